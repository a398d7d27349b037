//! The Rapier multibody plant against the analytic plant and against closed-form mechanics:
//! the torque mapping, first-order convergence, momentum conservation, the mount's natural
//! frequency, the static imbalance torque, and bad scenes.

use lyra_controller::Attitude;
use lyra_plant::analytic::{AnalyticPlant, Integrator};
use lyra_plant::env::torque::TorqueSum;
use lyra_plant::rapier::*;
use lyra_plant::{Plant, WheelCommand};
use nalgebra::{Matrix3, Vector3};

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
    AnalyticPlant::new(
        Matrix3::from_diagonal(&Vector3::new(2.0, 3.0, 4.0)),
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

/// A free-decay test of the compliant mount: the measured frequency of each kicked DoF equals
/// √(k/μ) with μ the reduced mass (or inertia) of the platform-with-wheel against the bus,
/// within 2%.
#[test]
fn mount_free_decay_frequency_matches_the_analytic_value() {
    let (m_bus, i_bus) = (40.0, Vector3::new(2.0, 3.0, 4.0));
    let (m_p, i_p) = (5.0, Vector3::new(0.05, 0.06, 0.07));
    // One wheel on the platform's centre, spinning about z at zero speed; rotation is tested
    // about x, away from the wheel's free axis.
    let w = wheel(Vector3::z(), Vector3::zeros());
    let (k_lin, k_ang) = (2.0e4, 50.0);
    let spec = RapierSpec {
        bus: MassModel::Explicit {
            mass: m_bus,
            com: Vector3::zeros(),
            inertia: Matrix3::from_diagonal(&i_bus),
        },
        mount: Mount::Spring {
            platform: Box::new(MassModel::Explicit {
                mass: m_p,
                com: Vector3::zeros(),
                inertia: Matrix3::from_diagonal(&i_p),
            }),
            position: Vector3::zeros(),
            linear_stiffness: Vector3::repeat(k_lin),
            angular_stiffness: Vector3::repeat(k_ang),
            linear_damping: Vector3::zeros(),
            angular_damping: Vector3::zeros(),
        },
        wheels: vec![w.clone()],
        dt: 1e-4,
        substeps: 4,
        drive: WheelDrive::JointMotor,
    };
    let env = TorqueSum::default();
    let idle = WheelCommand {
        hdot: Vector3::zeros(),
        wheel_rates: &[0.0],
    };
    // (dof, expected ω_n in rad/s)
    let m_top = m_p + w.mass;
    let i_top_x = i_p.x + w.transverse_inertia;
    let cases = [
        (0usize, (k_lin * (1.0 / m_top + 1.0 / m_bus)).sqrt()),
        (3usize, (k_ang * (1.0 / i_top_x + 1.0 / i_bus.x)).sqrt()),
    ];
    for (dof, expected) in cases {
        let mut r =
            RapierPlant::new(&spec, Attitude::identity(), Vector3::zeros(), &[0.0]).unwrap();
        r.kick_mount(dof, 1e-3);
        // Zero crossings of the joint velocity over 20 periods.
        let period = std::f64::consts::TAU / expected;
        let mut crossings = Vec::new();
        let mut prev = r.mount_velocities().unwrap()[dof];
        let mut t = 0.0;
        while t < 20.0 * period {
            r.advance(1e-4, &idle, &env).unwrap();
            t += 1e-4;
            let v = r.mount_velocities().unwrap()[dof];
            if prev > 0.0 && v <= 0.0 {
                crossings.push(t - 1e-4 * v / (v - prev));
            }
            prev = v;
        }
        let measured = std::f64::consts::TAU * (crossings.len() - 1) as f64
            / (crossings.last().unwrap() - crossings[0]);
        println!("mount dof {dof}: measured {measured:.4} rad/s, analytic {expected:.4} rad/s");
        assert!(
            (measured / expected - 1.0).abs() < 0.02,
            "dof {dof}: {measured} vs {expected}"
        );
    }
}

/// A static imbalance m at radius r on a wheel spinning at Ω, at lever arm L from the centre of
/// mass, torques the rest of the spacecraft with amplitude m r Ω² L (within 2%): measured as
/// the rate of change of the wheel's angular momentum about the system's centre of mass.
#[test]
fn static_imbalance_torque_has_the_expected_amplitude() {
    let (m, r, l, omega) = (0.002, 0.05, 0.4, 300.0);
    let mut w = wheel(Vector3::z(), Vector3::new(0.0, 0.0, l));
    w.static_imbalance = Some((m, r));
    let spec = RapierSpec {
        // A heavy bus, so the system's centre of mass stays at the bus's.
        bus: MassModel::Explicit {
            mass: 1.0e5,
            com: Vector3::zeros(),
            inertia: Matrix3::from_diagonal(&Vector3::new(1.0e4, 1.0e4, 1.0e4)),
        },
        mount: Mount::Rigid,
        wheels: vec![w],
        dt: 1e-4,
        substeps: 4,
        drive: WheelDrive::JointMotor,
    };
    let i_axis = I_A + m * r * r;
    let mut p = RapierPlant::new(
        &spec,
        Attitude::identity(),
        Vector3::zeros(),
        &[i_axis * omega],
    )
    .unwrap();
    let env = TorqueSum::default();
    let idle = WheelCommand {
        hdot: Vector3::zeros(),
        wheel_rates: &[0.0],
    };
    p.advance(1e-4, &idle, &env).unwrap();
    let wheel_k = |p: &RapierPlant| {
        let b = p.body_kinematics();
        let mt: f64 = b.iter().map(|x| x.mass).sum();
        let c = b.iter().map(|x| x.com * x.mass).sum::<Vector3<f64>>() / mt;
        let wb = &b[1];
        wb.inertia * wb.angvel + (wb.com - c).cross(&(wb.com_velocity * wb.mass))
    };
    let h = 1e-4;
    let mut k_prev = wheel_k(&p);
    let mut peak: f64 = 0.0;
    let turns = 20.0;
    let steps = (turns * std::f64::consts::TAU / omega / h) as usize;
    for _ in 0..steps {
        p.advance(h, &idle, &env).unwrap();
        let k = wheel_k(&p);
        let torque = (k - k_prev) / h;
        peak = peak.max(Vector3::new(torque.x, torque.y, 0.0).norm());
        k_prev = k;
    }
    let expected = m * r * omega * omega * l;
    println!("imbalance torque amplitude {peak:.5e} N·m, expected m r Ω² L = {expected:.5e}");
    assert!((peak / expected - 1.0).abs() < 0.02, "{peak} vs {expected}");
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
}

/// The speed-servo drive (Rapier's joint velocity motors tracking Ω_i(t)) realises the commanded
/// wheel momenta (to 5e-5 N·m·s at gain 100), but the bus follows the analytic plant only to
/// ~4e-2 rad over 100 s, 40× worse than the exact torque at a coarser step: Rapier's motor
/// constraint does not pass the reaction exactly. The figures are measured here; the exact
/// torque drive is the default for that reason.
#[test]
fn speed_servo_drive_follows_the_command() {
    let att = Attitude::from_axis_angle(&Vector3::new(1.0, 1.0, 1.0), 0.5).unwrap();
    let w0 = Vector3::new(0.01, -0.02, 0.03);
    let h0 = [0.5, -0.3, 0.2];
    let mut spec = peer(0.002, 4);
    spec.drive = WheelDrive::SpeedServo { gain: 100.0 };
    let mut r = RapierPlant::new(&spec, att, w0, &h0).unwrap();
    let mut a = analytic(att, w0, &h0);
    let env = TorqueSum::default();
    let rates = [0.001, -0.002, 0.0005];
    let (mut worst_h, mut worst_att): (f64, f64) = (0.0, 0.0);
    for _ in 0..100 {
        let cmd = WheelCommand {
            hdot: Vector3::new(0.001, -0.002, 0.0005),
            wheel_rates: &rates,
        };
        r.advance(1.0, &cmd, &env).unwrap();
        a.advance(1.0, &cmd, &env).unwrap();
        let (sr, sa) = (r.body_state(), a.body_state());
        worst_h = worst_h.max((sr.h - sa.h).norm());
        worst_att = worst_att.max(sr.attitude.relative_to(&sa.attitude).angle());
    }
    println!("speed servo: |Δh| ≤ {worst_h:.3e} N·m·s, attitude ≤ {worst_att:.3e} rad over 100 s");
    assert!(worst_h < 1e-4, "{worst_h}");
    assert!(worst_att < 0.1, "{worst_att}");
}

/// A dynamic imbalance (product of inertia P between the spin axis and a transverse direction)
/// on a wheel spinning at Ω torques the rest of the spacecraft with amplitude P Ω² (within 2%).
#[test]
fn dynamic_imbalance_torque_has_the_expected_amplitude() {
    let (p_xz, omega) = (2.0e-5, 300.0);
    let mut w = wheel(Vector3::z(), Vector3::zeros());
    w.dynamic_imbalance = p_xz;
    let spec = RapierSpec {
        bus: MassModel::Explicit {
            mass: 1.0e5,
            com: Vector3::zeros(),
            inertia: Matrix3::from_diagonal(&Vector3::new(1.0e4, 1.0e4, 1.0e4)),
        },
        mount: Mount::Rigid,
        wheels: vec![w],
        dt: 1e-4,
        substeps: 4,
        drive: WheelDrive::JointMotor,
    };
    let mut p = RapierPlant::new(
        &spec,
        Attitude::identity(),
        Vector3::zeros(),
        &[I_A * omega],
    )
    .unwrap();
    let env = TorqueSum::default();
    let idle = WheelCommand {
        hdot: Vector3::zeros(),
        wheel_rates: &[0.0],
    };
    p.advance(1e-4, &idle, &env).unwrap();
    let wheel_k = |p: &RapierPlant| {
        let b = p.body_kinematics();
        b[1].inertia * b[1].angvel
    };
    let h = 1e-4;
    let mut k_prev = wheel_k(&p);
    let mut peak: f64 = 0.0;
    let steps = (20.0 * std::f64::consts::TAU / omega / h) as usize;
    for _ in 0..steps {
        p.advance(h, &idle, &env).unwrap();
        let k = wheel_k(&p);
        let torque = (k - k_prev) / h;
        peak = peak.max(Vector3::new(torque.x, torque.y, 0.0).norm());
        k_prev = k;
    }
    let expected = p_xz * omega * omega;
    println!("dynamic imbalance torque amplitude {peak:.5e} N·m, expected P Ω² = {expected:.5e}");
    assert!((peak / expected - 1.0).abs() < 0.02, "{peak} vs {expected}");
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

/// The default drive, each wheel's revolute-joint motor pushing at its force limit |τ_i|,
/// realises the same τ_i = ḣ_i + I_a a_iᵀω̇ as the reference drive's equal and opposite body
/// torques. Rapier integrates the two through different matrices (body torques through its
/// semi-implicit Coriolis mass matrix, motor impulses through the plain one), so their motions
/// are two first-order discretisations of the same dynamics: the gap between them halves with dt
/// (a ratio of 2 for first order), and it stays below the reference drive's own error against
/// the analytic plant.
#[test]
fn joint_motor_drive_converges_to_the_body_torque_drive() {
    let att = Attitude::from_axis_angle(&Vector3::new(1.0, 1.0, 1.0), 0.5).unwrap();
    let w0 = Vector3::new(0.01, -0.02, 0.03);
    let h0 = [0.5, -0.3, 0.2];
    let env = TorqueSum::default();
    let gaps: Vec<(f64, f64)> = [0.008, 0.004, 0.002]
        .into_iter()
        .map(|dt| {
            let mut spec = peer(dt, 4);
            spec.drive = WheelDrive::Torque;
            let mut body_torque = RapierPlant::new(&spec, att, w0, &h0).unwrap();
            spec.drive = WheelDrive::JointMotor;
            let mut motor = RapierPlant::new(&spec, att, w0, &h0).unwrap();
            let mut exact = analytic(att, w0, &h0);
            for i in 0..30 {
                let cmd = wheel_command(i % 20 < 10);
                body_torque.advance(1.0, &cmd, &env).unwrap();
                motor.advance(1.0, &cmd, &env).unwrap();
                exact.advance(1.0, &cmd, &env).unwrap();
            }
            let (b, m, e) = (body_torque.body_state(), motor.body_state(), exact.body_state());
            let gap = m.attitude.relative_to(&b.attitude).angle();
            let reference_error = b.attitude.relative_to(&e.attitude).angle();
            println!("dt {dt}: motor vs body torque {gap:.3e} rad, body torque vs analytic {reference_error:.3e} rad");
            assert!(gap < reference_error, "dt {dt}: {gap:e} ≥ {reference_error:e}");
            assert!(gap > 0.0, "the two drives cannot be the same computation");
            (gap, reference_error)
        })
        .collect();
    for pair in gaps.windows(2) {
        let ratio = pair[0].0 / pair[1].0;
        assert!(
            (1.8..2.2).contains(&ratio),
            "gap ratio {ratio} for halving dt"
        );
    }
}

/// Energy of the torque-free gyrostat. With the wheels' relative momenta held (ḣ = 0),
/// `E = ½ωᵀJω` is conserved exactly (`Ė = ωᵀJω̇ = −ωᵀ(ω × (Jω + h)) = 0`), so its drift is the
/// integrator's alone. Rapier's drift is first order: it halves with dt (ratio 2), and grows
/// linearly in time (ratio 2 from 30 s to 60 s). Extrapolated by that linear growth, the default
/// step's drift over 600 s stays within the 1e-3 asked of the plant, for a spin of 0.06 rad/s with
/// 1 N·m·s in the wheels.
#[test]
fn energy_drift_is_first_order_and_small_at_the_default_step() {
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
    // (drift at 30 s, drift at 60 s), relative.
    let drifts = |dt: f64| {
        let mut r = RapierPlant::new(&peer(dt, DEFAULT_SUBSTEPS), att, w0, &h0).unwrap();
        let e0 = energy(&r);
        let mut at = Vec::new();
        for k in 1..=60 {
            r.advance(1.0, &cmd, &env).unwrap();
            if k % 30 == 0 {
                at.push(((energy(&r) - e0) / e0).abs());
            }
        }
        (at[0], at[1])
    };
    let coarse = drifts(2.0 * DEFAULT_DT);
    let default = drifts(DEFAULT_DT);
    println!(
        "energy drift over 60 s: {:.3e} at {} s, {:.3e} at {} s",
        coarse.1,
        2.0 * DEFAULT_DT,
        default.1,
        DEFAULT_DT
    );
    let in_dt = coarse.1 / default.1;
    let in_time = default.1 / default.0;
    assert!(
        (1.8..2.2).contains(&in_dt),
        "halving dt divides the drift by {in_dt}"
    );
    assert!(
        (1.8..2.2).contains(&in_time),
        "doubling the time multiplies it by {in_time}"
    );
    assert!(default.1 * 10.0 <= 1e-3, "600 s drift {}", default.1 * 10.0);
}
