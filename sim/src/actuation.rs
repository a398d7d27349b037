//! What happens to a command between the controller and the wheels: the computation's delay
//! and each wheel's torque noise (`[controller] delay_s`, `[[wheels]] torque_noise`).
//!
//! - Delay: the command computed from the sample at t_k acts from `t_k + delay` until the next
//!   one arrives, at `t_{k+1} + delay`. Before the first arrives the wheels are commanded
//!   nothing. The hold is flown in pieces at the arrivals, so the delay is held exactly on the
//!   loop's clock, whatever its ratio to the control period.
//! - Torque noise: each wheel's commanded ḣ_i gets `σ_i N` (N standard normal), drawn once per
//!   command, so constant over a control period; the body's Ḣ is `Σ ḣ_i a_i` of the noisy ones.
//!
//! A loop with neither has no actuation stage at all (`Simulation::actuation` is None).

use crate::clock::same_time;
use crate::sensors::stream;
use lyra_controller::WheelArray;
use nalgebra::Vector3;
use rand::rngs::Xoshiro256PlusPlus;
use rand::RngExt;
use rand_distr::StandardNormal;
use std::collections::VecDeque;

/// The stream of the torque noise in a run (with the seed, `sensors::stream`).
const STREAM_TORQUE: u64 = 4;

/// Validated delay and noise.
#[derive(Clone, Debug, PartialEq)]
pub struct ActuationSpec {
    /// s, ≥ 0.
    pub delay: f64,
    /// 1σ per wheel, N·m, ≥ 0.
    pub torque_noise: Vec<f64>,
    /// The run's seed.
    pub seed: u64,
}

/// One command on its way to the wheels.
#[derive(Clone, Debug, PartialEq)]
pub struct Command {
    /// When it starts to act, s.
    pub from: f64,
    /// The law's M_ctrl, body axes, N·m.
    pub m_ctrl: Vector3<f64>,
    /// Ḣ, body axes, N·m (noise included).
    pub hdot: Vector3<f64>,
    /// Each wheel's ḣ_i, N·m (noise included).
    pub rates: Vec<f64>,
}

/// The actuation stage of a run.
pub struct Actuation {
    delay: f64,
    noise: Vec<f64>,
    axes: Vec<Vector3<f64>>,
    rng: Xoshiro256PlusPlus,
    /// Commands not yet acting, in order of arrival.
    queue: VecDeque<Command>,
    acting: Command,
}

impl Actuation {
    /// The stage of `spec` for `wheels`.
    pub fn new(spec: &ActuationSpec, wheels: &WheelArray) -> Self {
        let n = wheels.len();
        Self {
            delay: spec.delay,
            noise: spec.torque_noise.clone(),
            axes: wheels.wheels().iter().map(|w| w.axis).collect(),
            rng: stream(spec.seed, STREAM_TORQUE, 0),
            queue: VecDeque::new(),
            acting: Command {
                from: f64::NEG_INFINITY,
                m_ctrl: Vector3::zeros(),
                hdot: Vector3::zeros(),
                rates: vec![0.0; n],
            },
        }
    }

    /// The controller's command at `t`: noise added, sent to act at `t + delay`; then the one
    /// acting at `t`.
    pub fn command(&mut self, t: f64, m_ctrl: &Vector3<f64>, rates: &[f64]) -> &Command {
        let mut noisy = rates.to_vec();
        let mut hdot = Vector3::zeros();
        for ((r, sigma), axis) in noisy.iter_mut().zip(&self.noise).zip(&self.axes) {
            if *sigma > 0.0 {
                *r += sigma * self.rng.sample::<f64, _>(StandardNormal);
            }
            hdot += axis * *r;
        }
        self.queue.push_back(Command {
            from: t + self.delay,
            m_ctrl: *m_ctrl,
            hdot,
            rates: noisy,
        });
        self.arrive(t);
        &self.acting
    }

    /// Make acting every command that has arrived by `t`.
    fn arrive(&mut self, t: f64) {
        while let Some(next) = self.queue.front() {
            if next.from < t || same_time(next.from, t) {
                self.acting = self
                    .queue
                    .pop_front()
                    .unwrap_or_else(|| self.acting.clone());
            } else {
                break;
            }
        }
    }

    /// The command acting now.
    pub fn acting(&self) -> &Command {
        &self.acting
    }

    /// Fly the hold `[t0, t0 + period]` in pieces, one per command acting in it:
    /// `piece(from, dt, command)`. The pieces' lengths are differences of offsets into the
    /// hold, the last ending at `period` itself: a hold no arrival splits is one piece of
    /// exactly `period`.
    pub fn hold<E>(
        &mut self,
        t0: f64,
        period: f64,
        piece: &mut dyn FnMut(f64, f64, &Command) -> Result<(), E>,
    ) -> Result<(), E> {
        let t1 = t0 + period;
        let (mut now, mut done) = (t0, 0.0);
        loop {
            let next = self
                .queue
                .front()
                .map(|c| c.from)
                .filter(|from| *from < t1 && !same_time(*from, t1))
                .unwrap_or(t1);
            if next > now && !same_time(next, now) {
                let to = if next == t1 { period } else { next - t0 };
                piece(now, to - done, &self.acting)?;
                (now, done) = (next, to);
            }
            if next == t1 {
                self.arrive(t1);
                return Ok(());
            }
            self.arrive(now);
        }
    }
}
