//! Reaction-wheel bearing friction: the model of Basilisk's `reactionWheelStateEffector`
//! (Basilisk 2.12, `updateContributions`), acting on each wheel's spin rate relative to the
//! bus, Ω_i = h_i / I_a (rad/s).
//!
//! The friction torque on the wheel is `τ_f = −F(Ω)`, with
//!
//! ```text
//! F(Ω) = f_c sign(Ω) + c_v Ω                                              (Coulomb + viscous)
//! F(Ω) = √(2e) (f_s − f_c) exp(−(Ω/β)²/2) Ω/(β√2) + f_c tanh(10Ω/β) + c_v Ω   (Stribeck, on)
//! F(Ω) = F(Ω_lc) Ω / Ω_lc            for |Ω| < Ω_lc, F(Ω_lc) from the branch in force
//! ```
//!
//! with `sign(0) = 0`; f_c `coulomb` (N·m), c_v `viscous` (N·m·s), f_s `static` (N·m), β
//! `stribeck_rate` (rad/s), Ω_lc `limit_cycle_rate` (rad/s). The linear piece below Ω_lc keeps
//! a wheel at rest from chattering across sign(Ω).
//!
//! **The Stribeck switch** is a state of each wheel, updated at every evaluation (every
//! integrator stage), in stage order, as Basilisk does:
//! - it turns on when |Ω| < Ω_lc/10 and β > 0;
//! - it stays on only while the wheel is not decelerating: sign(Ω) and sign(Ω − Ω_before) are
//!   not opposite, Ω_before being the rate when the current command began (Basilisk's
//!   `omegaBefore`, set when a command is applied); otherwise, or when β ≤ 0, it turns off,
//!   and stays off until the wheel is again below Ω_lc/10.
//!
//! The torque is internal to the spacecraft: it moves momentum from the wheel to the bus and
//! leaves the total unchanged, and it dissipates energy at the rate Σ Ω_i τ_f,i ≤ 0.

use thiserror::Error;

/// One wheel's friction parameters (Basilisk's fCoulomb, cViscous, fStatic, betaStatic,
/// omegaLimitCycle).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WheelFriction {
    /// f_c, N·m.
    pub coulomb: f64,
    /// c_v, N·m·s (per rad/s).
    pub viscous: f64,
    /// f_s, the breakaway torque of the Stribeck curve, N·m.
    pub static_torque: f64,
    /// β, rad/s; the Stribeck term acts only when it is positive.
    pub stribeck_rate: f64,
    /// Ω_lc, rad/s; below it the torque is linear in Ω (zero: no linear piece).
    pub limit_cycle_rate: f64,
}

/// A friction parameter that cannot describe a bearing.
#[derive(Clone, Debug, Error, PartialEq)]
#[error("{field} = {value}: {reason}")]
pub struct FrictionError {
    /// The parameter's name (`coulomb`, `viscous`, `static`, `stribeck_rate`,
    /// `limit_cycle_rate`).
    pub field: &'static str,
    pub value: f64,
    pub reason: &'static str,
}

impl WheelFriction {
    /// Check every parameter: finite and non-negative (β may be negative, which Basilisk reads
    /// as Stribeck off).
    pub fn validate(&self) -> Result<(), FrictionError> {
        let fields = [
            ("coulomb", self.coulomb),
            ("viscous", self.viscous),
            ("static", self.static_torque),
            ("limit_cycle_rate", self.limit_cycle_rate),
        ];
        for (field, value) in fields {
            if !(value.is_finite() && value >= 0.0) {
                return Err(FrictionError {
                    field,
                    value,
                    reason: "must be finite and zero or more",
                });
            }
        }
        if !self.stribeck_rate.is_finite() {
            return Err(FrictionError {
                field: "stribeck_rate",
                value: self.stribeck_rate,
                reason: "must be finite",
            });
        }
        Ok(())
    }

    /// A bound on |F(Ω)| over |Ω| ≤ `omega_max` (rad/s) whatever the Stribeck switch, N·m:
    /// `f_c + |f_s − f_c| + c_v Ω_max` with the Stribeck term (β > 0), `f_c + c_v Ω_max`
    /// without it, which the Coulomb-plus-viscous branch reaches at Ω_max.
    ///
    /// On the Stribeck branch, with x = Ω/β, the first term is `√e (f_s − f_c) x e^{−x²/2}`,
    /// and `|x| e^{−x²/2} ≤ e^{−1/2}` (at |x| = 1), so it stays within |f_s − f_c|; the tanh
    /// term within f_c. Below Ω_lc the linear piece is `F(Ω_lc) Ω/Ω_lc`: the rate-free terms
    /// shrink by |Ω|/Ω_lc ≤ 1 and the viscous one is `c_v Ω` again.
    pub fn peak_torque(&self, omega_max: f64) -> f64 {
        let stribeck = if self.stribeck_rate > 0.0 {
            (self.static_torque - self.coulomb).abs()
        } else {
            0.0
        };
        // A bearing without viscous friction has no rate term, even without a rate bound.
        let viscous = if self.viscous > 0.0 {
            self.viscous * omega_max
        } else {
            0.0
        };
        self.coulomb + stribeck + viscous
    }

    /// F(Ω) on the Coulomb-plus-viscous branch or the Stribeck one, without the linear piece.
    fn curve(&self, omega: f64, stribeck: bool) -> f64 {
        if stribeck {
            let beta = self.stribeck_rate;
            let x = omega / beta;
            (2.0 * core::f64::consts::E).sqrt()
                * (self.static_torque - self.coulomb)
                * (-x * x / 2.0).exp()
                * omega
                / (beta * core::f64::consts::SQRT_2)
                + self.coulomb * (omega * 10.0 / beta).tanh()
                + self.viscous * omega
        } else {
            sign(omega) * self.coulomb + self.viscous * omega
        }
    }

    /// The friction torque on the wheel, τ_f = −F(Ω) (N·m), at relative rate `omega` (rad/s),
    /// updating the wheel's Stribeck switch by the rule of the module's doc.
    pub fn torque(&self, omega: f64, state: &mut FrictionState) -> f64 {
        // Without β the switch is off and stays off: the common bearing skips its rule.
        state.stribeck = self.stribeck_rate > 0.0 && {
            let on = state.stribeck || omega.abs() < 0.1 * self.limit_cycle_rate;
            let decelerating = (sign(omega) - sign(omega - state.omega_before)).abs() >= 2.0;
            on && !decelerating
        };
        let lc = self.limit_cycle_rate;
        let force = if omega.abs() < lc {
            self.curve(lc, state.stribeck) / lc * omega
        } else {
            self.curve(omega, state.stribeck)
        };
        -force
    }
}

/// sign with sign(0) = 0, as Basilisk's `(Ω > 0) − (Ω < 0)`, and written as it is: two
/// comparisons and no branch (it is taken at every stage of every wheel).
fn sign(x: f64) -> f64 {
    f64::from(i8::from(x > 0.0) - i8::from(x < 0.0))
}

/// Each wheel's friction state: the Stribeck switch and the rate its current command began
/// at.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FrictionState {
    pub stribeck: bool,
    pub omega_before: f64,
}

/// The friction of a plant's wheels: per wheel, its parameters (None: frictionless) and state.
#[derive(Clone, Debug, Default)]
pub struct WheelFrictions {
    models: Vec<Option<WheelFriction>>,
    states: Vec<FrictionState>,
    /// The torque of each wheel's friction at the end of the last hold, N·m.
    last: Vec<f64>,
}

impl WheelFrictions {
    /// The frictions of `models.len()` wheels, each validated; None when no wheel has friction.
    pub fn new(models: Vec<Option<WheelFriction>>) -> Result<Option<Self>, (usize, FrictionError)> {
        for (i, m) in models.iter().enumerate() {
            if let Some(m) = m {
                m.validate().map_err(|e| (i, e))?;
            }
        }
        if models.iter().all(Option::is_none) {
            return Ok(None);
        }
        let n = models.len();
        Ok(Some(Self {
            models,
            states: vec![FrictionState::default(); n],
            last: vec![0.0; n],
        }))
    }

    /// Each wheel's parameters (None: frictionless).
    pub fn models(&self) -> &[Option<WheelFriction>] {
        &self.models
    }

    /// The number of wheels described.
    pub fn len(&self) -> usize {
        self.models.len()
    }

    /// True when no wheel is described.
    pub fn is_empty(&self) -> bool {
        self.models.is_empty()
    }

    /// A new command starts at these relative rates (rad/s): Basilisk's `omegaBefore`.
    pub fn begin_command(&mut self, omegas: impl Iterator<Item = f64>) {
        for (s, omega) in self.states.iter_mut().zip(omegas) {
            s.omega_before = omega;
        }
    }

    /// Wheel `i`'s friction torque at relative rate `omega` (rad/s), N·m, updating its switch.
    pub fn torque(&mut self, i: usize, omega: f64) -> f64 {
        match (self.models.get(i), self.states.get_mut(i)) {
            (Some(Some(m)), Some(state)) => m.torque(omega, state),
            _ => 0.0,
        }
    }

    /// Remember each wheel's friction torque at the end of a hold (read by [`Self::last`]),
    /// evaluated on a copy of the switches so that reporting changes nothing.
    pub fn note_end(&mut self, omegas: impl Iterator<Item = f64>) {
        for (i, omega) in omegas.enumerate() {
            let mut state = self.states[i];
            self.last[i] = match &self.models[i] {
                Some(m) => m.torque(omega, &mut state),
                None => 0.0,
            };
        }
    }

    /// Each wheel's state and last torque, for a plant's snapshot.
    pub fn saved(&self) -> (&[FrictionState], &[f64]) {
        (&self.states, &self.last)
    }

    /// Take back what [`WheelFrictions::saved`] gave; false, and nothing changed, when it is
    /// not of as many wheels.
    pub fn restore(&mut self, states: &[FrictionState], last: &[f64]) -> bool {
        if states.len() != self.states.len() || last.len() != self.last.len() {
            return false;
        }
        self.states.copy_from_slice(states);
        self.last.copy_from_slice(last);
        true
    }

    /// Each wheel's friction torque at the end of the last hold, N·m.
    pub fn last(&self) -> &[f64] {
        &self.last
    }

    /// Each wheel's state (for saving and restoring a plant).
    pub fn states(&self) -> &[FrictionState] {
        &self.states
    }

    /// Overwrite each wheel's state.
    pub fn restore_states(&mut self, states: &[FrictionState]) {
        self.states.copy_from_slice(states);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn coulomb_viscous() -> WheelFriction {
        WheelFriction {
            coulomb: 5e-4,
            viscous: 2e-6,
            limit_cycle_rate: 0.05,
            ..Default::default()
        }
    }

    /// A bearing with a Stribeck curve: breakaway 3 mN·m, Coulomb 1 mN·m, β = 2 rad/s.
    fn stribeck_wheel() -> WheelFriction {
        WheelFriction {
            coulomb: 1e-3,
            static_torque: 3e-3,
            stribeck_rate: 2.0,
            limit_cycle_rate: 0.5,
            ..Default::default()
        }
    }

    /// The peak bound is never exceeded on a fine grid of rates, with the switch on and off
    /// (the state forced both ways), and it is reached: at Ω_max on the Coulomb-plus-viscous
    /// branch, and within 0.1 % of f_s near Ω = β on the Stribeck one (where tanh(10) ≈ 1).
    #[test]
    fn the_peak_torque_bounds_every_rate_and_is_reached() {
        let omega_max = 600.0;
        for (f, reached) in [
            (coulomb_viscous(), 5e-4 + 2e-6 * omega_max),
            (stribeck_wheel(), 3e-3),
        ] {
            let peak = f.peak_torque(omega_max);
            let mut largest = 0.0_f64;
            for k in -60_000..=60_000 {
                let omega = omega_max * k as f64 / 60_000.0;
                for stribeck in [false, true] {
                    let mut s = FrictionState {
                        stribeck,
                        omega_before: 0.0,
                    };
                    largest = largest.max(f.torque(omega, &mut s).abs());
                }
            }
            assert!(largest <= peak, "{largest} above {peak}");
            assert!(
                largest >= reached * (1.0 - 1e-3),
                "{largest} against {reached}"
            );
        }
    }

    #[test]
    fn coulomb_and_viscous_oppose_the_spin() {
        let f = coulomb_viscous();
        let mut s = FrictionState::default();
        // Above the limit-cycle rate: −(f_c sign Ω + c_v Ω).
        assert_eq!(f.torque(100.0, &mut s), -(5e-4 + 2e-6 * 100.0));
        assert_eq!(f.torque(-100.0, &mut s), 5e-4 + 2e-6 * 100.0);
        // Below it: the value at Ω_lc scaled linearly, continuous at Ω_lc, zero at rest.
        let at_lc = -(5e-4 + 2e-6 * 0.05);
        assert!((f.torque(0.025, &mut s) - at_lc / 2.0).abs() < 1e-18);
        assert!((f.torque(0.05 * (1.0 - 1e-12), &mut s) - at_lc).abs() < 1e-15);
        assert_eq!(f.torque(0.0, &mut s), 0.0);
        // No linear piece: sign(0) = 0, so a wheel at rest feels nothing.
        let bare = WheelFriction {
            limit_cycle_rate: 0.0,
            ..f
        };
        assert_eq!(bare.torque(0.0, &mut s), 0.0);
        assert_eq!(bare.torque(1e-9, &mut s), -(5e-4 + 2e-15));
    }

    #[test]
    fn the_stribeck_curve_peaks_at_the_static_torque() {
        // Without viscous friction and for β ≫ the tanh's width, F peaks near Ω = β at
        // f_s − f_c + f_c tanh(10): the breakaway torque, by the curve's √(2e)/√2 scaling
        // (x e^{−x²/2} peaks at x = 1 with value e^{−1/2}).
        let f = stribeck_wheel();
        let peak = f.curve(2.0, true);
        let expected = (3e-3 - 1e-3) + 1e-3 * 10f64.tanh();
        assert!((peak - expected).abs() < 1e-15, "{peak} vs {expected}");
        for omega in [1.5, 1.9, 2.1, 3.0] {
            assert!(f.curve(omega, true) < peak);
        }
    }

    #[test]
    fn the_stribeck_switch_follows_basilisks_rule() {
        let f = stribeck_wheel();
        let mut s = FrictionState::default();
        // Starting from rest and accelerating: on, and it stays on while accelerating.
        assert_eq!(f.torque(0.01, &mut s), -f.curve(0.5, true) / 0.5 * 0.01);
        assert!(s.stribeck);
        s.omega_before = 0.01;
        assert_eq!(f.torque(1.0, &mut s), -f.curve(1.0, true));
        assert!(s.stribeck);
        // Decelerating (Ω > 0, Ω − Ω_before < 0): off, and off it stays above Ω_lc/10.
        s.omega_before = 1.2;
        assert_eq!(f.torque(1.0, &mut s), -f.curve(1.0, false));
        assert!(!s.stribeck);
        s.omega_before = 0.9;
        f.torque(1.0, &mut s);
        assert!(!s.stribeck);
        // Below Ω_lc/10 again it turns on, but only stays on if not decelerating.
        f.torque(0.04, &mut s);
        assert!(!s.stribeck);
        s.omega_before = 0.03;
        f.torque(0.04, &mut s);
        assert!(s.stribeck);
        // β ≤ 0 never switches it on.
        let off = WheelFriction {
            stribeck_rate: -1.0,
            ..f
        };
        let mut s = FrictionState::default();
        off.torque(0.01, &mut s);
        assert!(!s.stribeck);
    }

    /// The switch's rule as Basilisk writes it, step by step: on below Ω_lc/10 with β > 0,
    /// then off when decelerating or without β. `torque` folds it into one expression; this
    /// holds the two equal on every combination of the grid, and `sign` equal to its branches.
    #[test]
    fn the_switch_and_sign_equal_their_plain_forms() {
        fn plain_sign(x: f64) -> f64 {
            if x > 0.0 {
                1.0
            } else if x < 0.0 {
                -1.0
            } else {
                0.0
            }
        }
        fn plain_switch(f: &WheelFriction, omega: f64, s: FrictionState) -> bool {
            let beta_on = f.stribeck_rate > 0.0;
            let mut on = s.stribeck;
            if omega.abs() < 0.1 * f.limit_cycle_rate && beta_on {
                on = true;
            }
            let decelerating =
                (plain_sign(omega) - plain_sign(omega - s.omega_before)).abs() >= 2.0;
            on && !decelerating && beta_on
        }
        let specials = [0.0, -0.0, 1e-300, -1e-300, f64::NAN, f64::INFINITY];
        for x in specials.iter().chain(&[2.5, -2.5]) {
            assert_eq!(sign(*x).to_bits(), plain_sign(*x).to_bits(), "sign({x})");
        }
        let rates = [-1.0, -0.04, -0.01, 0.0, 0.01, 0.04, 0.06, 1.0, f64::NAN];
        for beta in [-1.0, 0.0, 2.0] {
            let f = WheelFriction {
                stribeck_rate: beta,
                ..stribeck_wheel()
            };
            for (omega, before, stribeck) in rates
                .iter()
                .flat_map(|o| rates.iter().map(move |b| (*o, *b)))
                .flat_map(|(o, b)| [(o, b, false), (o, b, true)])
            {
                let start = FrictionState {
                    stribeck,
                    omega_before: before,
                };
                let mut s = start;
                f.torque(omega, &mut s);
                assert_eq!(
                    s.stribeck,
                    plain_switch(&f, omega, start),
                    "{omega} {before}"
                );
            }
        }
    }

    #[test]
    fn parameters_are_validated() {
        let mut f = coulomb_viscous();
        f.viscous = -1.0;
        assert_eq!(f.validate().unwrap_err().field, "viscous");
        f.viscous = 0.0;
        f.stribeck_rate = f64::NAN;
        assert_eq!(f.validate().unwrap_err().field, "stribeck_rate");
        assert!(WheelFrictions::new(vec![None, None]).unwrap().is_none());
        let bad = WheelFriction {
            coulomb: f64::INFINITY,
            ..Default::default()
        };
        assert_eq!(WheelFrictions::new(vec![None, Some(bad)]).unwrap_err().0, 1);
    }
}
