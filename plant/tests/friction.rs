//! Wheel bearing friction in both plants, against closed-form mechanics and an independent
//! integration:
//! - one wheel on a principal axis spinning down under Coulomb plus viscous friction follows
//!   `Ω(t) = (Ω₀ + f_c/c_v) e^{−c_v t/I_a} − f_c/c_v`, and below Ω_lc decays as
//!   `e^{−F(Ω_lc) t/(Ω_lc I_a)}`, while the bus takes up what the wheel loses;
//! - a tumbling body with four skewed wheels keeps its total momentum, and its kinetic
//!   energy changes by exactly the internal torques' work `∫ Σ Ω_i (τ_f,i + τ_motor,i) dt`;
//! - the plant's hold equals a plain RK4 of the same equations written here from (1.2), (1.7)
//!   with the full inertia matrix, Stribeck switch included;
//! - the Rapier plant spins down the same wheel as the analytic one, to Rapier's accuracy.

use lyra_controller::Attitude;
use lyra_plant::analytic::{AnalyticPlant, Integrator};
use lyra_plant::env::torque::NoTorque;
use lyra_plant::friction::{FrictionState, WheelFriction, WheelFrictions};
use lyra_plant::integrate::rk4_step;
use lyra_plant::rapier::{MassModel, Mount, RapierPlant, RapierSpec, RapierWheel, WheelDrive};
use lyra_plant::{Plant, WheelCommand};
use nalgebra::{Matrix3, SVector, Vector3, Vector4};

const I_A: f64 = 0.0796;

fn j() -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::new(2.0, 3.0, 4.0))
}

fn coulomb_viscous() -> WheelFriction {
    WheelFriction {
        coulomb: 5e-4,
        viscous: 2e-6,
        limit_cycle_rate: 0.05,
        ..Default::default()
    }
}

fn plant(
    inertia: Matrix3<f64>,
    w0: Vector3<f64>,
    axes: Vec<Vector3<f64>>,
    h0: Vec<f64>,
    friction: WheelFriction,
    dt: f64,
) -> AnalyticPlant {
    let n = axes.len();
    AnalyticPlant::new(
        inertia,
        Attitude::identity(),
        w0,
        axes,
        vec![I_A; n],
        h0,
        Integrator::Rk4 { dt },
    )
    .unwrap()
    .with_friction(
        WheelFrictions::new(vec![Some(friction); n])
            .unwrap()
            .unwrap(),
    )
    .unwrap()
}

fn idle(n: usize) -> (Vec<f64>, WheelCommand<'static>) {
    let rates: &'static [f64] = Box::leak(vec![0.0; n].into_boxed_slice());
    (
        rates.to_vec(),
        WheelCommand {
            hdot: Vector3::zeros(),
            wheel_rates: rates,
        },
    )
}

#[test]
fn one_wheel_spins_down_as_the_closed_form_says() {
    let f = coulomb_viscous();
    let omega0 = 100.0;
    let mut p = plant(
        j(),
        Vector3::zeros(),
        vec![Vector3::x()],
        vec![I_A * omega0],
        f,
        0.01,
    );
    let (_, cmd) = idle(1);
    // Above Ω_lc: the exponential towards −f_c/c_v.
    let tau = I_A / f.viscous;
    let ratio = f.coulomb / f.viscous;
    for _ in 0..60 {
        p.advance(10.0, &cmd, &NoTorque).unwrap();
        let t = p.time();
        let expected = (omega0 + ratio) * (-t / tau).exp() - ratio;
        let omega = p.wheel_momenta()[0] / I_A;
        assert!(
            (omega - expected).abs() < 1e-9 * omega0,
            "t = {t}: Ω = {omega}, closed form {expected}"
        );
        // The bus takes what the wheel loses: J_x ω_x + h = I_a Ω₀, ω along x only.
        let s = p.body_state();
        assert!((2.0 * s.w.x + p.wheel_momenta()[0] - I_A * omega0).abs() < 1e-13);
        assert!(s.w.y.abs() < 1e-15 && s.w.z.abs() < 1e-15);
        // The reported friction is the model's at the end of the hold.
        let reported = p.wheel_friction()[0];
        let model = f.torque(omega, &mut FrictionState::default());
        assert!((reported - model).abs() < 1e-18, "{reported} vs {model}");
    }
    // Below Ω_lc: linear, Ω = Ω₁ e^{−k t/I_a} with k = F(Ω_lc)/Ω_lc.
    let mut p = plant(
        j(),
        Vector3::zeros(),
        vec![Vector3::x()],
        vec![I_A * 0.04],
        f,
        0.01,
    );
    let k = (f.coulomb + f.viscous * f.limit_cycle_rate) / f.limit_cycle_rate;
    p.advance(20.0, &cmd, &NoTorque).unwrap();
    let expected = 0.04 * (-k * 20.0 / I_A).exp();
    let omega = p.wheel_momenta()[0] / I_A;
    assert!(
        (omega - expected).abs() < 1e-10 * 0.04,
        "{omega} vs {expected}"
    );
}

fn skewed_axes() -> Vec<Vector3<f64>> {
    vec![
        Vector3::new(1.0, 0.2, 0.0).normalize(),
        Vector3::new(-0.1, 1.0, 0.3).normalize(),
        Vector3::new(0.0, 0.4, 1.0).normalize(),
        Vector3::new(1.0, 1.0, 1.0).normalize(),
    ]
}

fn off_diagonal_j() -> Matrix3<f64> {
    Matrix3::new(2.0, 0.1, -0.05, 0.1, 3.0, 0.2, -0.05, 0.2, 4.0)
}

/// Kinetic energy with J the locked inertia and h_i = I_a Ω_i relative momenta:
/// `T = ½ωᵀJω + ωᵀH + Σ h_i²/(2 I_a)` (the bus with wheels free plus each wheel's
/// `½ I_a (Ω_i + a_iᵀω)²`).
fn kinetic_energy(p: &AnalyticPlant) -> f64 {
    let s = p.body_state();
    0.5 * s.w.dot(&(p.inertia() * s.w))
        + s.w.dot(&s.h)
        + p.wheel_momenta()
            .iter()
            .map(|h| h * h / (2.0 * I_A))
            .sum::<f64>()
}

#[test]
fn a_tumbling_body_keeps_its_momentum_and_its_energy_balance() {
    let f = WheelFriction {
        coulomb: 2e-3,
        viscous: 1e-5,
        limit_cycle_rate: 0.5,
        ..Default::default()
    };
    let h0 = vec![I_A * 30.0, -I_A * 12.0, I_A * 0.3, I_A * 50.0];
    let mut p = plant(
        off_diagonal_j(),
        Vector3::new(0.05, -0.03, 0.08),
        skewed_axes(),
        h0,
        f,
        0.002,
    );
    let (_, cmd) = idle(4);
    let k0 = p.total_momentum_inertial();
    let e0 = kinetic_energy(&p);
    // The internal torques' power at every step, integrated by Simpson's rule over pairs of
    // steps. Each wheel's bearing and motor act between wheel and bus, so their power is
    // Ω_i (τ_f,i + τ_motor,i), and the motor holding ḣ_cmd = 0 gives τ_motor,i = I_a a_iᵀω̇
    // (the switch is off: no Stribeck term, so the friction is a function of Ω).
    let axes = skewed_axes();
    let power = |p: &AnalyticPlant| -> f64 {
        let friction: Vec<f64> = p
            .wheel_momenta()
            .iter()
            .map(|h| f.torque(h / I_A, &mut FrictionState::default()))
            .collect();
        let hdot: Vector3<f64> = axes.iter().zip(&friction).map(|(a, t)| a * *t).sum();
        let w_dot = p.angular_acceleration(&hdot, &Vector3::zeros());
        p.wheel_momenta()
            .iter()
            .zip(&friction)
            .zip(&axes)
            .map(|((h, tau_f), a)| h / I_A * (tau_f + I_A * a.dot(&w_dot)))
            .sum()
    };
    let mut samples = vec![power(&p)];
    for _ in 0..100_000 {
        p.advance(0.002, &cmd, &NoTorque).unwrap();
        samples.push(power(&p));
    }
    let work: f64 = samples
        .windows(3)
        .step_by(2)
        .map(|w| 0.002 / 3.0 * (w[0] + 4.0 * w[1] + w[2]))
        .sum();
    let k1 = p.total_momentum_inertial();
    assert!((k1 - k0).norm() < 1e-12 * k0.norm(), "{k0} -> {k1}");
    let lost = e0 - kinetic_energy(&p);
    assert!(lost > 1.0, "{lost}");
    // The third wheel crosses Ω_lc, where the torque has a kink: Simpson's error there is
    // O(step²) of one step's work, far below the tolerance.
    assert!(
        (lost + work).abs() < 1e-6 * lost,
        "energy lost {lost}, internal torques' work {work}"
    );
}

/// Λ̇ = ½ Λ∘(0, ω), scalar first, written out here rather than taken from the controller.
fn quaternion_rate(q: &Vector4<f64>, w: &Vector3<f64>) -> Vector4<f64> {
    0.5 * Vector4::new(
        -q[1] * w.x - q[2] * w.y - q[3] * w.z,
        q[0] * w.x + q[2] * w.z - q[3] * w.y,
        q[0] * w.y + q[3] * w.x - q[1] * w.z,
        q[0] * w.z + q[1] * w.y - q[2] * w.x,
    )
}

/// The same equations as the plant's friction hold, written from (1.2), (1.7) on the state
/// `(Λ, ω, h_1 … h_4)` with the full inertia and its inverse.
fn reference_rhs(
    friction: &WheelFriction,
    states: &mut [FrictionState; 4],
    rates: &[f64; 4],
    x: &SVector<f64, 11>,
) -> SVector<f64, 11> {
    let inertia = off_diagonal_j();
    let axes = skewed_axes();
    let q = Vector4::new(x[0], x[1], x[2], x[3]);
    let w = Vector3::new(x[4], x[5], x[6]);
    let mut hdot = [0.0; 4];
    let (mut big_h, mut big_hdot) = (Vector3::zeros(), Vector3::zeros());
    for i in 0..4 {
        hdot[i] = rates[i] + friction.torque(x[7 + i] / I_A, &mut states[i]);
        big_h += axes[i] * x[7 + i];
        big_hdot += axes[i] * hdot[i];
    }
    let w_dot = inertia.try_inverse().unwrap() * (-big_hdot - w.cross(&(inertia * w + big_h)));
    // Λ̇ = ½ Λ∘(0, ω).
    let dq = quaternion_rate(&q, &w);
    let mut d = SVector::<f64, 11>::zeros();
    d.fixed_rows_mut::<4>(0).copy_from(&dq);
    d.fixed_rows_mut::<3>(4).copy_from(&w_dot);
    for i in 0..4 {
        d[7 + i] = hdot[i];
    }
    d
}

#[test]
fn the_friction_hold_is_plain_rk4_of_the_same_equations() {
    // A Stribeck wheel starting near rest and commanded to spin up and down, so that the
    // switch turns on, and off at the first deceleration.
    let friction = WheelFriction {
        coulomb: 1e-3,
        viscous: 5e-6,
        static_torque: 3e-3,
        stribeck_rate: 2.0,
        limit_cycle_rate: 0.5,
    };
    let h0 = [I_A * 0.02, -I_A * 5.0, I_A * 0.0, I_A * 40.0];
    let w0 = Vector3::new(0.02, -0.01, 0.03);
    let mut p = plant(
        off_diagonal_j(),
        w0,
        skewed_axes(),
        h0.to_vec(),
        friction,
        0.05,
    );
    let mut x = SVector::<f64, 11>::zeros();
    x[0] = 1.0;
    x.fixed_rows_mut::<3>(4).copy_from(&w0);
    for i in 0..4 {
        x[7 + i] = h0[i];
    }
    let mut states = [FrictionState::default(); 4];
    let period = 0.2;
    let mut switched_on = false;
    for k in 0..500 {
        let sign = if k < 250 { 1.0 } else { -1.0 };
        let rates = [8e-3 * sign, 2e-3 * sign, -4e-3 * sign, 0.0];
        let axes = skewed_axes();
        let hdot: Vector3<f64> = (0..4).map(|i| axes[i] * rates[i]).sum();
        p.advance(
            period,
            &WheelCommand {
                hdot,
                wheel_rates: &rates,
            },
            &NoTorque,
        )
        .unwrap();
        for (s, h) in states.iter_mut().zip(x.iter().skip(7)) {
            s.omega_before = h / I_A;
        }
        let t0 = k as f64 * period;
        for step in 0..4 {
            let mut f =
                |_: f64, x: &SVector<f64, 11>| reference_rhs(&friction, &mut states, &rates, x);
            x = rk4_step(&mut f, t0 + step as f64 * 0.05, &x, 0.05);
            let n = x.fixed_rows::<4>(0).norm();
            for c in 0..4 {
                x[c] /= n;
            }
        }
        switched_on |= states[0].stribeck;
        if k == 252 {
            assert!(
                !states[0].stribeck,
                "the switch stayed on through the deceleration"
            );
        }
        let s = p.body_state();
        let q = s.attitude.as_vector4();
        for c in 0..4 {
            assert!((q[c] - x[c]).abs() < 1e-12, "step {k}: q");
        }
        assert!((s.w - x.fixed_rows::<3>(4)).norm() < 1e-12, "step {k}: ω");
        for i in 0..4 {
            assert!(
                (p.wheel_momenta()[i] - x[7 + i]).abs() < 1e-12,
                "step {k}: h_{i}"
            );
        }
    }
    assert!(switched_on, "the Stribeck switch never turned on");
}

#[test]
fn friction_needs_the_fixed_step_integrator() {
    let p = AnalyticPlant::new(
        j(),
        Attitude::identity(),
        Vector3::zeros(),
        vec![Vector3::x()],
        vec![I_A],
        vec![0.0],
        Integrator::Adaptive(lyra_plant::integrate::DormandPrince::new(1e-9, 1e-12, 1.0)),
    )
    .unwrap();
    let f = WheelFrictions::new(vec![Some(coulomb_viscous())])
        .unwrap()
        .unwrap();
    assert_eq!(
        p.with_friction(f).unwrap_err(),
        lyra_plant::PlantError::FrictionNeedsFixedStep
    );
}

#[test]
fn the_rapier_plant_spins_down_the_same_wheel() {
    let f = coulomb_viscous();
    let omega0 = 100.0;
    let spec = RapierSpec {
        bus: MassModel::Explicit {
            mass: 50.0,
            com: Vector3::zeros(),
            inertia: j() - Matrix3::from_diagonal(&Vector3::new(I_A, I_A / 2.0, I_A / 2.0)),
        },
        mount: Mount::Rigid,
        wheels: vec![RapierWheel {
            axis: Vector3::x(),
            position: Vector3::zeros(),
            mass: 1.0,
            axial_inertia: I_A,
            transverse_inertia: I_A / 2.0,
            static_imbalance: None,
            dynamic_imbalance: 0.0,
        }],
        dt: 0.01,
        substeps: 2,
        drive: WheelDrive::JointMotor,
    };
    let frictions = || WheelFrictions::new(vec![Some(f)]).unwrap().unwrap();
    let mut rapier = RapierPlant::new(
        &spec,
        Attitude::identity(),
        Vector3::zeros(),
        &[I_A * omega0],
    )
    .unwrap()
    .with_friction(frictions())
    .unwrap();
    let (_, cmd) = idle(1);
    let k0 = I_A * omega0;
    for _ in 0..30 {
        rapier.advance(10.0, &cmd, &NoTorque).unwrap();
    }
    let t = rapier.time();
    let expected =
        (omega0 + f.coulomb / f.viscous) * (-t * f.viscous / I_A).exp() - f.coulomb / f.viscous;
    let omega = rapier.wheel_momenta()[0] / I_A;
    // Rapier is first order in its step; the friction torque's effect over 300 s is
    // I_a ΔΩ ≈ 0.18 N·m·s, and its error is a small part of that.
    assert!(
        (omega - expected).abs() < 1e-3 * (omega0 - expected),
        "Rapier Ω = {omega}, closed form {expected}"
    );
    // Friction moves momentum from the wheel to the bus: J_x ω_x + h stays I_a Ω₀.
    let s = rapier.body_state();
    let k = (j() * s.w + s.h).norm();
    assert!((k - k0).abs() < 1e-6 * k0, "|K| {k0} -> {k}");
}

/// Basilisk's balanced-wheel equations (`reactionWheelStateEffector` with `spacecraft`'s hub),
/// as the peer benchmark maps the spacecraft: the hub's inertia L = J + J_s·1 (so that the
/// inertia with the wheels free, L − Σ J_s g gᵀ, is lyra's J), wheel speeds Ω_b relative to the
/// hub, motor torques u:
///
/// ```text
/// J ω̇ = −Σ g_i (u_i + f_i) − Σ J_s Ω_b,i ω × g_i − ω × (L ω)
/// J_s Ω̇_b,i = u_i + f_i − J_s g_iᵀ ω̇,          f_i = τ_f(Ω_b,i)
/// ```
///
/// Mapping: lyra's `h_i = J_s (Ω_b,i + g_iᵀω)` (Basilisk's wheel's absolute axial momentum) and
/// `ḣ_cmd,i = u_i`. Then `ḣ_i = u_i + f_i`, and `ω × (Lω) = ω × (Jω + J_s ω) = ω × Jω`, so
/// `Jω + Σ J_s Ω_b g = Jω + H − J_s ω` gives the same ω × (Jω + H): (1.7) exactly, except that
/// lyra's bearing sees `h_i/J_s = Ω_b,i + g_iᵀω`. Coulomb friction on wheels that never cross
/// zero is then identical; viscous friction differs by `c_v g_iᵀω`.
fn basilisk_rhs(friction: &WheelFriction, u: &[f64; 3], x: &SVector<f64, 10>) -> SVector<f64, 10> {
    let js = I_A;
    let jm = j();
    let l = jm + Matrix3::identity() * js;
    let q = Vector4::new(x[0], x[1], x[2], x[3]);
    let w = Vector3::new(x[4], x[5], x[6]);
    let mut rhs = -w.cross(&(l * w));
    let mut f = [0.0; 3];
    for i in 0..3 {
        let g = Vector3::ith(i, 1.0);
        f[i] = friction.torque(x[7 + i], &mut FrictionState::default());
        rhs -= g * (u[i] + f[i]) + w.cross(&g) * (js * x[7 + i]);
    }
    let w_dot = jm.try_inverse().unwrap() * rhs;
    let dq = quaternion_rate(&q, &w);
    let mut d = SVector::<f64, 10>::zeros();
    d.fixed_rows_mut::<4>(0).copy_from(&dq);
    d.fixed_rows_mut::<3>(4).copy_from(&w_dot);
    for i in 0..3 {
        d[7 + i] = (u[i] + f[i]) / js - w_dot[i];
    }
    d
}

/// lyra's plant and Basilisk's equations, mapped as the peer benchmark maps them, flown open
/// loop (a command switching sign every 20 s) with biased wheels: Coulomb friction makes them
/// fly the same to the two RK4s' truncation (0.01 s steps); viscous friction leaves lyra's
/// wheels short by about `c_v ∫ g_iᵀω dt` (the bearing's view of the body rate derived above),
/// relaxed by the viscous term itself.
#[test]
fn basilisks_equations_map_onto_lyras() {
    let w0 = Vector3::new(0.01, -0.02, 0.015);
    let omega_b0 = [60.0, -45.0, 80.0];
    let h0: Vec<f64> = (0..3).map(|i| I_A * (omega_b0[i] + w0[i])).collect();
    let fly = |friction: WheelFriction| {
        let mut p = plant(
            j(),
            w0,
            (0..3).map(|k| Vector3::ith(k, 1.0)).collect(),
            h0.clone(),
            friction,
            0.01,
        );
        let mut x = SVector::<f64, 10>::zeros();
        x[0] = 1.0;
        x.fixed_rows_mut::<3>(4).copy_from(&w0);
        for i in 0..3 {
            x[7 + i] = omega_b0[i];
        }
        // The shortfall's linearised equation, d(Δh_i)/dt = −c_v g_iᵀω − (c_v/I_a) Δh_i (the
        // bearing's view of the body rate, relaxed by the viscous term itself), stepped
        // exactly over each 0.01 s step with the trapezoid rule on ω.
        let decay = (-friction.viscous * 0.01 / I_A).exp();
        let mut shortfall = [0.0; 3];
        for k in 0..100 {
            let s = if (k / 20) % 2 == 0 { 1.0 } else { -1.0 };
            let u = [2e-3 * s, -1e-3 * s, 1.5e-3 * s];
            let hdot = Vector3::new(u[0], u[1], u[2]);
            p.advance(
                1.0,
                &WheelCommand {
                    hdot,
                    wheel_rates: &u,
                },
                &NoTorque,
            )
            .unwrap();
            for step in 0..100 {
                let before = Vector3::new(x[4], x[5], x[6]);
                let t = k as f64 + step as f64 * 0.01;
                x = rk4_step(&mut |_, x| basilisk_rhs(&friction, &u, x), t, &x, 0.01);
                let n = x.fixed_rows::<4>(0).norm();
                for c in 0..4 {
                    x[c] /= n;
                }
                for i in 0..3 {
                    let forcing = -friction.viscous * 0.005 * (before[i] + x[4 + i]);
                    shortfall[i] = shortfall[i] * decay + forcing;
                }
            }
        }
        (p, x, shortfall)
    };
    let coulomb = WheelFriction {
        coulomb: 5e-4,
        ..Default::default()
    };
    let (p, x, _) = fly(coulomb);
    let s = p.body_state();
    let q = s.attitude.as_vector4();
    let dq = (0..4).map(|c| (q[c] - x[c]).abs()).fold(0.0, f64::max);
    assert!(dq < 1e-12, "attitude differs by {dq}");
    assert!((s.w - x.fixed_rows::<3>(4)).norm() < 1e-12);
    for i in 0..3 {
        let mapped = I_A * (x[7 + i] + x[4 + i]);
        // 10⁴ steps of sums near 5 N·m·s, each rounding by about 1e-15: at most 1e-11.
        assert!(
            (p.wheel_momenta()[i] - mapped).abs() < 1e-11,
            "wheel {i}: lyra {} vs Basilisk mapped {mapped}",
            p.wheel_momenta()[i]
        );
    }
    let viscous = WheelFriction {
        coulomb: 5e-4,
        viscous: 1e-5,
        ..Default::default()
    };
    let (p, x, shortfall) = fly(viscous);
    for i in 0..3 {
        let mapped = I_A * (x[7 + i] + x[4 + i]);
        let short = p.wheel_momenta()[i] - mapped;
        let expected = shortfall[i];
        assert!(expected.abs() > 1e-6, "{expected}");
        assert!(
            (short - expected).abs() < 0.02 * expected.abs(),
            "wheel {i}: lyra short by {short}, linearised {expected}"
        );
    }
}
