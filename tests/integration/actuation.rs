//! Command delay and torque noise (`[controller] delay_s`, `[[wheels]] torque_noise`) on the
//! peer scenario: the delay held exactly on the loop's clock, the noise as specified and
//! constant over each control period. The wheels' body momentum H integrates the Ḣ acting, in
//! closed form between arrivals (the analytic plant's H is linear in time under a held Ḣ).

use lyra::recording::Recording;
use lyra::scenario::Scenario;
use lyra::simulation::Simulation;
use std::path::Path;

const PEER: &str = include_str!("../../scenarios/peer_basilisk.toml");

fn fly(text: &str) -> Recording {
    let s = Scenario::from_toml(text, "peer.toml", Path::new("scenarios")).unwrap();
    Simulation::from_scenario(s).unwrap().run(|_| {}).unwrap().0
}

fn with(delay: f64, noise: f64, duration: f64) -> String {
    PEER.replace("duration = 3600.0", &format!("duration = {duration}"))
        .replace("p = 0.5", &format!("p = 0.5\ndelay_s = {delay}"))
        .replace(
            "max_momentum = 50.0",
            &format!("max_momentum = 50.0\ntorque_noise = {noise}"),
        )
        .replace("every = 10", "every = 1")
}

/// What rounding leaves of a difference of two momenta near `h` that should be `expected`:
/// a few units in the last place of each, and of the per-wheel sums forming them.
fn rounding(h: f64, expected: f64) -> f64 {
    32.0 * f64::EPSILON * (h.abs() + expected.abs()) + 1e-30
}

fn columns(rec: &Recording, names: [&str; 3]) -> [Vec<f64>; 3] {
    names.map(|n| rec.column(n).unwrap())
}

/// A command computed at t_k acts from t_k + d. Over the hold [t_k, t_k+1] the command acting
/// at t_k goes on for the delay's part of a period past a whole number of periods, f = d − T⌊d/T⌋,
/// and the next one for the rest, so `H(t_k+1) − H(t_k) = Ḣ(t_k) f + Ḣ(t_k+1) (T − f)` with Ḣ
/// the recorded acting commands; the acting command at t_k is the one computed ⌊d/T⌋ + 1
/// samples before (⌈d/T⌉ when d is a whole number of periods).
#[test]
fn a_delay_is_held_exactly_on_the_loops_clock() {
    let period = 0.1;
    for (delay, lag) in [(0.02, 1usize), (0.25, 3), (0.1, 1)] {
        let rec = fly(&with(delay, 0.0, 60.0));
        let h = columns(&rec, ["h_x", "h_y", "h_z"]);
        let acting = columns(&rec, ["hdot_x", "hdot_y", "hdot_z"]);
        let asked = columns(&rec, ["hdot_cmd_x", "hdot_cmd_y", "hdot_cmd_z"]);
        let whole = (delay / period + 1e-9).floor();
        let f = delay - whole * period;
        let f = if f < 1e-12 { period } else { f };
        let mut largest = 0.0f64;
        for k in lag..rec.rows() - 1 {
            for axis in 0..3 {
                let expected = acting[axis][k] * f + acting[axis][k + 1] * (period - f);
                let got = h[axis][k + 1] - h[axis][k];
                let tol = rounding(h[axis][k], expected);
                assert!(
                    (got - expected).abs() <= tol,
                    "d = {delay}, k = {k}: {got:e} against {expected:e}"
                );
                assert_eq!(
                    acting[axis][k],
                    asked[axis][k - lag],
                    "d = {delay}, k = {k}"
                );
                largest = largest.max(acting[axis][k].abs());
            }
        }
        assert!(largest > 1e-3, "the wheels were commanded: {largest}");
        // Before the first command arrives the wheels are commanded nothing.
        assert_eq!(acting[0][0], 0.0);
    }
}

/// Each wheel's ḣ gets N(0, σ²) once per command: with three orthogonal wheels the acting Ḣ
/// less the controller's is that noise per axis. Over 6000 samples the standard deviation's
/// standard error is 1/√12000 ≈ 0.9 %, so 5 % is five of them, and the mean within 4σ/√n;
/// consecutive samples are uncorrelated (|ρ| < 4/√n); and each period's H grows by the noisy
/// Ḣ held, in closed form.
#[test]
fn torque_noise_is_as_specified_and_held_over_each_period() {
    let sigma = 1e-4;
    let rec = fly(&with(0.0, sigma, 600.0));
    let h = columns(&rec, ["h_x", "h_y", "h_z"]);
    let acting = columns(&rec, ["hdot_x", "hdot_y", "hdot_z"]);
    let asked = columns(&rec, ["hdot_cmd_x", "hdot_cmd_y", "hdot_cmd_z"]);
    let n = (rec.rows() - 1) as f64;
    for axis in 0..3 {
        let e: Vec<f64> = (0..rec.rows() - 1)
            .map(|k| acting[axis][k] - asked[axis][k])
            .collect();
        let mean = e.iter().sum::<f64>() / n;
        let sd = (e.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        assert!((sd / sigma - 1.0).abs() < 0.05, "axis {axis}: σ {sd:e}");
        assert!(
            mean.abs() < 4.0 * sigma / n.sqrt(),
            "axis {axis}: mean {mean:e}"
        );
        let rho = e.windows(2).map(|w| w[0] * w[1]).sum::<f64>() / (n * sd * sd);
        assert!(rho.abs() < 4.0 / n.sqrt(), "axis {axis}: ρ {rho}");
        for k in 0..rec.rows() - 1 {
            let got = h[axis][k + 1] - h[axis][k];
            let expected = acting[axis][k] * 0.1;
            assert!(
                (got - expected).abs() <= rounding(h[axis][k], expected),
                "k = {k}: {got:e} against {expected:e}, h {:e}",
                h[axis][k]
            );
        }
    }
}

/// No delay and no noise is the scenario as it was: the same recording, bit for bit, and no
/// actuation columns.
#[test]
fn without_delay_or_noise_nothing_changes() {
    let plain = PEER.replace("duration = 3600.0", "duration = 60.0");
    let base = fly(&plain);
    let zero = fly(&plain.replace("p = 0.5", "p = 0.5\ndelay_s = 0.0").replace(
        "max_momentum = 50.0",
        "max_momentum = 50.0\ntorque_noise = 0.0",
    ));
    assert_eq!(base.columns, zero.columns);
    assert_eq!(base.data, zero.data);
    assert!(!base.columns.iter().any(|c| c.starts_with("hdot_cmd")));
}

#[test]
fn bad_delays_and_noise_are_refused_naming_the_field() {
    let e = Scenario::from_toml(&with(-0.1, 0.0, 60.0), "peer.toml", Path::new("scenarios"))
        .err()
        .unwrap();
    assert_eq!(e.field, "controller.delay_s");
    let e = Scenario::from_toml(&with(0.0, -1.0, 60.0), "peer.toml", Path::new("scenarios"))
        .err()
        .unwrap();
    assert_eq!(e.field, "wheels[0].torque_noise");
    assert!(e.line.is_some());
}

/// A delay the run never reaches is flown as asked (any delay ≥ 0 is valid) and says so: no
/// command acts, so the attitude keeps its start, and the scenario's notes name the delay.
#[test]
fn a_delay_longer_than_the_run_is_noted() {
    let text = with(20.0, 0.0, 10.0);
    let s = Scenario::from_toml(&text, "peer.toml", Path::new("scenarios")).unwrap();
    assert!(
        s.notes
            .iter()
            .any(|n| n.contains("controller.delay_s = 20 s") && n.contains("no command acts")),
        "{:?}",
        s.notes
    );
    let rec = fly(&text);
    let hdot = rec.column("hdot_x").unwrap();
    assert!(hdot.iter().all(|v| *v == 0.0), "{hdot:?}");
    let shorter = Scenario::from_toml(&with(9.9, 0.0, 10.0), "peer.toml", Path::new("scenarios"));
    assert!(shorter.unwrap().notes.is_empty());
}

/// A keep-out slew's certificate takes the wheels to give the torque commanded: with torque
/// noise (unbounded, Gaussian) or bearing friction it does not hold as derived, and the
/// scenario's notes say so, naming each.
#[test]
fn torque_noise_and_friction_on_a_certified_slew_are_noted_as_outside_the_certificate() {
    let text = include_str!("../../scenarios/keepout_fig2_4.toml");
    let load = |t: &str| Scenario::from_toml(t, "fig2_4.toml", Path::new("scenarios")).unwrap();
    let outside = |s: &Scenario, what: &str| {
        s.notes
            .iter()
            .any(|n| n.contains("does not cover") && n.contains(what))
    };
    assert!(!load(text)
        .notes
        .iter()
        .any(|n| n.contains("does not cover")));
    let noisy = text.replace(
        "max_momentum = 5.0",
        "max_momentum = 5.0\ntorque_noise = 1e-6",
    );
    assert!(outside(&load(&noisy), "wheel torque noise"));
    let rubbing = text.replace(
        "max_momentum = 5.0",
        "max_momentum = 5.0\nfriction = { coulomb = 1e-5 }",
    );
    assert!(outside(&load(&rubbing), "wheel bearing friction"));
}
