//! The closed loop: the controller sampled every control period (zero-order hold), the plant
//! integrated in between. An FMU master coupling the controller and plant FMUs makes the same
//! calls in the same order, so both routes give the same trajectory.

use crate::scenario::Scenario;
use lyra_controller::guidance::ReferenceGenerator;
use lyra_controller::keepout::plan::{PlanReport, ZoneSpec};
use lyra_controller::keepout::{KeepOutLaw, Region};
use lyra_controller::{Attitude, BodyState, LawTorque, Realisation, ThreeAxisLaw, WheelArray};
use lyra_plant::analytic::AnalyticPlant;
use lyra_plant::env::torque::{NoTorque, TorqueModel, TorqueSum};
use lyra_plant::rapier::RapierPlant;
use lyra_plant::{Plant, PlantError, WheelCommand};
use nalgebra::{Matrix3, Vector3, Vector4};
use std::time::Instant;

/// Names of the fixed columns of `timeseries.csv` (ARCHITECTURE.md: add, never rename).
pub const BASE_COLUMNS: [&str; 16] = [
    "t",
    "q_w",
    "q_x",
    "q_y",
    "q_z",
    "w_x",
    "w_y",
    "w_z",
    "h_x",
    "h_y",
    "h_z",
    "m_ctrl_x",
    "m_ctrl_y",
    "m_ctrl_z",
    "err_angle",
    "lyapunov",
];
/// Columns added after the base ones.
/// `err_x,err_y,err_z` is the rotation vector (axis × angle, rad, body axes) of the attitude
/// error, the per-axis δα of the accuracy bounds.
pub const EXTRA_COLUMNS: [&str; 11] = [
    "w_rel_x",
    "w_rel_y",
    "w_rel_z",
    "hdot_x",
    "hdot_y",
    "hdot_z",
    "sat_torque",
    "sat_momentum",
    "err_x",
    "err_y",
    "err_z",
];

/// Push the first 15 of [`BASE_COLUMNS`] (`t` to `err_angle`) for one sample.
pub fn push_state_columns(
    out: &mut Vec<f64>,
    t: f64,
    state: &lyra_controller::BodyState,
    m_ctrl: &Vector3<f64>,
    err_angle: f64,
) {
    let q = state.attitude.scalar_first();
    out.extend_from_slice(&[
        t, q[0], q[1], q[2], q[3], state.w.x, state.w.y, state.w.z, state.h.x, state.h.y,
        state.h.z, m_ctrl.x, m_ctrl.y, m_ctrl.z, err_angle,
    ]);
}

/// Recorded samples, row-major, with the column names.
#[derive(Clone, Debug, Default)]
pub struct Recording {
    /// Column names.
    pub columns: Vec<String>,
    /// Row-major values.
    pub data: Vec<f64>,
    /// Each scene body's pose at the recorded samples (plants with a scene only).
    pub frames: Vec<crate::scene_export::Frame>,
}

impl Recording {
    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.data.len() / self.columns.len().max(1)
    }

    /// One column by name.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.columns.iter().position(|c| c == name)?;
        let n = self.columns.len();
        Some(self.data.iter().skip(k).step_by(n).copied().collect())
    }

    /// One row.
    pub fn row(&self, i: usize) -> &[f64] {
        let n = self.columns.len();
        &self.data[i * n..(i + 1) * n]
    }
}

/// Counters and figures of one run (part of `summary.json`).
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct RunStats {
    /// Plant integration steps.
    pub steps: u64,
    /// Control samples taken.
    pub control_samples: u64,
    /// Wall time of the simulation loop alone, s.
    pub sim_wall_s: f64,
    /// `sim_wall_s / steps`, µs.
    pub us_per_step: f64,
    /// Samples where the torque limit acted.
    pub torque_saturation_samples: u64,
    /// Samples where a wheel was held at its momentum limit.
    pub momentum_saturation_samples: u64,
    /// Final attitude error, rad.
    pub final_err_angle_rad: f64,
    /// Largest attitude error, rad.
    pub max_err_angle_rad: f64,
    /// Final |ω_rel|, rad/s.
    pub final_w_rel_rad_s: f64,
    /// Initial and final Lyapunov function values, J.
    pub lyapunov_initial: f64,
    /// Final Lyapunov value, J.
    pub lyapunov_final: f64,
    /// Largest per-wheel |h_i| seen, N·m·s.
    pub max_wheel_momentum: f64,
    /// Largest |M_ctrl| the law asked for, N·m.
    pub max_requested_torque: f64,
    /// Samples where the law asked for more than the actuators' torque limit M0.
    pub torque_demand_over_limit_samples: u64,
    /// True when the run stopped early on its convergence rule.
    pub stopped_converged: bool,
    /// Keep-out slew figures (slews only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub slew: Option<SlewStats>,
}

/// Columns a slew adds: the axis in inertial axes, and M_add.
pub const SLEW_COLUMNS: [&str; 7] = [
    "n_x",
    "n_y",
    "n_z",
    "m_add_x",
    "m_add_y",
    "m_add_z",
    "near_saddle",
];

/// The law and its reference.
pub enum Control {
    /// A chapter-1 tracking law following a three-axis reference.
    ThreeAxis {
        /// The law.
        law: ThreeAxisLaw,
        /// The reference.
        reference: Box<dyn ReferenceGenerator>,
    },
    /// A chapter-2 keep-out slew.
    Slew(Box<Slew>),
}

/// A planned keep-out slew.
pub struct Slew {
    /// The law, with the planned (possibly merged) zones.
    pub law: KeepOutLaw,
    /// What planning found.
    pub report: PlanReport,
    /// The zones as the user gave them: margins and violations are measured against these.
    pub user_zones: Vec<ZoneSpec>,
    /// Within this angle of a saddle the axis counts as near it (the escape radius d), rad.
    pub saddle_radius: f64,
}

/// Figures of a slew (part of `summary.json`).
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct SlewStats {
    /// Per user zone: (name, least margin over the run in rad; negative means it was entered).
    pub min_margin_rad: Vec<(String, f64)>,
    /// Samples with the axis inside any user zone.
    pub violation_samples: u64,
    /// Time within the escape radius of a saddle, s.
    pub near_saddle_s: f64,
    /// True when that time exceeded [`LINGER_S`].
    pub lingered_near_saddle: bool,
    /// Time with M_add acting, s.
    pub m_add_active_s: f64,
    /// Largest rise of V between samples, J (≤ 0 means V never rose).
    pub lyapunov_max_rise: f64,
    /// Largest rise of V between samples while M_add was off, J.
    pub lyapunov_max_rise_without_m_add: f64,
    /// Largest V over the run divided by V(0).
    pub lyapunov_peak_over_initial: f64,
    /// Time after which the pointing error stays under 0.1°, s (None if it never does).
    pub converged_0p1deg_s: Option<f64>,
    /// The plan: heights, merges, saddles, warnings.
    pub plan: PlanSummary,
}

/// The plan's findings, serialisable.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct PlanSummary {
    /// V(0), J.
    pub v0: f64,
    /// Per planned zone: (name, H, least V inside, J).
    pub heights: Vec<(String, f64, f64)>,
    /// Merged zones: (name, member names, area over the union of the members).
    pub merged: Vec<(String, Vec<String>, f64)>,
    /// Spurious equilibria: (direction, inertial; zone name; stable).
    pub saddles: Vec<([f64; 3], String, bool)>,
    /// Guaranteed safe time with moving zones, s.
    pub safe_time_s: Option<f64>,
    /// Warnings.
    pub warnings: Vec<String>,
}

/// Time near a saddle above which a run is reported as having lingered there, s.
pub const LINGER_S: f64 = 50.0;

impl Slew {
    fn plan_summary(&self) -> PlanSummary {
        let r = &self.report;
        PlanSummary {
            v0: r.v0,
            heights: r.heights.clone(),
            merged: r
                .merged
                .iter()
                .map(|m| (m.name.clone(), m.members.clone(), m.area_ratio))
                .collect(),
            saddles: r
                .saddles
                .iter()
                .map(|s| {
                    (
                        s.direction.into_inner().into(),
                        self.law.zones[s.zone].name.clone(),
                        s.stable,
                    )
                })
                .collect(),
            safe_time_s: r.safe_time,
            warnings: r.warnings.clone(),
        }
    }
}

/// Stop a run early once the pointing error stays below `err_angle` (rad) with the rate below
/// `rate` (rad/s) for `hold` seconds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StopRule {
    /// rad.
    pub err_angle: f64,
    /// rad/s.
    pub rate: f64,
    /// s.
    pub hold: f64,
}

/// The closed loop, built from a scenario or by hand.
pub struct Simulation {
    /// The plant.
    pub plant: Box<dyn Plant>,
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
}

/// Running figures of a run that every sample adds to (part of [`RunStats`]).
#[derive(Clone, Copy, Debug)]
struct Tally {
    /// (M0)², N²·m²: demands above it count as over the limit.
    torque_limit2: f64,
    /// The smallest |q0| of a three-axis error: the largest error angle, taken once at the end.
    min_abs_q0: f64,
    /// Squared, so the square root is taken once, at the end.
    max_requested_torque2: f64,
    demand_over_limit: u64,
    torque_saturation: u64,
    momentum_saturation: u64,
    max_wheel_momentum: f64,
    control_samples: u64,
}

impl Tally {
    fn new(torque_limit2: f64) -> Self {
        Self {
            torque_limit2,
            min_abs_q0: 1.0,
            max_requested_torque2: 0.0,
            demand_over_limit: 0,
            torque_saturation: 0,
            momentum_saturation: 0,
            max_wheel_momentum: 0.0,
            control_samples: 0,
        }
    }

    // `if`, not f64::max, in these: the same for non-NaN values, and one instruction each.
    // Not selects either: a select (maxsd) chains each sample's figure to the last one's,
    // where a predicted branch does not, and the loop is sensitive to such chains.

    /// A three-axis law's error.
    #[inline(always)]
    fn error(&mut self, out: &LawTorque) {
        let abs_q0 = out.error.q0().abs();
        if abs_q0 < self.min_abs_q0 {
            self.min_abs_q0 = abs_q0;
        }
    }

    /// The torque a law asked for, N·m.
    #[inline(always)]
    fn demand(&mut self, m_ctrl: &Vector3<f64>) {
        let m_norm2 = m_ctrl.norm_squared();
        if m_norm2 > self.max_requested_torque2 {
            self.max_requested_torque2 = m_norm2;
        }
        self.demand_over_limit += (m_norm2 > self.torque_limit2) as u64;
    }

    /// What the wheels realised, and their momenta (N·m·s) at the sample.
    #[inline(always)]
    fn realised(&mut self, real: &Realisation, wheel_momenta: &[f64]) {
        self.torque_saturation += real.saturation.torque as u64;
        self.momentum_saturation += real.saturation.momentum as u64;
        for h in wheel_momenta {
            if h.abs() > self.max_wheel_momentum {
                self.max_wheel_momentum = h.abs();
            }
        }
    }

    fn report(&self, stats: &mut RunStats) {
        stats.max_requested_torque = self.max_requested_torque2.sqrt();
        stats.torque_demand_over_limit_samples = self.demand_over_limit;
        stats.torque_saturation_samples = self.torque_saturation;
        stats.momentum_saturation_samples = self.momentum_saturation;
        stats.max_wheel_momentum = self.max_wheel_momentum;
        stats.control_samples = self.control_samples;
    }
}

/// The states at the samples a tight stretch records: each row is formed from one afterwards
/// ([`ThreeAxisSampling::rows`]), so that recording costs the loop a few stores, not a call.
struct RawSamples {
    /// Record the samples k that are multiples of this; `u64::MAX`: record none.
    every: u64,
    /// Per recorded sample: k, Λ (scalar first), ω and H as the plant gave them, then the
    /// wheels' momenta.
    data: Vec<f64>,
}

impl RawSamples {
    /// Values per recorded sample.
    fn stride(n_wheels: usize) -> usize {
        11 + n_wheels
    }
}

/// What a three-axis sample needs besides the plant.
struct ThreeAxisSampling<'a> {
    law: &'a ThreeAxisLaw,
    reference: &'a dyn ReferenceGenerator,
    inertia: &'a Matrix3<f64>,
    wheels: &'a WheelArray,
    /// The torques the law cancels; `None` when they are identically zero.
    known: Option<&'a TorqueSum>,
    /// Control period, s.
    period: f64,
}

impl ThreeAxisSampling<'_> {
    /// Samples `ks` that report no progress and face no stop rule: the law, the wheel
    /// realisation (1.8), the plant's hold and the running figures; the same calls, in the same
    /// order, as [`Simulation::run`]'s general body makes. The states of the samples to record
    /// go to `raw`. Generic over the plant and the environment torque, and one compact
    /// function per law, so that the law, the realisation and the analytic plant's step are
    /// compiled together into the loop: the closed loop's cost (issue 2, BENCHMARKS.md) was
    /// mostly the calls, branches and memory round trips between them when they were not.
    #[inline(never)]
    fn run<P: Plant + ?Sized, E: TorqueModel>(
        &self,
        plant: &mut P,
        environment: &E,
        ks: std::ops::Range<u64>,
        rates: &mut [f64],
        tally: &mut Tally,
        raw: &mut RawSamples,
    ) -> Result<(), PlantError> {
        // One copy of the loop per law, in which the law's own match on its kind folds away.
        match *self.law {
            law @ ThreeAxisLaw::Mrp { .. } => {
                self.samples(law, plant, environment, ks, rates, tally, raw)
            }
            law @ ThreeAxisLaw::Quaternion { .. } => {
                self.samples(law, plant, environment, ks, rates, tally, raw)
            }
            law @ ThreeAxisLaw::Dcm { .. } => {
                self.samples(law, plant, environment, ks, rates, tally, raw)
            }
        }
    }

    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn samples<P: Plant + ?Sized, E: TorqueModel>(
        &self,
        law: ThreeAxisLaw,
        plant: &mut P,
        environment: &E,
        ks: std::ops::Range<u64>,
        rates: &mut [f64],
        tally: &mut Tally,
        raw: &mut RawSamples,
    ) -> Result<(), PlantError> {
        let mut figures = *tally;
        // A fixed reference is taken once, not called for at every sample.
        let fixed = self.reference.fixed();
        let every = raw.every;
        let mut next_record = match every {
            u64::MAX => u64::MAX,
            every => ks.start.next_multiple_of(every),
        };
        for k in ks {
            let t = (k as i64) as f64 * self.period;
            let state = plant.body_state();
            // Only the state: the row's other figures are formed from it afterwards, by the
            // same calls, which costs the loop less than storing them here.
            if k == next_record {
                next_record = next_record.saturating_add(every);
                let q = state.attitude.as_vector4();
                raw.data.extend_from_slice(&[
                    k as f64, q[0], q[1], q[2], q[3], state.w.x, state.w.y, state.w.z, state.h.x,
                    state.h.y, state.h.z,
                ]);
                raw.data.extend_from_slice(plant.wheel_momenta());
            }
            let m_known = match self.known {
                None => Vector3::zeros(),
                Some(known) => known.torque(t, &state.attitude, &state.w),
            };
            let reference = match fixed {
                Some(reference) => reference,
                None => self.reference.at(t),
            };
            let out = law.torque(&state, &reference, self.inertia, &m_known);
            figures.error(&out);
            figures.demand(&out.m_ctrl);
            let real = self.wheels.realise(
                &out.m_ctrl,
                &state.w,
                &state.h,
                plant.wheel_momenta(),
                self.period,
                rates,
            );
            figures.realised(&real, plant.wheel_momenta());
            let cmd = WheelCommand {
                hdot: real.hdot,
                wheel_rates: rates,
            };
            let stepped = plant.advance(self.period, &cmd, environment);
            if stepped.is_err() {
                *tally = figures;
                return stepped;
            }
            figures.control_samples += 1;
        }
        *tally = figures;
        Ok(())
    }

    /// The rows of the samples in `raw`, formed by the calls the general body makes at a
    /// recorded sample, on the same state (so bit for bit the same rows: tests/runner_paths.rs).
    fn rows(&self, raw: &RawSamples, n_wheels: usize, rates: &mut [f64], data: &mut Vec<f64>) {
        for sample in raw.data.chunks_exact(RawSamples::stride(n_wheels)) {
            let t = (sample[0] as u64 as i64) as f64 * self.period;
            let state = BodyState {
                attitude: Attitude::from_unit_vector4(&Vector4::new(
                    sample[1], sample[2], sample[3], sample[4],
                )),
                w: Vector3::new(sample[5], sample[6], sample[7]),
                h: Vector3::new(sample[8], sample[9], sample[10]),
            };
            let wheel_momenta = &sample[11..];
            let m_known = match self.known {
                None => Vector3::zeros(),
                Some(known) => known.torque(t, &state.attitude, &state.w),
            };
            let reference = self.reference.at(t);
            let out = self.law.torque(&state, &reference, self.inertia, &m_known);
            let s = three_axis_sample(self.law, &out, self.inertia);
            let real = self.wheels.realise(
                &out.m_ctrl,
                &state.w,
                &state.h,
                wheel_momenta,
                self.period,
                rates,
            );
            push_row(data, t, &state, &s, &real, wheel_momenta);
            self.reference.record(t, &state.attitude, &state.w, data);
        }
    }
}

/// A three-axis law's figures at a recorded sample.
fn three_axis_sample(law: &ThreeAxisLaw, out: &LawTorque, inertia: &Matrix3<f64>) -> Sample {
    let full = law.diagnose(out, inertia);
    let v = out.error.positive_scalar().vector();
    let err = if v.norm() > 0.0 {
        v * (full.err_angle / v.norm())
    } else {
        v
    };
    Sample {
        m_ctrl: full.m_ctrl,
        lyapunov: full.lyapunov,
        err_angle: full.err_angle,
        w_rel: full.w_rel,
        err,
    }
}

/// The columns every row starts with: [`BASE_COLUMNS`], [`EXTRA_COLUMNS`], the wheels' momenta.
fn push_row(
    data: &mut Vec<f64>,
    t: f64,
    state: &BodyState,
    s: &Sample,
    real: &Realisation,
    wheel_momenta: &[f64],
) {
    push_state_columns(data, t, state, &s.m_ctrl, s.err_angle);
    data.extend_from_slice(&[
        s.lyapunov,
        s.w_rel.x,
        s.w_rel.y,
        s.w_rel.z,
        real.hdot.x,
        real.hdot.y,
        real.hdot.z,
        real.saturation.torque as u8 as f64,
        real.saturation.momentum as u8 as f64,
        s.err.x,
        s.err.y,
        s.err.z,
    ]);
    data.extend_from_slice(wheel_momenta);
}

/// What every law reports at a recorded sample.
struct Sample {
    m_ctrl: Vector3<f64>,
    lyapunov: f64,
    err_angle: f64,
    w_rel: Vector3<f64>,
    /// Rotation vector of the error, body axes, rad.
    err: Vector3<f64>,
}

impl Simulation {
    /// Build the loop a scenario describes, with the analytic plant.
    pub fn from_scenario(s: Scenario) -> Result<Self, PlantError> {
        let (environment, known) = s.torque_sums();
        let wheels = s.wheels;
        let plant: Box<dyn Plant> = match &s.rapier {
            None => Box::new(AnalyticPlant::new(
                s.inertia,
                s.attitude0,
                s.w0,
                wheels.wheels().iter().map(|w| w.axis).collect(),
                wheels.wheels().iter().map(|w| w.axial_inertia).collect(),
                s.wheel_momenta0,
                s.integrator,
            )?),
            Some(spec) => Box::new(
                RapierPlant::new(spec, s.attitude0, s.w0, &s.wheel_momenta0)
                    .map_err(|e| PlantError::Scene(e.to_string()))?,
            ),
        };
        Ok(Self {
            plant,
            control: s.control,
            inertia: s.inertia,
            wheels,
            environment,
            known,
            control_period: s.control_period,
            duration: s.duration,
            record_every: s.record_every,
            stop: None,
        })
    }

    /// What a sky map of this run shows (slews only).
    pub fn sky_map(&self) -> Option<crate::plots::SkyMap> {
        let Control::Slew(slew) = &self.control else {
            return None;
        };
        let end = self.duration;
        Some(crate::plots::SkyMap {
            zones: slew
                .user_zones
                .iter()
                .map(|z| {
                    let at_end = match &z.motion {
                        None => z.region,
                        Some(m) => z.region.rotated(&m.at(end)),
                    };
                    (z.name.clone(), z.region, at_end)
                })
                .collect(),
            merged: slew
                .report
                .merged
                .iter()
                .filter_map(|m| {
                    let z = slew.law.zones.iter().find(|z| z.name == m.name)?;
                    Some((m.name.clone(), z.region))
                })
                .collect(),
            target: slew.law.target.into_inner(),
            saddles: slew
                .report
                .saddles
                .iter()
                .map(|s| s.direction.into_inner())
                .collect(),
        })
    }

    /// The column names of the recording.
    pub fn columns(&self) -> Vec<String> {
        let mut columns: Vec<String> = BASE_COLUMNS.iter().map(|s| s.to_string()).collect();
        columns.extend(EXTRA_COLUMNS.iter().map(|s| s.to_string()));
        columns.extend((1..=self.wheels.len()).map(|i| format!("h_wheel_{i}")));
        if let Control::ThreeAxis { reference, .. } = &self.control {
            columns.extend(reference.columns());
        }
        if let Control::Slew(slew) = &self.control {
            columns.extend(SLEW_COLUMNS.iter().map(|s| s.to_string()));
            columns.extend(slew.user_zones.iter().map(|z| format!("margin_{}", z.name)));
        }
        columns
    }

    /// Run to the end. `progress` is called with the fraction done, about a hundred times.
    pub fn run(
        &mut self,
        mut progress: impl FnMut(f64),
    ) -> Result<(Recording, RunStats), PlantError> {
        self.run_reporting(&mut progress)
    }

    /// [`Self::run`], not generic: the loop is compiled once, in this crate, so that the CLI,
    /// the benchmarks, the FMU and the tests all run the same machine code (as a generic it was
    /// compiled into each caller, and could be inlined differently in each).
    #[inline(never)]
    fn run_reporting(
        &mut self,
        progress: &mut dyn FnMut(f64),
    ) -> Result<(Recording, RunStats), PlantError> {
        let n_wheels = self.wheels.len();
        let columns = self.columns();
        let width = columns.len();
        let samples = (self.duration / self.control_period).round() as u64;
        let mut rec = Recording {
            columns,
            data: Vec::with_capacity(width * (samples / self.record_every + 2) as usize),
            frames: Vec::new(),
        };
        let has_scene = !self.plant.scene().is_empty();
        let mut stats = RunStats::default();
        let mut slew_stats = match &self.control {
            Control::Slew(s) => Some(SlewStats {
                min_margin_rad: s
                    .user_zones
                    .iter()
                    .map(|z| (z.name.clone(), f64::INFINITY))
                    .collect(),
                lyapunov_max_rise: f64::NEG_INFINITY,
                lyapunov_max_rise_without_m_add: f64::NEG_INFINITY,
                plan: s.plan_summary(),
                ..Default::default()
            }),
            Control::ThreeAxis { .. } => None,
        };
        let mut v_prev = f64::NAN;
        let mut v_peak: f64 = 0.0;
        let mut last_above_0p1deg: Option<f64> = None;
        let mut settled_since: Option<f64> = None;
        let mut rates = vec![0.0; n_wheels];
        let tick = (samples / 100).max(1);
        let record_every = self.record_every.max(1);
        let known_is_zero = self.known.is_zero();
        let environment_is_zero = self.environment.is_zero();
        let steps0 = self.plant.integration_steps();
        let torque_limit = self.wheels.body_torque_limit();
        let mut tally = Tally::new(torque_limit * torque_limit);
        let mut max_err: f64 = 0.0;
        // Three-axis samples that report no progress and face no stop rule go through the tight
        // loop of `ThreeAxisSampling`; all others through the body below.
        let tight = matches!(self.control, Control::ThreeAxis { .. }) && self.stop.is_none();
        // The tight loop keeps the states of the samples to record, unless the plant has a
        // scene, whose poses only the plant can give at the sample.
        let mut raw = RawSamples {
            every: if has_scene { u64::MAX } else { record_every },
            data: Vec::new(),
        };
        if tight && !has_scene {
            let per_stretch = tick.div_ceil(record_every) + 1;
            raw.data
                .reserve(per_stretch as usize * RawSamples::stride(n_wheels));
        }
        let mut row_rates = vec![0.0; n_wheels];
        // The recording's pages are touched before the clock starts: their first-touch faults
        // cost a run 5 % (BENCHMARKS.md), and whether a run pays them depends on what the
        // allocator did before, not on the simulation.
        rec.data.resize(rec.data.capacity(), 0.0);
        rec.data.clear();
        let start = Instant::now();
        let mut k = 0u64;
        while k <= samples {
            if tight && k > 0 {
                let next = |every: u64| k.div_ceil(every) * every;
                let end = match raw.every {
                    u64::MAX => next(record_every).min(next(tick)),
                    _ => next(tick),
                }
                .min(samples);
                if end > k {
                    let Control::ThreeAxis { law, reference } = &self.control else {
                        unreachable!("tight runs are three-axis runs")
                    };
                    let sampling = ThreeAxisSampling {
                        law,
                        reference: reference.as_ref(),
                        inertia: &self.inertia,
                        wheels: &self.wheels,
                        known: (!known_is_zero).then_some(&self.known),
                        period: self.control_period,
                    };
                    // The analytic plant's step is compiled into the loop, and so is the
                    // knowledge that nothing disturbs it; any other plant is called through
                    // the trait.
                    let (ks, rates, tally, raw) = (k..end, &mut rates, &mut tally, &mut raw);
                    match self.plant.as_any_mut().downcast_mut::<AnalyticPlant>() {
                        Some(analytic) if environment_is_zero => {
                            sampling.run(analytic, &NoTorque, ks, rates, tally, raw)?
                        }
                        Some(analytic) => {
                            sampling.run(analytic, &self.environment, ks, rates, tally, raw)?
                        }
                        None => {
                            let plant = self.plant.as_mut();
                            sampling.run(plant, &self.environment, ks, rates, tally, raw)?
                        }
                    }
                    sampling.rows(raw, n_wheels, &mut row_rates, &mut rec.data);
                    raw.data.clear();
                    k = end;
                    continue;
                }
            }
            // Through i64: one conversion instruction, where u64 → f64 takes several.
            let t = (k as i64) as f64 * self.control_period;
            let state = self.plant.body_state();
            let m_known = if known_is_zero {
                Vector3::zeros()
            } else {
                self.known.torque(t, &state.attitude, &state.w)
            };
            let record = k.is_multiple_of(record_every) || k == samples;
            let mut slew_row: Option<(Vector3<f64>, Vector3<f64>, f64)> = None;
            let (m_ctrl, sample) = match &mut self.control {
                Control::ThreeAxis { law, reference } => {
                    let reference = reference.at(t);
                    let out = law.torque(&state, &reference, &self.inertia, &m_known);
                    tally.error(&out);
                    let sample = (record || k == 0 || self.stop.is_some())
                        .then(|| three_axis_sample(law, &out, &self.inertia));
                    (out.m_ctrl, sample)
                }
                Control::Slew(slew) => {
                    let out =
                        slew.law
                            .evaluate(t, &state.attitude, &state.w, &self.inertia, &m_known);
                    let st = slew_stats.as_mut().expect("slew stats exist for slews");
                    let n = out.axis_inertial;
                    let mut inside = false;
                    for (z, (_, m)) in slew.user_zones.iter().zip(st.min_margin_rad.iter_mut()) {
                        let region = match &z.motion {
                            None => z.region,
                            Some(mo) => z.region.rotated(&mo.at(t)),
                        };
                        // A cone's margin falls as (n, h) rises: compare cosines, and take the
                        // arc cosine only when the record is beaten.
                        if let Region::Cone { axis, alpha, .. } = region {
                            let cos_bound = (m.min(std::f64::consts::PI) + alpha).cos();
                            if n.dot(&axis) <= cos_bound && m.is_finite() {
                                inside |= *m < 0.0 && n.dot(&axis) > alpha.cos();
                                continue;
                            }
                        }
                        let margin = region.margin(&n);
                        *m = m.min(margin);
                        inside |= margin < 0.0;
                    }
                    st.violation_samples += inside as u64;
                    let dt = self.control_period;
                    let near = out.near_saddle.is_some()
                        || slew.report.saddles.iter().any(|sd| {
                            n.dot(&sd.direction_at(t)).clamp(-1.0, 1.0).acos() < slew.saddle_radius
                        });
                    if near {
                        st.near_saddle_s += dt;
                    }
                    let add_on = out.m_add.norm() > 0.0;
                    if add_on {
                        st.m_add_active_s += dt;
                    }
                    if v_prev.is_finite() {
                        let rise = out.lyapunov - v_prev;
                        st.lyapunov_max_rise = st.lyapunov_max_rise.max(rise);
                        if !add_on {
                            st.lyapunov_max_rise_without_m_add =
                                st.lyapunov_max_rise_without_m_add.max(rise);
                        }
                    }
                    v_prev = out.lyapunov;
                    v_peak = v_peak.max(out.lyapunov);
                    let b = state.attitude.to_body(&slew.law.target);
                    let axis = slew.law.body_axis.cross(&b);
                    let err = if axis.norm() > 0.0 {
                        axis * (out.err_angle / axis.norm())
                    } else {
                        axis
                    };
                    slew_row = Some((n, out.m_add, near as u8 as f64));
                    (
                        out.m_ctrl,
                        Some(Sample {
                            m_ctrl: out.m_ctrl,
                            lyapunov: out.lyapunov,
                            err_angle: out.err_angle,
                            w_rel: state.w,
                            err,
                        }),
                    )
                }
            };
            tally.demand(&m_ctrl);
            if let Some(s) = &sample {
                max_err = max_err.max(s.err_angle);
                if s.err_angle >= 0.1f64.to_radians() {
                    last_above_0p1deg = Some(t);
                }
            }
            let hold = self.control_period;
            let real = self.wheels.realise(
                &m_ctrl,
                &state.w,
                &state.h,
                self.plant.wheel_momenta(),
                hold,
                &mut rates,
            );
            tally.realised(&real, self.plant.wheel_momenta());
            let sample_ref = sample.as_ref();
            if k == 0 {
                stats.lyapunov_initial = sample_ref.map_or(0.0, |s| s.lyapunov);
            }
            let mut stop_now = k == samples;
            if let (Some(rule), Some(s)) = (&self.stop, sample_ref) {
                if s.err_angle < rule.err_angle && s.w_rel.norm() < rule.rate {
                    let since = *settled_since.get_or_insert(t);
                    if t - since >= rule.hold {
                        stop_now = true;
                        stats.stopped_converged = true;
                    }
                } else {
                    settled_since = None;
                }
            }
            if record || stop_now {
                let s = sample_ref.expect("recorded samples are evaluated in full");
                push_row(
                    &mut rec.data,
                    t,
                    &state,
                    s,
                    &real,
                    self.plant.wheel_momenta(),
                );
                if let Control::ThreeAxis { reference, .. } = &self.control {
                    reference.record(t, &state.attitude, &state.w, &mut rec.data);
                }
                if has_scene {
                    rec.frames.push((t, self.plant.body_poses()));
                }
                if let (Some((n, m_add, near)), Control::Slew(slew)) = (slew_row, &self.control) {
                    rec.data
                        .extend_from_slice(&[n.x, n.y, n.z, m_add.x, m_add.y, m_add.z, near]);
                    for z in &slew.user_zones {
                        let region = match &z.motion {
                            None => z.region,
                            Some(mo) => z.region.rotated(&mo.at(t)),
                        };
                        rec.data.push(region.margin(&n));
                    }
                }
                if stop_now {
                    stats.final_err_angle_rad = s.err_angle;
                    stats.final_w_rel_rad_s = s.w_rel.norm();
                    stats.lyapunov_final = s.lyapunov;
                    if let Some(st) = slew_stats.as_mut() {
                        st.converged_0p1deg_s = (s.err_angle < 0.1f64.to_radians())
                            .then(|| last_above_0p1deg.map_or(0.0, |t| t + self.control_period));
                    }
                    break;
                }
            }
            let cmd = WheelCommand {
                hdot: real.hdot,
                wheel_rates: &rates,
            };
            self.plant.advance(hold, &cmd, &self.environment)?;
            tally.control_samples += 1;
            if k.is_multiple_of(tick) {
                progress(k as f64 / samples as f64);
            }
            k += 1;
        }
        stats.sim_wall_s = start.elapsed().as_secs_f64();
        tally.report(&mut stats);
        stats.max_err_angle_rad = match &self.control {
            Control::ThreeAxis { .. } => 2.0 * tally.min_abs_q0.min(1.0).acos(),
            Control::Slew(_) => max_err,
        };
        stats.steps = self.plant.integration_steps() - steps0;
        stats.us_per_step = 1e6 * stats.sim_wall_s / stats.steps.max(1) as f64;
        if let Some(mut st) = slew_stats {
            st.lingered_near_saddle = st.near_saddle_s > LINGER_S;
            st.lyapunov_peak_over_initial = v_peak / stats.lyapunov_initial.max(f64::MIN_POSITIVE);
            stats.slew = Some(st);
        }
        progress(1.0);
        Ok((rec, stats))
    }
}
