//! Chapter 3 costs: synthesising the 300 s reference of sec. 3.7 (the route ODE with
//! its feasibility checks), and the closed loop of `scenarios/route_l1000.toml` (3000 control
//! samples through the wheels, reference evaluated every sample), each against the peer
//! scenario's 3000-sample loop as a baseline.

use criterion::{criterion_group, Criterion};
use lyra::scenario::Scenario;
use lyra::simulation::Simulation;
use std::hint::black_box;
use std::path::Path;

fn load(name: &str) -> Scenario {
    Scenario::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenarios")
            .join(name),
    )
    .unwrap()
}

fn route(c: &mut Criterion) {
    let mut g = c.benchmark_group("route");
    g.sample_size(10);
    // Loading the scenario synthesises the reference: the file is tiny, the ODE is the cost.
    g.bench_function("synthesise_300s", |b| {
        b.iter(|| black_box(load("route_l1000.toml").duration))
    });
    g.bench_function("closed_loop_300s", |b| {
        b.iter(|| {
            let mut sim = Simulation::from_scenario(load("route_l1000.toml")).unwrap();
            black_box(sim.run(|_| {}).unwrap().1.steps)
        })
    });
    g.bench_function("peer_baseline_300s", |b| {
        b.iter(|| {
            let mut s = load("peer_basilisk.toml");
            s.duration = 300.0;
            let mut sim = Simulation::from_scenario(s).unwrap();
            black_box(sim.run(|_| {}).unwrap().1.steps)
        })
    });
    g.finish();
}

criterion_group!(benches, route);
