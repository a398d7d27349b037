//! LyraController: the chapter-1 three-axis laws and the wheel realisation (1.8), as an FMU.
//!
//! Outputs are the controller's sample step ([`ControllerStep::sample`], the one the simulation
//! loop takes) on the inputs at the same instant (direct feedthrough): a master sets `q, w, h, q_ref, w_ref, dw_ref, m_ext`, reads `hdot, m_ctrl, V,
//! err_angle`, and holds `hdot` over the step. `hold` is the control period the momentum limit
//! plans for (a wheel never passes `H_max` within it).

use super::{start_values, Model, ModelState};
use crate::error::ModelError;
use crate::variables::{index, Causality as C, Enumeration, TableBuilder, Variable};
use lyra_controller::step::{ControllerStep, Guidance, LawSample};
use lyra_controller::{
    Attitude, BodyState, MinimumTorque, Reference, ThreeAxisLaw, Unwinding, WheelArray,
};
use nalgebra::{Matrix3, Vector3};
use onboard::Onboard;
pub use onboard::OnboardState;
use std::sync::OnceLock;

mod onboard;

/// The `law` parameter's choices.
const LAW_KIND: Enumeration = Enumeration {
    type_name: "Law",
    items: &[
        ("quaternion", "the quaternion law (1.6)"),
        ("dcm", "the DCM law (1.5)"),
        ("mrp", "Basilisk's mrpFeedback, controlLawType 1"),
    ],
};

/// The controller's variable table.
pub fn table() -> &'static [Variable] {
    static TABLE: OnceLock<Vec<Variable>> = OnceLock::new();
    TABLE.get_or_init(|| {
        let law = TableBuilder::default()
            .matrix("J", [[2.0, 0.0, 0.0], [0.0, 3.0, 0.0], [0.0, 0.0, 4.0]], "kg.m2", "inertia tensor, body axes")
            .enumeration("law", 0, LAW_KIND, "0 = quaternion (1.6), 1 = DCM (1.5), 2 = MRP (Basilisk mrpFeedback, controlLawType 1)")
            .scalar("k_q", 0.2, C::Parameter, Some("N.m"), "quaternion law attitude gain")
            .tunable()
            .scalar("k_a", 0.05, C::Parameter, Some("N.m"), "DCM law attitude gain")
            .tunable()
            .scalar("k_w", 1.0, C::Parameter, Some("N.m.s"), "rate gain of the quaternion and DCM laws")
            .tunable()
            .scalar("K", 0.05, C::Parameter, Some("N.m"), "MRP law attitude gain")
            .tunable()
            .scalar("P", 0.5, C::Parameter, Some("N.m.s"), "MRP law rate gain")
            .tunable()
            .scalar("M0", 0.2, C::Parameter, Some("N.m"), "wheel torque limit, on |hdot| and on each wheel")
            .scalar("H_max", 50.0, C::Parameter, Some("N.m.s"), "wheel momentum limit, each wheel")
            .scalar("hold", 0.1, C::Parameter, Some("s"), "control period the momentum limit plans for")
            .vector("q", &[1.0, 0.0, 0.0, 0.0], C::Input, None, "attitude of the body relative to inertial, scalar first")
            .vector("w", &[0.0; 3], C::Input, Some("rad/s"), "body rate, body axes")
            .vector("h", &[0.0; 3], C::Input, Some("N.m.s"), "wheel momentum relative to the body, body axes")
            .vector("q_ref", &[1.0, 0.0, 0.0, 0.0], C::Input, None, "reference attitude relative to inertial, scalar first")
            .vector("w_ref", &[0.0; 3], C::Input, Some("rad/s"), "reference rate, reference axes")
            .vector("dw_ref", &[0.0; 3], C::Input, Some("rad/s2"), "reference angular acceleration, reference axes")
            .vector("m_ext", &[0.0; 3], C::Input, Some("N.m"), "modelled external torque the law cancels, body axes")
            .vector("hdot", &[0.0; 3], C::Output, Some("N.m"), "wheel momentum rate command, limits applied, body axes")
            .vector("m_ctrl", &[0.0; 3], C::Output, Some("N.m"), "control torque before the limits, body axes")
            .scalar("V", 0.0, C::Output, Some("kg.m2/s2"), "the law's Lyapunov function (an energy, J)")
            .scalar("err_angle", 0.0, C::Output, Some("rad"), "principal angle of the attitude error");
        onboard::variables(law).build()
    })
}

struct Slots {
    j: usize,
    law: usize,
    k_q: usize,
    k_a: usize,
    k_w: usize,
    k: usize,
    p: usize,
    m0: usize,
    h_max: usize,
    hold: usize,
    q: usize,
    w: usize,
    h: usize,
    q_ref: usize,
    w_ref: usize,
    dw_ref: usize,
    m_ext: usize,
    hdot: usize,
    m_ctrl: usize,
    v: usize,
    err: usize,
}

fn slots() -> &'static Slots {
    static SLOTS: OnceLock<Slots> = OnceLock::new();
    SLOTS.get_or_init(|| {
        let t = table();
        Slots {
            j: index(t, "J[1,1]"),
            law: index(t, "law"),
            k_q: index(t, "k_q"),
            k_a: index(t, "k_a"),
            k_w: index(t, "k_w"),
            k: index(t, "K"),
            p: index(t, "P"),
            m0: index(t, "M0"),
            h_max: index(t, "H_max"),
            hold: index(t, "hold"),
            q: index(t, "q[1]"),
            w: index(t, "w[1]"),
            h: index(t, "h[1]"),
            q_ref: index(t, "q_ref[1]"),
            w_ref: index(t, "w_ref[1]"),
            dw_ref: index(t, "dw_ref[1]"),
            m_ext: index(t, "m_ext[1]"),
            hdot: index(t, "hdot[1]"),
            m_ctrl: index(t, "m_ctrl[1]"),
            v: index(t, "V"),
            err: index(t, "err_angle"),
        }
    })
}

/// The controller FMU's model.
pub struct ControllerModel {
    values: Vec<f64>,
    law: Option<(ThreeAxisLaw, WheelArray, Matrix3<f64>)>,
    /// The estimator, from initialisation on, when `knowledge` is estimated.
    onboard: Option<Onboard>,
}

impl Default for ControllerModel {
    fn default() -> Self {
        Self {
            values: start_values(table()),
            law: None,
            onboard: None,
        }
    }
}

fn v3(v: &[f64], at: usize) -> Vector3<f64> {
    Vector3::new(v[at], v[at + 1], v[at + 2])
}

fn positive(v: &[f64], at: usize, name: &'static str) -> Result<f64, ModelError> {
    let x = v[at];
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(ModelError::out_of_domain(name, x, "must be positive"))
    }
}

impl ControllerModel {
    fn build(&self) -> Result<(ThreeAxisLaw, WheelArray, Matrix3<f64>), ModelError> {
        let s = slots();
        let v = &self.values;
        let j = Matrix3::from_fn(|r, c| v[s.j + 3 * r + c]);
        lyra_controller::inertia::validate(&j)?;
        // The law's own check names the gain; the variable table names K and P in capitals.
        let law = match v[s.law] as i32 {
            0 => ThreeAxisLaw::Quaternion {
                k_q: v[s.k_q],
                k_w: v[s.k_w],
                unwinding: Unwinding::PositiveScalar,
            },
            1 => ThreeAxisLaw::Dcm {
                k_a: v[s.k_a],
                k_w: v[s.k_w],
            },
            2 => ThreeAxisLaw::Mrp {
                k: v[s.k],
                p: v[s.p],
            },
            other => {
                return Err(ModelError::out_of_domain(
                    "law",
                    other,
                    "must be 0 (quaternion), 1 (DCM) or 2 (MRP)",
                ))
            }
        }
        .checked()
        .map_err(|e| {
            let name = match e.gain {
                "k" => "K",
                "p" => "P",
                other => other,
            };
            ModelError::out_of_domain(name, e.value, "must be positive")
        })?;
        let wheels = WheelArray::orthogonal(
            1.0,
            positive(v, s.m0, "M0")?,
            positive(v, s.h_max, "H_max")?,
            MinimumTorque::None,
        )?;
        positive(v, s.hold, "hold")?;
        Ok((law, wheels, j))
    }
}

impl Model for ControllerModel {
    fn reset(&mut self) {
        *self = Self::default();
    }

    fn table(&self) -> &'static [Variable] {
        table()
    }

    fn values(&self) -> &[f64] {
        &self.values
    }

    fn values_mut(&mut self) -> &mut [f64] {
        &mut self.values
    }

    fn initialise(&mut self, start_time: f64) -> Result<(), ModelError> {
        self.law = Some(self.build()?);
        self.onboard = if onboard::estimated(&self.values) {
            Some(Onboard::new(&self.values, start_time)?)
        } else {
            None
        };
        self.refresh_outputs()
    }

    /// The gains are tunable: any positive gains keep each law's Lyapunov function decreasing
    /// along the continuous closed loop ((1.5), (1.6)), so the law is rebuilt with them at the
    /// next sample; a gain that is not positive is refused by the law's own check.
    fn retune(&mut self) -> Result<(), ModelError> {
        if self.law.is_some() {
            self.law = Some(self.build()?);
        }
        Ok(())
    }

    fn refresh_outputs(&mut self) -> Result<(), ModelError> {
        // Before initialisation ends the law is built from the parameters set so far: a master
        // may read the outputs in initialization mode (FMI 2.0 §3.2.3, FMI 3.0 §2.3.3), and a
        // Jacobi master hands them to the plant for its first step.
        let built;
        let (law, wheels, j) = match &self.law {
            Some(law) => law,
            None => {
                built = self.build()?;
                &built
            }
        };
        let s = slots();
        let v = &self.values;
        let q = [v[s.q], v[s.q + 1], v[s.q + 2], v[s.q + 3]];
        let attitude = Attitude::from_scalar_first(q)
            .ok_or_else(|| ModelError::out_of_domain("q", format!("{q:?}"), "has zero norm"))?;
        let qr = [v[s.q_ref], v[s.q_ref + 1], v[s.q_ref + 2], v[s.q_ref + 3]];
        let reference = Attitude::from_scalar_first(qr).ok_or_else(|| {
            ModelError::out_of_domain("q_ref", format!("{qr:?}"), "has zero norm")
        })?;
        let truth = BodyState {
            attitude,
            w: v3(v, s.w),
            h: v3(v, s.h),
        };
        // On estimated knowledge the law samples the estimate. Before initialisation ends
        // that is the estimator's start, from the parameters and inputs so far.
        let started;
        let onboard = match (&mut self.onboard, onboard::estimated(v)) {
            (_, false) => None,
            (Some(o), true) => {
                o.take(v)?;
                Some(&*o)
            }
            (None, true) => {
                started = Onboard::new(v, 0.0)?;
                Some(&started)
            }
        };
        let state = match onboard {
            Some(o) => o.seen(truth.h),
            None => truth,
        };
        let r = Reference {
            attitude: reference,
            w: v3(v, s.w_ref),
            dw: v3(v, s.dw_ref),
        };
        let step = ControllerStep {
            guidance: Guidance::track(law, &r),
            inertia: j,
            wheels,
            hold: v[s.hold],
        };
        let mut rates = [0.0; 3];
        let h = [state.h.x, state.h.y, state.h.z];
        let (sample, real) = step.sample(0.0, &state, &h, &v3(v, s.m_ext), &mut rates);
        let LawSample::Track(torque) = sample else {
            return Err(ModelError::Unavailable(
                "the controller FMU tracks a three-axis reference",
            ));
        };
        let out = law.diagnose(&torque, j);
        // A state so far from any physical one that the law's torque overflows (a rate of
        // 1e155 rad/s, finite as set) gives no command, as in the flight step: refused by the
        // input it came from, the outputs left as they were.
        let finite = real
            .hdot
            .iter()
            .chain(out.m_ctrl.iter())
            .all(|x| x.is_finite())
            && out.lyapunov.is_finite();
        if !finite {
            // The rate the law took: the input w, or on estimated knowledge the gyro's reading
            // less the bias estimate.
            let name = if onboard.is_some() { "gyro" } else { "w" };
            return Err(ModelError::out_of_domain(
                name,
                format!("[{:e}, {:e}, {:e}]", state.w.x, state.w.y, state.w.z),
                "is so large that the law's torque overflows",
            ));
        }
        let v = &mut self.values;
        v[s.hdot..s.hdot + 3].copy_from_slice(real.hdot.as_slice());
        v[s.m_ctrl..s.m_ctrl + 3].copy_from_slice(out.m_ctrl.as_slice());
        v[s.v] = out.lyapunov;
        v[s.err] = out.err_angle;
        if let Some(o) = onboard {
            o.write_outputs(v);
        }
        Ok(())
    }

    fn do_step(&mut self, _t: f64, _h: f64) -> Result<(), ModelError> {
        // Stateless: the outputs follow the inputs whenever they are read.
        Ok(())
    }

    fn internal_state(&self) -> Result<ModelState, ModelError> {
        Ok(ModelState::Controller {
            built: self.law.is_some(),
            onboard: self.onboard.as_ref().map(Onboard::state),
        })
    }

    fn restore_internal_state(&mut self, state: &ModelState) -> Result<(), ModelError> {
        let ModelState::Controller { built, onboard } = state else {
            return Err(ModelError::State("the saved state is not a controller's"));
        };
        self.law = if *built { Some(self.build()?) } else { None };
        self.onboard = match onboard {
            Some(saved) => Some(Onboard::restore(&self.values, saved)?),
            None => None,
        };
        Ok(())
    }
}
