//! LyraPlant: the analytic rigid body with three orthogonal reaction wheels along the body axes,
//! equations (1.2) and (1.7), as a co-simulation FMU (lyra's own integrator) and a Model
//! Exchange FMU (the master's integrator, through the same right-hand side).
//!
//! Wheel i spins about body axis i, so `h[i]` is both the body momentum component and wheel i's
//! relative axial momentum, and `hdot[i]` its rate, held over each step.
//!
//! The parameter `plant` swaps fidelity: 0 is the analytic plant, 1 the Rapier multibody plant:
//! a bus of `rapier_bus_mass`, three balanced thin-disc wheels of `rapier_wheel_mass` on
//! revolute joints at `rapier_wheel_position`, on the bus or (`rapier_mount = 1`) on a platform
//! on a 6-DoF spring mount, the bus's inertia chosen by the parallel-axis theorem so that the
//! locked spacecraft has exactly J about its centre of mass; step `rapier_dt`,
//! `rapier_substeps` iterations. Model Exchange always offers the analytic right-hand side
//! (Rapier has no continuous-state form).
//!
//! FMU states: the analytic plant's are its state vector. A Rapier world has far more state
//! than its bodies' poses (joint coordinates and velocities, the solver's warm-start impulses):
//! its FMU state is Rapier's own snapshot of the world (`RapierPlant::save`, as CBOR bytes),
//! which restoring puts on a scene built again from the parameters, bit for bit, at a size and
//! cost that do not grow with the time flown.

use super::{start_values, Model, ModelState};
use crate::error::ModelError;
use crate::variables::{index, Causality as C, Enumeration, TableBuilder, Variable};
use lyra_controller::{Attitude, BodyState};
use lyra_plant::analytic::{pack, Integrator, RigidBody, StateVector};
use lyra_plant::env::torque::ConstantTorque;
use lyra_plant::integrate::DormandPrince;
use lyra_plant::{AnyPlant, Plant, PlantError, WheelCommand};
use nalgebra::{Matrix3, Vector3};
use scene::rapier_scene;
use sensors::PlantSensors;
pub use sensors::{defaults as sensor_defaults, SensorsState};
use std::sync::OnceLock;

mod scene;
mod sensors;
mod state;

const Q0: [f64; 4] = [
    std::f64::consts::FRAC_1_SQRT_2,
    0.408_248_290_463_863,
    0.408_248_290_463_863,
    0.408_248_290_463_863,
];

/// The `plant` parameter's choices.
const PLANT_KIND: Enumeration = Enumeration {
    type_name: "Plant",
    items: &[
        (
            "analytic",
            "the Euler-equation rigid body with wheels (1.2), (1.7)",
        ),
        (
            "rapier",
            "the Rapier multibody: bus, wheels on revolute joints",
        ),
    ],
};
/// The `integrator` parameter's choices.
const INTEGRATOR_KIND: Enumeration = Enumeration {
    type_name: "Integrator",
    items: &[
        (
            "rk4",
            "classical Runge-Kutta, equal steps no longer than dt",
        ),
        ("dormand_prince", "adaptive Dormand-Prince 5(4) at rtol"),
    ],
};
/// The `rapier_mount` parameter's choices.
const MOUNT_KIND: Enumeration = Enumeration {
    type_name: "Mount",
    items: &[
        ("rigid", "the wheels sit on the bus"),
        (
            "spring",
            "the wheels sit on a platform on a 6-DoF spring mount",
        ),
    ],
};

/// The plant's variable table.
pub fn table() -> &'static [Variable] {
    static TABLE: OnceLock<Vec<Variable>> = OnceLock::new();
    TABLE.get_or_init(|| {
        let plant = TableBuilder::default()
            .matrix("J", [[2.0, 0.0, 0.0], [0.0, 3.0, 0.0], [0.0, 0.0, 4.0]], "kg.m2", "inertia tensor with the wheels locked, body axes")
            .vector("q0", &Q0, C::Parameter, None, "initial attitude relative to inertial, scalar first (default 90 deg about (1,1,1))")
            .vector("w0", &[0.0; 3], C::Parameter, Some("rad/s"), "initial body rate, body axes")
            .vector("h0", &[0.0; 3], C::Parameter, Some("N.m.s"), "initial wheel momentum, body axes")
            .scalar("wheel_inertia", 0.05, C::Parameter, Some("kg.m2"), "axial inertia of each wheel")
            .enumeration("plant", 0, PLANT_KIND, "co-simulation plant: 0 = analytic (Euler equations), 1 = Rapier multibody")
            .enumeration("integrator", 0, INTEGRATOR_KIND, "co-simulation integrator of the analytic plant: 0 = RK4 with step dt, 1 = Dormand-Prince 5(4)")
            .scalar("dt", 0.1, C::Parameter, Some("s"), "longest RK4 step: each communication step is cut into equal steps no longer than this")
            .scalar("rtol", 1e-10, C::Parameter, None, "Dormand-Prince relative tolerance")
            .scalar("rapier_dt", 0.002, C::Parameter, Some("s"), "longest Rapier step: each communication step is cut into equal steps no longer than this")
            .integer("rapier_substeps", 4, "Rapier solver iterations per step")
            .scalar("rapier_bus_mass", 100.0, C::Parameter, Some("kg"), "Rapier scene: the bus's mass (its inertia is chosen so the locked spacecraft has J about its centre of mass)")
            .scalar("rapier_wheel_mass", 1.0, C::Parameter, Some("kg"), "Rapier scene: each wheel's mass (a thin disc, transverse inertia half the axial)")
            .matrix("rapier_wheel_position", [[0.0; 3]; 3], "m", "Rapier scene: row i is wheel i's position on its mount, mount axes")
            .enumeration("rapier_mount", 0, MOUNT_KIND, "Rapier scene: 0 = wheels on the bus, 1 = wheels on a platform on a 6-DoF spring mount")
            .scalar("rapier_platform_mass", 5.0, C::Parameter, Some("kg"), "Rapier scene: the platform's mass")
            .scalar("rapier_platform_inertia", 0.05, C::Parameter, Some("kg.m2"), "Rapier scene: the platform's principal inertia (the same on every axis)")
            .vector("rapier_platform_position", &[0.0; 3], C::Parameter, Some("m"), "Rapier scene: the platform's position on the bus, bus axes")
            .vector("rapier_mount_linear_stiffness", &[2.0e4; 3], C::Parameter, Some("N/m"), "Rapier scene: the mount's stiffness along each bus axis")
            .vector("rapier_mount_angular_stiffness", &[50.0; 3], C::Parameter, Some("N.m/rad"), "Rapier scene: the mount's stiffness about each bus axis")
            .vector("rapier_mount_linear_damping", &[5.0; 3], C::Parameter, Some("N.s/m"), "Rapier scene: the mount's damping along each bus axis")
            .vector("rapier_mount_angular_damping", &[0.01; 3], C::Parameter, Some("N.m.s/rad"), "Rapier scene: the mount's damping about each bus axis")
            .vector("hdot", &[0.0; 3], C::Input, Some("N.m"), "wheel momentum rate, held over the step, body axes")
            .vector("m_dist", &[0.0; 3], C::Input, Some("N.m"), "external torque, held over the step, body axes")
            .vector("q", &Q0, C::Output, None, "attitude relative to inertial, scalar first")
            .vector("w", &[0.0; 3], C::Output, Some("rad/s"), "body rate, body axes")
            .vector("h", &[0.0; 3], C::Output, Some("N.m.s"), "wheel momentum relative to the body, body axes")
            // The states' scales, which a Model Exchange master's absolute tolerance follows:
            // q is a unit quaternion, a slewing bus turns at a few deg/s, and wheels of this
            // class store about a newton-metre-second.
            .nominal("q", 1.0)
            .nominal("w", 0.1)
            .nominal("h", 1.0)
            .derivatives(&["q", "w", "h"], |name| match name.as_bytes()[0] {
                b'q' => Some("1/s"),
                b'w' => Some("rad/s2"),
                _ => Some("N.m"),
            });
        sensors::variables(plant).build()
    })
}

struct Slots {
    j: usize,
    q0: usize,
    w0: usize,
    h0: usize,
    wheel_inertia: usize,
    plant: usize,
    integrator: usize,
    dt: usize,
    rtol: usize,
    rapier_dt: usize,
    rapier_substeps: usize,
    rapier_bus_mass: usize,
    rapier_wheel_mass: usize,
    rapier_wheel_position: usize,
    rapier_mount: usize,
    rapier_platform_mass: usize,
    rapier_platform_inertia: usize,
    rapier_platform_position: usize,
    rapier_mount_linear_stiffness: usize,
    rapier_mount_angular_stiffness: usize,
    rapier_mount_linear_damping: usize,
    rapier_mount_angular_damping: usize,
    hdot: usize,
    m_dist: usize,
    q: usize,
    der: usize,
}

fn slots() -> &'static Slots {
    static SLOTS: OnceLock<Slots> = OnceLock::new();
    SLOTS.get_or_init(|| {
        let t = table();
        Slots {
            j: index(t, "J[1,1]"),
            q0: index(t, "q0[1]"),
            w0: index(t, "w0[1]"),
            h0: index(t, "h0[1]"),
            wheel_inertia: index(t, "wheel_inertia"),
            plant: index(t, "plant"),
            integrator: index(t, "integrator"),
            rapier_dt: index(t, "rapier_dt"),
            rapier_substeps: index(t, "rapier_substeps"),
            rapier_bus_mass: index(t, "rapier_bus_mass"),
            rapier_wheel_mass: index(t, "rapier_wheel_mass"),
            rapier_wheel_position: index(t, "rapier_wheel_position[1,1]"),
            rapier_mount: index(t, "rapier_mount"),
            rapier_platform_mass: index(t, "rapier_platform_mass"),
            rapier_platform_inertia: index(t, "rapier_platform_inertia"),
            rapier_platform_position: index(t, "rapier_platform_position[1]"),
            rapier_mount_linear_stiffness: index(t, "rapier_mount_linear_stiffness[1]"),
            rapier_mount_angular_stiffness: index(t, "rapier_mount_angular_stiffness[1]"),
            rapier_mount_linear_damping: index(t, "rapier_mount_linear_damping[1]"),
            rapier_mount_angular_damping: index(t, "rapier_mount_angular_damping[1]"),
            dt: index(t, "dt"),
            rtol: index(t, "rtol"),
            hdot: index(t, "hdot[1]"),
            m_dist: index(t, "m_dist[1]"),
            q: index(t, "q[1]"),
            der: index(t, "der(q[1])"),
        }
    })
}

/// How far |q| may drift from 1 under a Model Exchange master's integrator before a step event
/// renormalises it. The drift scales q's outputs and q̇ by at most a part in 10⁹, far below any
/// attitude accuracy asked of the loop; CVode at the declared tolerance (1e-10) stays inside it
/// for many steps, so events are rare there, while a crude integrator gets one at every step.
pub const QUATERNION_NORM_EVENT: f64 = 1e-9;

/// The plant FMU's model.
pub struct PlantModel {
    values: Vec<f64>,
    /// The plant `plant` names (0 analytic, 1 Rapier), from initialisation on.
    plant: Option<AnyPlant>,
    /// Model Exchange: the states the master set last.
    me_states: StateVector,
    body: Option<RigidBody>,
    /// The master's start time.
    start_time: f64,
    /// The gyro and star tracker, when `sensors` is on.
    sensors: Option<PlantSensors>,
}

impl Default for PlantModel {
    fn default() -> Self {
        Self {
            values: start_values(table()),
            plant: None,
            me_states: StateVector::zeros(),
            start_time: 0.0,
            body: None,
            sensors: None,
        }
    }
}

fn v3(v: &[f64], at: usize) -> Vector3<f64> {
    Vector3::new(v[at], v[at + 1], v[at + 2])
}

impl PlantModel {
    fn write_outputs(&mut self, x: &StateVector) {
        let at = slots().q;
        self.values[at..at + 10].copy_from_slice(x.as_slice());
    }

    /// The continuous states the parameters start from (q0 normalised, w0, h0): what Model
    /// Exchange reports before fmi2ExitInitializationMode builds the plant.
    fn initial_states(&self) -> Result<StateVector, ModelError> {
        let s = slots();
        let v = &self.values;
        Ok(pack(&self.initial_attitude()?, &v3(v, s.w0), &v3(v, s.h0)))
    }

    /// Advance the plant by `h` seconds with `hdot` and `m_dist` held, and write its state to
    /// the outputs.
    fn advance_held(
        &mut self,
        h: f64,
        hdot: Vector3<f64>,
        m_dist: Vector3<f64>,
    ) -> Result<(), PlantError> {
        let rates = [hdot.x, hdot.y, hdot.z];
        let cmd = WheelCommand {
            hdot,
            wheel_rates: &rates,
        };
        let x = match self.plant.as_mut() {
            // `do_step` builds the plant first.
            None => return Ok(()),
            Some(AnyPlant::Analytic(p)) => {
                p.advance(h, &cmd, &ConstantTorque(m_dist))?;
                *p.state_vector()
            }
            Some(AnyPlant::Rapier(r)) => {
                r.advance(h, &cmd, &ConstantTorque(m_dist))?;
                let b = r.body_state();
                pack(&b.attitude, &b.w, &b.h)
            }
        };
        self.write_outputs(&x);
        Ok(())
    }

    /// The true state the plant stands at.
    fn truth(&self) -> BodyState {
        match &self.plant {
            Some(p) => p.body_state(),
            None => BodyState {
                attitude: Attitude::identity(),
                w: Vector3::zeros(),
                h: Vector3::zeros(),
            },
        }
    }

    /// The attitude `q0` names, normalised.
    fn initial_attitude(&self) -> Result<Attitude, ModelError> {
        let s = slots();
        let v = &self.values;
        let q0 = [v[s.q0], v[s.q0 + 1], v[s.q0 + 2], v[s.q0 + 3]];
        Attitude::from_scalar_first(q0)
            .ok_or_else(|| ModelError::out_of_domain("q0", format!("{q0:?}"), "has zero norm"))
    }
}

impl Model for PlantModel {
    fn reset(&mut self) {
        *self = Self::default();
    }

    fn table(&self) -> &'static [Variable] {
        table()
    }

    fn values(&self) -> &[f64] {
        &self.values
    }

    fn values_mut(&mut self) -> &mut [f64] {
        &mut self.values
    }

    fn initialise(&mut self, start_time: f64) -> Result<(), ModelError> {
        let s = slots();
        let v = &self.values;
        let j = Matrix3::from_fn(|r, c| v[s.j + 3 * r + c]);
        lyra_controller::inertia::validate(&j)?;
        let attitude = self.initial_attitude()?;
        let ia = v[s.wheel_inertia];
        if !(ia.is_finite() && ia > 0.0) {
            return Err(ModelError::out_of_domain(
                "wheel_inertia",
                ia,
                "must be positive",
            ));
        }
        let integrator = match v[s.integrator] as i32 {
            0 => {
                let dt = v[s.dt];
                if !(dt.is_finite() && dt > 0.0) {
                    return Err(ModelError::out_of_domain("dt", dt, "must be positive"));
                }
                Integrator::Rk4 { dt }
            }
            1 => {
                let rtol = v[s.rtol];
                if !(rtol.is_finite() && rtol > 0.0) {
                    return Err(ModelError::out_of_domain("rtol", rtol, "must be positive"));
                }
                Integrator::Adaptive(DormandPrince::new(rtol, rtol * 1e-2, f64::INFINITY))
            }
            other => {
                return Err(ModelError::out_of_domain(
                    "integrator",
                    other,
                    "must be 0 (RK4) or 1 (Dormand-Prince)",
                ))
            }
        };
        let h0 = v3(v, s.h0);
        let momenta = [h0.x, h0.y, h0.z];
        let scene = match v[s.plant] as i32 {
            0 => None,
            1 => {
                let substeps = v[s.rapier_substeps];
                if substeps.is_nan() || substeps < 1.0 {
                    return Err(ModelError::out_of_domain(
                        "rapier_substeps",
                        substeps,
                        "must be at least 1",
                    ));
                }
                Some(rapier_scene(v, j, ia, substeps as usize)?)
            }
            other => {
                return Err(ModelError::out_of_domain(
                    "plant",
                    other,
                    "must be 0 (analytic) or 1 (Rapier)",
                ))
            }
        };
        let mut plant = lyra_sim::plant::build(lyra_sim::plant::PlantSpec {
            inertia: j,
            attitude,
            w: v3(v, s.w0),
            wheels: (0..3).map(|k| (Vector3::ith(k, 1.0), ia)).collect(),
            momenta: &momenta,
            integrator,
            rapier: scene.as_ref(),
            friction: None,
        })?;
        if let AnyPlant::Analytic(p) = &mut plant {
            // Its clock starts at the master's start time.
            let x = *p.state_vector();
            p.restore(start_time, &x, &momenta);
        }
        self.start_time = start_time;
        self.body = Some(RigidBody::new(j)?);
        self.me_states = pack(&attitude, &v3(v, s.w0), &h0);
        let x = self.me_states;
        self.write_outputs(&x);
        let truth = plant.body_state();
        self.plant = Some(plant);
        self.sensors = if sensors::enabled(&self.values) {
            Some(PlantSensors::new(&mut self.values, start_time, &truth)?)
        } else {
            None
        };
        Ok(())
    }

    /// The state derivatives `der(…)` at the current outputs and inputs.
    fn refresh_outputs(&mut self) -> Result<(), ModelError> {
        if self.plant.is_none() {
            // Before initialisation ends the sensors' outputs are their first samples, from
            // the parameters so far (the gyro's reading of w0 is a draw of its seed's stream):
            // a master may hand them to the controller in initialization mode.
            if sensors::enabled(&self.values) {
                let truth = BodyState {
                    attitude: self.initial_attitude()?,
                    w: v3(&self.values, slots().w0),
                    h: v3(&self.values, slots().h0),
                };
                PlantSensors::new(&mut self.values, 0.0, &truth)?;
            }
            return Ok(());
        }
        let s = slots();
        let x = StateVector::from_column_slice(&self.values[s.q..s.q + 10]);
        let Some(body) = &self.body else {
            return Ok(());
        };
        let d = body.derivatives(&x, &v3(&self.values, s.hdot), &v3(&self.values, s.m_dist));
        self.values[s.der..s.der + 10].copy_from_slice(d.as_slice());
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<(), ModelError> {
        let s = slots();
        let hdot = v3(&self.values, s.hdot);
        let m_dist = v3(&self.values, s.m_dist);
        if self.plant.is_none() {
            return Err(ModelError::Unavailable("the plant is not initialised"));
        }
        let Some(mut sensors) = self.sensors.take() else {
            return Ok(self.advance_held(h, hdot, m_dist)?);
        };
        let stepped = sensors.check_step(h).and_then(|_| {
            sensors.step(
                self,
                t,
                h,
                &mut |m: &mut Self, dt| m.advance_held(dt, hdot, m_dist),
                &|m: &Self| m.truth(),
                &|m: &mut Self| &mut m.values,
            )
        });
        self.sensors = Some(sensors);
        stepped
    }

    fn internal_state(&self) -> Result<ModelState, ModelError> {
        Ok(sensors::with_sensors(
            self.plant_state()?,
            self.sensors.as_ref().map(PlantSensors::state),
        ))
    }

    fn restore_internal_state(&mut self, state: &ModelState) -> Result<(), ModelError> {
        let ModelState::Sensed { plant, sensors } = state else {
            self.restore_plant(state)?;
            if self.sensors.is_some() {
                return Err(ModelError::State(
                    "the saved state has no sensors, and sensors is on",
                ));
            }
            return Ok(());
        };
        self.restore_plant(plant)?;
        match self.sensors.as_mut() {
            Some(s) => s.restore(sensors),
            None => Err(ModelError::State(
                "the saved state has sensors, and sensors is off",
            )),
        }
    }

    /// The sensors sample at instants of their own within each communication step, which a
    /// Model Exchange master's integrator does not give.
    fn model_exchange_refusal(&self) -> Option<ModelError> {
        sensors::enabled(&self.values).then(|| {
            ModelError::out_of_domain(
                "sensors",
                1,
                "needs co-simulation: the gyro and tracker sample at their own instants within each step",
            )
        })
    }

    fn continuous_states(&self) -> usize {
        10
    }

    fn get_states(&self, x: &mut [f64]) -> Result<(), ModelError> {
        match &self.body {
            Some(_) => x.copy_from_slice(self.me_states.as_slice()),
            None => x.copy_from_slice(self.initial_states()?.as_slice()),
        }
        Ok(())
    }

    fn set_states(&mut self, x: &[f64]) -> Result<(), ModelError> {
        self.me_states = StateVector::from_column_slice(x);
        let states = self.me_states;
        self.write_outputs(&states);
        Ok(())
    }

    /// The quaternion has left the unit sphere by more than [`QUATERNION_NORM_EVENT`]: a
    /// step event, at which [`Model::event_update`] puts it back. The master's integrator
    /// solves q̇ = ½ q ⊗ ω (1.2) without the constraint |q| = 1, which no general solver
    /// keeps: fmpy's Euler lets |q| grow at every step, CVode lets it wander by its tolerance.
    fn completed_integrator_step(&mut self) -> bool {
        let q = self.me_states.fixed_rows::<4>(0);
        (q.norm() - 1.0).abs() > QUATERNION_NORM_EVENT
    }

    /// Project q back onto the unit sphere (q / |q|, the nearest unit quaternion, the same
    /// attitude); w and h are untouched.
    fn event_update(&mut self) -> Result<bool, ModelError> {
        let norm = self.me_states.fixed_rows::<4>(0).norm();
        if !(norm.is_finite() && norm > 0.0) {
            return Err(ModelError::out_of_domain(
                "q",
                norm,
                "has no direction (its norm must be finite and positive)",
            ));
        }
        if norm == 1.0 {
            return Ok(false);
        }
        self.me_states.fixed_rows_mut::<4>(0).unscale_mut(norm);
        let states = self.me_states;
        self.write_outputs(&states);
        Ok(true)
    }

    fn derivatives(&self, dx: &mut [f64]) -> Result<(), ModelError> {
        let s = slots();
        let (hdot, m_dist) = (v3(&self.values, s.hdot), v3(&self.values, s.m_dist));
        let d = match &self.body {
            Some(body) => body.derivatives(&self.me_states, &hdot, &m_dist),
            // Initialization mode: the initial states' derivatives, from the parameters so far.
            None => {
                let v = &self.values;
                let j = Matrix3::from_fn(|r, c| v[s.j + 3 * r + c]);
                lyra_controller::inertia::validate(&j)?;
                RigidBody::new(j)?.derivatives(&self.initial_states()?, &hdot, &m_dist)
            }
        };
        dx.copy_from_slice(d.as_slice());
        Ok(())
    }
}
