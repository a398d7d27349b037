//! Chapter 4 cost: the 10-orbit HEO run of `scenarios/desat_heo.toml` (25.8
//! simulated days) with adaptive Dormand–Prince landing on every event, against the same
//! loop on fixed-step RK4 at 1 s over one orbit (its cost per simulated day is the baseline).

use criterion::{criterion_group, Criterion};
use lyra::desat::run;
use lyra::scenario::desat::from_toml;
use std::hint::black_box;
use std::path::Path;

fn text() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/desat_heo.toml"))
        .unwrap()
}

fn desat(c: &mut Criterion) {
    let mut g = c.benchmark_group("desat");
    g.sample_size(10);
    let adaptive = from_toml(&text(), "desat_heo.toml").unwrap();
    g.bench_function("heo_10_orbits_adaptive", |b| {
        b.iter(|| black_box(run(&adaptive, |_| {}).unwrap().1.steps))
    });
    let fixed = from_toml(
        &text().replacen("orbits = 10", "orbits = 1", 1).replacen(
            "[desaturation]",
            "[integrator]\nkind = \"rk4\"\ndt = 1.0\n\n[desaturation]",
            1,
        ),
        "desat_heo_rk4.toml",
    )
    .unwrap();
    g.bench_function("heo_1_orbit_rk4_1s", |b| {
        b.iter(|| black_box(run(&fixed, |_| {}).unwrap().1.steps))
    });
    g.finish();
}

criterion_group!(benches, desat);
