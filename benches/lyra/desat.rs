//! Chapter 4 cost: the 10-orbit HEO run of `scenarios/desat_heo.toml` (25.8 simulated days,
//! 223 081 control samples of 10 s), against the same loop with the environment off (no
//! gravity gradient, vanishing panels): the ratio is what solar pressure and the gravity
//! gradient cost at every integrator stage.

use criterion::{criterion_group, Criterion};
use lyra::scenario::Scenario;
use lyra::simulation::Simulation;
use std::hint::black_box;
use std::path::Path;

fn text() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/desat_heo.toml"))
        .unwrap()
}

fn desat(c: &mut Criterion) {
    let mut g = c.benchmark_group("desat");
    g.sample_size(10);
    let run = |text: &str| {
        let s = Scenario::from_toml(text, "desat_heo.toml", Path::new(".")).unwrap();
        let mut sim = Simulation::from_scenario(s).unwrap();
        sim.record_every = u64::MAX;
        sim.run(|_| {}).unwrap().1.control_samples
    };
    let full = text();
    g.bench_function("heo_10_orbits", |b| b.iter(|| black_box(run(&full))));
    let free = full
        .replacen(
            "regime_radius = 1.5e7",
            "regime_radius = 1.5e7\ngravity_gradient = false",
            1,
        )
        .replace("area = 1.5", "area = 1e-300");
    g.bench_function("heo_10_orbits_torque_free", |b| {
        b.iter(|| black_box(run(&free)))
    });
    g.finish();
}

criterion_group!(benches, desat);
