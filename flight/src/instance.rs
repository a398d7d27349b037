//! A flight instance: the configuration validated once into lyra-controller's own types, and
//! the step that the simulator takes too ([`ControllerStep::sample`], fed by the
//! [`Estimator`] when the MEKF is on, as `lyra-sim`'s loop feeds it).

use crate::config::*;
use crate::io::*;
use core::ffi::CStr;
use lyra_controller::estimator::{Estimator, TrackerSample, KEPT_INTERVALS};
use lyra_controller::guidance::profiles::AxisProfile;
use lyra_controller::guidance::ReferenceGenerator;
use lyra_controller::keepout::saddle::Antipode;
use lyra_controller::keepout::zone::Zone;
use lyra_controller::keepout::{Escape, GradientSign, KeepOutLaw, Region, Saddle, ZoneMotion};
use lyra_controller::mekf::{Estimate, GyroNoise, Mekf};
use lyra_controller::step::{ControllerStep, Guidance, LawSample};
use lyra_controller::{
    Attitude, BodyState, MinimumTorque, Reference, ThreeAxisLaw, Unwinding, Wheel, WheelArray,
};
use nalgebra::{Matrix3, Unit, Vector3};

/// Marks a state that `lyra_flight_init` built (a guard against stepping raw memory).
pub(crate) const MAGIC: u64 = 0x4c59_5241_464c_5431; // "LYRAFLT1"

/// A configuration or measurement error: its code, field and element.
pub(crate) type Refusal = LyraFlightStatus;

fn config_error(field: &'static CStr, index: i32) -> Refusal {
    LyraFlightStatus::error(LYRA_FLIGHT_INVALID_CONFIG, field, index)
}

fn measurement_error(field: &'static CStr, index: i32) -> Refusal {
    LyraFlightStatus::error(LYRA_FLIGHT_INVALID_MEASUREMENT, field, index)
}

fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// A 3×3 matrix from its rows, element by element (`from_row_slice` would carry a length
/// assertion into the flight build).
fn row_major(m: &[f64; 9]) -> Matrix3<f64> {
    Matrix3::new(m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8])
}

/// `Ok` when `ok`, else the config error naming `field`.
fn require(ok: bool, field: &'static CStr) -> Result<(), Refusal> {
    if ok {
        Ok(())
    } else {
        Err(config_error(field, -1))
    }
}

fn positive(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

fn vector(v: &[f64; 3]) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

fn unit(v: &[f64; 3], field: &'static CStr, index: i32) -> Result<Unit<Vector3<f64>>, Refusal> {
    if !finite(v) {
        return Err(config_error(field, index));
    }
    Unit::try_new(vector(v), 1e-12).ok_or(config_error(field, index))
}

fn attitude(q: &[f64; 4], field: &'static CStr) -> Result<Attitude, Refusal> {
    Attitude::from_scalar_first(*q).ok_or(config_error(field, -1))
}

/// The three-axis reference as a generator.
#[derive(Clone, Copy, Debug)]
enum Tracked {
    Fixed(Reference),
    Profile(AxisProfile),
}

impl Tracked {
    fn generator(&self) -> &dyn ReferenceGenerator {
        match self {
            Tracked::Fixed(r) => r,
            Tracked::Profile(p) => p,
        }
    }
}

/// What the instance steers by. The keep-out law is much the larger; an instance holds one, in
/// memory of fixed size, so the sizes' difference costs nothing (and boxing needs an allocator).
#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)]
enum Control {
    Track {
        law: ThreeAxisLaw,
        reference: Tracked,
    },
    KeepOut(KeepOutLaw),
}

/// A validated instance, living in the caller's `LyraFlightState`. `#[repr(C)]` puts `magic`
/// at its first word, where `lyra_flight_step` looks for it.
#[derive(Clone, Debug)]
#[repr(C)]
pub(crate) struct Instance {
    /// [`MAGIC`] once built.
    pub(crate) magic: u64,
    inertia: Matrix3<f64>,
    period: f64,
    wheels: WheelArray,
    control: Control,
    estimator: Option<Estimator<KEPT_INTERVALS>>,
}

impl Instance {
    /// Validate `c` whole and build the instance, or name the first field that fails.
    pub(crate) fn build(c: &LyraFlightConfig) -> Result<Self, Refusal> {
        if !finite(&c.inertia) {
            return Err(config_error(c"inertia", -1));
        }
        let inertia = row_major(&c.inertia);
        lyra_controller::inertia::validate(&inertia).map_err(|_| config_error(c"inertia", -1))?;
        if !positive(c.period) {
            return Err(config_error(c"period", -1));
        }
        let wheels = wheels(c)?;
        let control = match c.law {
            LYRA_FLIGHT_LAW_QUATERNION | LYRA_FLIGHT_LAW_DCM | LYRA_FLIGHT_LAW_MRP => {
                Control::Track {
                    law: three_axis_law(c)?,
                    reference: reference(&c.reference)?,
                }
            }
            LYRA_FLIGHT_LAW_KEEPOUT => Control::KeepOut(keepout_law(&c.keepout)?),
            _ => return Err(config_error(c"law", -1)),
        };
        let estimator = match c.estimator.kind {
            LYRA_FLIGHT_KNOWLEDGE_GIVEN => None,
            LYRA_FLIGHT_KNOWLEDGE_MEKF => Some(estimator(&c.estimator)?),
            _ => return Err(config_error(c"estimator.kind", -1)),
        };
        Ok(Self {
            magic: MAGIC,
            inertia,
            period: c.period,
            wheels,
            control,
            estimator,
        })
    }

    /// One control sample at time `t`: the estimator takes the step's sensor samples (MEKF),
    /// then the controller's sample step gives the wheel commands.
    pub(crate) fn step(
        &mut self,
        m: &LyraFlightMeasurements,
        t: f64,
        out: &mut LyraFlightCommands,
    ) -> Result<(), Refusal> {
        // The array holds at most LYRA_FLIGHT_MAX_WHEELS wheels, so both slices are whole.
        let n = self.wheels.len();
        let momenta = m.wheel_momentum.get(..n).unwrap_or(&[]);
        check_measurements(m, t, momenta, self.estimator.is_some())?;
        let h = self.wheels.body_momentum(momenta);
        let mut flags = 0;
        let seen = match &mut self.estimator {
            None => BodyState {
                attitude: Attitude::from_scalar_first(m.q).ok_or(measurement_error(c"q", -1))?,
                w: vector(&m.w),
                h,
            },
            Some(estimator) => {
                let before = estimator.counts();
                take_sensor_samples(estimator, m);
                let counts = estimator.counts();
                if counts.taken == 0 {
                    flags |= LYRA_FLIGHT_ESTIMATOR_NO_FIX;
                }
                if counts.refused > before.refused || counts.gyro_refused > before.gyro_refused {
                    flags |= LYRA_FLIGHT_ESTIMATOR_REFUSED;
                }
                let e = estimator.estimate();
                out.bias_est = e.bias.into();
                out.attitude_sigma = e.attitude_sigma().into();
                estimator.seen(h)
            }
        };
        let guidance = match &self.control {
            Control::Track { law, reference } => Guidance::track(law, reference.generator()),
            Control::KeepOut(law) => Guidance::KeepOut(law),
        };
        let step = ControllerStep {
            guidance,
            inertia: &self.inertia,
            wheels: &self.wheels,
            hold: self.period,
        };
        let mut rates = [0.0; LYRA_FLIGHT_MAX_WHEELS];
        let m_known = vector(&m.m_known);
        let wheel_rates = rates.get_mut(..n).unwrap_or(&mut []);
        let (law, real) = step.sample(t, &seen, momenta, &m_known, wheel_rates);
        // A state so far from any physical one that the law's torque overflows (a rate of
        // 1e155 rad/s) gives no command: the step refuses the rate it was given.
        if !(real.hdot.iter().all(|v| v.is_finite()) && rates.iter().all(|v| v.is_finite())) {
            let field = if self.estimator.is_some() {
                c"gyro"
            } else {
                c"w"
            };
            return Err(measurement_error(field, -1));
        }
        out.wheel_torque = rates;
        out.hdot = real.hdot.into();
        out.m_ctrl = (*law.m_ctrl()).into();
        if real.saturation.torque {
            flags |= LYRA_FLIGHT_TORQUE_SATURATED;
        }
        if real.saturation.momentum {
            flags |= LYRA_FLIGHT_MOMENTUM_SATURATED;
        }
        match (&law, &self.control) {
            (LawSample::Track(torque), Control::Track { law, .. }) => {
                let d = law.diagnose(torque, &self.inertia);
                out.lyapunov = d.lyapunov;
                out.err_angle = d.err_angle;
                out.keepout_margin = f64::NAN;
            }
            (LawSample::KeepOut(k), Control::KeepOut(plan)) => {
                out.lyapunov = k.lyapunov;
                out.err_angle = k.err_angle;
                out.keepout_margin = plan
                    .zones
                    .iter()
                    .map(|z| z.region_at(t).margin(&k.axis_inertial))
                    .fold(f64::INFINITY, f64::min);
                if k.near_saddle.is_some() {
                    flags |= LYRA_FLIGHT_NEAR_SADDLE;
                }
            }
            _ => {}
        }
        out.flags = flags;
        out.q_est = seen.attitude.scalar_first();
        out.w_est = seen.w.into();
        Ok(())
    }
}

/// Every number the step reads is finite, and the counts fit their arrays.
fn check_measurements(
    m: &LyraFlightMeasurements,
    t: f64,
    momenta: &[f64],
    mekf: bool,
) -> Result<(), Refusal> {
    if !t.is_finite() {
        return Err(measurement_error(c"t", -1));
    }
    if let Some(i) = momenta.iter().position(|h| !h.is_finite()) {
        return Err(measurement_error(c"wheel_momentum", i as i32));
    }
    if !finite(&m.m_known) {
        return Err(measurement_error(c"m_known", -1));
    }
    if !mekf {
        if !finite(&m.w) {
            return Err(measurement_error(c"w", -1));
        }
        return Ok(());
    }
    if m.gyro_count as usize > LYRA_FLIGHT_MAX_GYRO_SAMPLES {
        return Err(measurement_error(c"gyro_count", -1));
    }
    if m.tracker_count as usize > LYRA_FLIGHT_MAX_TRACKER_SAMPLES {
        return Err(measurement_error(c"tracker_count", -1));
    }
    let mut last = f64::NEG_INFINITY;
    for (i, g) in m.gyro.iter().take(m.gyro_count as usize).enumerate() {
        if !(g.t.is_finite() && finite(&g.rate)) || g.t < last {
            return Err(measurement_error(c"gyro", i as i32));
        }
        last = g.t;
    }
    for (i, s) in m.trackers.iter().take(m.tracker_count as usize).enumerate() {
        let ok = s.epoch.is_finite()
            && s.arrival.is_finite()
            && s.arrival >= s.epoch
            && finite(&s.covariance)
            && (s.valid == 0 || Attitude::from_scalar_first(s.q).is_some());
        if !ok {
            return Err(measurement_error(c"trackers", i as i32));
        }
    }
    Ok(())
}

/// The step's tracker samples wait in the estimator's queue; then each gyro sample, in time
/// order, takes those that have arrived by its time (the order of `lyra-sim`'s loop).
fn take_sensor_samples(estimator: &mut Estimator<KEPT_INTERVALS>, m: &LyraFlightMeasurements) {
    for s in m.trackers.iter().take(m.tracker_count as usize) {
        let sample = TrackerSample {
            tracker: s.tracker as usize,
            epoch: s.epoch,
            arrival: s.arrival,
            attitude: if s.valid != 0 {
                Attitude::from_scalar_first(s.q)
            } else {
                None
            },
            covariance: row_major(&s.covariance),
        };
        // A full queue drops the sample; the estimator's counts do not see it, so the flag does.
        let _ = estimator.receive(sample);
    }
    for g in m.gyro.iter().take(m.gyro_count as usize) {
        estimator.gyro_sample(g.t, vector(&g.rate), |_| {});
    }
}

fn wheels(c: &LyraFlightConfig) -> Result<WheelArray, Refusal> {
    let count = c.wheel_count as usize;
    if !(3..=LYRA_FLIGHT_MAX_WHEELS).contains(&count) {
        return Err(config_error(c"wheel_count", -1));
    }
    let mut wheels = [Wheel {
        axis: Vector3::zeros(),
        axial_inertia: 1.0,
        max_torque: f64::INFINITY,
        max_momentum: f64::INFINITY,
    }; LYRA_FLIGHT_MAX_WHEELS];
    for (i, (w, given)) in wheels.iter_mut().zip(&c.wheels).take(count).enumerate() {
        let index = i as i32;
        if !finite(&given.axis) {
            return Err(config_error(c"wheels.axis", index));
        }
        for (value, field) in [
            (given.axial_inertia, c"wheels.axial_inertia"),
            (given.max_torque, c"wheels.max_torque"),
            (given.max_momentum, c"wheels.max_momentum"),
        ] {
            if value.is_nan() || value <= 0.0 {
                return Err(config_error(field, index));
            }
        }
        if !given.axial_inertia.is_finite() {
            return Err(config_error(c"wheels.axial_inertia", index));
        }
        *w = Wheel {
            axis: vector(&given.axis),
            axial_inertia: given.axial_inertia,
            max_torque: given.max_torque,
            max_momentum: given.max_momentum,
        };
    }
    let minimum = match c.min_torque_kind {
        LYRA_FLIGHT_MIN_TORQUE_NONE => MinimumTorque::None,
        LYRA_FLIGHT_MIN_TORQUE_DEAD_BAND => MinimumTorque::DeadBand(c.min_torque),
        LYRA_FLIGHT_MIN_TORQUE_QUANTUM => MinimumTorque::Quantum(c.min_torque),
        _ => return Err(config_error(c"min_torque_kind", -1)),
    };
    let given = wheels.get(..count).unwrap_or(&[]);
    WheelArray::new(given, c.body_torque_limit, minimum).map_err(|e| match e {
        lyra_controller::wheels::WheelError::ZeroAxis { index, .. } => {
            config_error(c"wheels.axis", index as i32)
        }
        lyra_controller::wheels::WheelError::BadArrayLimit {
            field: "min_torque",
            ..
        } => config_error(c"min_torque", -1),
        lyra_controller::wheels::WheelError::BadArrayLimit { .. } => {
            config_error(c"body_torque_limit", -1)
        }
        _ => config_error(c"wheels", -1),
    })
}

fn three_axis_law(c: &LyraFlightConfig) -> Result<ThreeAxisLaw, Refusal> {
    let law = match c.law {
        LYRA_FLIGHT_LAW_QUATERNION => ThreeAxisLaw::Quaternion {
            k_q: c.k_q,
            k_w: c.k_w,
            unwinding: match c.unwinding {
                LYRA_FLIGHT_UNWINDING_NONE => Unwinding::None,
                LYRA_FLIGHT_UNWINDING_SIGN_Q0 => Unwinding::SignQ0,
                LYRA_FLIGHT_UNWINDING_POSITIVE_SCALAR => Unwinding::PositiveScalar,
                _ => return Err(config_error(c"unwinding", -1)),
            },
        },
        LYRA_FLIGHT_LAW_DCM => ThreeAxisLaw::Dcm {
            k_a: c.k_a,
            k_w: c.k_w,
        },
        _ => ThreeAxisLaw::Mrp { k: c.k, p: c.p },
    };
    law.checked().map_err(|e| {
        config_error(
            match e.gain {
                "k_q" => c"k_q",
                "k_a" => c"k_a",
                "k" => c"k",
                "p" => c"p",
                _ => c"k_w",
            },
            -1,
        )
    })
}

fn reference(r: &LyraFlightReference) -> Result<Tracked, Refusal> {
    match r.kind {
        LYRA_FLIGHT_REFERENCE_FIXED => {
            if !finite(&r.w) {
                return Err(config_error(c"reference.w", -1));
            }
            if !finite(&r.dw) {
                return Err(config_error(c"reference.dw", -1));
            }
            Ok(Tracked::Fixed(Reference {
                attitude: attitude(&r.q, c"reference.q")?,
                w: vector(&r.w),
                dw: vector(&r.dw),
            }))
        }
        LYRA_FLIGHT_REFERENCE_AXIS_PROFILE => {
            if !(r.rate.is_finite() && r.amplitude.is_finite()) {
                return Err(config_error(c"reference.rate", -1));
            }
            if r.amplitude != 0.0 && !positive(r.period) {
                return Err(config_error(c"reference.period", -1));
            }
            Ok(Tracked::Profile(AxisProfile {
                initial: attitude(&r.q, c"reference.q")?,
                axis: unit(&r.axis, c"reference.axis", -1)?,
                rate: r.rate,
                amplitude: r.amplitude,
                period: r.period,
            }))
        }
        _ => Err(config_error(c"reference.kind", -1)),
    }
}

/// Zone names as a loaded law holds them (they appear in no output of the flight build).
const ZONE_NAMES: [&str; LYRA_FLIGHT_MAX_ZONES] = ["z1", "z2", "z3", "z4", "z5", "z6", "z7", "z8"];

fn keepout_law(k: &LyraFlightKeepOut) -> Result<KeepOutLaw, Refusal> {
    require(positive(k.k_r), c"keepout.k_r")?;
    require(positive(k.k_w), c"keepout.k_w")?;
    let count = k.zone_count as usize;
    require(count <= LYRA_FLIGHT_MAX_ZONES, c"keepout.zone_count")?;
    let mut law = KeepOutLaw {
        k_r: k.k_r,
        k_w: k.k_w,
        body_axis: unit(&k.body_axis, c"keepout.body_axis", -1)?,
        target: unit(&k.target, c"keepout.target", -1)?,
        zones: Default::default(),
        escape: None,
        gradient_sign: GradientSign::Derived,
    };
    for (i, (z, name)) in k.zones.iter().zip(ZONE_NAMES).take(count).enumerate() {
        let bad = || config_error(c"keepout.zones", i as i32);
        let region = match z.kind {
            LYRA_FLIGHT_ZONE_CONE => Region::cone(vector(&z.axis), z.size, z.influence),
            LYRA_FLIGHT_ZONE_ELLIPSE => {
                Region::ellipse(vector(&z.axis), vector(&z.focus2), z.size, z.influence)
            }
            _ => return Err(bad()),
        }
        .map_err(|_| bad())?;
        let motion = if z.moving != 0 {
            Some(ZoneMotion::new(vector(&z.motion_axis), z.motion_rate).map_err(|_| bad())?)
        } else {
            None
        };
        let zone = Zone::new(name, region, z.height, motion).map_err(|_| bad())?;
        law.zones.try_push(zone).map_err(|_| bad())?;
    }
    if k.escape == 0 {
        return Ok(law);
    }
    require(positive(k.escape_torque), c"keepout.escape_torque")?;
    require(positive(k.escape_radius), c"keepout.escape_radius")?;
    require(!k.escape_gate.is_nan(), c"keepout.escape_gate")?;
    let saddles = k.saddle_count as usize;
    require(saddles <= LYRA_FLIGHT_MAX_SADDLES, c"keepout.saddle_count")?;
    let mut escape = Escape {
        max_torque: k.escape_torque,
        radius: k.escape_radius,
        saddles: Default::default(),
        gate: k.escape_gate,
        antipode: None,
    };
    for (i, s) in k.saddles.iter().take(saddles).enumerate() {
        let zone = law
            .zones
            .get(s.zone as usize)
            .ok_or(config_error(c"keepout.saddles", i as i32))?;
        if !s.potential.is_finite() {
            return Err(config_error(c"keepout.saddles", i as i32));
        }
        let saddle = Saddle {
            direction: unit(&s.direction, c"keepout.saddles", i as i32)?,
            zone: s.zone as usize,
            stable: s.stable != 0,
            potential: s.potential,
            motion: zone.motion,
        };
        escape
            .saddles
            .try_push(saddle)
            .map_err(|_| config_error(c"keepout.saddles", i as i32))?;
    }
    if k.antipode != 0 {
        if k.antipode_gate.is_nan() {
            return Err(config_error(c"keepout.antipode_gate", -1));
        }
        escape.antipode = Some(Antipode {
            axis: unit(&k.antipode_axis, c"keepout.antipode_axis", -1)?,
            gate: k.antipode_gate,
        });
    }
    law.escape = Some(escape);
    Ok(law)
}

fn estimator(e: &LyraFlightEstimator) -> Result<Estimator<KEPT_INTERVALS>, Refusal> {
    if !finite(&e.bias0) {
        return Err(config_error(c"estimator.bias0", -1));
    }
    for (v, field) in [
        (e.arw, c"estimator.arw"),
        (e.rrw, c"estimator.rrw"),
        (e.attitude_sigma, c"estimator.attitude_sigma"),
        (e.bias_sigma, c"estimator.bias_sigma"),
    ] {
        if !positive(v) {
            return Err(config_error(field, -1));
        }
    }
    let start = Estimate {
        t: 0.0,
        attitude: attitude(&e.q0, c"estimator.q0")?,
        bias: vector(&e.bias0),
        covariance: Mekf::<KEPT_INTERVALS>::diagonal_covariance(e.attitude_sigma, e.bias_sigma),
    };
    let filter = Mekf::new(
        GyroNoise {
            arw: e.arw,
            rrw: e.rrw,
        },
        start,
    )
    .map_err(|_| config_error(c"estimator", -1))?;
    Ok(Estimator::new(filter, Vector3::zeros()))
}
