//! The Rapier multibody plant against the analytic plant and against closed-form mechanics, one
//! test binary: here the torque mapping, first-order convergence, momentum and energy
//! conservation, the locked inertia of offset parts, and bad scenes; the compliant mount's free
//! decay, gyroscopic splitting and the imbalance torques in `mount.rs`; the wheel drives in
//! `drives.rs`.

use lyra_controller::Attitude;
use lyra_plant::analytic::{AnalyticPlant, Integrator};
use lyra_plant::env::torque::TorqueSum;
use lyra_plant::rapier::*;
use lyra_plant::{Plant, WheelCommand};
use nalgebra::{Matrix3, Vector3};

mod drives;
mod mount;
mod root;
mod snapshot;

const I_A: f64 = 0.0796;

fn wheel(axis: Vector3<f64>, position: Vector3<f64>) -> RapierWheel {
    RapierWheel {
        axis,
        position,
        mass: 1.0,
        axial_inertia: I_A,
        transverse_inertia: I_A / 2.0,
        static_imbalance: None,
        dynamic_imbalance: 0.0,
    }
}

/// J = diag(2, 3, 4) with three orthogonal wheels at the bus's centre of mass.
fn peer(dt: f64, substeps: usize) -> RapierSpec {
    let bus =
        Matrix3::from_diagonal(&Vector3::new(2.0, 3.0, 4.0)) - Matrix3::identity() * (2.0 * I_A);
    RapierSpec {
        bus: MassModel::Explicit {
            mass: 50.0,
            com: Vector3::zeros(),
            inertia: bus,
        },
        mount: Mount::Rigid,
        wheels: (0..3)
            .map(|k| wheel(Vector3::ith(k, 1.0), Vector3::zeros()))
            .collect(),
        dt,
        substeps,
        drive: WheelDrive::JointMotor,
    }
}

fn analytic(att: Attitude, w0: Vector3<f64>, h0: &[f64]) -> AnalyticPlant {
    analytic_with(
        Matrix3::from_diagonal(&Vector3::new(2.0, 3.0, 4.0)),
        att,
        w0,
        h0,
    )
}

/// The analytic plant of inertia `j` with three axial wheels, RK4 at 1 ms.
fn analytic_with(j: Matrix3<f64>, att: Attitude, w0: Vector3<f64>, h0: &[f64]) -> AnalyticPlant {
    AnalyticPlant::new(
        j,
        att,
        w0,
        (0..3).map(|k| Vector3::ith(k, 1.0)).collect(),
        vec![I_A; 3],
        h0.to_vec(),
        Integrator::Rk4 { dt: 0.001 },
    )
    .unwrap()
}

/// The open-loop test command: ḣ = (0.001, −0.002, 0.0005) N·m on the three axial wheels while
/// `on`, else nothing.
fn wheel_command(on: bool) -> WheelCommand<'static> {
    const RATES: [f64; 3] = [0.001, -0.002, 0.0005];
    WheelCommand {
        hdot: if on {
            Vector3::from(RATES)
        } else {
            Vector3::zeros()
        },
        wheel_rates: if on { &RATES } else { &[0.0; 3] },
    }
}

/// Open-loop wheel commands for 100 s (ḣ on for the first half), Rapier against analytic RK4:
/// (attitude difference rad, relative rate difference, wheel momentum difference N·m·s).
fn open_loop_errors(dt: f64, substeps: usize) -> (f64, f64, f64) {
    let att = Attitude::from_axis_angle(&Vector3::new(1.0, 1.0, 1.0), 0.5).unwrap();
    let w0 = Vector3::new(0.01, -0.02, 0.03);
    let h0 = [0.5, -0.3, 0.2];
    let mut r = RapierPlant::new(&peer(dt, substeps), att, w0, &h0).unwrap();
    let mut a = analytic(att, w0, &h0);
    let env = TorqueSum::default();
    for i in 0..100 {
        let cmd = wheel_command(i < 50);
        r.advance(1.0, &cmd, &env).unwrap();
        a.advance(1.0, &cmd, &env).unwrap();
    }
    let (sr, sa) = (r.body_state(), a.body_state());
    (
        sr.attitude.relative_to(&sa.attitude).angle(),
        (sr.w - sa.w).norm() / sa.w.norm(),
        (sr.h - sa.h).norm(),
    )
}

/// The exact torque mapping τ = ḣ + I_a aᵀω̇ makes Rapier follow the analytic plant, with an
/// error that halves with dt: first order, as Rapier's integrator is.
#[test]
fn rapier_follows_the_analytic_plant_to_first_order_in_dt() {
    let errs: Vec<(f64, (f64, f64, f64))> = [0.02, 0.01, 0.005]
        .iter()
        .map(|&dt| (dt, open_loop_errors(dt, 4)))
        .collect();
    for (dt, e) in &errs {
        println!(
            "dt {dt}: attitude {:.3e} rad, rate {:.3e} rel, h {:.3e} N·m·s",
            e.0, e.1, e.2
        );
    }
    for k in 0..2 {
        let order_att = (errs[k].1 .0 / errs[k + 1].1 .0).log2();
        let order_rate = (errs[k].1 .1 / errs[k + 1].1 .1).log2();
        println!(
            "order {}→{}: attitude {order_att:.2}, rate {order_rate:.2}",
            errs[k].0,
            errs[k + 1].0
        );
        assert!(
            (0.8..1.3).contains(&order_att),
            "attitude order {order_att}"
        );
        assert!((0.8..1.3).contains(&order_rate), "rate order {order_rate}");
    }
    // The wheels' momenta follow the command exactly, whatever dt.
    assert!(errs.iter().all(|(_, e)| e.2 < 1e-4), "{errs:?}");
}

/// Torque-free with the wheels spinning (12–25 rad/s), the total angular momentum drifts at
/// most 1e-4 relative over 1000 s at 0.002 s × 16 substeps (an effective 1.25e-4 s).
///
/// Rapier's drift is first order in its substep dt/substeps (linearised implicit gyroscopic
/// term), so the claim is shown on 100 s runs: at 4 and 8 substeps the drift halves with the
/// substep; from 50 s to 100 s it grows no faster than linearly; and the 16-substep drift it
/// extrapolates to, drift(8)/2, is at most 1e-5 over 100 s, the claim's rate (1e-4 per 1000 s).
#[test]
fn angular_momentum_is_kept_with_the_wheels_spinning() {
    let drift = |substeps: usize| {
        let att = Attitude::from_axis_angle(&Vector3::new(0.2, -1.0, 0.4), 1.0).unwrap();
        let mut r = RapierPlant::new(
            &peer(0.002, substeps),
            att,
            Vector3::new(0.02, 0.01, -0.03),
            &[1.0, -2.0, 1.5],
        )
        .unwrap();
        let env = TorqueSum::default();
        let idle = WheelCommand {
            hdot: Vector3::zeros(),
            wheel_rates: &[0.0; 3],
        };
        r.advance(1.0, &idle, &env).unwrap();
        let k0 = r.angular_momentum();
        let mut at_50 = 0.0;
        for second in 1..=100 {
            r.advance(1.0, &idle, &env).unwrap();
            if second == 50 {
                at_50 = (r.angular_momentum() - k0).norm() / k0.norm();
            }
        }
        (at_50, (r.angular_momentum() - k0).norm() / k0.norm())
    };
    let (half_4, drift_4) = drift(4);
    let (_, drift_8) = drift(8);
    println!("|K| drift over 100 s: {drift_4:.3e} at 4 substeps, {drift_8:.3e} at 8");
    let order = drift_4 / drift_8;
    assert!((1.6..=2.5).contains(&order), "substep ratio {order}");
    let growth = drift_4 / half_4;
    assert!(
        growth <= 2.2,
        "50 s to 100 s ratio {growth}: faster than linear"
    );
    assert!(drift_8 / 2.0 <= 1e-5, "{drift_8:e}");
}

#[test]
fn bad_scenes_are_refused_naming_the_field() {
    let base = peer(0.01, 4);
    let mut s = base.clone();
    s.wheels[1].axis = Vector3::zeros();
    assert!(matches!(
        RapierPlant::new(&s, Attitude::identity(), Vector3::zeros(), &[0.0; 3]),
        Err(SceneError::ZeroAxis { index: 1, .. })
    ));
    let mut s = base.clone();
    s.bus = MassModel::Parts(vec![Part {
        shape: PartShape::Cuboid {
            half_extents: Vector3::new(0.5, 0.5, 0.5),
        },
        position: Vector3::zeros(),
        density: -1.0,
    }]);
    let e = RapierPlant::new(&s, Attitude::identity(), Vector3::zeros(), &[0.0; 3])
        .err()
        .unwrap();
    assert!(
        e.to_string().contains("rapier.bus.parts[0].density = -1"),
        "{e}"
    );
    let mut s = base.clone();
    s.bus = MassModel::Parts(vec![Part {
        shape: PartShape::Cuboid {
            half_extents: Vector3::new(0.5, -0.5, 0.5),
        },
        position: Vector3::zeros(),
        density: 100.0,
    }]);
    let e = RapierPlant::new(&s, Attitude::identity(), Vector3::zeros(), &[0.0; 3])
        .err()
        .unwrap();
    assert!(
        e.to_string().contains("rapier.bus.parts[0].size[1] = -1"),
        "{e}"
    );
    let spring = |k: f64| Mount::Spring {
        platform: Box::new(MassModel::Explicit {
            mass: 5.0,
            com: Vector3::zeros(),
            inertia: Matrix3::identity() * 0.05,
        }),
        position: Vector3::zeros(),
        linear_stiffness: Vector3::new(1.0e4, k, 1.0e4),
        angular_stiffness: Vector3::repeat(10.0),
        linear_damping: Vector3::zeros(),
        angular_damping: Vector3::zeros(),
    };
    let mut s = base.clone();
    s.mount = spring(f64::NAN);
    let e = RapierPlant::new(&s, Attitude::identity(), Vector3::zeros(), &[0.0; 3])
        .err()
        .unwrap();
    assert!(
        e.to_string()
            .contains("rapier.mount.linear_stiffness[1] = NaN"),
        "{e}"
    );
    s.mount = spring(-5.0);
    let e = RapierPlant::new(&s, Attitude::identity(), Vector3::zeros(), &[0.0; 3])
        .err()
        .unwrap();
    assert!(
        e.to_string()
            .contains("rapier.mount.linear_stiffness[1] = -5"),
        "{e}"
    );
    // 1e4 N/m on 5 kg is 7.1 Hz: dt = 0.01 s is too coarse, and the message suggests a step.
    s.mount = spring(1.0e4);
    let e = RapierPlant::new(&s, Attitude::identity(), Vector3::zeros(), &[0.0; 3])
        .err()
        .unwrap();
    assert!(matches!(e, SceneError::StepTooLarge { .. }), "{e}");
    assert!(e.to_string().contains("use dt ≤"), "{e}");
    // A bus whose moments break the triangle inequality (1 > 0.2 + 0.2): the inertia's own
    // error is kept as the source, under the field's name.
    let mut s = base.clone();
    s.bus = MassModel::Explicit {
        mass: 50.0,
        com: Vector3::zeros(),
        inertia: Matrix3::from_diagonal(&Vector3::new(0.2, 0.2, 1.0)),
    };
    let e = RapierPlant::new(&s, Attitude::identity(), Vector3::zeros(), &[0.0; 3])
        .err()
        .unwrap();
    assert!(
        matches!(
            &e,
            SceneError::Inertia { field, source } if field == "rapier.bus.inertia"
                && matches!(**source, lyra_controller::inertia::InertiaError::Triangle(..))
        ),
        "{e:?}"
    );
    assert!(std::error::Error::source(&e).is_some());
}

/// Wheels 0.4 m off centre and a spring-mounted platform 0.3 m out: the bus chosen by
/// `bus_for_locked_inertia` gives the locked spacecraft exactly the target J about its centre of
/// mass, with that centre at the body origin. J is summed here body by body from the world's
/// own bodies by the parallel-axis theorem, a route independent of the plant's assembly.
#[test]
fn offset_wheels_and_platform_get_the_exact_locked_inertia_and_centre() {
    let target = Matrix3::new(6.0, 0.2, -0.1, 0.2, 7.0, 0.3, -0.1, 0.3, 8.0);
    let wheels: Vec<RapierWheel> = [
        Vector3::new(0.4, 0.0, 0.0),
        Vector3::new(0.0, 0.4, 0.1),
        Vector3::new(-0.2, 0.1, 0.4),
    ]
    .iter()
    .enumerate()
    .map(|(k, p)| wheel(Vector3::ith(k, 1.0), *p))
    .collect();
    let mount = Mount::Spring {
        platform: Box::new(MassModel::Explicit {
            mass: 5.0,
            com: Vector3::new(0.0, 0.02, 0.0),
            inertia: Matrix3::from_diagonal(&Vector3::new(0.05, 0.06, 0.07)),
        }),
        position: Vector3::new(0.1, -0.2, 0.3),
        linear_stiffness: Vector3::repeat(2e4),
        angular_stiffness: Vector3::repeat(50.0),
        linear_damping: Vector3::zeros(),
        angular_damping: Vector3::zeros(),
    };
    let bus = bus_for_locked_inertia(&target, 80.0, &mount, &wheels);
    let spec = RapierSpec {
        bus,
        mount,
        wheels,
        dt: 0.002,
        substeps: 4,
        drive: WheelDrive::JointMotor,
    };
    let mut plant =
        RapierPlant::new(&spec, Attitude::identity(), Vector3::zeros(), &[0.0; 3]).unwrap();
    // Rapier fills in the bodies' world mass properties on its first step; at rest and
    // torque-free nothing moves.
    let idle = WheelCommand {
        hdot: Vector3::zeros(),
        wheel_rates: &[0.0; 3],
    };
    plant.advance(0.002, &idle, &TorqueSum(vec![])).unwrap();
    let bodies = plant.body_kinematics();
    let mass: f64 = bodies.iter().map(|b| b.mass).sum();
    let centre = bodies.iter().map(|b| b.com * b.mass).sum::<Vector3<f64>>() / mass;
    let about_centre: Matrix3<f64> = bodies
        .iter()
        .map(|b| {
            let d = b.com - centre;
            b.inertia + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * b.mass
        })
        .sum();
    let scale = target.norm();
    println!(
        "offset scene: centre {:.2e} m from the origin, |J − J_target| = {:.2e} |J|",
        centre.norm(),
        (about_centre - target).norm() / scale
    );
    assert!(centre.norm() < 1e-12, "{centre}");
    assert!(
        (about_centre - target).norm() < 1e-12 * scale,
        "{about_centre}"
    );
    assert!(
        (plant.inertia() - target).norm() < 1e-12 * scale,
        "{}",
        plant.inertia()
    );
}

/// Energy of the torque-free gyrostat. With the wheels' relative momenta held (ḣ = 0),
/// `E = ½ωᵀJω` is conserved exactly (`Ė = ωᵀJω̇ = −ωᵀ(ω × (Jω + h)) = 0`), so its drift is the
/// integrator's alone. Where the step is small Rapier's drift is first order: it halves with dt
/// (ratio 2) and grows linearly in time (ratio 2 from 30 s to 60 s). At the default step and
/// substeps it stays within the 1e-3 over 600 s asked of the plant, for a spin of 0.06 rad/s
/// with 1 N·m·s in the wheels, flown for the whole 600 s.
#[test]
fn energy_drift_is_first_order_and_within_1e_3_at_the_defaults() {
    let att = Attitude::identity();
    let w0 = Vector3::new(0.05, -0.03, 0.02);
    let h0 = [0.8, -0.5, 0.3];
    let env = TorqueSum::default();
    let cmd = WheelCommand {
        hdot: Vector3::zeros(),
        wheel_rates: &[0.0; 3],
    };
    let energy = |r: &RapierPlant| {
        let w = r.body_state().w;
        0.5 * w.dot(&(r.inertia() * w))
    };
    // The relative drift at every 30 s, over `seconds`.
    let drifts = |dt: f64, substeps: usize, seconds: usize| {
        let mut r = RapierPlant::new(&peer(dt, substeps), att, w0, &h0).unwrap();
        let e0 = energy(&r);
        let mut at = Vec::new();
        for k in 1..=seconds {
            r.advance(1.0, &cmd, &env).unwrap();
            if k % 30 == 0 {
                at.push(((energy(&r) - e0) / e0).abs());
            }
        }
        at
    };
    let (fine, coarse) = (drifts(0.002, 4, 60), drifts(0.004, 4, 60));
    println!(
        "energy drift over 60 s: {:.3e} at 0.004 s, {:.3e} at 0.002 s (4 substeps)",
        coarse[1], fine[1]
    );
    let in_dt = coarse[1] / fine[1];
    let in_time = fine[1] / fine[0];
    assert!(
        (1.8..2.2).contains(&in_dt),
        "halving dt divides the drift by {in_dt}"
    );
    assert!(
        (1.8..2.2).contains(&in_time),
        "doubling the time multiplies it by {in_time}"
    );
    let default = *drifts(DEFAULT_DT, DEFAULT_SUBSTEPS, 600).last().unwrap();
    println!("energy drift over 600 s at {DEFAULT_DT} s × {DEFAULT_SUBSTEPS}: {default:.3e}");
    assert!(default <= 1e-3, "600 s drift {default}");
}

/// Rapier's limit with fast wheels, held so that it cannot change unseen. With the wheels at
/// 16–40 rad/s (h = (1.3, −2.4, 3.2) N·m·s) the gyrostat nutates at ω_n = √(Σ h_i² J_i / det J)
/// = 1.60 rad/s, and rapier3d's linearised backward-Euler treatment of the gyroscopic and
/// Coriolis terms damps that nutation: ½ωᵀJω falls while |K| is kept. The fall is the
/// integrator's, first order in the substep (halving it halves the fall over 10 s), and it
/// goes the way damping goes, down, never up.
#[test]
fn fast_wheels_lose_nutation_energy_at_first_order_in_the_substep() {
    let att = Attitude::identity();
    let w0 = Vector3::new(0.05, -0.03, 0.02);
    let h0 = [1.3, -2.4, 3.2];
    let env = TorqueSum::default();
    let cmd = WheelCommand {
        hdot: Vector3::zeros(),
        wheel_rates: &[0.0; 3],
    };
    let fall = |dt: f64| {
        let mut r = RapierPlant::new(&peer(dt, 3), att, w0, &h0).unwrap();
        let energy = |r: &RapierPlant| {
            let w = r.body_state().w;
            0.5 * w.dot(&(r.inertia() * w))
        };
        let momentum = |r: &RapierPlant| {
            let s = r.body_state();
            s.attitude.to_inertial(&(r.inertia() * s.w + s.h))
        };
        let (e0, k0) = (energy(&r), momentum(&r));
        for _ in 0..10 {
            r.advance(1.0, &cmd, &env).unwrap();
        }
        let k_drift = (momentum(&r) - k0).norm() / k0.norm();
        ((e0 - energy(&r)) / e0, k_drift)
    };
    let (coarse, k_coarse) = fall(0.0025);
    let (fine, k_fine) = fall(0.00125);
    println!("fast wheels, energy fall over 10 s: {coarse:.3e} at 0.0025 s × 3, {fine:.3e} at 0.00125 s × 3 (|K| {k_coarse:.1e}, {k_fine:.1e})");
    assert!(coarse > 0.0 && fine > 0.0, "{coarse} {fine}");
    assert!(
        (1.8..2.2).contains(&(coarse / fine)),
        "ratio {}",
        coarse / fine
    );
    assert!(k_coarse < 1e-4 && k_fine < 1e-4, "{k_coarse} {k_fine}");
}
