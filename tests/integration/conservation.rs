//! The torque-free analytic plant keeps its first integrals, and its integrators have the
//! orders they claim.

use lyra_controller::Attitude;
use lyra_plant::analytic::{AnalyticPlant, Integrator};
use lyra_plant::env::torque::{ConstantTorque, NoTorque, TorqueModel};
use lyra_plant::integrate::DormandPrince;
use lyra_plant::{Plant, WheelCommand};
use nalgebra::{Matrix3, Vector3};

/// A general J (products of inertia), so the plant takes its full-matrix form.
fn general_inertia() -> Matrix3<f64> {
    Matrix3::new(2.0, 0.1, -0.05, 0.1, 3.0, 0.2, -0.05, 0.2, 4.0)
}

/// Principal body axes, so the plant takes its componentwise form.
fn principal_inertia() -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::new(2.0, 3.0, 4.0))
}

fn tumbling_gyrostat(integrator: Integrator) -> AnalyticPlant {
    gyrostat_with(general_inertia(), integrator)
}

fn gyrostat_with(j: Matrix3<f64>, integrator: Integrator) -> AnalyticPlant {
    let axes = vec![Vector3::x(), Vector3::y(), Vector3::z()];
    AnalyticPlant::new(
        j,
        Attitude::from_scalar_first([0.8, 0.2, -0.3, 0.4]).unwrap(),
        Vector3::new(0.05, -0.3, 0.12),
        axes,
        vec![0.05; 3],
        vec![0.6, -0.4, 0.9], // spinning wheels
        integrator,
    )
    .unwrap()
}

/// With the wheels' relative momenta held (Ḣ = 0), (1.7) is a free gyrostat: the inertial total
/// momentum K = Dᵀ(Jω + H) and the energy ½(ω, Jω) are exact integrals.
#[test]
fn torque_free_gyrostat_conserves_momentum_and_energy_over_1e4_s() {
    let mut plant = tumbling_gyrostat(Integrator::Adaptive(DormandPrince::new(1e-15, 1e-17, 10.0)));
    let energy = |p: &AnalyticPlant| {
        let s = p.body_state();
        0.5 * s.w.dot(&(p.inertia() * s.w))
    };
    let (k0, e0) = (plant.total_momentum_inertial(), energy(&plant));
    let cmd = WheelCommand {
        hdot: Vector3::zeros(),
        wheel_rates: &[0.0; 3],
    };
    let mut worst_k: f64 = 0.0;
    let mut worst_e: f64 = 0.0;
    for _ in 0..100 {
        plant.advance(100.0, &cmd, &NoTorque).unwrap();
        worst_k = worst_k.max((plant.total_momentum_inertial() - k0).norm() / k0.norm());
        worst_e = worst_e.max((energy(&plant) - e0).abs() / e0);
    }
    eprintln!("relative drift over 1e4 s: momentum {worst_k:e}, energy {worst_e:e}");
    assert!(worst_k <= 1e-12, "momentum drift {worst_k:e}");
    assert!(worst_e <= 1e-12, "energy drift {worst_e:e}");
    assert!((plant.time() - 1e4).abs() < 1e-9);
}

/// RK4's global error falls by about 2⁴ when dt is halved (measured against a tight adaptive
/// solution, an independent route): for either form of the Euler equation, torque-free and
/// under an external torque (the fixed-step loop's two right-hand sides), with the wheels
/// accelerating (H in closed form over the hold).
#[test]
fn rk4_error_falls_sixteenfold_when_dt_halves() {
    let rates = [1e-3, -2e-3, 5e-4];
    let cmd = WheelCommand {
        hdot: Vector3::from(rates),
        wheel_rates: &rates,
    };
    let torque = ConstantTorque(Vector3::new(2e-3, -1e-3, 3e-3));
    for (name, j) in [
        ("general", general_inertia()),
        ("principal", principal_inertia()),
    ] {
        let envs: [(&str, &dyn TorqueModel); 2] =
            [("torque-free", &NoTorque), ("torqued", &torque)];
        for (env_name, env) in envs {
            let reference = {
                let dp = DormandPrince::new(1e-14, 1e-16, 1.0);
                let mut p = gyrostat_with(j, Integrator::Adaptive(dp));
                p.advance(50.0, &cmd, env).unwrap();
                *p.state_vector()
            };
            let err = |dt: f64| {
                let mut p = gyrostat_with(j, Integrator::Rk4 { dt });
                p.advance(50.0, &cmd, env).unwrap();
                (p.state_vector() - reference).norm()
            };
            let (e1, e2) = (err(0.2), err(0.1));
            let ratio = e1 / e2;
            eprintln!("{name} J, {env_name}: RK4 error {e1:e} → {e2:e}, ratio {ratio:.2}");
            assert!(
                (13.0..19.0).contains(&ratio),
                "{name} J, {env_name}: RK4 error ratio {ratio} ({e1:e} → {e2:e})"
            );
        }
    }
}
