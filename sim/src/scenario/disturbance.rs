//! The `[[disturbance]]` sections: the external torques on the plant, and which of them the
//! law knows and cancels.

use super::locator::{positive, vector, Locator};
use super::orbit::{earth_orbit, OrbitFile};
use super::Disturbance;
use crate::error::ScenarioError;
use lyra_plant::env::torque::{
    AerodynamicTorque, ConstantTorque, GravityGradient, HarmonicTorque, Interpolation,
    TabulatedTorque, TorqueModel,
};
use lyra_plant::env::MU_EARTH;
use nalgebra::{Matrix3, Vector3};
use serde::Deserialize;
use std::path::Path;
use std::sync::Arc;

#[derive(Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub(super) enum DisturbanceFile {
    Constant {
        torque: [f64; 3],
        #[serde(default)]
        known: bool,
    },
    Harmonic {
        amplitude: [f64; 3],
        period: f64,
        #[serde(default)]
        phase_deg: [f64; 3],
        #[serde(default)]
        known: bool,
    },
    Table {
        file: String,
        #[serde(default)]
        interpolation: InterpolationName,
        #[serde(default)]
        known: bool,
    },
    GravityGradient {
        orbit: OrbitFile,
        #[serde(default)]
        known: bool,
    },
    /// Drag in an exponential atmosphere about a centre-of-pressure offset.
    Aerodynamic {
        orbit: OrbitFile,
        /// kg/m³ at `altitude0`.
        density0: f64,
        altitude0: f64,
        scale_height: f64,
        area: f64,
        drag_coefficient: f64,
        cp_offset: [f64; 3],
        #[serde(default)]
        known: bool,
    },
}

#[derive(Debug, Default, Deserialize, Clone, Copy)]
#[serde(rename_all = "snake_case")]
pub(super) enum InterpolationName {
    #[default]
    Hold,
    Linear,
}

/// The torques of `disturbances` the law does not know (the unmodelled ones), summed.
pub(super) fn unknown(disturbances: &[super::Disturbance]) -> lyra_plant::env::torque::TorqueSum {
    lyra_plant::env::torque::TorqueSum(
        disturbances
            .iter()
            .filter(|d| !d.known)
            .map(|d| d.model.clone())
            .collect(),
    )
}

/// The disturbance torques; tables are read relative to `base`, and gravity gradient acts on J.
pub(super) fn disturbances(
    loc: &Locator,
    files: &[DisturbanceFile],
    base: &Path,
    inertia: &Matrix3<f64>,
) -> Result<Vec<Disturbance>, ScenarioError> {
    let mut disturbances = Vec::new();
    for (i, d) in files.iter().enumerate() {
        let f = |name: &str| format!("disturbance[{i}].{name}");
        let (model, known): (Arc<dyn TorqueModel>, bool) = match d {
            DisturbanceFile::Constant { torque, known } => {
                (Arc::new(ConstantTorque(vector(*torque))), *known)
            }
            DisturbanceFile::Harmonic {
                amplitude,
                period,
                phase_deg,
                known,
            } => (
                Arc::new(HarmonicTorque {
                    amplitude: vector(*amplitude),
                    period: positive(loc, &f("period"), *period)?,
                    phase: vector(*phase_deg) * std::f64::consts::PI / 180.0,
                }),
                *known,
            ),
            DisturbanceFile::Table {
                file,
                interpolation,
                known,
            } => {
                let interpolation = match interpolation {
                    InterpolationName::Hold => Interpolation::Hold,
                    InterpolationName::Linear => Interpolation::Linear,
                };
                let table = read_torque_table(&base.join(file), interpolation)
                    .map_err(|e| e.in_field(loc, &f("file")))?;
                (Arc::new(table), *known)
            }
            DisturbanceFile::Aerodynamic {
                orbit,
                density0,
                altitude0,
                scale_height,
                area,
                drag_coefficient,
                cp_offset,
                known,
            } => {
                let o = earth_orbit(loc, &f("orbit"), orbit)?;
                (
                    Arc::new(AerodynamicTorque {
                        orbit: Box::new(o),
                        density0: positive(loc, &f("density0"), *density0)?,
                        altitude0: *altitude0,
                        scale_height: positive(loc, &f("scale_height"), *scale_height)?,
                        earth_radius: 6.371e6,
                        earth_rate: lyra_controller::guidance::route::EARTH_RATE,
                        area: positive(loc, &f("area"), *area)?,
                        drag_coefficient: positive(loc, &f("drag_coefficient"), *drag_coefficient)?,
                        cp_offset: vector(*cp_offset),
                    }),
                    *known,
                )
            }
            DisturbanceFile::GravityGradient { orbit, known } => {
                let o = earth_orbit(loc, &f("orbit"), orbit)?;
                (
                    Arc::new(GravityGradient {
                        orbit: Box::new(o),
                        inertia: *inertia,
                        mu: MU_EARTH,
                    }),
                    *known,
                )
            }
        };
        disturbances.push(Disturbance { model, known });
    }
    Ok(disturbances)
}

/// Why a torque table was refused: the table's own line when the fault is in one.
#[derive(Debug)]
pub struct TableError {
    /// The table's path.
    pub file: String,
    /// 1-based line of the table, when the fault is in one.
    pub line: Option<usize>,
    /// What is wrong, with the value.
    pub message: String,
}

impl TableError {
    /// The error as the scenario's: it names the scenario field that points to the table, and
    /// the table's file and line.
    fn in_field(self, loc: &Locator, field: &str) -> ScenarioError {
        let place = match self.line {
            Some(l) => format!("{}:{l}", self.file),
            None => self.file,
        };
        loc.error(field, format!("{place}: {}", self.message))
    }
}

/// Read a torque table: CSV lines `t, m_x, m_y, m_z` (s, N·m), `#` comments and one optional
/// header line. Errors name the line.
pub fn read_torque_table(
    path: &Path,
    interpolation: Interpolation,
) -> Result<TabulatedTorque, TableError> {
    let error = |line: Option<usize>, message: String| TableError {
        file: path.display().to_string(),
        line,
        message,
    };
    let text =
        std::fs::read_to_string(path).map_err(|e| error(None, format!("cannot read: {e}")))?;
    let (mut times, mut torques, mut lines) = (Vec::new(), Vec::new(), Vec::new());
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let parsed: Result<Vec<f64>, _> = fields.iter().map(|s| s.parse::<f64>()).collect();
        match parsed {
            Err(_) if times.is_empty() && n == 0 => continue, // header
            Err(_) => return Err(error(Some(n + 1), format!("`{line}` is not four numbers"))),
            Ok(v) if v.len() != 4 => {
                return Err(error(
                    Some(n + 1),
                    format!("expected 4 columns (t, m_x, m_y, m_z), found {}", v.len()),
                ))
            }
            Ok(v) if v.iter().any(|x| !x.is_finite()) => {
                return Err(error(
                    Some(n + 1),
                    format!("`{line}` holds a non-finite number"),
                ))
            }
            Ok(v) => {
                times.push(v[0]);
                torques.push(Vector3::new(v[1], v[2], v[3]));
                lines.push(n + 1);
            }
        }
    }
    TabulatedTorque::new(times, torques, interpolation).map_err(|e| {
        // A sample out of order is on a line of its own.
        let line = match e {
            lyra_plant::env::torque::TableError::NotIncreasing { sample, .. } => {
                lines.get(sample.wrapping_sub(1)).copied()
            }
            _ => None,
        };
        error(line, e.to_string())
    })
}
