//! The Rapier plant's cost against the analytic plant's, side by side in one run:
//! `scenarios/rapier_slew.toml` as shipped (the Rapier multibody plant at its default step and
//! substeps, 0.025 s × 20, the bus on its pivot) and with only its `plant` key swapped to
//! "analytic" (RK4 at the file's 0.01 s), the same closed loop, controller and recording; and a
//! third run on the Rapier plant at 0.002 s × 4, a fine setting whose energy drift is a third
//! of the default's. Each flies the slew's first 20 s, so each figure divided by 20 is the
//! cost per simulated second; their ratio is what BENCHMARKS.md quotes
//! (`cargo bench --bench lyra -- plant_swap/ && scripts/bench-medians.sh`).

use criterion::{criterion_group, BatchSize, Criterion};
use lyra::scenario::Scenario;
use lyra::simulation::Simulation;
use std::hint::black_box;
use std::path::Path;

const SIMULATED_SECONDS: f64 = 20.0;

/// The slew with `plant` swapped in, and the Rapier step and substeps replaced when given.
fn slew(plant: &str, rapier_step: Option<(f64, usize)>) -> Scenario {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let text = std::fs::read_to_string(dir.join("rapier_slew.toml")).unwrap();
    let text = text.replacen("plant = \"rapier\"", &format!("plant = \"{plant}\""), 1);
    let mut s = Scenario::from_toml(&text, "rapier_slew.toml", &dir).unwrap();
    s.duration = SIMULATED_SECONDS;
    if let (Some(spec), Some((dt, substeps))) = (s.rapier.as_mut(), rapier_step) {
        spec.dt = dt;
        spec.substeps = substeps;
    }
    s
}

fn plant_swap(c: &mut Criterion) {
    let mut g = c.benchmark_group("plant_swap");
    g.sample_size(10);
    for (name, plant, rapier_step) in [
        ("analytic", "analytic", None),
        ("rapier_default", "rapier", None),
        ("rapier_0.002x4", "rapier", Some((0.002, 4))),
    ] {
        g.bench_function(format!("rapier_slew_20s_{name}"), |b| {
            b.iter_batched(
                || Simulation::from_scenario(slew(plant, rapier_step)).unwrap(),
                |mut sim| black_box(sim.run(|_| {}).unwrap().1.steps),
                BatchSize::LargeInput,
            )
        });
    }
    g.finish();
}

criterion_group!(benches, plant_swap);
