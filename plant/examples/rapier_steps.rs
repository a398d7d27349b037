//! The Rapier plant's accuracy and cost against its step and substeps, for choosing them:
//! `cargo run --release -p lyra-plant --example rapier_steps` prints, for each (dt, substeps),
//! the drift of the torque-free gyrostat's conserved energy ½ωᵀJω and of its total angular
//! momentum |K| over 600 s, and the wall time per simulated second, beside the analytic plant's
//! on the same run (BENCHMARKS.md quotes the table). The scene is built as `RapierPlant::new`
//! builds it, the bus on its pivot at the centre of mass; a last row flies the default step
//! with the bus on a free joint, the plain form, for its cost. The spacecraft is the peer's,
//! J = diag(2, 3, 4), turning at (0.05, −0.03, 0.02) rad/s with the wheels' momenta held, once
//! with the wheels holding (0.8, −0.5, 0.3) N·m·s and once (1.3, −2.4, 3.2) N·m·s (16–40 rad/s).

use lyra_controller::Attitude;
use lyra_plant::analytic::{AnalyticPlant, Integrator};
use lyra_plant::env::torque::TorqueSum;
use lyra_plant::rapier::{MassModel, Mount, RapierPlant, RapierSpec, RapierWheel, WheelDrive};
use lyra_plant::{Plant, WheelCommand};
use nalgebra::{Matrix3, Vector3};
use std::time::Instant;

const I_A: f64 = 0.0796;
const SECONDS: usize = 600;

fn spec(dt: f64, substeps: usize) -> RapierSpec {
    RapierSpec {
        bus: MassModel::Explicit {
            mass: 50.0,
            com: Vector3::zeros(),
            inertia: Matrix3::from_diagonal(&Vector3::new(2.0, 3.0, 4.0))
                - Matrix3::identity() * (2.0 * I_A),
        },
        mount: Mount::Rigid,
        wheels: (0..3)
            .map(|k| RapierWheel {
                axis: Vector3::ith(k, 1.0),
                position: Vector3::zeros(),
                mass: 1.0,
                axial_inertia: I_A,
                transverse_inertia: I_A / 2.0,
                static_imbalance: None,
                dynamic_imbalance: 0.0,
            })
            .collect(),
        dt,
        substeps,
        drive: WheelDrive::JointMotor,
    }
}

/// The two spins flown: the wheels' momenta (N·m·s) and their rates (rad/s, I_a = 0.0796).
const SPINS: [(&str, [f64; 3]); 2] = [
    ("wheels at 10, 6, 4 rad/s", [0.8, -0.5, 0.3]),
    ("wheels at 16, 30, 40 rad/s", [1.3, -2.4, 3.2]),
];

fn main() {
    let w0 = Vector3::new(0.05, -0.03, 0.02);
    let env = TorqueSum::default();
    let idle = WheelCommand {
        hdot: Vector3::zeros(),
        wheel_rates: &[0.0; 3],
    };
    let j = Matrix3::from_diagonal(&Vector3::new(2.0, 3.0, 4.0));
    let energy = |w: Vector3<f64>| 0.5 * w.dot(&(j * w));
    let default = (
        lyra_plant::rapier::DEFAULT_DT,
        lyra_plant::rapier::DEFAULT_SUBSTEPS,
    );
    let rows = [(0.002, 4), (0.01, 4), (0.025, 3), (0.025, 8), default];

    for (spin, h0) in SPINS {
        let mut analytic = AnalyticPlant::new(
            j,
            Attitude::identity(),
            w0,
            (0..3).map(|k| Vector3::ith(k, 1.0)).collect(),
            vec![I_A; 3],
            h0.to_vec(),
            Integrator::Rk4 { dt: 0.1 },
        )
        .expect("the peer spacecraft");
        let e0 = energy(w0);
        let began = Instant::now();
        for _ in 0..SECONDS {
            analytic
                .advance(1.0, &idle, &env)
                .expect("a torque-free second");
        }
        let analytic_cost = began.elapsed().as_secs_f64() / SECONDS as f64;
        let analytic_drift = (energy(analytic.body_state().w) - e0).abs() / e0;
        println!("\n{spin}\n");
        println!("| dt (s) | substeps | energy drift, 600 s | \\|K\\| drift, 600 s | µs per simulated s | × analytic |");
        println!("|---|---|---|---|---|---|");
        println!(
            "| analytic RK4 0.1 | – | {analytic_drift:.1e} | – | {:.1} | 1 |",
            analytic_cost * 1e6
        );
        let cases = rows.iter().map(|r| (*r, true)).chain([(default, false)]);
        for ((dt, substeps), pivot) in cases {
            let scene = spec(dt, substeps);
            let mut r = if pivot {
                RapierPlant::new(&scene, Attitude::identity(), w0, &h0)
            } else {
                RapierPlant::with_free_root(&scene, Attitude::identity(), w0, &h0)
            }
            .expect("a valid scene");
            let mut label = substeps.to_string();
            if (dt, substeps) == default {
                label += " (default)";
            }
            if !pivot {
                label += ", free root";
            }
            // |K| is read from the bodies once a step has set their velocities.
            r.advance(dt, &idle, &env).expect("a first step");
            let (e_start, k_start) = (energy(r.body_state().w), r.angular_momentum());
            let began = Instant::now();
            for _ in 0..SECONDS {
                r.advance(1.0, &idle, &env).expect("a torque-free second");
            }
            let cost = began.elapsed().as_secs_f64() / SECONDS as f64;
            let e_drift = (energy(r.body_state().w) - e_start).abs() / e_start;
            let k_drift = (r.angular_momentum() - k_start).norm() / k_start.norm();
            println!(
                "| {dt} | {label} | {e_drift:.2e} | {k_drift:.1e} | {:.0} | {:.0} |",
                cost * 1e6,
                cost / analytic_cost
            );
        }
    }
}
