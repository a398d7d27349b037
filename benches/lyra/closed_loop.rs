//! Cost of one closed-loop step (law + wheel realisation + RK4 plant step) and of its parts, on
//! the peer_basilisk configuration. `cargo bench --bench lyra`.

use criterion::{criterion_group, BatchSize, Criterion};
use lyra::plant::Plant;
use lyra::scenario::Scenario;
use lyra::simulation::Simulation;
use lyra_controller::{Attitude, BodyState, Reference, ThreeAxisLaw};
use lyra_plant::env::torque::NoTorque;
use lyra_plant::WheelCommand;
use nalgebra::{Matrix3, Vector3};
use std::hint::black_box;
use std::path::Path;

pub(crate) fn peer() -> Scenario {
    Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/peer_basilisk.toml"))
        .unwrap()
}

fn parts(c: &mut Criterion) {
    let j = Matrix3::from_diagonal(&Vector3::new(2.0, 3.0, 4.0));
    let state = BodyState {
        attitude: Attitude::from_axis_angle(&Vector3::new(1.0, 1.0, 1.0), 0.7).unwrap(),
        w: Vector3::new(0.01, -0.02, 0.005),
        h: Vector3::new(0.1, 0.0, -0.05),
    };
    let r = Reference::inertial(Attitude::identity());
    let law = ThreeAxisLaw::Mrp { k: 0.05, p: 0.5 };
    c.bench_function("law_mrp_evaluate", |b| {
        b.iter(|| black_box(law.evaluate(black_box(&state), &r, &j, &Vector3::zeros())))
    });
    c.bench_function("law_mrp_torque", |b| {
        b.iter(|| black_box(law.torque(black_box(&state), &r, &j, &Vector3::zeros())))
    });
    let s = peer();
    let wheels = s.wheels.clone();
    let mut rates = [0.0; 3];
    c.bench_function("wheel_realise_3", |b| {
        b.iter(|| {
            black_box(wheels.realise(
                black_box(&Vector3::new(0.01, 0.02, -0.01)),
                &state.w,
                &state.h,
                &[0.1, 0.0, -0.05],
                0.1,
                &mut rates,
            ))
        })
    });
    let mut sim = Simulation::from_scenario(peer()).unwrap();
    let cmd_rates = [0.0; 3];
    let cmd = WheelCommand {
        hdot: Vector3::zeros(),
        wheel_rates: &cmd_rates,
    };
    c.bench_function("plant_rk4_step", |b| {
        b.iter(|| sim.plant.advance(0.1, black_box(&cmd), &NoTorque).unwrap())
    });
}

/// Whole runs of peer_basilisk as shipped (recording every 10th sample), 3600 s and 36000 s
/// (36 000 and 360 000 steps): divide by the steps for µs/step. The long run's errors decay
/// through the subnormal range; its cost per step must match the short run's. The third run
/// records every 100th sample, to show what the recorded rows cost. Reading and building the
/// scenario is set-up, outside the timing (as `sim_wall_s` in summary.json leaves it out);
/// `Simulation::run` is timed whole.
fn whole_run(c: &mut Criterion) {
    let mut g = c.benchmark_group("peer_basilisk_run");
    g.sample_size(10);
    for (name, duration, every) in [
        ("3600s", 3600.0, None),
        ("36000s", 36000.0, None),
        ("3600s_every_100", 3600.0, Some(100)),
    ] {
        g.bench_function(name, |b| {
            b.iter_batched(
                || {
                    let mut s = peer();
                    s.duration = duration;
                    if let Some(every) = every {
                        s.record_every = every;
                    }
                    Simulation::from_scenario(s).unwrap()
                },
                |mut sim| black_box(sim.run(|_| {}).unwrap().1.steps),
                BatchSize::LargeInput,
            )
        });
    }
    g.finish();
}

/// The same hour of the peer scenario flown on the true state, on estimated knowledge with
/// frictionless wheels (`peer_estimated.toml` without its `friction` lines: a 5 Hz tracker
/// 0.05 s late and a 10 Hz gyro into the MEKF), and as shipped (with bearing friction, which
/// integrates the wheels with the body) against the same wheels on the true state, all 36 000
/// control samples: the ratios are the estimator's and the sensors' cost per control step, and
/// the friction's, in the same run.
fn knowledge_cost(c: &mut Criterion) {
    let mut g = c.benchmark_group("knowledge");
    g.sample_size(10);
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let read = |file: &str| std::fs::read_to_string(dir.join(file)).unwrap();
    let estimated = read("peer_estimated.toml");
    let frictionless: String = estimated
        .lines()
        .filter(|l| !l.starts_with("friction = "))
        .map(|l| format!("{l}\n"))
        .collect();
    // The shipped scenario on the true state: the same wheels and friction, its knowledge's
    // sections left out up to the next section it keeps.
    let mut skipping = false;
    let truth_friction: String = estimated
        .lines()
        .filter(|l| {
            if l.starts_with('[') {
                skipping = ["[[star_tracker]]", "[gyro]", "[estimator]"].contains(l);
            }
            !skipping
        })
        .map(|l| match l {
            "knowledge = \"estimated\"" => "knowledge = \"truth\"\n".to_string(),
            l => format!("{l}\n"),
        })
        .collect();
    for (name, text) in [
        ("truth", read("peer_basilisk.toml")),
        ("estimated", frictionless),
        ("truth_friction", truth_friction),
        ("estimated_friction", estimated),
    ] {
        g.bench_function(name, |b| {
            b.iter_batched(
                || {
                    let s = Scenario::from_toml(&text, name, &dir).unwrap();
                    Simulation::from_scenario(s).unwrap()
                },
                |mut sim| black_box(sim.run(|_| {}).unwrap().1.control_samples),
                BatchSize::LargeInput,
            )
        });
    }
    g.finish();
}

criterion_group!(benches, parts, whole_run, knowledge_cost);
