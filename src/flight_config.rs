//! A scenario's controller as a lyra-flight
//! configuration (`flight/include/lyra_flight.h`), written as C source an engineer can read
//! and compile into a flight loop (`lyra flight-config SCENARIO --out DIR`):
//!
//! - `DIR/flight_config.c`: `lyra_example_config(LyraFlightConfig *)` fills every field the
//!   scenario sets (the law and gains, the reference or the planned keep-out slew with its
//!   zones, heights and saddles, the wheels, the estimator);
//! - `DIR/plant_config.c`, when lyra's C plant (`ffi/include/lyra.h`) can fly the scenario
//!   (three wheels along the body axes, RK4, no disturbance, friction, delay or torque noise):
//!   `lyra_example_plant(LyraPlantConfig *)`, the run's duration, period and recording step.
//!
//! `examples/flight/run.sh` compiles both with `examples/flight/flight_loop.c`.
//!
//! Numbers are printed in Rust's shortest round-trip form, which C's `strtod` reads back to
//! the same double, so the C side flies exactly the scenario's values.

use lyra_controller::keepout::{KeepOutLaw, Region};
use lyra_controller::{MinimumTorque, ThreeAxisLaw, Unwinding};
use lyra_flight::*;
use lyra_plant::analytic::Integrator;
use lyra_sim::control::Control;
use lyra_sim::scenario::Scenario;
use std::fmt::Write;

/// Why a scenario's controller cannot be a flight configuration.
#[derive(Debug, thiserror::Error)]
pub enum FlightConfigError {
    /// A scenario key the flight build does not fly.
    #[error("{field}: {why}")]
    Unsupported {
        /// The scenario's key.
        field: &'static str,
        /// What the flight build flies instead.
        why: String,
    },
}

fn unsupported(field: &'static str, why: impl Into<String>) -> FlightConfigError {
    FlightConfigError::Unsupported {
        field,
        why: why.into(),
    }
}

/// The flight configuration of `s`'s controller.
pub fn flight_config(s: &Scenario) -> Result<LyraFlightConfig, FlightConfigError> {
    let mut c = LyraFlightConfig::default();
    for r in 0..3 {
        for col in 0..3 {
            c.inertia[3 * r + col] = s.inertia[(r, col)];
        }
    }
    c.period = s.control_period;
    let wheels = s.wheels.wheels();
    if wheels.len() > LYRA_FLIGHT_MAX_WHEELS {
        return Err(unsupported(
            "wheels",
            format!("the flight build drives at most {LYRA_FLIGHT_MAX_WHEELS} wheels"),
        ));
    }
    c.wheel_count = wheels.len() as u32;
    for (given, w) in c.wheels.iter_mut().zip(wheels) {
        *given = LyraFlightWheel {
            axis: w.axis.into(),
            axial_inertia: w.axial_inertia,
            max_torque: w.max_torque,
            max_momentum: w.max_momentum,
        };
    }
    c.body_torque_limit = s.wheels.body_torque_limit();
    (c.min_torque_kind, c.min_torque) = match s.wheels.minimum() {
        MinimumTorque::None => (LYRA_FLIGHT_MIN_TORQUE_NONE, 0.0),
        MinimumTorque::DeadBand(m) => (LYRA_FLIGHT_MIN_TORQUE_DEAD_BAND, m),
        MinimumTorque::Quantum(m) => (LYRA_FLIGHT_MIN_TORQUE_QUANTUM, m),
    };
    match &s.control {
        Control::ThreeAxis { law, reference } => {
            three_axis(&mut c, law);
            let Some(r) = reference.fixed() else {
                return Err(unsupported(
                    "reference",
                    "the flight build tracks a fixed reference or flies a keep-out slew; a moving reference comes from the caller's guidance",
                ));
            };
            c.reference = LyraFlightReference {
                kind: LYRA_FLIGHT_REFERENCE_FIXED,
                q: r.attitude.scalar_first(),
                w: r.w.into(),
                dw: r.dw.into(),
                ..Default::default()
            };
        }
        Control::Slew(slew) => {
            c.law = LYRA_FLIGHT_LAW_KEEPOUT;
            c.keepout = keepout(&slew.law);
        }
        Control::Desaturation { .. } => {
            return Err(unsupported(
                "desaturation",
                "the flight build tracks a fixed reference or flies a keep-out slew; the desaturation planner's attitude comes from the caller's guidance",
            ))
        }
    }
    if let Some(k) = &s.knowledge {
        c.estimator = LyraFlightEstimator {
            kind: LYRA_FLIGHT_KNOWLEDGE_MEKF,
            arw: k.gyro.arw,
            rrw: k.gyro.rrw,
            // The simulation starts its estimate at the truth turned by a draw of the run's
            // seed; a flight computer starts from its first solution, here the truth.
            q0: s.attitude0.scalar_first(),
            bias0: [0.0; 3],
            attitude_sigma: k.attitude_sigma,
            bias_sigma: k.bias_sigma,
        };
    }
    Ok(c)
}

fn three_axis(c: &mut LyraFlightConfig, law: &ThreeAxisLaw) {
    match *law {
        ThreeAxisLaw::Quaternion {
            k_q,
            k_w,
            unwinding,
        } => {
            c.law = LYRA_FLIGHT_LAW_QUATERNION;
            (c.k_q, c.k_w) = (k_q, k_w);
            c.unwinding = match unwinding {
                Unwinding::None => LYRA_FLIGHT_UNWINDING_NONE,
                Unwinding::SignQ0 => LYRA_FLIGHT_UNWINDING_SIGN_Q0,
                Unwinding::PositiveScalar => LYRA_FLIGHT_UNWINDING_POSITIVE_SCALAR,
            };
        }
        ThreeAxisLaw::Dcm { k_a, k_w } => {
            c.law = LYRA_FLIGHT_LAW_DCM;
            (c.k_a, c.k_w) = (k_a, k_w);
        }
        ThreeAxisLaw::Mrp { k, p } => {
            c.law = LYRA_FLIGHT_LAW_MRP;
            (c.k, c.p) = (k, p);
        }
    }
}

/// The planned slew, zones after merging and inflation, as the law flies it.
fn keepout(law: &KeepOutLaw) -> LyraFlightKeepOut {
    let mut k = LyraFlightKeepOut {
        body_axis: law.body_axis.into_inner().into(),
        target: law.target.into_inner().into(),
        k_r: law.k_r,
        k_w: law.k_w,
        zone_count: law.zones.len() as u32,
        ..Default::default()
    };
    for (out, z) in k.zones.iter_mut().zip(&law.zones) {
        let (kind, axis, focus2, size, influence) = match z.region {
            Region::Cone { axis, alpha, beta } => (LYRA_FLIGHT_ZONE_CONE, axis, axis, alpha, beta),
            Region::Ellipse {
                focus1,
                focus2,
                size,
                influence,
            } => (LYRA_FLIGHT_ZONE_ELLIPSE, focus1, focus2, size, influence),
        };
        *out = LyraFlightZone {
            kind,
            axis: axis.into_inner().into(),
            focus2: if kind == LYRA_FLIGHT_ZONE_ELLIPSE {
                focus2.into_inner().into()
            } else {
                [0.0; 3]
            },
            size,
            influence,
            height: z.height,
            moving: z.motion.is_some() as u32,
            motion_axis: z.motion.map_or([0.0; 3], |m| m.axis.into_inner().into()),
            motion_rate: z.motion.map_or(0.0, |m| m.rate),
        };
    }
    if let Some(e) = &law.escape {
        k.escape = 1;
        k.escape_torque = e.max_torque;
        k.escape_radius = e.radius;
        k.escape_gate = e.gate;
        k.saddle_count = e.saddles.len() as u32;
        for (out, s) in k.saddles.iter_mut().zip(&e.saddles) {
            *out = LyraFlightSaddle {
                direction: s.direction.into_inner().into(),
                zone: s.zone as u32,
                stable: s.stable as u32,
                potential: s.potential,
            };
        }
        if let Some(a) = &e.antipode {
            k.antipode = 1;
            k.antipode_axis = a.axis.into_inner().into();
            k.antipode_gate = a.gate;
        }
    }
    k
}

/// C's spelling of a double that reads back to the same value.
fn c_double(v: f64) -> String {
    if v == f64::INFINITY {
        "INFINITY".into()
    } else if v == f64::NEG_INFINITY {
        "-INFINITY".into()
    } else {
        format!("{v:?}")
    }
}

/// Assignments into a C `LyraFlightConfig *c`, one a line, of every field that is not zero.
struct Assignments {
    text: String,
}

impl Assignments {
    fn real(&mut self, path: &str, v: f64) {
        if v != 0.0 {
            let _ = writeln!(self.text, "    c->{path} = {};", c_double(v));
        }
    }

    fn int(&mut self, path: &str, v: u32) {
        if v != 0 {
            let _ = writeln!(self.text, "    c->{path} = {v};");
        }
    }

    fn reals(&mut self, path: &str, values: &[f64]) {
        for (i, v) in values.iter().enumerate() {
            self.real(&format!("{path}[{i}]"), *v);
        }
    }
}

/// The assignments that make a zeroed config equal to `c`.
fn config_lines(c: &LyraFlightConfig) -> String {
    let mut w = Assignments {
        text: String::new(),
    };
    w.reals("inertia", &c.inertia);
    w.real("period", c.period);
    w.int("law", c.law);
    w.int("unwinding", c.unwinding);
    for (name, v) in [
        ("k_q", c.k_q),
        ("k_a", c.k_a),
        ("k_w", c.k_w),
        ("k", c.k),
        ("p", c.p),
    ] {
        w.real(name, v);
    }
    let r = &c.reference;
    w.int("reference.kind", r.kind);
    w.reals("reference.q", &r.q);
    w.reals("reference.w", &r.w);
    w.reals("reference.dw", &r.dw);
    w.reals("reference.axis", &r.axis);
    w.real("reference.rate", r.rate);
    w.real("reference.amplitude", r.amplitude);
    w.real("reference.period", r.period);
    let k = &c.keepout;
    w.reals("keepout.body_axis", &k.body_axis);
    w.reals("keepout.target", &k.target);
    w.real("keepout.k_r", k.k_r);
    w.real("keepout.k_w", k.k_w);
    w.int("keepout.zone_count", k.zone_count);
    for (i, z) in k.zones.iter().take(k.zone_count as usize).enumerate() {
        let p = format!("keepout.zones[{i}]");
        w.int(&format!("{p}.kind"), z.kind);
        w.reals(&format!("{p}.axis"), &z.axis);
        w.reals(&format!("{p}.focus2"), &z.focus2);
        w.real(&format!("{p}.size"), z.size);
        w.real(&format!("{p}.influence"), z.influence);
        w.real(&format!("{p}.height"), z.height);
        w.int(&format!("{p}.moving"), z.moving);
        w.reals(&format!("{p}.motion_axis"), &z.motion_axis);
        w.real(&format!("{p}.motion_rate"), z.motion_rate);
    }
    w.int("keepout.escape", k.escape);
    w.real("keepout.escape_torque", k.escape_torque);
    w.real("keepout.escape_radius", k.escape_radius);
    w.real("keepout.escape_gate", k.escape_gate);
    w.int("keepout.saddle_count", k.saddle_count);
    for (i, s) in k.saddles.iter().take(k.saddle_count as usize).enumerate() {
        let p = format!("keepout.saddles[{i}]");
        w.reals(&format!("{p}.direction"), &s.direction);
        w.int(&format!("{p}.zone"), s.zone);
        w.int(&format!("{p}.stable"), s.stable);
        w.real(&format!("{p}.potential"), s.potential);
    }
    w.int("keepout.antipode", k.antipode);
    w.reals("keepout.antipode_axis", &k.antipode_axis);
    w.real("keepout.antipode_gate", k.antipode_gate);
    w.int("wheel_count", c.wheel_count);
    for (i, wheel) in c.wheels.iter().take(c.wheel_count as usize).enumerate() {
        let p = format!("wheels[{i}]");
        w.reals(&format!("{p}.axis"), &wheel.axis);
        w.real(&format!("{p}.axial_inertia"), wheel.axial_inertia);
        w.real(&format!("{p}.max_torque"), wheel.max_torque);
        w.real(&format!("{p}.max_momentum"), wheel.max_momentum);
    }
    w.real("body_torque_limit", c.body_torque_limit);
    w.int("min_torque_kind", c.min_torque_kind);
    w.real("min_torque", c.min_torque);
    let e = &c.estimator;
    w.int("estimator.kind", e.kind);
    w.real("estimator.arw", e.arw);
    w.real("estimator.rrw", e.rrw);
    w.reals("estimator.q0", &e.q0);
    w.reals("estimator.bias0", &e.bias0);
    w.real("estimator.attitude_sigma", e.attitude_sigma);
    w.real("estimator.bias_sigma", e.bias_sigma);
    w.text
}

/// `flight_config.c` for scenario `name`.
pub fn config_source(name: &str, c: &LyraFlightConfig) -> String {
    format!(
        "/* lyra-flight configuration of scenario `{name}`, written by `lyra flight-config`. */\n\
         #include <math.h>\n#include <string.h>\n#include \"lyra_flight.h\"\n\n\
         void lyra_example_config(LyraFlightConfig *c);\n\n\
         void lyra_example_config(LyraFlightConfig *c) {{\n    memset(c, 0, sizeof *c);\n{}}}\n",
        config_lines(c)
    )
}

/// `plant_config.c`: lyra's C plant flying `s`, or why it cannot.
pub fn plant_source(s: &Scenario) -> Result<String, FlightConfigError> {
    let dt = match s.integrator {
        Integrator::Rk4 { dt } => dt,
        Integrator::Adaptive(_) => {
            return Err(unsupported("integrator", "the C plant integrates with RK4"))
        }
    };
    let wheels = s.wheels.wheels();
    let along_axes = wheels.len() == 3
        && wheels.iter().enumerate().all(|(i, w)| w.axis[i] == 1.0)
        && wheels
            .iter()
            .all(|w| w.axial_inertia == wheels[0].axial_inertia);
    if !along_axes {
        return Err(unsupported(
            "wheels",
            "the C plant has three equal wheels along the body axes",
        ));
    }
    if !s.disturbances.is_empty()
        || s.rapier.is_some()
        || s.friction.is_some()
        || s.actuation.is_some()
        || s.knowledge.is_some()
    {
        return Err(unsupported(
            "plant",
            "the C plant is the analytic plant without disturbances, friction, delay, torque noise or sensors",
        ));
    }
    let samples = (s.duration / s.control_period).round() as u64;
    let mut text = format!(
        "/* lyra's C plant for scenario `{}`, written by `lyra flight-config`. */\n\
         #include <string.h>\n#include \"lyra.h\"\n\n\
         const double lyra_example_period = {};\nconst unsigned long lyra_example_samples = {samples};\n\
         const unsigned long lyra_example_every = {};\n\n\
         void lyra_example_plant(LyraPlantConfig *p);\n\n\
         void lyra_example_plant(LyraPlantConfig *p) {{\n",
        s.name,
        c_double(s.control_period),
        s.record_every.max(1)
    );
    for r in 0..3 {
        for col in 0..3 {
            let _ = writeln!(
                text,
                "    p->inertia[{}] = {};",
                3 * r + col,
                c_double(s.plant_inertia[(r, col)])
            );
        }
    }
    for (i, q) in s.attitude0.scalar_first().iter().enumerate() {
        let _ = writeln!(text, "    p->initial.q[{i}] = {};", c_double(*q));
    }
    for i in 0..3 {
        let _ = writeln!(text, "    p->initial.w[{i}] = {};", c_double(s.w0[i]));
        let h0 = s.wheel_momenta0.get(i).copied().unwrap_or(0.0);
        let _ = writeln!(text, "    p->initial.h[{i}] = {};", c_double(h0));
    }
    let _ = writeln!(
        text,
        "    p->wheel_inertia = {};\n    p->dt = {};\n}}",
        c_double(wheels[0].axial_inertia),
        c_double(dt)
    );
    Ok(text)
}
