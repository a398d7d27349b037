//! The cost of simulating one second of the peer spacecraft (J = diag(2, 3, 4), three wheels)
//! on each plant, at the step each needs for its documented accuracy: the analytic plant with
//! RK4 at 0.1 s, the Rapier multibody plant at its default step and substeps, with the bus on
//! its pivot (as `RapierPlant::new` builds the scene) and on a free joint (the plain form).

use criterion::{criterion_group, Criterion};
use lyra_controller::Attitude;
use lyra_plant::analytic::{AnalyticPlant, Integrator};
use lyra_plant::env::torque::TorqueSum;
use lyra_plant::rapier::{
    MassModel, Mount, RapierPlant, RapierSpec, RapierWheel, WheelDrive, DEFAULT_DT,
    DEFAULT_SUBSTEPS,
};
use lyra_plant::{Plant, WheelCommand};
use nalgebra::{Matrix3, Vector3};
use std::hint::black_box;

fn plants(c: &mut Criterion) {
    let j = Matrix3::from_diagonal(&Vector3::new(2.0, 3.0, 4.0));
    let att = Attitude::from_axis_angle(&Vector3::new(1.0, 1.0, 1.0), 0.5).unwrap();
    let w0 = Vector3::new(0.01, -0.02, 0.03);
    let h0 = [0.5, -0.3, 0.2];
    let env = TorqueSum::default();
    // Torque-free with the wheels spinning: the benchmark runs for hours of simulated time.
    let rates = [0.0; 3];
    let cmd = WheelCommand {
        hdot: Vector3::zeros(),
        wheel_rates: &rates,
    };
    let mut analytic = AnalyticPlant::new(
        j,
        att,
        w0,
        (0..3).map(|k| Vector3::ith(k, 1.0)).collect(),
        vec![0.0796; 3],
        h0.to_vec(),
        Integrator::Rk4 { dt: 0.1 },
    )
    .unwrap();
    c.bench_function("plant_second/analytic_rk4_0.1s", |b| {
        b.iter(|| {
            for _ in 0..10 {
                analytic.advance(0.1, black_box(&cmd), &env).unwrap();
            }
        })
    });
    let spec = RapierSpec {
        bus: MassModel::Explicit {
            mass: 50.0,
            com: Vector3::zeros(),
            inertia: j - Matrix3::identity() * (2.0 * 0.0796),
        },
        mount: Mount::Rigid,
        wheels: (0..3)
            .map(|k| RapierWheel {
                axis: Vector3::ith(k, 1.0),
                position: Vector3::zeros(),
                mass: 1.0,
                axial_inertia: 0.0796,
                transverse_inertia: 0.0398,
                static_imbalance: None,
                dynamic_imbalance: 0.0,
            })
            .collect(),
        dt: DEFAULT_DT,
        substeps: DEFAULT_SUBSTEPS,
        drive: WheelDrive::JointMotor,
    };
    // At the default step and substeps: the scene as `RapierPlant::new` builds it (the bus on
    // its pivot at the centre of mass), and the plain form with the bus on a free joint.
    for (name, pivot) in [
        ("rapier_default", true),
        ("rapier_default_free_root", false),
    ] {
        let mut rapier = if pivot {
            RapierPlant::new(&spec, att, w0, &h0).unwrap()
        } else {
            RapierPlant::with_free_root(&spec, att, w0, &h0).unwrap()
        };
        assert_eq!(rapier.turns_on_a_pivot(), pivot);
        c.bench_function(&format!("plant_second/{name}"), |b| {
            b.iter(|| {
                for _ in 0..10 {
                    rapier.advance(0.1, black_box(&cmd), &env).unwrap();
                }
            })
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = plants
}
