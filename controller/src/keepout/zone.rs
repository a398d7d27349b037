//! Keep-out zones on the unit sphere of directions: cones (sec. 2.4.1) and spherical ellipses
//! (sec. 2.4.4), each carrying the local cubic potential, fixed in inertial space or turning
//! uniformly about an inertial axis (a slowly moving Sun, say).
//!
//! Every zone has a normalised distance λ: λ < 0 inside the keep-out region, 0 on its boundary,
//! 1 on the edge of its influence region.
//!
//! | zone | λ |
//! |---|---|
//! | cone (h, α, β) | `(∠(n, h) − α)/(β − α)` |
//! | ellipse (F1, F2, A, B) | `(∠(n, F1) + ∠(n, F2) − A)/(B − A)` |
//!
//! and the potential is `f = H` for λ < 0, `H(1 − 3λ² + 2λ³)` on [0, 1], 0 beyond.

use crate::figure::Figure;
use arrayvec::ArrayString;
use core::f64::consts::PI;
use nalgebra::{Rotation3, Unit, Vector3};
#[cfg(not(feature = "std"))]
use num_traits::Float as _;
use thiserror::Error;

/// Why a zone is refused.
#[derive(Debug, Error, PartialEq)]
pub enum ZoneError {
    /// A direction of zero length.
    #[error("{field} {value:?} has zero length")]
    ZeroAxis {
        /// The direction's name.
        field: &'static str,
        /// Its value.
        value: [f64; 3],
    },
    /// A cone half-angle outside (0, π).
    #[error(
        "half-angle {v0} rad must be in (0, π)",
        v0 = Figure::of(.0),
    )]
    HalfAngle(f64),
    /// An influence radius not between the zone's size and π.
    #[error(
        "influence radius β = {beta} rad must exceed the half-angle α = {alpha} rad and be below π",
        alpha = Figure::of(.alpha),
        beta = Figure::of(.beta),
    )]
    Influence {
        /// α, rad.
        alpha: f64,
        /// β, rad.
        beta: f64,
    },
    /// Foci that coincide or are antipodal.
    #[error(
        "ellipse foci are {v0} rad apart: they must be neither coincident nor antipodal",
        v0 = Figure::of(.0),
    )]
    Foci(f64),
    /// An ellipse size not greater than the distance between its foci.
    #[error(
        "ellipse size A = {size} rad must exceed the distance between the foci, {focal} rad",
        size = Figure::of(.size),
        focal = Figure::of(.focal),
    )]
    Size {
        /// A, rad.
        size: f64,
        /// ∠(F1, F2), rad.
        focal: f64,
    },
    /// An ellipse influence size out of range.
    #[error(
        "ellipse influence B = {influence} rad must exceed A = {size} rad and be below 2π − ∠(F1, F2) = {limit} rad",
        size = Figure::of(.size),
        influence = Figure::of(.influence),
        limit = Figure::of(.limit),
    )]
    EllipseInfluence {
        /// A, rad.
        size: f64,
        /// B, rad.
        influence: f64,
        /// The largest B, rad.
        limit: f64,
    },
    /// A height that is not positive.
    #[error(
        "height H = {v0} must be positive",
        v0 = Figure::of(.0),
    )]
    Height(f64),
    /// A zone rotation that is not finite.
    #[error(
        "zone rotation rate {v0} rad/s must be finite",
        v0 = Figure::of(.0),
    )]
    Rate(f64),
    /// A name longer than a zone holds.
    #[error("zone name of {length} bytes is longer than the {ZONE_NAME_LEN} a zone holds")]
    NameLength {
        /// The name's length, bytes.
        length: usize,
    },
}

/// The longest zone name, bytes: a zone is a fixed-size value, so that a law's zones need no
/// allocation.
pub const ZONE_NAME_LEN: usize = 32;

fn unit(field: &'static str, v: Vector3<f64>) -> Result<Unit<Vector3<f64>>, ZoneError> {
    if !v.iter().all(|x| x.is_finite()) {
        return Err(ZoneError::ZeroAxis {
            field,
            value: v.into(),
        });
    }
    Unit::try_new(v, 1e-12).ok_or(ZoneError::ZeroAxis {
        field,
        value: v.into(),
    })
}

/// The angle between two unit vectors, rad, accurate near 0 and π.
pub fn angle_between(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

/// The shape of a zone, in inertial axes at t = 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Region {
    /// A circular cone of directions.
    Cone {
        /// Axis h, unit.
        axis: Unit<Vector3<f64>>,
        /// Half-angle α, rad.
        alpha: f64,
        /// Influence radius β > α, rad.
        beta: f64,
    },
    /// A spherical ellipse `{x : ∠(x, F1) + ∠(x, F2) ≤ A}` with influence out to the sum B.
    Ellipse {
        /// First focus, unit.
        focus1: Unit<Vector3<f64>>,
        /// Second focus, unit.
        focus2: Unit<Vector3<f64>>,
        /// Size A (sum of focal distances on the boundary), rad.
        size: f64,
        /// Influence size B > A, rad.
        influence: f64,
    },
}

impl Region {
    /// A validated cone: axis (any length > 0), half-angle α and influence radius β, rad.
    pub fn cone(axis: Vector3<f64>, alpha: f64, beta: f64) -> Result<Self, ZoneError> {
        let axis = unit("cone axis", axis)?;
        if !(alpha > 0.0 && alpha < PI) {
            return Err(ZoneError::HalfAngle(alpha));
        }
        if !(beta > alpha && beta < PI) {
            return Err(ZoneError::Influence { alpha, beta });
        }
        Ok(Region::Cone { axis, alpha, beta })
    }

    /// A validated spherical ellipse: foci, size A and influence size B, rad.
    pub fn ellipse(
        focus1: Vector3<f64>,
        focus2: Vector3<f64>,
        size: f64,
        influence: f64,
    ) -> Result<Self, ZoneError> {
        let focus1 = unit("ellipse focus1", focus1)?;
        let focus2 = unit("ellipse focus2", focus2)?;
        let focal = angle_between(&focus1, &focus2);
        if !(focal > 1e-9 && focal < PI - 1e-9) {
            return Err(ZoneError::Foci(focal));
        }
        if size.is_nan() || size <= focal {
            return Err(ZoneError::Size { size, focal });
        }
        let limit = 2.0 * PI - focal;
        if !(influence > size && influence < limit) {
            return Err(ZoneError::EllipseInfluence {
                size,
                influence,
                limit,
            });
        }
        Ok(Region::Ellipse {
            focus1,
            focus2,
            size,
            influence,
        })
    }

    /// The width of the influence ring in λ's denominator, rad (β − α, or B − A).
    pub fn width(&self) -> f64 {
        match *self {
            Region::Cone { alpha, beta, .. } => beta - alpha,
            Region::Ellipse {
                size, influence, ..
            } => influence - size,
        }
    }

    /// The region grown by `delta` (rad) all round, for a guarantee under a knowledge error: a
    /// cone's half-angle and influence radius each grow by δ; an ellipse's size and influence
    /// size by 2δ, which contains every direction within δ of it (a point p within δ of q has
    /// `d(p, f₁) + d(p, f₂) ≤ d(q, f₁) + d(q, f₂) + 2δ` by the triangle inequality). The
    /// influence band keeps its width for the cone and for the ellipse's size.
    pub fn inflated(&self, delta: f64) -> Result<Self, ZoneError> {
        match *self {
            Region::Cone { axis, alpha, beta } => {
                Region::cone(axis.into_inner(), alpha + delta, beta + delta)
            }
            Region::Ellipse {
                focus1,
                focus2,
                size,
                influence,
            } => Region::ellipse(
                focus1.into_inner(),
                focus2.into_inner(),
                size + 2.0 * delta,
                influence + 2.0 * delta,
            ),
        }
    }

    /// A cap (centre, radius) that contains the keep-out region, and one that contains the
    /// influence region. Exact for cones. For an ellipse the centre is the foci's midpoint and,
    /// by the spherical median formula `cos∠(x,m) = (cos θ1 + cos θ2)/(2 cos(d/2))` with
    /// `|θ1 − θ2| ≤ d`, every point with `θ1 + θ2 = S ≤ π` lies within S/2 of it; beyond π the
    /// triangle bound (S + d)/2 is used.
    pub fn bounding_caps(&self) -> (Unit<Vector3<f64>>, f64, f64) {
        match *self {
            Region::Cone { axis, alpha, beta } => (axis, alpha, beta),
            Region::Ellipse {
                focus1,
                focus2,
                size,
                influence,
            } => {
                let d = angle_between(&focus1, &focus2);
                let mid = Unit::new_normalize(focus1.into_inner() + focus2.into_inner());
                let radius = |s: f64| {
                    if s <= PI {
                        s / 2.0
                    } else {
                        ((s + d) / 2.0).min(PI)
                    }
                };
                (mid, radius(size), radius(influence))
            }
        }
    }

    /// True when the two regions' influence caps intersect (the caps of
    /// [`Region::bounding_caps`]); when false, no point is in both influence regions.
    pub fn influence_meets(&self, other: &Region) -> bool {
        let (ca, _, ra) = self.bounding_caps();
        let (cb, _, rb) = other.bounding_caps();
        angle_between(&ca, &cb) < ra + rb
    }

    /// The same region turned by `r`.
    pub fn rotated(&self, r: &Rotation3<f64>) -> Region {
        match *self {
            Region::Cone { axis, alpha, beta } => Region::Cone {
                axis: Unit::new_unchecked(r * axis.into_inner()),
                alpha,
                beta,
            },
            Region::Ellipse {
                focus1,
                focus2,
                size,
                influence,
            } => Region::Ellipse {
                focus1: Unit::new_unchecked(r * focus1.into_inner()),
                focus2: Unit::new_unchecked(r * focus2.into_inner()),
                size,
                influence,
            },
        }
    }

    /// λ at the inertial direction `x` (unit).
    pub fn lambda(&self, x: &Vector3<f64>) -> f64 {
        match self {
            Region::Cone { axis, alpha, beta } => (angle_between(x, axis) - alpha) / (beta - alpha),
            Region::Ellipse {
                focus1,
                focus2,
                size,
                influence,
            } => (angle_between(x, focus1) + angle_between(x, focus2) - size) / (influence - size),
        }
    }

    /// Signed angular margin of `x` from the keep-out boundary, rad, negative inside.
    ///
    /// Exact for a cone. For an ellipse it is `(θ1 + θ2 − A)/2`: a step δ changes each focal
    /// distance by at most δ, so this never exceeds the true distance to the boundary, outside
    /// or inside; it is exact on the major axis. A conservative figure with the right sign.
    pub fn margin(&self, x: &Vector3<f64>) -> f64 {
        match self {
            Region::Cone { axis, alpha, .. } => angle_between(x, axis) - alpha,
            Region::Ellipse {
                focus1,
                focus2,
                size,
                ..
            } => 0.5 * (angle_between(x, focus1) + angle_between(x, focus2) - size),
        }
    }

    /// True when `x` (unit) is in the closed keep-out region; cheaper than [`Region::margin`]
    /// for a cone (one dot product).
    pub fn contains(&self, x: &Vector3<f64>) -> bool {
        match self {
            Region::Cone { axis, alpha, .. } => x.dot(axis) >= alpha.cos(),
            Region::Ellipse { .. } => self.margin(x) <= 0.0,
        }
    }

    /// The inertial directions whose angles from `n` sum into λ (one for a cone, two for an
    /// ellipse), padded with `None`.
    pub fn directions(&self) -> [Option<Unit<Vector3<f64>>>; 2] {
        match *self {
            Region::Cone { axis, .. } => [Some(axis), None],
            Region::Ellipse { focus1, focus2, .. } => [Some(focus1), Some(focus2)],
        }
    }
}

/// `(f, df/dλ)` of the cubic potential with height `height` at λ.
pub fn cubic(height: f64, lambda: f64) -> (f64, f64) {
    if lambda < 0.0 {
        (height, 0.0)
    } else if lambda > 1.0 {
        (0.0, 0.0)
    } else {
        let l2 = lambda * lambda;
        (
            height * (1.0 - 3.0 * l2 + 2.0 * l2 * lambda),
            height * (6.0 * l2 - 6.0 * lambda),
        )
    }
}

/// A uniform rotation of a zone about an inertial axis: its geometry at time t is
/// `R(axis, rate·t)` applied to the geometry at t = 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ZoneMotion {
    /// Rotation axis, unit, inertial.
    pub axis: Unit<Vector3<f64>>,
    /// Rotation rate, rad/s.
    pub rate: f64,
}

impl ZoneMotion {
    /// A validated motion.
    pub fn new(axis: Vector3<f64>, rate: f64) -> Result<Self, ZoneError> {
        if !rate.is_finite() {
            return Err(ZoneError::Rate(rate));
        }
        Ok(Self {
            axis: unit("motion axis", axis)?,
            rate,
        })
    }

    /// The rotation at time t, s.
    pub fn at(&self, t: f64) -> Rotation3<f64> {
        Rotation3::from_axis_angle(&self.axis, self.rate * t)
    }
}

/// A keep-out zone: a region, its potential height and, optionally, its motion.
#[derive(Clone, Debug, PartialEq)]
pub struct Zone {
    /// A name for outputs (`margin_<name>`).
    pub name: ArrayString<ZONE_NAME_LEN>,
    /// The region at t = 0.
    pub region: Region,
    /// Height H > 0 of the potential inside.
    pub height: f64,
    /// None for a zone fixed in inertial space.
    pub motion: Option<ZoneMotion>,
}

/// The potential of one zone at one instant, seen from the body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ZoneTerm {
    /// λ.
    pub lambda: f64,
    /// f(λ).
    pub f: f64,
    /// df/dλ.
    pub df: f64,
    /// u, body axes, with `dλ/dt = (ω, u) + ∂λ/∂t`, 1/rad.
    pub u: Vector3<f64>,
    /// ∂λ/∂t from the zone's own motion, 1/s.
    pub dlambda_dt: f64,
}

impl Zone {
    /// A validated zone.
    pub fn new(
        name: &str,
        region: Region,
        height: f64,
        motion: Option<ZoneMotion>,
    ) -> Result<Self, ZoneError> {
        if !(height.is_finite() && height > 0.0) {
            return Err(ZoneError::Height(height));
        }
        let name =
            ArrayString::from(name).map_err(|_| ZoneError::NameLength { length: name.len() })?;
        Ok(Self {
            name,
            region,
            height,
            motion,
        })
    }

    /// The region at time t, s.
    pub fn region_at(&self, t: f64) -> Region {
        match &self.motion {
            None => self.region,
            Some(m) => self.region.rotated(&m.at(t)),
        }
    }

    /// The zone's term for the body axis `n` (body axes, unit) at time t, with `to_body` taking
    /// inertial vectors to body axes (D).
    ///
    /// With `d(Dh)/dt = −ω × Dh + Dḣ`, `d∠(n, Dh)/dt = (ω, Dh × n)/sin∠ − (n, Dḣ)/sin∠`, so each
    /// direction contributes `(Dh × n)/sin∠` to u and `−(n, Dḣ)/sin∠` to ∂λ/∂t, both divided
    /// by the ring width.
    pub fn term(
        &self,
        n: &Vector3<f64>,
        t: f64,
        to_body: impl Fn(&Vector3<f64>) -> Vector3<f64>,
    ) -> ZoneTerm {
        let region = self.region_at(t);
        let width = region.width();
        let mut sum = 0.0;
        let mut u = Vector3::zeros();
        let mut dlambda_dt = 0.0;
        for dir in region.directions().into_iter().flatten() {
            let dh = to_body(&dir);
            let cross = dh.cross(n);
            let sin = cross.norm();
            sum += sin.atan2(n.dot(&dh));
            if sin > 1e-300 {
                u += cross / sin;
                if let Some(m) = &self.motion {
                    let hdot = m.axis.cross(&dir) * m.rate;
                    dlambda_dt -= n.dot(&to_body(&hdot)) / sin;
                }
            }
        }
        let offset = match region {
            Region::Cone { alpha, .. } => alpha,
            Region::Ellipse { size, .. } => size,
        };
        let lambda = (sum - offset) / width;
        let (f, df) = cubic(self.height, lambda);
        ZoneTerm {
            lambda,
            f,
            df,
            u: u / width,
            dlambda_dt: dlambda_dt / width,
        }
    }
}

#[cfg(test)]
mod tests;
