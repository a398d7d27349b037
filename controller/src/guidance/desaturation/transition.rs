//! Turns between attitudes that keep the Sun inside the panels' keep-in cone (chapter 4's
//! limit (4.3), ∠(r_s, n̂) ≤ θ_max, held through every re-plan and regime switch).
//!
//! **The path.** A turn starts at t0 from the reference the body followed (D0, and its spin
//! σ0 = (ω0, ŝ0) about the Sun's body direction ŝ0 = D0 r_s) and ends on the new plan D1(t).
//! The origin coasts about the Sun line while its spin is braked, so the reference rate is
//! continuous at t0:
//!
//! ```text
//! D_c(t) = R(ŝ0, −φ(t)) D0,   φ(t) = σ0 ∫_{t0}^{t} (1 − u) dt'       (R(a, φ): active rotation)
//! C = D1 D_cᵀ,  s_c = D_c r_s,  s1 = D1 r_s = C s_c
//! C = R(e, β) R(s_c, γ)       swing: e = s_c × s1/|s_c × s1|, β = ∠(s_c, s1), takes s_c to s1;
//!                             twist: R(s_c, γ) = R(e, β)ᵀ C fixes s_c, so it turns about s_c
//! D(t) = R(e, uβ) R(s_c, uγ) D_c(t),   u = u(t) ∈ [0, 1]
//! ```
//!
//! so `D(t) r_s = R(e, uβ) s_c`: the Sun's body direction runs along the shorter great-circle
//! arc from s_c to s1. The coast turns about the Sun line and leaves s_c on ŝ0 (up to the
//! Sun's own motion, about 1° a day). The keep-in cone {s : ∠(s, n̂) ≤ θ_max}, θ_max < π/2, is
//! convex on the sphere, so an arc between two of its points never leaves it: a turn between
//! two Sun-constrained attitudes keeps the Sun inside all the way. From a start outside the
//! cone (s_c outside, s1 inside) the arc meets the cone in one piece that ends at s1: the Sun
//! enters once and stays. γ is followed continuously through the turn (the coast and a
//! spinning plan wind it past ±π): it is tabulated at the turn's start and each evaluation
//! takes the branch nearest the table.
//!
//! **The timing.** `u(τ) = 10τ³ − 15τ⁴ + 6τ⁵`, τ = (t − t0)/T, starts and ends at rest
//! (u̇ = ü = 0), with `max u̇ = 15/8` and `max |ü| = 10/√3` per T and T². With Φ = β + |γ| at
//! t0, the path's rate and acceleration are at most
//!
//! ```text
//! |ω| ≤ (Φ + |σ0|T/2) u̇/T + |σ0|,   |ω̇| ≤ (Φ + |σ0|T/2) |ü|/T² + |σ0| u̇/T,
//! ```
//!
//! and the wheels must give `J ω̇ + ω × K` on top of the law's feedback. The duration is the
//! shortest T with
//!
//! ```text
//! J_max Φ (10/√3)/T² + [J_max |σ0| (5/√3 + 15/8) + |K| Φ 15/8]/T + |K| |σ0| (15/16 + 1) ≤ f τ_g,
//! ```
//!
//! τ_g the torque the wheels give in every direction and f = [`TORQUE_SHARE`]: the rest of the
//! budget is left to the feedback and to the plan's own motion. When the origin's spin alone
//! takes more than 9/10 of the share, the constant term is capped there, so the turn is slow
//! but finite; the run's Sun monitor then has the last word.
//!
//! The reference's rate and acceleration come from the path by central differences in the
//! path's own frame: with r(τ) the rotation vector of D(t+τ) relative to D(t),
//! r(τ) = ω τ + ω̇ τ²/2 + O(τ³) (Bortz's equation: the ½ r × ω term adds ω × ω = 0 at second
//! order), so `ω = (r(h) − r(−h))/2h + O(h²)` and `ω̇ = (r(h) + r(−h))/h² + O(h²)`.

use crate::attitude::{perpendicular, Attitude};
use crate::three_axis::Reference;
use core::f64::consts::TAU;
use nalgebra::{Rotation3, Unit, Vector3};

/// The share of the wheels' guaranteed torque a turn's own motion may use.
pub const TORQUE_SHARE: f64 = 0.5;

/// The largest |u̇| of the quintic timing, per 1/T.
const MAX_RATE: f64 = 15.0 / 8.0;

/// The largest |ü| of the quintic timing, per 1/T²: 10/√3.
const MAX_ACCELERATION: f64 = 5.773_502_691_896_258;

/// Samples of the twist table over a turn: the twist moves by far less than π between two.
const TWIST_SAMPLES: usize = 512;

/// What the wheels can do, for timing a turn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TurnBudget {
    /// The largest principal moment J_max, kg·m².
    pub inertia: f64,
    /// The total angular momentum |K| at the turn's start, N·m·s.
    pub momentum: f64,
    /// The torque τ_g the wheels give in every direction, N·m.
    pub torque: f64,
}

/// One turn from the reference the body followed to a new attitude, along the Sun-keeping
/// path (module docs), from `start` for `duration` seconds.
#[derive(Clone, Debug, PartialEq)]
pub struct SunKeepingTurn {
    /// When the turn starts, s.
    pub start: f64,
    /// How long it takes, s (> 0).
    pub duration: f64,
    /// D0: the attitude the turn starts from.
    from: Attitude,
    /// ŝ0: the Sun's direction in the origin's body axes at the start.
    spin_axis: Unit<Vector3<f64>>,
    /// σ0: the origin's spin about ŝ0 at the start, rad/s.
    spin: f64,
    /// γ at `start + k duration / TWIST_SAMPLES`, unwrapped.
    twists: Vec<f64>,
}

/// The swing and twist between two attitudes for the Sun `sun` (inertial).
#[derive(Clone, Copy, Debug)]
struct SwingTwist {
    swing_axis: Unit<Vector3<f64>>,
    swing: f64,
    twist_axis: Unit<Vector3<f64>>,
    twist: f64,
}

impl SwingTwist {
    fn of(from: &Attitude, to: &Attitude, sun: &Vector3<f64>) -> Self {
        let (d0, d1) = (from.dcm(), to.dcm());
        let c = Rotation3::from_matrix_unchecked(d1 * d0.transpose());
        let s0 = Unit::new_normalize(d0 * sun);
        let s1 = d1 * sun;
        // atan2 rather than acos: the swing is often a small fraction of a degree, where acos
        // loses half the digits (and the central differences would amplify the loss).
        let swing = s0.cross(&s1).norm().atan2(s0.dot(&s1));
        // s0 and s1 opposite (only a start with the Sun behind the panels) leave the swing
        // axis free: any axis square to s0 takes s0 to −s0.
        let swing_axis = Unit::try_new(s0.cross(&s1), 1e-12)
            .unwrap_or_else(|| Unit::new_normalize(perpendicular(&s0)));
        let twist = Rotation3::from_axis_angle(&swing_axis, swing).transpose() * c;
        let e = perpendicular(&s0);
        let turned = twist * e;
        let twist_angle = e.cross(&turned).dot(&s0).atan2(e.dot(&turned));
        Self {
            swing_axis,
            swing,
            twist_axis: s0,
            twist: twist_angle,
        }
    }

    /// The rotation a fraction u along: D(u) D0ᵀ.
    fn at(&self, u: f64) -> Rotation3<f64> {
        Rotation3::from_axis_angle(&self.swing_axis, u * self.swing)
            * Rotation3::from_axis_angle(&self.twist_axis, u * self.twist)
    }
}

/// The attitude a fraction `u` ∈ [0, 1] along the Sun-keeping path from `from` to `to` (both
/// held still), for the Sun `sun` (unit, inertial), with the shorter twist.
pub fn sun_keeping_path(from: &Attitude, to: &Attitude, sun: &Vector3<f64>, u: f64) -> Attitude {
    let path = SwingTwist::of(from, to, sun);
    Attitude::from_dcm(&(path.at(u).matrix() * from.dcm()))
}

/// u(τ) of the quintic timing, τ clamped to [0, 1].
fn quintic(tau: f64) -> f64 {
    let tau = tau.clamp(0.0, 1.0);
    tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau))
}

/// ∫₀^τ (1 − u) dτ' for the quintic, τ clamped to [0, 1]: τ − (5τ⁴/2 − 3τ⁵ + τ⁶).
fn quintic_remainder(tau: f64) -> f64 {
    let tau = tau.clamp(0.0, 1.0);
    let t4 = tau.powi(4);
    tau - t4 * (2.5 + tau * (-3.0 + tau))
}

impl SunKeepingTurn {
    /// The turn from `from` (the reference the body follows at `start`) to the plan `to`, for
    /// the Sun `sun` (unit, inertial), timed by the budget inequality of the module docs; None
    /// when there is nothing to turn (under a nano-radian, and no spin).
    pub fn new(
        start: f64,
        from: &Reference,
        to: &dyn Fn(f64) -> Attitude,
        sun: &dyn Fn(f64) -> Vector3<f64>,
        budget: &TurnBudget,
    ) -> Option<Self> {
        let spin_axis = Unit::new_normalize(from.attitude.to_body(&sun(start)));
        let spin = from.w.dot(&spin_axis);
        let first = SwingTwist::of(&from.attitude, &to(start), &sun(start));
        let angle = first.swing + first.twist.abs();
        if angle < 1e-9 && spin.abs() < 1e-12 {
            return None;
        }
        let TurnBudget {
            inertia: j,
            momentum: k,
            torque,
        } = *budget;
        let share = TORQUE_SHARE * torque;
        // a/T² + b/T = c in x = 1/T: x = 2c/(b + √(b² + 4ac)), free of cancellation.
        let a = j * angle * MAX_ACCELERATION;
        let b = j * spin.abs() * (0.5 * MAX_ACCELERATION + MAX_RATE) + k * angle * MAX_RATE;
        let c = (share - k * spin.abs() * (0.5 * MAX_RATE + 1.0)).max(0.1 * share);
        let x = 2.0 * c / (b + (b * b + 4.0 * a * c).sqrt());
        let mut turn = Self {
            start,
            duration: 1.0 / x,
            from: from.attitude,
            spin_axis,
            spin,
            twists: Vec::with_capacity(TWIST_SAMPLES + 1),
        };
        let mut last = first.twist;
        for i in 0..=TWIST_SAMPLES {
            let t = start + turn.duration * i as f64 / TWIST_SAMPLES as f64;
            let raw = SwingTwist::of(&turn.origin(t), &to(t), &sun(t)).twist;
            last = nearest_branch(raw, last);
            turn.twists.push(last);
        }
        Some(turn)
    }

    /// When the turn ends, s.
    pub fn end(&self) -> f64 {
        self.start + self.duration
    }

    /// u(t): 0 before the start, 1 after the end, the quintic in between.
    pub fn progress(&self, t: f64) -> f64 {
        quintic((t - self.start) / self.duration)
    }

    /// D_c(t): the origin, coasting about the Sun line while its spin is braked.
    fn origin(&self, t: f64) -> Attitude {
        let tau = (t - self.start) / self.duration;
        // Before the start the origin spins on at σ0 (the central differences look there).
        let phi = self.spin
            * self.duration
            * if tau < 0.0 {
                tau
            } else {
                quintic_remainder(tau)
            };
        let coast = Rotation3::from_axis_angle(&self.spin_axis, -phi);
        Attitude::from_dcm(&(coast.matrix() * self.from.dcm()))
    }

    /// The twist table's value at t (linear between samples).
    fn twist_near(&self, t: f64) -> f64 {
        let x = ((t - self.start) / self.duration).clamp(0.0, 1.0) * TWIST_SAMPLES as f64;
        let i = (x.floor() as usize).min(TWIST_SAMPLES - 1);
        let f = x - i as f64;
        self.twists[i] * (1.0 - f) + self.twists[i + 1] * f
    }

    /// D(t) on the path (module docs) to the plan `to`, for the Sun `sun`.
    pub fn attitude(
        &self,
        t: f64,
        to: &dyn Fn(f64) -> Attitude,
        sun: &dyn Fn(f64) -> Vector3<f64>,
    ) -> Attitude {
        let origin = self.origin(t);
        let mut path = SwingTwist::of(&origin, &to(t), &sun(t));
        path.twist = nearest_branch(path.twist, self.twist_near(t));
        Attitude::from_dcm(&(path.at(self.progress(t)).matrix() * origin.dcm()))
    }

    /// The reference at t: the attitude, and ω and ω̇ by central differences (module docs)
    /// with a step of 10⁻⁴ of the turn (the truncation error is then about 10⁻⁶ of ω, well
    /// above rounding).
    pub fn reference(
        &self,
        t: f64,
        to: &dyn Fn(f64) -> Attitude,
        sun: &dyn Fn(f64) -> Vector3<f64>,
    ) -> Reference {
        let h = 1e-4 * self.duration;
        let here = self.attitude(t, to, sun);
        let rotation = |t: f64| {
            self.attitude(t, to, sun)
                .relative_to(&here)
                .positive_scalar()
                .as_unit_quaternion()
                .scaled_axis()
        };
        let (ahead, behind) = (rotation(t + h), rotation(t - h));
        Reference {
            attitude: here,
            w: (ahead - behind) / (2.0 * h),
            dw: (ahead + behind) / (h * h),
        }
    }
}

/// `raw + 2πk` nearest to `near`.
fn nearest_branch(raw: f64, near: f64) -> f64 {
    raw + TAU * ((near - raw) / TAU).round()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The panels' mean normal and the Sun for these tests.
    fn normal() -> Vector3<f64> {
        Vector3::new(0.1, -0.2, 1.0).normalize()
    }

    fn sun() -> Vector3<f64> {
        Vector3::new(0.3, 0.9, -0.2).normalize()
    }

    /// An attitude with the Sun at `angle` from the normal, `azimuth` about it, and `roll` about
    /// the Sun line: D maps r_s to the body direction at that angle.
    fn attitude_with_sun_at(angle: f64, azimuth: f64, roll: f64) -> Attitude {
        let n = normal();
        let e = perpendicular(&n);
        let s_body = Rotation3::from_axis_angle(&Unit::new_normalize(n), azimuth)
            * Rotation3::from_axis_angle(&Unit::new_normalize(e), angle)
            * n;
        // D r_s = s_body: the rotation taking r_s to s_body, then a roll about s_body.
        let align = Rotation3::rotation_between(&sun(), &s_body).unwrap();
        let d = Rotation3::from_axis_angle(&Unit::new_normalize(s_body), roll) * align;
        Attitude::from_dcm(d.matrix())
    }

    fn sun_angle(a: &Attitude) -> f64 {
        a.to_body(&sun()).angle(&normal())
    }

    #[test]
    fn path_ends_at_both_attitudes_and_keeps_the_sun_on_the_arc() {
        let theta_max = 10f64.to_radians();
        let mut checked = 0;
        for i in 0..40 {
            let f = i as f64;
            let from =
                attitude_with_sun_at(theta_max * (0.3 + 0.7 * (f * 0.37).sin().abs()), f, 2.0 * f);
            let to = attitude_with_sun_at(theta_max * (f * 0.91).cos().abs(), 1.7 * f + 2.0, -f);
            let start = sun_keeping_path(&from, &to, &sun(), 0.0);
            let end = sun_keeping_path(&from, &to, &sun(), 1.0);
            assert!(start.relative_to(&from).angle() < 1e-12);
            assert!(
                end.relative_to(&to).angle() < 1e-12,
                "{}",
                end.relative_to(&to).angle()
            );
            // Every point of the path has the Sun on the great circle through s0 and s1, no
            // further from the normal than the worse end: inside the cone.
            let (s0, s1) = (from.to_body(&sun()), to.to_body(&sun()));
            let plane = s0.cross(&s1);
            for k in 0..=100 {
                let a = sun_keeping_path(&from, &to, &sun(), k as f64 / 100.0);
                let s = a.to_body(&sun());
                if plane.norm() > 1e-9 {
                    assert!(s.dot(&plane.normalize()).abs() < 1e-12);
                }
                assert!(sun_angle(&a) <= sun_angle(&from).max(sun_angle(&to)) + 1e-12);
                assert!(sun_angle(&a) <= theta_max + 1e-12);
                checked += 1;
            }
        }
        assert_eq!(checked, 40 * 101);
    }

    #[test]
    fn a_start_outside_the_cone_enters_once_and_stays() {
        let theta_max = 10f64.to_radians();
        for (angle, roll) in [(40f64, 0.3), (120.0, -2.0), (179.0, 1.0)] {
            let from = attitude_with_sun_at(angle.to_radians(), 0.4, roll);
            let to = attitude_with_sun_at(theta_max, 2.5, 0.7);
            let inside: Vec<bool> = (0..=1000)
                .map(|k| {
                    let a = sun_keeping_path(&from, &to, &sun(), k as f64 / 1000.0);
                    sun_angle(&a) <= theta_max + 1e-12
                })
                .collect();
            let entered = inside.iter().position(|&x| x).unwrap();
            assert!(
                inside[entered..].iter().all(|&x| x),
                "left the cone after entering"
            );
        }
    }

    /// A turn from `from` spinning at `spin` about the Sun line to the plan `to`.
    fn turn(from: Attitude, spin: f64, to: &dyn Fn(f64) -> Attitude, start: f64) -> SunKeepingTurn {
        let reference = Reference {
            attitude: from,
            w: from.to_body(&sun()) * spin,
            dw: Vector3::zeros(),
        };
        let budget = TurnBudget {
            inertia: 200.0,
            momentum: 1.5,
            torque: 0.01,
        };
        SunKeepingTurn::new(start, &reference, to, &|_| sun(), &budget).unwrap()
    }

    #[test]
    fn reference_rates_are_the_paths_derivatives() {
        // The origin spins about the Sun line and the plan turns (as a gravity plan does with
        // the orbit–Sun frame): ω and ω̇ from the finite differences must match the attitude's
        // own motion, checked independently through q̇ = ½ q ⊗ (0, ω) at a much finer step.
        let axis1 = Unit::new_normalize(Vector3::new(-1.0, 0.1, 0.4));
        let from = attitude_with_sun_at(0.1, 0.3, 0.2);
        let to0 = attitude_with_sun_at(0.15, 2.0, 1.4);
        let to = move |t: f64| to0.compose(&Attitude::from_axis_angle(&axis1, -3e-4 * t).unwrap());
        let sun_at = |_t: f64| sun();
        let turn = turn(from, 2e-3, &to, 100.0);
        for t in [150.0, 333.0, 550.0, 700.0, 980.0] {
            let r = turn.reference(t, &to, &sun_at);
            let q = |t: f64| turn.attitude(t, &to, &sun_at).as_vector4();
            let dt = 1e-3;
            let q_dot = (q(t + dt) - q(t - dt)) / (2.0 * dt);
            let expected = crate::attitude::quaternion_rate(&r.attitude.as_vector4(), &r.w);
            assert!(
                (q_dot - expected).norm() < 1e-5 * expected.norm(),
                "{t}: {q_dot} vs {expected}"
            );
            let w = |t: f64| turn.reference(t, &to, &sun_at).w;
            let dw = (w(t + 0.1) - w(t - 0.1)) / 0.2;
            assert!(
                (dw - r.dw).norm() < 1e-4 * r.dw.norm() + 1e-12,
                "{t}: {dw} vs {}",
                r.dw
            );
        }
        // The rate is continuous at the start: the origin's spin about the Sun line.
        let at_start = turn.reference(100.0, &to, &sun_at);
        assert!(
            (at_start.w - from.to_body(&sun()) * 2e-3).norm() < 1e-8,
            "{}",
            at_start.w
        );
    }

    #[test]
    fn a_spinning_origin_keeps_the_sun_and_winds_the_twist_continuously() {
        // A fast spin (a gravity plan near the orbit–Sun singularity) coasts many radians about
        // the Sun line while it is braked: the twist winds past ±π, the path stays continuous,
        // and the Sun stays on the arc the whole way.
        let theta_max = 10f64.to_radians();
        let from = attitude_with_sun_at(theta_max, 0.3, 0.2);
        let to_fixed = attitude_with_sun_at(theta_max, 2.0, 1.4);
        let to = move |_t: f64| to_fixed;
        let turn = turn(from, 6e-3, &to, 0.0);
        assert!(
            turn.spin.abs() * turn.duration / 2.0 > TAU,
            "{}",
            turn.duration
        );
        let n = 20_000;
        let mut last = turn.attitude(0.0, &to, &|_| sun());
        for k in 1..=n {
            let t = turn.duration * k as f64 / n as f64;
            let a = turn.attitude(t, &to, &|_| sun());
            let step = a.relative_to(&last).angle();
            assert!(step < 1e-2, "jump of {step} rad at {t}");
            assert!(
                sun_angle(&a) <= theta_max + 1e-12,
                "{} at {t}",
                sun_angle(&a)
            );
            last = a;
        }
        assert!(last.relative_to(&to_fixed).angle() < 1e-9);
    }

    #[test]
    fn duration_meets_the_torque_budget_exactly() {
        let (j, k, tau) = (200.0, 1.5, 0.01);
        let to_fixed = attitude_with_sun_at(0.1, 2.0, 1.4);
        let to = move |_t: f64| to_fixed;
        for (roll, spin) in [
            (0.3, 0.0),
            (1.0, 0.0),
            (2.5, 0.0),
            (0.3, 1e-3),
            (2.5, -1.2e-3),
        ] {
            let from = attitude_with_sun_at(0.05, 0.3, roll);
            let turn = turn(from, spin, &to, 0.0);
            let path = SwingTwist::of(&from, &to_fixed, &sun());
            let (phi, sigma, t) = (path.swing + path.twist.abs(), spin.abs(), turn.duration);
            let demand = j * phi * MAX_ACCELERATION / (t * t)
                + (j * sigma * (0.5 * MAX_ACCELERATION + MAX_RATE) + k * phi * MAX_RATE) / t
                + k * sigma * (0.5 * MAX_RATE + 1.0);
            assert!(
                (demand / (TORQUE_SHARE * tau) - 1.0).abs() < 1e-9,
                "{roll} {spin}: {demand}"
            );
        }
        // The timing's extremes and the coast integral, from the quintic itself.
        let h = 1e-4;
        let (mut rate, mut acc, mut integral) = (0.0f64, 0.0f64, 0.0);
        for k in 1..10_000 {
            let t = k as f64 * 1e-4;
            let (a, b, c) = (quintic(t - h), quintic(t), quintic(t + h));
            rate = rate.max((c - a) / (2.0 * h));
            acc = acc.max(((c - 2.0 * b + a) / (h * h)).abs());
            integral += (1.0 - b) * 1e-4;
        }
        assert!(
            (rate - MAX_RATE).abs() < 1e-6 && (acc - MAX_ACCELERATION).abs() < 1e-4,
            "{rate} {acc}"
        );
        assert!(
            (integral + 0.5e-4 - quintic_remainder(1.0)).abs() < 1e-6,
            "{integral}"
        );
        assert_eq!(quintic_remainder(1.0), 0.5);
    }
}
