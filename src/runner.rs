//! The closed loop: the controller sampled every control period (zero-order hold), the plant
//! integrated in between. An FMU master coupling the controller and plant FMUs makes the same
//! calls in the same order, so both routes give the same trajectory.

use crate::scenario::Scenario;
use lyra_controller::guidance::ReferenceGenerator;
use lyra_controller::{ThreeAxisLaw, WheelArray};
use lyra_plant::analytic::AnalyticPlant;
use lyra_plant::env::torque::{TorqueModel, TorqueSum};
use lyra_plant::{Plant, PlantError, WheelCommand};
use nalgebra::Matrix3;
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

/// Recorded samples, row-major, with the column names.
#[derive(Clone, Debug, Default)]
pub struct Recording {
    /// Column names.
    pub columns: Vec<String>,
    /// Row-major values.
    pub data: Vec<f64>,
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
}

/// The closed loop, built from a scenario or by hand.
pub struct Simulation {
    /// The plant.
    pub plant: Box<dyn Plant>,
    /// The law.
    pub law: ThreeAxisLaw,
    /// The controller's model of J, kg·m².
    pub inertia: Matrix3<f64>,
    /// The wheels and limits.
    pub wheels: WheelArray,
    /// The reference.
    pub reference: Box<dyn ReferenceGenerator>,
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
}

impl Simulation {
    /// Build the loop a scenario describes, with the analytic plant.
    pub fn from_scenario(s: Scenario) -> Result<Self, PlantError> {
        let (environment, known) = s.torque_sums();
        let wheels = s.wheels;
        let plant = AnalyticPlant::new(
            s.inertia,
            s.attitude0,
            s.w0,
            wheels.wheels().iter().map(|w| w.axis).collect(),
            wheels.wheels().iter().map(|w| w.axial_inertia).collect(),
            s.wheel_momenta0,
            s.integrator,
        )?;
        Ok(Self {
            plant: Box::new(plant),
            law: s.law,
            inertia: s.inertia,
            wheels,
            reference: s.reference,
            environment,
            known,
            control_period: s.control_period,
            duration: s.duration,
            record_every: s.record_every,
        })
    }

    /// Run to the end. `progress` is called with the fraction done, about a hundred times.
    pub fn run(
        &mut self,
        mut progress: impl FnMut(f64),
    ) -> Result<(Recording, RunStats), PlantError> {
        let n_wheels = self.wheels.len();
        let mut columns: Vec<String> = BASE_COLUMNS.iter().map(|s| s.to_string()).collect();
        columns.extend(EXTRA_COLUMNS.iter().map(|s| s.to_string()));
        columns.extend((1..=n_wheels).map(|i| format!("h_wheel_{i}")));
        let width = columns.len();
        let samples = (self.duration / self.control_period).round() as u64;
        let mut rec = Recording {
            columns,
            data: Vec::with_capacity(width * (samples / self.record_every + 2) as usize),
        };
        let mut stats = RunStats::default();
        let mut rates = vec![0.0; n_wheels];
        let tick = (samples / 100).max(1);
        let steps0 = self.plant.integration_steps();
        let mut min_abs_q0: f64 = 1.0;
        let start = Instant::now();
        for k in 0..=samples {
            let t = k as f64 * self.control_period;
            let state = self.plant.body_state();
            let reference = self.reference.at(t);
            let m_known = self.known.torque(t, &state.attitude, &state.w);
            let out = self.law.torque(&state, &reference, &self.inertia, &m_known);
            let hold = self.control_period;
            let real = self.wheels.realise(
                &out.m_ctrl,
                &state.w,
                &state.h,
                self.plant.wheel_momenta(),
                hold,
                &mut rates,
            );
            stats.torque_saturation_samples += real.saturation.torque as u64;
            stats.momentum_saturation_samples += real.saturation.momentum as u64;
            // The largest error is the smallest |q0|; the angle is taken once, at the end.
            min_abs_q0 = min_abs_q0.min(out.error.q0().abs());
            for h in self.plant.wheel_momenta() {
                stats.max_wheel_momentum = stats.max_wheel_momentum.max(h.abs());
            }
            if k == 0 {
                stats.lyapunov_initial = self.law.diagnose(&out, &self.inertia).lyapunov;
            }
            if k % self.record_every == 0 || k == samples {
                let full = self.law.diagnose(&out, &self.inertia);
                let q = state.attitude.scalar_first();
                let v = out.error.positive_scalar().vector();
                let err = if v.norm() > 0.0 {
                    v * (full.err_angle / v.norm())
                } else {
                    v
                };
                rec.data.extend_from_slice(&[
                    t,
                    q[0],
                    q[1],
                    q[2],
                    q[3],
                    state.w.x,
                    state.w.y,
                    state.w.z,
                    state.h.x,
                    state.h.y,
                    state.h.z,
                    full.m_ctrl.x,
                    full.m_ctrl.y,
                    full.m_ctrl.z,
                    full.err_angle,
                    full.lyapunov,
                    full.w_rel.x,
                    full.w_rel.y,
                    full.w_rel.z,
                    real.hdot.x,
                    real.hdot.y,
                    real.hdot.z,
                    real.saturation.torque as u8 as f64,
                    real.saturation.momentum as u8 as f64,
                    err.x,
                    err.y,
                    err.z,
                ]);
                rec.data.extend_from_slice(self.plant.wheel_momenta());
                if k == samples {
                    stats.final_err_angle_rad = full.err_angle;
                    stats.final_w_rel_rad_s = full.w_rel.norm();
                    stats.lyapunov_final = full.lyapunov;
                    break;
                }
            }
            let cmd = WheelCommand {
                hdot: real.hdot,
                wheel_rates: &rates,
            };
            self.plant.advance(hold, &cmd, &self.environment)?;
            stats.control_samples += 1;
            if k % tick == 0 {
                progress(k as f64 / samples as f64);
            }
        }
        stats.sim_wall_s = start.elapsed().as_secs_f64();
        stats.max_err_angle_rad = 2.0 * min_abs_q0.min(1.0).acos();
        stats.steps = self.plant.integration_steps() - steps0;
        stats.us_per_step = 1e6 * stats.sim_wall_s / stats.steps.max(1) as f64;
        progress(1.0);
        Ok((rec, stats))
    }
}
