//! The compliant mount and the wheels' imbalance: free decay on all six axes, gyroscopic
//! splitting of the tilt modes, and the imbalance torques, against closed-form mechanics.

use super::*;

/// A platform of `i_p` (and 5 kg) on the six-spring mount at the bus's centre of mass, with one
/// wheel (about z) at its centre, spinning at `omega` rad/s relative to it.
fn mounted(
    bus: (f64, Vector3<f64>),
    i_p: Vector3<f64>,
    damping: (f64, f64),
    dt: f64,
) -> (RapierSpec, RapierWheel) {
    let w = wheel(Vector3::z(), Vector3::zeros());
    let spec = RapierSpec {
        bus: MassModel::Explicit {
            mass: bus.0,
            com: Vector3::zeros(),
            inertia: Matrix3::from_diagonal(&bus.1),
        },
        mount: Mount::Spring {
            platform: Box::new(MassModel::Explicit {
                mass: 5.0,
                com: Vector3::zeros(),
                inertia: Matrix3::from_diagonal(&i_p),
            }),
            position: Vector3::zeros(),
            linear_stiffness: Vector3::repeat(MOUNT_K.0),
            angular_stiffness: Vector3::repeat(MOUNT_K.1),
            linear_damping: Vector3::repeat(damping.0),
            angular_damping: Vector3::repeat(damping.1),
        },
        wheels: vec![w.clone()],
        dt,
        substeps: 4,
        drive: WheelDrive::JointMotor,
    };
    (spec, w)
}

/// The mount's stiffness (N/m, N·m/rad).
const MOUNT_K: (f64, f64) = (2.0e4, 50.0);

/// Free decay of the damped mount on all six axes. Everything sits at the bus's centre of mass
/// on principal axes, so each DoF is its own damped oscillator μẍ + cẋ + kx = 0, with μ the
/// reduced mass or inertia of the platform-with-wheel against the bus (1/μ = 1/m_top + 1/m_bus):
/// it rings at ω_d = √(ω_n² − σ²), ω_n = √(k/μ), and decays as e^{−σt}, σ = c/(2μ). About z the
/// wheel turns freely on its bearing, so only the platform's own inertia counts there; about x
/// and y the wheel's transverse inertia tilts with it. Measured from the kicked DoF's velocity:
/// the frequency from its zero crossings (within 1 %), the decay from its peaks (within 3 %,
/// plus what a first-order implicit integrator may add, ω_n²dt/2).
#[test]
fn mount_free_decay_matches_the_damped_oscillator_on_all_six_axes() {
    let (m_bus, i_bus) = (40.0, Vector3::new(2.0, 3.0, 4.0));
    let i_p = Vector3::new(0.05, 0.06, 0.07);
    let (c_lin, c_ang) = (40.0, 0.05);
    let dt = 1e-4;
    let (spec, w) = mounted((m_bus, i_bus), i_p, (c_lin, c_ang), dt);
    let env = TorqueSum::default();
    let idle = WheelCommand {
        hdot: Vector3::zeros(),
        wheel_rates: &[0.0],
    };
    let m_top = 5.0 + w.mass;
    let i_top = [
        i_p.x + w.transverse_inertia,
        i_p.y + w.transverse_inertia,
        i_p.z,
    ];
    for dof in 0..6 {
        let (mu, k, c) = if dof < 3 {
            (1.0 / (1.0 / m_top + 1.0 / m_bus), MOUNT_K.0, c_lin)
        } else {
            let a = dof - 3;
            (1.0 / (1.0 / i_top[a] + 1.0 / i_bus[a]), MOUNT_K.1, c_ang)
        };
        let omega_n = (k / mu).sqrt();
        let sigma = c / (2.0 * mu);
        let omega_d = (omega_n * omega_n - sigma * sigma).sqrt();
        let mut r =
            RapierPlant::new(&spec, Attitude::identity(), Vector3::zeros(), &[0.0]).unwrap();
        r.kick_mount(dof, 1e-3);
        let (mut crossings, mut peaks) = (Vec::new(), Vec::new());
        let mut history = [0.0; 3];
        let mut t = 0.0;
        while t < 12.0 * std::f64::consts::TAU / omega_d {
            r.advance(dt, &idle, &env).unwrap();
            t += dt;
            let v = r.mount_velocities().unwrap()[dof];
            let prev = history[2];
            if prev > 0.0 && v <= 0.0 {
                crossings.push(t - dt * v / (v - prev));
            }
            // A maximum of v at the previous sample, refined by the parabola through three.
            let (a, b) = (history[1], history[2]);
            if b > a && b >= v && b > 0.0 {
                let curvature = a - 2.0 * b + v;
                peaks.push((
                    t - dt + 0.5 * dt * (a - v) / curvature,
                    b - 0.125 * (a - v).powi(2) / curvature,
                ));
            }
            history = [history[1], history[2], v];
        }
        let measured_omega = std::f64::consts::TAU * (crossings.len() - 1) as f64
            / (crossings.last().unwrap() - crossings[0]);
        let ((t0, a0), (t1, a1)) = (peaks[1], *peaks.last().unwrap());
        let measured_sigma = (a0 / a1).ln() / (t1 - t0);
        println!(
            "mount dof {dof}: ω_d {measured_omega:.4} (expected {omega_d:.4}) rad/s, σ {measured_sigma:.4} (expected {sigma:.4}) 1/s"
        );
        assert!(
            (measured_omega / omega_d - 1.0).abs() < 0.01,
            "dof {dof}: {measured_omega} vs {omega_d}"
        );
        let allowance = 0.03 * sigma + omega_n * omega_n * dt / 2.0;
        assert!(
            (measured_sigma - sigma).abs() <= allowance,
            "dof {dof}: σ {measured_sigma} vs {sigma} ± {allowance}"
        );
    }
}

/// A spinning wheel splits the platform's two tilt modes (gyroscopic splitting). With the wheel's
/// momentum H = I_a Ω along z and a bus heavy enough to stay still, the tilts obey
/// I θ̈_x + H θ̇_y + k θ_x = 0 and I θ̈_y − H θ̇_x + k θ_y = 0 (I the platform's tilt inertia with
/// the wheel's transverse inertia): two circular whirls of opposite sense at
/// ω± = (√(H² + 4Ik) ± H)/(2I), in place of the one √(k/I) of a still wheel. Measured as the
/// peaks of the spectrum of θ̇_x + iθ̇_y at positive and negative frequencies, within 1 %.
#[test]
fn a_spinning_wheel_splits_the_mount_tilt_modes() {
    let i_p = Vector3::new(0.05, 0.05, 0.07);
    let dt = 1e-4;
    let (spec, w) = mounted((1.0e4, Vector3::repeat(1.0e4)), i_p, (0.0, 0.0), dt);
    let spin = 20.0;
    let h = w.axial_inertia * spin;
    let tilt_inertia = i_p.x + w.transverse_inertia;
    let k = MOUNT_K.1;
    let root = (h * h + 4.0 * tilt_inertia * k).sqrt();
    let (fast, slow) = (
        (root + h) / (2.0 * tilt_inertia),
        (root - h) / (2.0 * tilt_inertia),
    );
    let still = (k / tilt_inertia).sqrt();
    assert!(
        fast > 1.3 * still && slow < 0.75 * still,
        "the spin should split the modes well apart"
    );

    let mut r = RapierPlant::new(&spec, Attitude::identity(), Vector3::zeros(), &[h]).unwrap();
    r.kick_mount(3, 1e-3);
    let env = TorqueSum::default();
    let idle = WheelCommand {
        hdot: Vector3::zeros(),
        wheel_rates: &[0.0],
    };
    // θ̇_x + iθ̇_y every 1 ms over 10 s.
    let mut samples = Vec::new();
    for n in 1..=100_000 {
        r.advance(dt, &idle, &env).unwrap();
        if n % 10 == 0 {
            let v = r.mount_velocities().unwrap();
            samples.push((n as f64 * dt, v[3], v[4]));
        }
    }
    // |Σ z(t) e^{−iωt}| with a Hann window: the spectrum's magnitude at ω (rad/s, either sign).
    let len = samples.len() as f64;
    let spectrum = |omega: f64| {
        let (mut re, mut im) = (0.0, 0.0);
        for (n, &(t, x, y)) in samples.iter().enumerate() {
            let window = 0.5 - 0.5 * (std::f64::consts::TAU * n as f64 / len).cos();
            let (c, s) = ((omega * t).cos(), (omega * t).sin());
            // (x + iy)(c − is)
            re += window * (x * c + y * s);
            im += window * (y * c - x * s);
        }
        re.hypot(im)
    };
    // The peak on each side of zero: a coarse search, then a fine one around it.
    let peak = |sign: f64| {
        let best = |from: f64, to: f64, step: f64| {
            let mut at = from;
            let mut best = (from, 0.0);
            while at <= to {
                let m = spectrum(sign * at);
                if m > best.1 {
                    best = (at, m);
                }
                at += step;
            }
            best.0
        };
        let coarse = best(1.0, 3.0 * still, 0.05);
        best(coarse - 0.05, coarse + 0.05, 0.0005)
    };
    let mut measured = [peak(1.0), peak(-1.0)];
    measured.sort_by(f64::total_cmp);
    println!("gyroscopic splitting: {measured:?} rad/s, expected [{slow:.4}, {fast:.4}], still wheel {still:.4}");
    assert!(
        (measured[0] / slow - 1.0).abs() < 0.01,
        "{measured:?} vs {slow}"
    );
    assert!(
        (measured[1] / fast - 1.0).abs() < 0.01,
        "{measured:?} vs {fast}"
    );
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
