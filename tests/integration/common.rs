//! Helpers shared by the closed-loop tests: build a loop by hand, without a scenario file.

use lyra::control::Control;
use lyra::observe::tally::RunStats;
use lyra::recording::Recording;
use lyra::simulation::Simulation;
use lyra_controller::guidance::profiles::InertialHold;
use lyra_controller::guidance::ReferenceGenerator;
use lyra_controller::{Attitude, MinimumTorque, ThreeAxisLaw, WheelArray};
use lyra_plant::analytic::{AnalyticPlant, Integrator};
use lyra_plant::env::torque::{TorqueModel, TorqueSum};
use nalgebra::{Matrix3, Vector3};
use std::sync::Arc;

pub fn diag(a: f64, b: f64, c: f64) -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::new(a, b, c))
}

/// Unlimited orthogonal wheels, so the loop is exactly the law.
pub fn free_wheels() -> WheelArray {
    WheelArray::orthogonal(0.05, f64::INFINITY, f64::INFINITY, MinimumTorque::None).unwrap()
}

pub struct Loop {
    pub inertia: Matrix3<f64>,
    pub law: ThreeAxisLaw,
    pub wheels: WheelArray,
    pub attitude0: Attitude,
    pub w0: Vector3<f64>,
    pub reference: Box<dyn ReferenceGenerator>,
    pub disturbance: Option<Arc<dyn TorqueModel>>,
    pub control_period: f64,
    pub dt: f64,
    pub duration: f64,
}

impl Loop {
    pub fn regulate(
        inertia: Matrix3<f64>,
        law: ThreeAxisLaw,
        attitude0: Attitude,
        w0: Vector3<f64>,
    ) -> Self {
        Self {
            inertia,
            law,
            wheels: free_wheels(),
            attitude0,
            w0,
            reference: Box::new(InertialHold {
                attitude: Attitude::identity(),
            }),
            disturbance: None,
            control_period: 0.1,
            dt: 0.05,
            duration: 600.0,
        }
    }

    pub fn run(self) -> (Recording, RunStats) {
        let n = self.wheels.len();
        let plant = AnalyticPlant::new(
            self.inertia,
            self.attitude0,
            self.w0,
            self.wheels.wheels().iter().map(|w| w.axis).collect(),
            self.wheels
                .wheels()
                .iter()
                .map(|w| w.axial_inertia)
                .collect(),
            vec![0.0; n],
            Integrator::Rk4 { dt: self.dt },
        )
        .unwrap();
        let environment = TorqueSum(self.disturbance.into_iter().collect());
        let mut sim = Simulation {
            plant: plant.into(),
            control: Control::ThreeAxis {
                law: self.law,
                reference: self.reference,
            },
            inertia: self.inertia,
            wheels: self.wheels,
            environment,
            known: TorqueSum::default(),
            control_period: self.control_period,
            duration: self.duration,
            record_every: 1,
            stop: None,
            knowledge: None,
            actuation: None,
            interrupt: None,
        };
        sim.run(|_| {}).unwrap()
    }
}

/// Largest |x| of a column over rows with t ≥ t0.
pub fn max_abs_after(rec: &Recording, name: &str, t0: f64) -> f64 {
    let t = rec.column("t").unwrap();
    rec.column(name)
        .unwrap()
        .iter()
        .zip(&t)
        .filter(|(_, t)| **t >= t0)
        .map(|(v, _)| v.abs())
        .fold(0.0, f64::max)
}

/// A CSV file's columns by name (a `timeseries.csv` as `lyra run` writes it).
pub fn csv_columns(path: &std::path::Path) -> std::collections::HashMap<String, Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let names: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let mut columns: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    for line in lines {
        for (c, v) in columns.iter_mut().zip(line.split(',')) {
            c.push(v.parse().unwrap());
        }
    }
    names.into_iter().zip(columns).collect()
}

/// The tests' gyro (0.005°/√h ARW, 0.02°/h/√h RRW, a bias of (1, −0.5, 0.3)°/h) sampled at
/// `rate_hz`, and the MEKF's prior: σ = `attitude_sigma_deg` and `bias_sigma_deg_h` per axis.
/// [`propagated_variance_with`] takes the same ARW and RRW.
pub fn gyro_and_filter(rate_hz: f64, attitude_sigma_deg: f64, bias_sigma_deg_h: f64) -> String {
    format!(
        "
[gyro]
rate_hz = {rate_hz:?}
arw_deg_rt_h = 0.005
rrw_deg_h_rt_h = 0.02
bias_deg_h = [1.0, -0.5, 0.3]

[estimator]
kind = \"mekf\"
initial_attitude_sigma_deg = {attitude_sigma_deg:?}
initial_bias_sigma_deg_h = {bias_sigma_deg_h:?}
"
    )
}

/// Each axis's attitude variance (rad²) the MEKF carries after `t` s of the gyro at rest from
/// σ0 = `s0` (rad), with no tracker sample, for the tests' 2°/h bias prior and the ARW and RRW
/// of [`gyro_and_filter`]: σ0² + σ_b² t² + σ_v² t + σ_u² t³/3 (mekf.rs: the discrete Q is the
/// continuous model's).
pub fn propagated_variance(s0: f64, t: f64) -> f64 {
    propagated_variance_with(s0, 2.0 * std::f64::consts::PI / 180.0 / 3600.0, t)
}

/// [`propagated_variance`] for a bias prior of σ_b = `sb` (rad/s).
pub fn propagated_variance_with(s0: f64, sb: f64, t: f64) -> f64 {
    let deg = std::f64::consts::PI / 180.0;
    let (sv, su) = (0.005 * deg / 60.0, 0.02 * deg / 3600.0 / 60.0);
    s0 * s0 + sb * sb * t * t + sv * sv * t + su * su * t.powi(3) / 3.0
}

/// The delay margin of `J s² + (k_ω s + 2k_a) e^{−sd}` by hand, s: at the gain crossover ω_c,
/// where J²ω_c⁴ = k_ω²ω_c² + 4k_a² (a quadratic in ω_c²), the phase the delay may take is
/// atan(k_ω ω_c/(2k_a)).
pub fn delay_margin_by_hand(j: f64, k_a: f64, k_w: f64) -> f64 {
    let w_c =
        ((k_w * k_w + (k_w.powi(4) + 16.0 * j * j * k_a * k_a).sqrt()) / (2.0 * j * j)).sqrt();
    (k_w * w_c / (2.0 * k_a)).atan() / w_c
}

/// The number printed right after `phrase` in `text` (up to the next space).
pub fn number_after(text: &str, phrase: &str) -> f64 {
    text.split(phrase)
        .nth(1)
        .and_then(|t| t.split(' ').next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("no number after {phrase:?} in {text}"))
}
