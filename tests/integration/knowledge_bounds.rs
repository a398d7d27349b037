//! The accuracy bound of sec. 1.5–1.6 with knowledge error (`lyra_controller::bounds`'s
//! knowledge module): the shipped bounds demonstration (the quaternion law holding an inertial
//! attitude under a constant-plus-harmonic disturbance of at most 5e-4 N·m per axis) flown on
//! a coarse star tracker (600″ across, 2000″ about its boresight), a gyro and the MEKF over 20
//! seeds. Once the start has settled (the loop's
//! own settling horizon, and the filter's convergence), every seed's true attitude error stays
//! within the pointing bound on every axis, and the bound is not vacuous: within 3× of the
//! largest error seen.

use lyra::scenario::Scenario;
use lyra::simulation::Simulation;
use rayon::prelude::*;
use std::path::Path;

const BOUNDS_DEMO: &str = include_str!("../../scenarios/bounds_demo.toml");
const TRACKER: &str = r#"
[[star_tracker]]
boresight = [0.0, 0.0, 1.0]
noise_cross_arcsec = 600.0
noise_about_arcsec = 2000.0
rate_hz = 2.0
latency_s = 0.05

"#;

fn scenario(seed: u64) -> String {
    BOUNDS_DEMO.replacen(
        "control_period = 0.05",
        &format!("control_period = 0.05\nknowledge = \"estimated\"\nseed = {seed}"),
        1,
    ) + TRACKER
        + &crate::common::gyro_and_filter(20.0, 0.05, 2.0)
}

/// When the start has settled, s: the loop's own settling horizon and the filter's
/// convergence.
const SETTLED: f64 = 300.0;

/// The pointing bound `text`'s scenario gives, and its notes.
fn bound_of(text: &str) -> (Option<lyra::knowledge_bound::PointingBound>, Vec<String>) {
    let s = Scenario::from_toml(text, "kb.toml", Path::new(".")).unwrap();
    (s.knowledge.and_then(|k| k.pointing), s.notes)
}

/// Fly `text`: each axis's largest true error after [`SETTLED`], rad, and the recording. The
/// run gives its pointing bound.
fn worst_error_after_settling(text: &str) -> ([f64; 3], lyra::recording::Recording) {
    let s = Scenario::from_toml(text, "kb.toml", Path::new(".")).unwrap();
    let (rec, stats) = Simulation::from_scenario(s).unwrap().run(|_| {}).unwrap();
    assert!(stats.knowledge.unwrap().pointing.is_some());
    let t = rec.column("t").unwrap();
    let from = t.iter().position(|&t| t >= SETTLED).unwrap();
    let worst = ["err_x", "err_y", "err_z"].map(|c| {
        rec.column(c).unwrap()[from..]
            .iter()
            .map(|e| e.abs())
            .fold(0.0, f64::max)
    });
    (worst, rec)
}

#[test]
fn the_pointing_bound_holds_on_estimated_knowledge_and_is_not_vacuous() {
    let s = Scenario::from_toml(&scenario(0), "kb.toml", Path::new(".")).unwrap();
    let bound = s
        .knowledge
        .as_ref()
        .and_then(|k| k.pointing.clone())
        .expect("a pointing bound");
    // The truth's bound is `lyra bounds`'s: the shipped demo's M_max = 5e-4 N·m per axis.
    assert_eq!(bound.m_max_n_m, [5e-4; 3]);
    let worst: Vec<[f64; 3]> = (0..20u64)
        .into_par_iter()
        .map(|seed| worst_error_after_settling(&scenario(seed)).0)
        .collect();
    let mut past_control = false;
    for i in 0..3 {
        let seen = worst.iter().map(|w| w[i]).fold(0.0, f64::max);
        let (b, control) = (bound.pointing_bound_rad[i], bound.control_bound_rad[i]);
        println!(
            "axis {i}: largest true error after {SETTLED} s over 20 seeds {:.3e} rad; bound {:.3e} (control {:.3e}, knowledge {:.3e}); ratio {:.2}",
            seen,
            b,
            control,
            b - control,
            b / seen
        );
        assert!(seen <= b, "axis {i}: {seen} over {b}");
        assert!(b <= 3.0 * seen, "axis {i}: {b} against {seen}");
        past_control |= seen > control;
    }
    // The knowledge error is part of what is seen: the truth's own bound is passed on some axis
    // (the tracker's 2000″ about its boresight, body z), so the bound needs its knowledge terms.
    assert!(past_control);
    println!("{:?}", bound.knowledge);
}

/// Bearing friction is a torque the law does not cancel (it commands ḣ_i, the bearing takes
/// F_i of it), so the pointing bound takes its peak with the disturbances': the same demo with
/// the wheels biased to 2 N·m·s (none crosses zero in the run) and 1 mN·m of Coulomb friction
/// on each. Each wheel lies along a body axis, so each axis's M_max gains exactly f_c. Over 8
/// seeds the true error stays within that bound after the start settles, and passes the bound
/// that leaves friction out: the friction's term is needed.
#[test]
fn the_pointing_bound_takes_the_bearings_friction() {
    let rubbing = |seed: u64| {
        scenario(seed).replace(
            "max_momentum = 20.0",
            "max_momentum = 20.0\nmomentum0 = 2.0\nfriction = { coulomb = 1e-3 }",
        )
    };
    let bound_of = |text: &str| {
        let s = Scenario::from_toml(text, "kb.toml", Path::new(".")).unwrap();
        s.knowledge
            .and_then(|k| k.pointing)
            .expect("a pointing bound")
    };
    let with = bound_of(&rubbing(0));
    let without = bound_of(&rubbing(0).replace("friction = { coulomb = 1e-3 }", ""));
    for i in 0..3 {
        assert!(
            (with.m_max_n_m[i] - (5e-4 + 1e-3)).abs() < 1e-18,
            "{:?}",
            with.m_max_n_m
        );
        assert_eq!(without.m_max_n_m[i], 5e-4);
    }
    let worst: Vec<[f64; 3]> = (0..8u64)
        .into_par_iter()
        .map(|seed| {
            let (worst, rec) = worst_error_after_settling(&rubbing(seed));
            for wheel in ["h_wheel_1", "h_wheel_2", "h_wheel_3"] {
                let h = rec.column(wheel).unwrap();
                assert!(h.iter().all(|h| *h > 0.0), "{wheel} crossed zero");
            }
            worst
        })
        .collect();
    let mut past_frictionless = false;
    for i in 0..3 {
        let seen = worst.iter().map(|w| w[i]).fold(0.0, f64::max);
        let (b, b0) = (with.pointing_bound_rad[i], without.pointing_bound_rad[i]);
        println!(
            "axis {i}: largest true error {seen:.3e} rad; bound {b:.3e}, without friction {b0:.3e}"
        );
        assert!(seen <= b, "axis {i}: {seen} over {b}");
        past_frictionless |= seen > b0;
    }
    assert!(past_frictionless);
}

/// With a command delay the bound is the delayed loop's (`bounds::delayed`): over 8 seeds with
/// a 1.5 s delay (thirty control periods, 0.7 of the x axis's delay margin) the true error
/// stays within it after the start settles, and within 3× of it. Past the loop's
/// delay margin (2.107 s about x, from the crossover's phase) there is none, and the notes
/// say why and name the margin.
#[test]
fn the_pointing_bound_of_a_delayed_loop_holds() {
    const D: f64 = 1.5;
    let delayed = |seed: u64, d: f64| {
        scenario(seed).replacen("k_w = 1.2", &format!("k_w = 1.2\ndelay_s = {d}"), 1)
    };
    let bound = bound_of(&delayed(0, D)).0.expect("a pointing bound");
    let undelayed = bound_of(&scenario(0)).0.unwrap();
    assert_eq!(bound.delay_s, D);
    let worst: Vec<[f64; 3]> = (0..8u64)
        .into_par_iter()
        .map(|seed| worst_error_after_settling(&delayed(seed, D)).0)
        .collect();
    for i in 0..3 {
        let seen = worst.iter().map(|w| w[i]).fold(0.0, f64::max);
        let (b, b0) = (bound.pointing_bound_rad[i], undelayed.pointing_bound_rad[i]);
        println!("axis {i}: largest true error {seen:.3e} rad with a {D} s delay; bound {b:.3e} (undelayed {b0:.3e})");
        assert!(seen <= b && b <= 3.0 * seen, "axis {i}: {seen} against {b}");
    }
    // The margin the note names, by hand: J = 2 (the x axis, the highest crossover), the
    // quaternion law's k_a = k_q/4 = 0.1 and k_ω = 1.2; ω_c² solves J²ω⁴ = k_ω²ω² + 4k_a².
    let margin = crate::common::delay_margin_by_hand(2.0, 0.1, 1.2);
    assert!(D < 0.75 * margin && 3.0 > margin);
    let (none, notes) = bound_of(&delayed(0, 3.0));
    assert!(none.is_none());
    let note = notes
        .iter()
        .find(|n| n.contains("knowledge.pointing is not given") && n.contains("unstable"))
        .unwrap_or_else(|| panic!("{notes:?}"));
    let named = crate::common::number_after(note, "whose delay margin is ");
    assert!(
        (named - margin).abs() <= 1e-12 * margin,
        "{named} against {margin}"
    );
}

/// The control period is a hold: the command computed at a sample acts until the next, and
/// the bound takes it as a torque of at most T V(φ) times the loop's inputs (the held module of
/// `lyra_controller::bounds`). At about half the longest period that allows, the demo's true error
/// stays within the sampled bound over 8 seeds, and the bound exceeds the short period's by the
/// hold's factor; past the longest period there is no bound, and the notes name the limit.
#[test]
fn the_pointing_bound_takes_the_hold() {
    let s = Scenario::from_toml(&scenario(0), "kb.toml", Path::new(".")).unwrap();
    let lyra::control::Control::ThreeAxis { law, .. } = &s.control else {
        unreachable!("the demo tracks")
    };
    let longest = lyra::knowledge_bound::longest_held_period(law, &s.inertia, 0.0).unwrap();
    // About half the longest, a whole number of the gyro's 0.05 s intervals.
    let period = (0.5 * longest / 0.05).floor() * 0.05;
    let held = |seed: u64, t: f64| {
        scenario(seed).replacen("control_period = 0.05", &format!("control_period = {t}"), 1)
    };
    let bound = bound_of(&held(0, period)).0.expect("a pointing bound");
    let short = bound_of(&scenario(0)).0.unwrap();
    assert_eq!(bound.period_s, period);
    let worst: Vec<[f64; 3]> = (0..8u64)
        .into_par_iter()
        .map(|seed| worst_error_after_settling(&held(seed, period)).0)
        .collect();
    for i in 0..3 {
        let seen = worst.iter().map(|w| w[i]).fold(0.0, f64::max);
        let (b, b0) = (bound.pointing_bound_rad[i], short.pointing_bound_rad[i]);
        println!(
            "axis {i}: largest true error {seen:.3e} rad at T = {period:.3} s (longest {longest:.3} s); bound {b:.3e} (factor {:.3}; at 0.05 s {b0:.3e})",
            bound.hold_factor[i]
        );
        assert!(seen <= b, "axis {i}: {seen} against {b}");
        assert!(bound.hold_factor[i] > short.hold_factor[i]);
    }
    let (none, notes) = bound_of(&held(0, ((1.1 * longest) / 0.05).ceil() * 0.05));
    assert!(none.is_none());
    assert!(
        notes
            .iter()
            .any(|n| n.contains("knowledge.pointing is not given")
                && n.contains("control_period below")),
        "{notes:?}"
    );
}
