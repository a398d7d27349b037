//! The loop's observers see every sample and integration step, whatever is recorded: the
//! least zone margin does not depend on the recording period, nor do a desaturation run's
//! integration steps (its rows come from the integrator's dense output).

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

/// desat_heo recorded at every control sample watches the same Sun and ends its orbits with
/// the same momenta, to the bit, as recorded every 60th: the recorder only watches.
#[test]
fn desaturation_figures_do_not_depend_on_the_recording_period() {
    let text = std::fs::read_to_string(scenario("desat_heo.toml")).unwrap();
    let every = "every = 60 ";
    assert!(text.contains(every), "the file spaces the records");
    let run = |n: &str| crate::desat::run_text(&text.replacen(every, &format!("every = {n} "), 1));
    let (rec_60, stats_60) = run("60");
    let (rec_1, stats_1) = run("1");
    assert!(rec_1.rows() > 50 * rec_60.rows());
    assert_eq!(stats_1.sun, stats_60.sun);
    // Once the Sun is inside its limit, the watcher's largest angle is the recorded rows'
    // largest, or above it (it watches the integration steps between them too).
    let recorded = |rec: &lyra::recording::Recording| {
        let angles = rec.column("sun_angle").unwrap();
        let inside = angles
            .iter()
            .position(|&a| a <= stats_1.sun.limit_rad)
            .unwrap();
        angles[inside..].iter().copied().fold(0.0, f64::max)
    };
    let watched = stats_1.sun.max_angle_after_start_rad;
    println!(
        "Sun: watched {watched} rad, recorded at every sample {} rad",
        recorded(&rec_1)
    );
    assert!(watched >= recorded(&rec_1) - 1e-12 && watched >= recorded(&rec_60) - 1e-12);
    for (a, b) in stats_1.orbits.iter().zip(&stats_60.orbits) {
        assert_eq!((a.t, a.k_norm, a.h_norm), (b.t, b.k_norm, b.h_norm));
    }
}
