//! Cost of the analytic plant per control period (0.1 s) with each integrator, torque-free
//! tumbling gyrostat. `cargo bench -p lyra-plant --bench plant`.

use criterion::{criterion_group, Criterion};
use lyra_controller::Attitude;
use lyra_plant::analytic::{AnalyticPlant, Integrator};
use lyra_plant::env::torque::NoTorque;
use lyra_plant::integrate::DormandPrince;
use lyra_plant::{Plant, WheelCommand};
use nalgebra::{Matrix3, Vector3};
use std::hint::black_box;

fn plant(integrator: Integrator) -> AnalyticPlant {
    AnalyticPlant::new(
        Matrix3::from_diagonal(&Vector3::new(2.0, 3.0, 4.0)),
        Attitude::from_scalar_first([0.8, 0.2, -0.3, 0.4]).unwrap(),
        Vector3::new(0.05, -0.3, 0.12),
        vec![Vector3::x(), Vector3::y(), Vector3::z()],
        vec![0.05; 3],
        vec![0.6, -0.4, 0.9],
        integrator,
    )
    .unwrap()
}

fn integrators(c: &mut Criterion) {
    let cmd = WheelCommand {
        hdot: Vector3::zeros(),
        wheel_rates: &[0.0; 3],
    };
    let mut rk4 = plant(Integrator::Rk4 { dt: 0.1 });
    c.bench_function("period_0.1s_rk4", |b| {
        b.iter(|| rk4.advance(0.1, black_box(&cmd), &NoTorque).unwrap())
    });
    let mut dp = plant(Integrator::Adaptive(DormandPrince::new(1e-10, 1e-12, 1.0)));
    c.bench_function("period_0.1s_dopri5_1e-10", |b| {
        b.iter(|| dp.advance(0.1, black_box(&cmd), &NoTorque).unwrap())
    });
}

criterion_group!(benches, integrators);
