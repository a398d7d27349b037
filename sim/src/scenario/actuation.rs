//! `[controller] delay_s` and each wheel's `torque_noise` (`crate::actuation`), and what the
//! run's notes say about them: a delay the run never reaches, and the torques a keep-out
//! slew's certificate does not cover.

use super::locator::Locator;
use super::spacecraft::WheelFile;
use crate::actuation::ActuationSpec;
use crate::error::ScenarioError;

/// The delay and noise, validated; None when both are zero.
pub(super) fn spec(
    loc: &Locator,
    delay: f64,
    wheels: &[WheelFile],
    seed: u64,
) -> Result<Option<ActuationSpec>, ScenarioError> {
    if !(delay.is_finite() && delay >= 0.0) {
        return Err(loc.error(
            "controller.delay_s",
            format!("{delay} must be zero or more"),
        ));
    }
    let mut noise = Vec::with_capacity(wheels.len());
    for (i, w) in wheels.iter().enumerate() {
        if !(w.torque_noise.is_finite() && w.torque_noise >= 0.0) {
            return Err(loc.error(
                &format!("wheels[{i}].torque_noise"),
                format!("{} must be zero or more", w.torque_noise),
            ));
        }
        noise.push(w.torque_noise);
    }
    if delay == 0.0 && noise.iter().all(|n| *n == 0.0) {
        return Ok(None);
    }
    Ok(Some(ActuationSpec {
        delay,
        torque_noise: noise,
        seed,
    }))
}

/// Why an estimated three-axis run has no pointing bound.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum NoPointing {
    /// The linearised loop cannot stand the command delay: the least axis's margin, s.
    Delay { margin: f64 },
    /// The control period is not shorter than the longest the hold's bound allows, s.
    Hold { longest: f64 },
    /// Every star tracker has an exclusion that nothing keeps it clear of, so the knowledge
    /// bound counts none working, and the filter's covariance has no steady state.
    Blinded,
}

/// The notes a run gets: a delay not shorter than the run (any delay ≥ 0 is valid, and none of
/// its commands acts), why a three-axis run on estimated knowledge has no pointing bound, and,
/// for a keep-out slew, every torque its certificate leaves out. The
/// law's V̇ = −k_ω|ω|² (2.5) holds with the torques it does not cancel at zero; noise,
/// friction and unknown disturbances break that, and the zone monitors watch them all.
pub(super) fn notes(
    actuation: Option<&ActuationSpec>,
    duration: f64,
    slew: bool,
    friction: bool,
    unknown_disturbances: bool,
    no_pointing: Option<NoPointing>,
    control_period: f64,
) -> Vec<String> {
    let mut notes = Vec::new();
    let delay = actuation.map_or(0.0, |a| a.delay);
    match no_pointing {
        Some(NoPointing::Delay { margin }) => notes.push(format!(
            "knowledge.pointing is not given: with controller.delay_s = {delay} s the linearised loop J α̈ + k_ω α̇(t − d) + 2k_a α(t − d) = M is unstable about an axis, whose delay margin is {margin} s (or, that close to it, too lightly damped to settle within the bound's integration)"
        )),
        Some(NoPointing::Hold { longest }) => notes.push(format!(
            "knowledge.pointing is not given: the hold's bound needs control_period below {longest:.4} s (1/V of the command's impulse response, controller/src/bounds/held.rs), and it is {control_period} s"
        )),
        Some(NoPointing::Blinded) => notes.push(
            "knowledge.pointing is not given: every star tracker has an exclusion that may blind it, and nothing in the run plans it clear (a keep-out slew does), so the knowledge bound counts each tracker blinded all run, where the filter's covariance has no steady state; a tracker without exclusions gives one".to_string()
        ),
        None => {}
    }
    if let Some(a) = actuation.filter(|a| a.delay >= duration) {
        notes.push(format!(
            "controller.delay_s = {} s is not shorter than the run ({duration} s): no command acts in it",
            a.delay
        ));
    }
    let noise = actuation.is_some_and(|a| a.torque_noise.iter().any(|n| *n > 0.0));
    let outside: Vec<&str> = [
        (noise, "wheel torque noise"),
        (friction, "wheel bearing friction"),
        (unknown_disturbances, "disturbances the law does not know"),
    ]
    .into_iter()
    .filter_map(|(present, what)| present.then_some(what))
    .collect();
    if slew && !outside.is_empty() {
        notes.push(format!(
            "the keep-out certificate takes every torque the law does not cancel to be zero, and does not cover {} (the zone monitors still watch every integration step)",
            outside.join(", ")
        ));
    }
    notes
}
