//! Solar radiation pressure on flat panels: the exact model (4.1) for simulation and the
//! two-panel small-angle model (4.4) for planning.
//!
//! Everything here is in body axes. `sun` is the unit vector from the spacecraft to the Sun.
//! Panels are two-sided with the same optical coefficients on both faces: a panel lit from
//! behind acts through its back face (normal −n), and one seen edge-on feels nothing.

use crate::figure::Figure;
use nalgebra::Vector3;
use thiserror::Error;

/// The solar flux at 1 AU used by the seed, Φ0, W/m².
pub const SOLAR_FLUX: f64 = 1367.0;
/// The speed of light, m/s.
pub const SPEED_OF_LIGHT: f64 = 299_792_458.0;

/// A flat panel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Panel {
    /// Area S, m².
    pub area: f64,
    /// Centre of pressure relative to the centre of mass, R, body axes, m.
    pub centre: Vector3<f64>,
    /// Unit normal n of the front face, body axes.
    pub normal: Vector3<f64>,
    /// Reflection coefficient α (the reflected fraction), in [0, 1].
    pub reflectivity: f64,
    /// Specular fraction μ of the reflected light, in [0, 1].
    pub specular: f64,
}

/// Why a panel is refused.
#[derive(Debug, Error, PartialEq)]
pub enum PanelError {
    /// A coefficient outside [0, 1].
    #[error(
        "{field} = {value} must be in [0, 1]",
        value = Figure::of(.value),
    )]
    Coefficient {
        /// Which coefficient.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// A normal that is zero or not of unit length.
    #[error(
        "normal {0:?} must be a unit vector (length {v1}; 1 ± 0.01 is normalised)",
        v1 = Figure::of(.1),
    )]
    Normal([f64; 3], f64),
    /// A non-positive or non-finite area, or a non-finite centre.
    #[error(
        "{field} = {value} must be finite{and_positive}",
        and_positive = if *.field == "area" { " and positive" } else { "" },
        value = Figure::of(.value),
    )]
    Value {
        /// Which number.
        field: &'static str,
        /// Its value.
        value: f64,
    },
}

impl Panel {
    /// A checked panel. Normals within 1 % of unit length are normalised (the seed prints
    /// them to three digits: (0.075, 0.075, 0.996) has length 1.0016); others are refused.
    pub fn new(
        area: f64,
        centre: Vector3<f64>,
        normal: Vector3<f64>,
        reflectivity: f64,
        specular: f64,
    ) -> Result<Self, PanelError> {
        if !(area.is_finite() && area > 0.0) {
            return Err(PanelError::Value {
                field: "area",
                value: area,
            });
        }
        if let Some(v) = centre.iter().find(|v| !v.is_finite()) {
            return Err(PanelError::Value {
                field: "centre",
                value: *v,
            });
        }
        for (field, value) in [("reflectivity", reflectivity), ("specular", specular)] {
            if !(0.0..=1.0).contains(&value) {
                return Err(PanelError::Coefficient { field, value });
            }
        }
        let length = normal.norm();
        if !(length - 1.0).abs().le(&0.01) {
            return Err(PanelError::Normal([normal.x, normal.y, normal.z], length));
        }
        Ok(Self {
            area,
            centre,
            normal: normal / length,
            reflectivity,
            specular,
        })
    }

    /// The exact torque (4.1) on this panel, N·m, for the Sun along `sun` and a flux scale
    /// `pressure` = Φ/c (N/m²; zero in shadow):
    /// `M = −S P (s, n) R × ((1−α) s + 2αμ(s, n) n + α(1−μ)(s + ⅔ n))` with the lit face's n.
    pub fn torque(&self, sun: &Vector3<f64>, pressure: f64) -> Vector3<f64> {
        let c = sun.dot(&self.normal);
        let (c, n) = if c >= 0.0 {
            (c, self.normal)
        } else {
            (-c, -self.normal)
        };
        let (a, m) = (self.reflectivity, self.specular);
        let force_shape =
            sun * (1.0 - a) + n * (2.0 * a * m * c) + (sun + n * (2.0 / 3.0)) * (a * (1.0 - m));
        self.centre.cross(&force_shape) * (-self.area * pressure * c)
    }
}

/// The total exact torque (4.1) over all panels, N·m.
pub fn exact_torque(panels: &[Panel], sun: &Vector3<f64>, pressure: f64) -> Vector3<f64> {
    panels
        .iter()
        .fold(Vector3::zeros(), |acc, p| acc + p.torque(sun, pressure))
}

/// The small-angle two-panel model (4.4): `M_s ≈ p × s + q` for the Sun within small angles
/// of both normals, with `R = (R1+R2)/2`, `ρ = (R1−R2)/2`, `n = (n1+n2)/2`, `ν = (n1−n2)/2`,
/// `a = −S P(1−αμ)`, `b = −S(2P/3)α(1−μ)`, `d = −2SPαμ`, `p = 2aR` and
/// `q = 2(b+d)(R × n + ρ × ν)`. Exact at (s, nᵢ) = 1; the error is of second order in the
/// angles between s and the normals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoPanelModel {
    /// p, N·m per unit Sun vector, body axes.
    pub p: Vector3<f64>,
    /// q, N·m, body axes.
    pub q: Vector3<f64>,
    /// The mean normal n = (n1+n2)/2 (not unit), body axes.
    pub mean_normal: Vector3<f64>,
}

/// Why (4.4) cannot be built.
#[derive(Debug, Error, PartialEq)]
pub enum TwoPanelError {
    /// (4.4) needs exactly two panels.
    #[error("the simplified model (4.4) needs exactly two panels, got {0}")]
    Count(usize),
    /// (4.4) assumes the panels share S, α and μ.
    #[error("the simplified model (4.4) needs panels of equal area and optical coefficients")]
    Unequal,
}

impl TwoPanelModel {
    /// (4.4) for two panels of equal area and coefficients, at flux scale `pressure` (N/m²).
    pub fn new(panels: &[Panel], pressure: f64) -> Result<Self, TwoPanelError> {
        let [p1, p2] = panels else {
            return Err(TwoPanelError::Count(panels.len()));
        };
        if p1.area != p2.area || p1.reflectivity != p2.reflectivity || p1.specular != p2.specular {
            return Err(TwoPanelError::Unequal);
        }
        let (s, al, mu) = (p1.area, p1.reflectivity, p1.specular);
        let a = -s * pressure * (1.0 - al * mu);
        let b = -s * (2.0 * pressure / 3.0) * al * (1.0 - mu);
        let d = -2.0 * s * pressure * al * mu;
        let r = (p1.centre + p2.centre) / 2.0;
        let rho = (p1.centre - p2.centre) / 2.0;
        let n = (p1.normal + p2.normal) / 2.0;
        let nu = (p1.normal - p2.normal) / 2.0;
        Ok(Self {
            p: r * (2.0 * a),
            q: (r.cross(&n) + rho.cross(&nu)) * (2.0 * (b + d)),
            mean_normal: n,
        })
    }

    /// `p × s + q`, N·m.
    pub fn torque(&self, sun: &Vector3<f64>) -> Vector3<f64> {
        self.p.cross(sun) + self.q
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    fn pressure() -> f64 {
        SOLAR_FLUX / SPEED_OF_LIGHT
    }

    fn worked_example(tilt: f64) -> [Panel; 2] {
        let n1 = Vector3::new(tilt, tilt, 1.0).normalize();
        let n2 = Vector3::new(-tilt, -tilt, 1.0).normalize();
        [
            Panel::new(1.5, Vector3::new(0.0, 0.75, 0.15), n1, 0.1, 0.5).unwrap(),
            Panel::new(1.5, Vector3::new(0.0, -0.85, 0.15), n2, 0.1, 0.5).unwrap(),
        ]
    }

    /// (4.4) against (4.1) with every small angle (panel tilts, Sun off the normal) scaled by
    /// ε: the error falls fourfold per halving (second order), and vanishes at ε = 0.
    #[test]
    fn simplified_model_matches_the_exact_one_to_second_order() {
        let error = |eps: f64| {
            let panels = worked_example(0.075 * eps);
            let model = TwoPanelModel::new(&panels, pressure()).unwrap();
            let sun = Rotation3::from_axis_angle(
                &nalgebra::Unit::new_normalize(Vector3::new(1.0, -0.4, 0.0)),
                0.17 * eps,
            ) * Vector3::z();
            (exact_torque(&panels, &sun, pressure()) - model.torque(&sun)).norm()
        };
        assert!(error(0.0) < 1e-20);
        let mut previous = error(1.0);
        for k in 1..6 {
            let e = error(0.5f64.powi(k));
            let ratio = previous / e;
            assert!((ratio - 4.0).abs() < 0.15, "halving {k}: ratio {ratio}");
            previous = e;
        }
    }

    /// The physics of (4.1): a fully absorbing panel pushes along −s, a perfect mirror along
    /// −n with twice the absorbed momentum at normal incidence; the back face acts like the
    /// front; a panel at the centre of mass gives no torque.
    #[test]
    fn exact_model_forces_are_the_radiation_pressure_ones() {
        let r = Vector3::new(0.0, 1.0, 0.0);
        let sun = Vector3::new(0.6, 0.0, 0.8);
        let black = Panel::new(2.0, r, Vector3::z(), 0.0, 0.0).unwrap();
        // Force −S P (s·n) s → torque R × that.
        let expected = r.cross(&(sun * (-2.0 * pressure() * 0.8)));
        assert!((black.torque(&sun, pressure()) - expected).norm() < 1e-15);
        let mirror = Panel::new(2.0, r, Vector3::z(), 1.0, 1.0).unwrap();
        let expected = r.cross(&(Vector3::z() * (-2.0 * pressure() * 2.0 * 0.8 * 0.8)));
        assert!((mirror.torque(&sun, pressure()) - expected).norm() < 1e-15);
        let back = Vector3::new(0.6, 0.0, -0.8);
        let flipped = Panel::new(2.0, r, -Vector3::z(), 0.3, 0.4).unwrap();
        let front = Panel::new(2.0, r, Vector3::z(), 0.3, 0.4).unwrap();
        assert!(
            (front.torque(&back, pressure()) - flipped.torque(&back, pressure())).norm() < 1e-15
        );
        let centred = Panel::new(2.0, Vector3::zeros(), Vector3::z(), 0.3, 0.4).unwrap();
        assert_eq!(centred.torque(&sun, pressure()), Vector3::zeros());
    }

    #[test]
    fn bad_panels_are_refused() {
        let (r, n) = (Vector3::zeros(), Vector3::z());
        assert!(matches!(
            Panel::new(1.0, r, n, 1.2, 0.5),
            Err(PanelError::Coefficient {
                field: "reflectivity",
                ..
            })
        ));
        assert!(matches!(
            Panel::new(1.0, r, n, 0.1, -0.1),
            Err(PanelError::Coefficient {
                field: "specular",
                ..
            })
        ));
        assert!(Panel::new(1.0, r, n, f64::NAN, 0.5).is_err());
        assert!(matches!(
            Panel::new(1.0, r, Vector3::zeros(), 0.1, 0.5),
            Err(PanelError::Normal(..))
        ));
        assert!(matches!(
            Panel::new(1.0, r, n * 1.1, 0.1, 0.5),
            Err(PanelError::Normal(..))
        ));
        assert!(matches!(
            Panel::new(1.0, r, Vector3::new(f64::NAN, 0.0, 1.0), 0.1, 0.5),
            Err(PanelError::Normal(..))
        ));
        assert!(Panel::new(0.0, r, n, 0.1, 0.5).is_err());
        let p = Panel::new(1.0, r, n, 0.1, 0.5).unwrap();
        assert_eq!(TwoPanelModel::new(&[p], 1.0), Err(TwoPanelError::Count(1)));
    }
}
