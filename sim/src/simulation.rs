//! The closed loop: the controller sampled every control period and held (zero-order hold),
//! the plant integrated in between, observers watching every sample and integration step.
//!
//! There is one loop ([`closed_loop`]), generic over the plant, the environment torque and
//! the observers, so each combination is compiled into one piece of straight code. An FMU
//! master coupling the controller and plant FMUs makes the same calls in the same order:
//! LyraController's sample is [`ControllerStep::sample`], LyraPlant's doStep is
//! [`Plant::advance`].

use crate::actuation::Actuation;
use crate::control::{Control, StopRule};
use crate::desat::DesatGuidance;
use crate::knowledge::{Knowledge, KnowledgeError};
use crate::observe::desat::DesatWatch;
use crate::observe::progress::Progress;
use crate::observe::recorder::Recorder;
use crate::observe::slew::SlewMonitor;
use crate::observe::stop::StopWatch;
use crate::observe::tally::{RunStats, Tally};
use crate::observe::{Flow, Observer, SampleView};
use crate::recording::{
    tracker_columns, Recording, Stream, BASE_COLUMNS, ESTIMATION_COLUMNS, EXTRA_COLUMNS,
    SLEW_COLUMNS,
};
use crate::scenario::Scenario;
use lyra_controller::step::ControllerStep;
use lyra_controller::{BodyState, WheelArray};
use lyra_plant::env::torque::{NoTorque, TorqueModel, TorqueSum};
use lyra_plant::{AnyPlant, Plant, PlantError, WheelCommand};
use nalgebra::{Matrix3, Vector3};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// The closed loop, built from a scenario or by hand.
pub struct Simulation {
    /// The plant.
    pub plant: AnyPlant,
    /// The law and its reference.
    pub control: Control,
    /// The controller's model of J, kg·m².
    pub inertia: Matrix3<f64>,
    /// The wheels and limits.
    pub wheels: WheelArray,
    /// Every torque on the plant.
    pub environment: TorqueSum,
    /// The torques the law knows and cancels.
    pub known: TorqueSum,
    /// Control period, s.
    pub control_period: f64,
    /// Simulated time, s.
    pub duration: f64,
    /// Record every n-th sample (the last sample is always recorded).
    pub record_every: u64,
    /// Stop early once converged (None: run the whole duration).
    pub stop: Option<StopRule>,
    /// Estimated knowledge: the controller flies on the MEKF fed by the sensors (None: it
    /// sees the true state).
    pub knowledge: Option<Knowledge>,
    /// Command delay and torque noise (None: the wheels get each command as computed).
    pub actuation: Option<Actuation>,
    /// Set to a nonzero value (a signal's number) to stop the run at its next sample, keeping
    /// what it recorded ([`Ending::Interrupted`]); None: nothing can interrupt it.
    pub interrupt: Option<Arc<AtomicUsize>>,
}

/// How a run ended. Whatever the ending, the recording holds every sample taken up to it.
#[derive(Clone, Debug, PartialEq)]
pub enum Ending {
    /// It reached its duration, or its stop rule.
    Complete,
    /// Its reference ended first (a route's last waypoint): complete, at `t` (s), for `reason`.
    Ended { t: f64, reason: &'static str },
    /// The plant could not advance from the last recorded sample.
    Failed {
        /// When, s.
        t: f64,
        /// What the plant said, with the saturation that preceded it when there was one.
        reason: String,
        /// The plant's error.
        error: PlantError,
    },
    /// The stream's sink refused a row ([`Simulation::run_streaming`]; its owner holds the
    /// error): the run stopped at the sample `t` (s).
    Unwritten { t: f64 },
    /// [`Simulation::interrupt`] was set.
    Interrupted {
        /// The last sample's time, s.
        t: f64,
        /// The value it was set to (the CLI sets a signal's number).
        signal: usize,
    },
}

/// A run's records, figures and ending.
pub struct Run {
    pub recording: Recording,
    pub stats: RunStats,
    pub ending: Ending,
}

/// Why a scenario's loop could not be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum BuildError {
    /// The plant refused its part.
    #[error(transparent)]
    Plant(#[from] PlantError),
    /// The sensors or the estimator refused theirs.
    #[error(transparent)]
    Knowledge(#[from] KnowledgeError),
}

/// Everything that watches a [`Simulation::run`].
struct RunObservers<'a> {
    tally: Tally,
    recorder: Recorder<'a>,
    slew: Option<SlewMonitor<'a>>,
    desat: Option<DesatWatch<'a>>,
    stop: Option<StopWatch>,
    progress: Progress<'a>,
    interrupt: Option<&'a AtomicUsize>,
    /// The sample an interruption stopped the run at, and the value that stopped it.
    interrupted: Option<(f64, usize)>,
}

impl Observer for RunObservers<'_> {
    fn sample<P: Plant + ?Sized>(&mut self, at: &SampleView, plant: &P) -> Flow {
        // The stop rule and an interruption decide first, so that every other observer sees
        // the last sample.
        let mut stop = match &mut self.stop {
            Some(watch) => watch.sample(at, plant),
            None => Flow::Continue,
        };
        if let Some(signal) = self.interrupt.map(|i| i.load(Ordering::Relaxed)) {
            if signal != 0 {
                self.interrupted = Some((at.t, signal));
                stop = Flow::Stop;
            }
        }
        let at = &SampleView {
            last: at.last || stop == Flow::Stop,
            ..*at
        };
        self.tally.sample(at, plant);
        if let Some(slew) = &mut self.slew {
            slew.sample(at, plant);
        }
        if let Some(desat) = &mut self.desat {
            desat.sample(at, plant);
        }
        if self.recorder.sample(at, plant) == Flow::Stop {
            stop = Flow::Stop;
        }
        self.progress.sample(at, plant);
        stop
    }

    fn step(&mut self, t: f64, state: &BodyState) {
        if let Some(slew) = &mut self.slew {
            slew.step(t, state);
        }
        if let Some(desat) = &mut self.desat {
            desat.step(t, state);
        }
    }

    fn watches_steps(&self) -> bool {
        self.slew.as_ref().is_some_and(|s| s.watches_steps()) || self.desat.is_some()
    }
}

/// The loop over samples `0..=samples` of `period` seconds: at each, the planner's events (a
/// desaturation run's re-plans), the controller's sample, the observers, then the plant's
/// advance with the command held. Ends after the last sample
/// or when an observer stops it; returns the number of holds advanced.
///
/// With `knowledge`, the controller samples on what the estimator knows, and each hold is
/// flown from sensor event to sensor event ([`Knowledge::hold`]); with `actuation`, the
/// command reaches the wheels late and noisy, the hold flown in pieces at its arrivals
/// ([`Actuation::hold`]). Without either, the true state and one advance per hold.
#[allow(clippy::too_many_arguments)]
fn closed_loop<P: Plant + ?Sized, E: TorqueModel, O: Observer>(
    plant: &mut P,
    environment: &E,
    known: Option<&TorqueSum>,
    step: &ControllerStep,
    planner: Option<&DesatGuidance>,
    period: f64,
    samples: u64,
    rates: &mut [f64],
    observers: &mut O,
    mut knowledge: Option<&mut Knowledge>,
    mut actuation: Option<&mut Actuation>,
) -> Result<u64, (f64, PlantError)> {
    let watch_steps = observers.watches_steps();
    for k in 0..=samples {
        // Through i64: one conversion instruction, where u64 → f64 takes several.
        let t = (k as i64) as f64 * period;
        let state = plant.body_state();
        let estimated;
        let seen = match &knowledge {
            None => &state,
            Some(knowledge) => {
                estimated = knowledge.seen(&state);
                &estimated
            }
        };
        if let Some(planner) = planner {
            planner.at_sample(t, seen);
        }
        let m_known = match known {
            None => Vector3::zeros(),
            Some(known) => known.torque(t, &seen.attitude, &seen.w),
        };
        let (law, real) = step.sample(t, seen, plant.wheel_momenta(), &m_known, rates);
        if let Some(a) = actuation.as_deref_mut() {
            a.command(t, law.m_ctrl(), rates);
        }
        let at = SampleView {
            k,
            t,
            last: k == samples,
            state: &state,
            wheel_momenta: plant.wheel_momenta(),
            law: &law,
            real: &real,
            step,
            knowledge: knowledge.as_deref(),
            actuation: actuation.as_deref(),
        };
        if observers.sample(&at, plant) == Flow::Stop || k == samples {
            return Ok(k);
        }
        // One stretch of the hold with one command: from `from`, for `dt` seconds.
        let mut fly =
            |plant: &mut P, from: f64, dt: f64, hdot: Vector3<f64>, wheel_rates: &[f64]| {
                let cmd = WheelCommand { hdot, wheel_rates };
                let mut advance = |plant: &mut P, dt: f64| {
                    if watch_steps {
                        plant.advance_observed(dt, &cmd, environment, &mut |t, s| {
                            observers.step(t, s)
                        })
                    } else {
                        plant.advance(dt, &cmd, environment)
                    }
                };
                match knowledge.as_deref_mut() {
                    None => advance(plant, dt),
                    Some(knowledge) => {
                        knowledge.hold(plant, from, dt, &mut advance, &|p: &P| p.body_state())
                    }
                }
            };
        let flown = match actuation.as_deref_mut() {
            None => fly(plant, t, period, real.hdot, rates),
            Some(a) => a.hold(t, period, &mut |from, dt, c| {
                fly(plant, from, dt, c.hdot, &c.rates)
            }),
        };
        flown.map_err(|e| (t, e))?;
    }
    Ok(samples)
}

impl Simulation {
    /// Build the loop a scenario describes.
    pub fn from_scenario(s: Scenario) -> Result<Self, BuildError> {
        let (environment, known) = s.torque_sums();
        let wheels = s.wheels;
        let plant = match s.rapier_plant {
            // The scene validation built, flown as it is.
            Some(built) => crate::plant::with_friction(AnyPlant::Rapier(built), s.friction)?,
            None => crate::plant::build(crate::plant::PlantSpec {
                inertia: s.plant_inertia,
                attitude: s.attitude0,
                w: s.w0,
                wheels: wheels
                    .wheels()
                    .iter()
                    .map(|w| (w.axis, w.axial_inertia))
                    .collect(),
                momenta: &s.wheel_momenta0,
                integrator: s.integrator,
                rapier: s.rapier.as_ref(),
                friction: s.friction,
            })?,
        };
        let actuation = s.actuation.as_ref().map(|a| Actuation::new(a, &wheels));
        Ok(Self {
            control: s.control,
            inertia: s.inertia,
            wheels,
            environment,
            known,
            control_period: s.control_period,
            duration: s.duration,
            record_every: s.record_every,
            stop: None,
            actuation,
            interrupt: None,
            knowledge: match &s.knowledge {
                None => None,
                Some(spec) => Some(Knowledge::new(spec, &plant.body_state())?),
            },
            plant,
        })
    }

    /// The column names of the recording.
    pub fn columns(&self) -> Vec<String> {
        let mut columns: Vec<String> = BASE_COLUMNS.iter().map(|s| s.to_string()).collect();
        columns.extend(EXTRA_COLUMNS.iter().map(|s| s.to_string()));
        columns.extend((1..=self.wheels.len()).map(|i| format!("h_wheel_{i}")));
        if let Some(reference) = self.control.reference() {
            columns.extend(reference.columns());
        }
        if let Some(slew) = self.control.slew() {
            columns.extend(SLEW_COLUMNS.iter().map(|s| s.to_string()));
            columns.extend(slew.user_zones.iter().map(|z| format!("margin_{}", z.name)));
        }
        if self.actuation.is_some() {
            columns.extend(["hdot_cmd_x", "hdot_cmd_y", "hdot_cmd_z"].map(String::from));
        }
        if let Some(k) = &self.knowledge {
            columns.extend(ESTIMATION_COLUMNS.iter().map(|s| s.to_string()));
            columns.extend((1..=k.trackers()).flat_map(tracker_columns));
        }
        let frictions = self.plant.wheel_friction().len();
        columns.extend((1..=frictions).map(|i| format!("friction_wheel_{i}")));
        columns
    }

    /// Run to the end. `progress` is called with the fraction done, about a hundred times.
    /// A plant that cannot advance is an error, and the records are dropped with it: see
    /// [`Self::run_keeping`] for the run that keeps them.
    pub fn run(
        &mut self,
        mut progress: impl FnMut(f64),
    ) -> Result<(Recording, RunStats), PlantError> {
        let run = self.run_reporting(&mut progress, None);
        match run.ending {
            Ending::Failed { error, .. } => Err(error),
            Ending::Complete
            | Ending::Ended { .. }
            | Ending::Interrupted { .. }
            | Ending::Unwritten { .. } => Ok((run.recording, run.stats)),
        }
    }

    /// [`Self::run`], keeping what was recorded whatever the ending: a plant that cannot
    /// advance, or an [`Self::interrupt`], ends the run at the last sample taken.
    pub fn run_keeping(&mut self, mut progress: impl FnMut(f64)) -> Run {
        self.run_reporting(&mut progress, None)
    }

    /// [`Self::run_keeping`], each recorded row going to `stream`'s sink as it is recorded
    /// and memory keeping at most `stream.keep_rows` of them (every k-th and the last, for the
    /// plots: [`Recording::kept_every`]), so memory does not grow with the duration. A row the
    /// sink refuses ends the run ([`Ending::Unwritten`]).
    pub fn run_streaming(&mut self, mut progress: impl FnMut(f64), stream: Stream<'_>) -> Run {
        self.run_reporting(&mut progress, Some(stream))
    }

    /// [`Self::run`], not generic: the loop is compiled once, in this crate, so that the CLI,
    /// the benchmarks, the FMU and the tests all run the same machine code.
    #[inline(never)]
    fn run_reporting(&mut self, progress: &mut dyn FnMut(f64), stream: Option<Stream>) -> Run {
        let columns = self.columns();
        let duration = self.duration;
        let mut samples = (duration / self.control_period).round() as u64;
        // A reference that ends first (a route's last waypoint) ends the run at the last
        // sample before its end.
        let reference_end = self.control.reference().and_then(|r| r.ends_at());
        let mut ended = None;
        if let Some((t_end, reason)) = reference_end {
            let last = (t_end / self.control_period * (1.0 + 1e-12)).floor() as u64;
            if last < samples {
                samples = last;
                ended = Some((last as f64 * self.control_period, reason));
            }
        }
        let Self {
            plant,
            control,
            inertia,
            wheels,
            environment,
            known,
            control_period,
            record_every,
            stop,
            knowledge,
            actuation,
            interrupt,
            ..
        } = self;
        // A run consumes its knowledge (the sensors' streams and the filter), as it does the
        // plant's state.
        let mut knowledge = knowledge.take();
        let mut actuation = actuation.take();
        let period = *control_period;
        let step = control.step(inertia, wheels, period);
        let reference = control.reference();
        let planner = control.desaturation();
        let has_scene = !plant.scene().is_empty();
        let mut observers = RunObservers {
            tally: Tally::new(wheels.body_torque_limit()),
            recorder: Recorder::new(
                columns,
                *record_every,
                samples,
                reference,
                control.slew(),
                has_scene,
                stream,
            ),
            slew: control.slew().map(|s| SlewMonitor::new(s, period)),
            desat: planner.map(|p| DesatWatch::new(p, inertia)),
            stop: stop.map(StopWatch::new),
            progress: Progress::new(progress, samples),
            interrupt: interrupt.as_deref(),
            interrupted: None,
        };
        let known = (!known.is_zero()).then_some(&*known);
        let mut rates = vec![0.0; wheels.len()];
        let steps0 = plant.integration_steps();
        let start = Instant::now();
        let obs = &mut observers;
        // Each plant's step is compiled into the loop, and so is the knowledge that nothing
        // disturbs it.
        let holds = match plant {
            AnyPlant::Analytic(p) if environment.is_zero() => closed_loop(
                p,
                &NoTorque,
                known,
                &step,
                planner,
                period,
                samples,
                &mut rates,
                obs,
                knowledge.as_mut(),
                actuation.as_mut(),
            ),
            AnyPlant::Analytic(p) => closed_loop(
                p,
                &*environment,
                known,
                &step,
                planner,
                period,
                samples,
                &mut rates,
                obs,
                knowledge.as_mut(),
                actuation.as_mut(),
            ),
            AnyPlant::Rapier(p) => closed_loop(
                p.as_mut(),
                &*environment,
                known,
                &step,
                planner,
                period,
                samples,
                &mut rates,
                obs,
                knowledge.as_mut(),
                actuation.as_mut(),
            ),
        };
        let (holds, failure) = match holds {
            Ok(holds) => (holds, None),
            Err((t, error)) => (((t / period).round() as u64), Some((t, error))),
        };
        let mut stats = RunStats {
            sim_wall_s: start.elapsed().as_secs_f64(),
            control_samples: holds,
            steps: plant.integration_steps() - steps0,
            ..Default::default()
        };
        stats.us_per_step = 1e6 * stats.sim_wall_s / stats.steps.max(1) as f64;
        let RunObservers {
            tally,
            recorder,
            slew,
            desat,
            stop,
            mut progress,
            interrupted,
            ..
        } = observers;
        let unwritten = recorder.refused.then(|| {
            let rec = &recorder.recording;
            rec.rows()
                .checked_sub(1)
                .map_or(0.0, |last| rec.row(last)[0])
        });
        let ending = match (failure, interrupted) {
            (Some((t, error)), _) => Ending::Failed {
                // The plant's own time of failure where it names one, else the hold's start.
                t: match error {
                    PlantError::NonFinite { t } => t,
                    _ => t,
                },
                reason: failure_reason(&error, t, &tally),
                error,
            },
            (None, Some((t, signal))) => Ending::Interrupted { t, signal },
            (None, None) if unwritten.is_some() => Ending::Unwritten {
                t: unwritten.unwrap_or_default(),
            },
            (None, None) => match ended {
                Some((t, reason)) if !stop.as_ref().is_some_and(|s| s.fired) => {
                    Ending::Ended { t, reason }
                }
                _ => Ending::Complete,
            },
        };
        tally.report(&mut stats);
        stats.stopped_converged = stop.is_some_and(|s| s.fired);
        stats.slew = slew.map(|s| s.finish(stats.lyapunov_initial));
        stats.desaturation = desat.map(|d| d.finish(duration));
        stats.knowledge = knowledge.map(|k| k.finish(&plant.body_state()));
        if matches!(ending, Ending::Complete | Ending::Ended { .. }) {
            progress.done();
        }
        Run {
            recording: recorder.recording,
            stats,
            ending,
        }
    }
}

/// What a failed run tells its user: the plant's error, and the saturation that preceded it
/// when the wheels were at a limit up to the failure (the usual road to a spin-up).
fn failure_reason(error: &PlantError, t: f64, tally: &Tally) -> String {
    let what = match error {
        PlantError::NonFinite { .. } => error.to_string(),
        _ => format!("the plant could not advance from t = {t} s: {error}"),
    };
    match tally.saturated_since() {
        Some((since, momentum)) => format!(
            "{what}, after the wheels had been at their {} limit since t = {since} s",
            if momentum { "momentum" } else { "torque" }
        ),
        None => what,
    }
}
