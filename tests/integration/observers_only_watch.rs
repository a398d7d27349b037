//! Observers only watch. A run with one more observer (a stop rule that never fires, which
//! asks for the law's figures at every sample) and runs recorded more or less often must agree
//! exactly at every sample they both record, and in every running figure: what is watched or
//! recorded never changes the trajectory.

use lyra::observe::tally::RunStats;
use lyra::scenario::Scenario;
use lyra::simulation::Simulation;
use std::path::Path;

fn load(name: &str, duration: f64) -> Scenario {
    let mut s = Scenario::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenarios")
            .join(name),
    )
    .unwrap();
    s.duration = duration;
    s
}

fn run(mut s: Scenario, every: u64) -> (lyra::recording::Recording, RunStats) {
    s.record_every = every;
    Simulation::from_scenario(s).unwrap().run(|_| {}).unwrap()
}

/// The run with a stop rule that never fires: one more observer at every sample.
fn run_general(mut s: Scenario, every: u64) -> (lyra::recording::Recording, RunStats) {
    s.record_every = every;
    let mut sim = Simulation::from_scenario(s).unwrap();
    sim.stop = Some(lyra::control::StopRule {
        err_angle: -1.0,
        rate: -1.0,
        hold: 0.0,
    });
    let out = sim.run(|_| {}).unwrap();
    assert!(!out.1.stopped_converged);
    out
}

/// The same recorded samples with and without the extra observer, and recorded at other periods.
#[test]
fn a_never_firing_stop_rule_changes_nothing() {
    let (plain_rec, plain) = run(load("peer_basilisk.toml", 300.0), 25);
    let (general_rec, general) = run_general(load("peer_basilisk.toml", 300.0), 25);
    assert_eq!(plain_rec.data, general_rec.data);
    assert_eq!(plain.max_wheel_momentum, general.max_wheel_momentum);
    assert_eq!(plain.max_err_angle_rad, general.max_err_angle_rad);
    assert_eq!(plain.control_samples, general.control_samples);
}

/// peer_basilisk: analytic plant, no disturbance, fixed inertial reference (the loop compiled
/// with the plant and without environment torques). bounds_demo: disturbances the law does not
/// know (the environment path). route_l1000: a moving reference, gravity gradient and drag.
/// rapier_slew: the Rapier plant, called through the trait.
#[test]
fn observers_do_not_change_the_run() {
    for (name, duration) in [
        ("peer_basilisk.toml", 600.0),
        ("bounds_demo.toml", 300.0),
        ("route_l1000.toml", 100.0),
        ("rapier_slew.toml", 20.0),
    ] {
        let (every_sample, all_stats) = run_general(load(name, duration), 1);
        let (sparse, sparse_stats) = run(load(name, duration), 25);
        assert!(sparse.rows() > 3, "{name}: too few rows to compare");
        let last = every_sample.rows() - 1;
        for i in 0..sparse.rows() {
            // Row i of the sparse run is sample 25 i, except the last, which is the final one.
            let k = if i + 1 == sparse.rows() { last } else { 25 * i };
            assert_eq!(
                sparse.row(i),
                every_sample.row(k),
                "{name}: sample {k} differs between the two paths"
            );
        }
        let figures = |s: &RunStats| {
            (
                s.steps,
                s.control_samples,
                s.torque_saturation_samples,
                s.momentum_saturation_samples,
                s.torque_demand_over_limit_samples,
                s.max_wheel_momentum,
                s.max_requested_torque,
                s.max_err_angle_rad,
                s.final_err_angle_rad,
                s.lyapunov_final,
            )
        };
        assert_eq!(
            figures(&sparse_stats),
            figures(&all_stats),
            "{name}: running figures differ"
        );
        assert!(
            all_stats.max_requested_torque > 0.0 && all_stats.steps > 100,
            "{name}: the compared run must do something"
        );
    }
}
