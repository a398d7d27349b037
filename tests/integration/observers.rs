//! The loop's observers see every sample and integration step, whatever is recorded: the
//! least zone margin does not depend on the recording period, nor do a desaturation run's
//! integration steps (its rows come from the integrator's dense output).

use lyra::scenario::desat::from_toml;
use lyra::scenario::Scenario;
use lyra::simulation::Simulation;
use std::path::Path;

fn scenario(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name)
}

/// A keep-out slew recorded every 100th sample reports the same least margin per zone as the
/// same slew recorded at every sample: the monitor watches the loop, not the recording.
#[test]
fn least_zone_margin_does_not_depend_on_the_recording() {
    let run = |every: u64| {
        let mut s = Scenario::load(&scenario("keepout_fig2_8.toml")).unwrap();
        s.record_every = every;
        let mut sim = Simulation::from_scenario(s).unwrap();
        let (rec, stats) = sim.run(|_| {}).unwrap();
        (rec.rows(), stats.slew.unwrap().min_margin_rad)
    };
    let (rows_all, every_sample) = run(1);
    let (rows_some, every_100th) = run(100);
    assert!(
        rows_all > 50 * rows_some,
        "{rows_all} rows against {rows_some}"
    );
    assert!(!every_sample.is_empty());
    assert_eq!(every_sample, every_100th);
    for (_, m) in &every_sample {
        assert!(m.is_finite());
    }
}

/// desat_heo recorded every 10 s takes no more integration steps than recorded every 600 s
/// (the bound is 1.1×; with dense output the steps are the same).
#[test]
fn desaturation_steps_do_not_depend_on_the_recording_period() {
    let text = std::fs::read_to_string(scenario("desat_heo.toml")).unwrap();
    let run = |period: &str| {
        let t = text.replace(
            "record_period = 600.0",
            &format!("record_period = {period}"),
        );
        assert!(
            text.contains("record_period = 600.0"),
            "the file sets the period"
        );
        let s = from_toml(&t, "desat_heo.toml").unwrap();
        lyra::desat::run(&s, |_| {}).unwrap()
    };
    let (rec_600, stats_600) = run("600.0");
    let (rec_10, stats_10) = run("10.0");
    assert!(rec_10.rows() > 50 * rec_600.rows());
    assert!(
        stats_10.steps as f64 <= 1.1 * stats_600.steps as f64,
        "{} steps recorded every 10 s against {} every 600 s",
        stats_10.steps,
        stats_600.steps
    );
    // The Sun watched at every step sees the same excursions whatever is recorded.
    assert_eq!(stats_10.sun, stats_600.sun);
    // Once the Sun is inside its limit, the watcher's largest angle is the recorded rows'
    // largest, or above it (the rows fall between the watched instants).
    let recorded = |rec: &lyra::recording::Recording| {
        let angles = rec.column("sun_angle").unwrap();
        let inside = angles
            .iter()
            .position(|&a| a <= stats_10.sun.limit_rad)
            .unwrap();
        angles[inside..].iter().copied().fold(0.0, f64::max)
    };
    let watched = stats_10.sun.max_angle_after_start_rad;
    println!(
        "Sun: watched {watched} rad, recorded every 10 s {} rad",
        recorded(&rec_10)
    );
    assert!(watched >= recorded(&rec_10) - 1e-9 && watched >= recorded(&rec_600) - 1e-9);
    // The same steps give the same orbit ends.
    for (a, b) in stats_10.orbits.iter().zip(&stats_600.orbits) {
        assert_eq!(a.t, b.t);
        assert!((a.k_norm - b.k_norm).abs() <= 1e-12 * a.k_norm.max(1.0));
    }
}
