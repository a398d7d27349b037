//! A converging run must never leave its state in subnormal numbers (which slow x86 by up to
//! 100×): peer_basilisk for 36 000 s drives its errors through 1e-300 and below.

use lyra::runner::Simulation;
use lyra::scenario::Scenario;
use std::path::Path;

#[test]
fn state_never_holds_subnormal_numbers_as_errors_decay() {
    let mut s =
        Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/peer_basilisk.toml"))
            .unwrap();
    s.duration = 36000.0;
    s.record_every = 100;
    let (rec, stats) = Simulation::from_scenario(s).unwrap().run(|_| {}).unwrap();
    assert_eq!(
        stats.final_err_angle_rad, 0.0,
        "the error decays below every normal number"
    );
    let mut subnormal = 0;
    for name in [
        "q_x",
        "q_y",
        "q_z",
        "w_x",
        "w_y",
        "w_z",
        "h_x",
        "h_y",
        "h_z",
        "h_wheel_1",
        "h_wheel_2",
        "h_wheel_3",
    ] {
        subnormal += rec
            .column(name)
            .unwrap()
            .iter()
            .filter(|v| **v != 0.0 && !v.is_normal())
            .count();
    }
    assert_eq!(subnormal, 0);
}
