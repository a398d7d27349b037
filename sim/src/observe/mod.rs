//! Observers of the closed loop: what sees each control sample and each integration step.
//!
//! The loop ([`crate::simulation`]) computes; observers only watch. Each one keeps its own
//! figures: the run's statistics ([`tally`]), the recording ([`recorder`]), the keep-out
//! monitor ([`slew`]), the stop rule ([`stop`]) and the progress callback ([`progress`]).

pub mod desat;
pub mod progress;
pub mod recorder;
pub mod slew;
pub mod stop;
pub mod tally;

use crate::actuation::Actuation;
use crate::knowledge::Knowledge;
use lyra_controller::step::{ControllerStep, Guidance, LawSample};
use lyra_controller::{BodyState, Realisation};
use lyra_plant::Plant;
use nalgebra::Vector3;

/// Whether the loop goes on after a sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flow {
    /// Hold this sample's command and go on.
    Continue,
    /// End the run at this sample.
    Stop,
}

/// One control sample as the observers see it.
#[derive(Clone, Copy)]
pub struct SampleView<'a> {
    /// Sample number, from 0.
    pub k: u64,
    /// Time, s.
    pub t: f64,
    /// True at the run's last sample (its end, or a stop rule's).
    pub last: bool,
    /// The plant's state at the sample.
    pub state: &'a BodyState,
    /// Each wheel's h_i, N·m·s.
    pub wheel_momenta: &'a [f64],
    /// The law's output.
    pub law: &'a LawSample,
    /// The wheels' realisation of it, held until the next sample.
    pub real: &'a Realisation,
    /// The controller that produced them.
    pub step: &'a ControllerStep<'a>,
    /// What the controller knew, when it flew on an estimate (None: the true state).
    pub knowledge: Option<&'a Knowledge>,
    /// The command on its way, under a delay or torque noise (None: `real` acts as computed).
    pub actuation: Option<&'a Actuation>,
}

/// What every law reports at a sample, for the recording and the run's figures.
#[derive(Clone, Copy, Debug)]
pub struct Figures {
    /// M_ctrl, body axes, N·m.
    pub m_ctrl: Vector3<f64>,
    /// The law's Lyapunov function, J.
    pub lyapunov: f64,
    /// Principal angle of the attitude error (three-axis) or ∠(n, n_ref) (slews), rad.
    pub err_angle: f64,
    /// ω_rel, body axes, rad/s (ω itself for slews, whose reference is at rest).
    pub w_rel: Vector3<f64>,
    /// Rotation vector of the error, body axes, rad.
    pub err: Vector3<f64>,
}

/// `v` scaled to length `angle`, or `v` itself when it is zero.
fn with_length(v: Vector3<f64>, angle: f64) -> Vector3<f64> {
    let n = v.norm();
    if n > 0.0 {
        v * (angle / n)
    } else {
        v
    }
}

impl SampleView<'_> {
    /// The law's figures at this sample: V and the error need more than the torque, so they
    /// are formed only where an observer asks.
    pub fn figures(&self) -> Figures {
        match (self.law, &self.step.guidance) {
            (LawSample::Track(out), Guidance::Track { law, .. }) => {
                let full = law.diagnose(out, self.step.inertia);
                match self.knowledge {
                    None => Figures {
                        m_ctrl: full.m_ctrl,
                        lyapunov: full.lyapunov,
                        err_angle: full.err_angle,
                        w_rel: full.w_rel,
                        err: with_length(out.error.positive_scalar().vector(), full.err_angle),
                    },
                    // The law's error is the estimate's, Λ_ref̃∘Λ̂; the pointing error is the
                    // truth's, Λ_ref̃∘Λ = (Λ_ref̃∘Λ̂)∘(Λ̂̃∘Λ). V and ω_rel stay the law's own.
                    Some(k) => {
                        let knowledge_error =
                            self.state.attitude.relative_to(&k.estimate().attitude);
                        let error = out.error.compose(&knowledge_error);
                        Figures {
                            m_ctrl: full.m_ctrl,
                            lyapunov: full.lyapunov,
                            err_angle: error.angle(),
                            w_rel: full.w_rel,
                            err: error.rotation_vector(),
                        }
                    }
                }
            }
            (LawSample::KeepOut(out), Guidance::KeepOut(law)) => {
                let b = self.state.attitude.to_body(&law.target);
                // The law's angle is its estimate's on estimated knowledge; the pointing error
                // is the true axis's.
                let err_angle = match self.knowledge {
                    None => out.err_angle,
                    Some(_) => law.body_axis.dot(&b).clamp(-1.0, 1.0).acos(),
                };
                Figures {
                    m_ctrl: out.m_ctrl,
                    lyapunov: out.lyapunov,
                    err_angle,
                    w_rel: self.state.w,
                    err: with_length(law.body_axis.cross(&b), err_angle),
                }
            }
            _ => unreachable!("a law's output comes from its own guidance"),
        }
    }
}

/// Something that watches the loop.
pub trait Observer {
    /// Every control sample, before its command is held. `plant` is there for what only the
    /// plant can give (its bodies' poses).
    fn sample<P: Plant + ?Sized>(&mut self, at: &SampleView, plant: &P) -> Flow;

    /// The state at the end of every integration step, at time `t` (s).
    fn step(&mut self, _t: f64, _state: &BodyState) {}

    /// Whether [`Observer::step`] does anything (the loop skips the calls otherwise).
    fn watches_steps(&self) -> bool {
        false
    }
}
