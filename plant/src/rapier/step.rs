//! The Rapier plant's step: its default length, and one `advance`, the period cut into equal
//! Rapier steps no longer than the scene's dt, with before each step the external torque on the
//! bus and, for the torque drives, each wheel's motor torque from (1.7),
//! `τ_i = ḣ_i + I_a a_iᵀ ω̇` (see the parent module).

use super::*;

/// The longest default Rapier step, s (see [`default_step`]). With [`DEFAULT_SUBSTEPS`], a
/// substep of 1.25 ms: chosen by accuracy, the longest that keeps a 90° chapter-1 slew, with
/// the wheels at the centre or 0.4–0.5 m from it, within 1e-4 rad of the analytic plant
/// (`tests/integration/rapier.rs`). Rapier's error follows the substep dt/substeps, and each
/// substep costs about the same whatever dt is (BENCHMARKS.md's step table).
pub const DEFAULT_DT: f64 = 0.025;
/// The default solver substeps per Rapier step (see [`DEFAULT_DT`]).
pub const DEFAULT_SUBSTEPS: usize = 20;

/// The Rapier step of a scene that names none: the longest that is no longer than
/// [`DEFAULT_DT`], nor than a twentieth of the mount's fastest natural period (the check
/// `RapierPlant::new` makes), and that divides `control_period` into whole steps.
pub fn default_step(mount: &Mount, control_period: f64) -> f64 {
    let longest = mount_frequencies(mount)
        .into_iter()
        .fold(DEFAULT_DT, |dt, f| dt.min(1.0 / (20.0 * f)));
    // A relative 1e-9 absorbs rounding, as `advance` does.
    let steps = (control_period / longest * (1.0 - 1e-9)).ceil().max(1.0);
    control_period / steps
}

/// Lower bounds of a compliant mount's natural frequencies, Hz (none for a rigid mount):
/// each axis's stiffness over the platform's own mass or principal inertia. The bus only raises
/// them, through the reduced mass, so the step check on the largest is on the safe side.
pub fn mount_frequencies(mount: &Mount) -> Vec<f64> {
    let Mount::Spring {
        platform,
        linear_stiffness,
        angular_stiffness,
        ..
    } = mount
    else {
        return Vec::new();
    };
    let (pm, _) = body_mass(platform);
    let (m, ip) = (pm.mass(), pm.principal_inertia());
    (0..3)
        .flat_map(|k| {
            [
                (linear_stiffness[k] / m).sqrt() / std::f64::consts::TAU,
                (angular_stiffness[k] / ip[k]).sqrt() / std::f64::consts::TAU,
            ]
        })
        .collect()
}

impl Plant for RapierPlant {
    fn time(&self) -> f64 {
        self.t
    }

    fn body_state(&self) -> BodyState {
        let (attitude, w, rot) = self.attitude_and_rate();
        BodyState {
            attitude,
            w,
            h: self.body_momentum(&rot),
        }
    }

    fn wheel_momenta(&self) -> &[f64] {
        &self.wheel_momenta
    }

    fn advance(
        &mut self,
        dt: f64,
        cmd: &WheelCommand,
        env: &dyn TorqueModel,
    ) -> Result<(), PlantError> {
        if cmd.wheel_rates.len() != self.wheels.len() {
            return Err(PlantError::Mismatch {
                what: "wheel commands and wheels",
            });
        }
        // Equal steps, as few as keep each no longer than the scene's dt: dt itself when the
        // period is a whole multiple of it (a relative 1e-9 absorbs rounding), slightly shorter
        // ones for any other period (a master's variable communication step).
        let step = self.step;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(PlantError::StepMismatch { period: dt, step });
        }
        let n = (dt / step * (1.0 - 1e-9)).ceil().max(1.0);
        if n > MAX_STEPS_PER_ADVANCE as f64 {
            return Err(PlantError::TooManySteps {
                period: dt,
                step,
                limit: MAX_STEPS_PER_ADVANCE,
            });
        }
        let step = if n * step == dt { step } else { dt / n };
        self.world.integration_parameters.dt = step;
        let t0 = self.t;
        if let Some(f) = self.friction.as_mut() {
            let rates = self.wheel_momenta.iter().zip(&self.wheels);
            f.begin_command(rates.map(|(h, w)| h / w.axial_inertia));
        }
        if let WheelDrive::SpeedServo { gain } = self.drive {
            // Velocity motors tracking Ω_i at the end of each step.
            for (i, w) in self.wheels.iter().enumerate() {
                let target = (self.wheel_momenta[i] + cmd.wheel_rates[i] * dt) / w.axial_inertia;
                let (mb, link) = self.world.multibody_joints.get_mut(w.joint).expect("joint");
                mb.link_mut(link)
                    .expect("link")
                    .joint
                    .data
                    .set_motor_velocity(JointAxis::AngX, target, gain);
            }
        }
        for k in 0..n as usize {
            let t = t0 + k as f64 * step;
            let (attitude, w, bus_rot) = self.attitude_and_rate();
            let h = self.body_momentum(&bus_rot);
            let m_ext = env.torque(t, &attitude, &w);
            for h in [self.bus, self.mount] {
                self.world.bodies[h].reset_torques(false);
            }
            for wl in &self.wheels {
                self.world.bodies[wl.body].reset_torques(false);
            }
            if !env.is_zero() {
                self.world.bodies[self.bus].add_torque(bus_rot * dvec(&m_ext), false);
            }
            let mount_rot = *self.world.bodies[self.mount].rotation();
            let to_bus = bus_rot.inverse() * mount_rot;
            // The bearings' torques, from each wheel's rate relative to the mount, act between
            // wheel and mount whatever the drive, and enter the feedforward's Ḣ.
            let mut hdot = cmd.hdot;
            if let Some(frictions) = self.friction.as_mut() {
                for (i, wl) in self.wheels.iter().enumerate() {
                    let tau = frictions.torque(i, self.wheel_momenta[i] / wl.axial_inertia);
                    let a_world = mount_rot * dvec(&wl.axis);
                    self.world.bodies[wl.body].add_torque(a_world * tau, false);
                    self.world.bodies[self.mount].add_torque(-a_world * tau, false);
                    hdot += nvec(to_bus * dvec(&wl.axis)) * tau;
                }
            }
            if matches!(self.drive, WheelDrive::Torque | WheelDrive::JointMotor) {
                let w_dot = self.inertia_inv * (m_ext - hdot - w.cross(&(self.inertia * w + h)));
                for (i, wl) in self.wheels.iter().enumerate() {
                    let a_bus = nvec(to_bus * dvec(&wl.axis));
                    let tau = cmd.wheel_rates[i] + wl.axial_inertia * a_bus.dot(&w_dot);
                    if self.drive == WheelDrive::JointMotor {
                        let rate = self.wheel_momenta[i] / wl.axial_inertia;
                        let (mb, link) = self
                            .world
                            .multibody_joints
                            .get_mut(wl.joint)
                            .expect("joint");
                        let motor = &mut mb.link_mut(link).expect("link").joint.data;
                        motor.set_motor_velocity(
                            JointAxis::AngX,
                            rate + tau.signum() * UNREACHABLE_RATE,
                            MOTOR_GAIN,
                        );
                        motor.set_motor_max_force(JointAxis::AngX, tau.abs());
                    } else {
                        let a_world = mount_rot * dvec(&wl.axis);
                        self.world.bodies[wl.body].add_torque(a_world * tau, false);
                        self.world.bodies[self.mount].add_torque(-a_world * tau, false);
                    }
                }
            }
            self.world.step();
            self.steps += 1;
            self.refresh_momenta();
        }
        self.t = t0 + dt;
        if let Some(f) = self.friction.as_mut() {
            let rates = self.wheel_momenta.iter().zip(&self.wheels);
            f.note_end(rates.map(|(h, w)| h / w.axial_inertia));
        }
        let (_, w, _) = self.attitude_and_rate();
        if !(w.iter().all(|x| x.is_finite()) && self.wheel_momenta.iter().all(|x| x.is_finite())) {
            return Err(PlantError::NonFinite { t: self.t });
        }
        Ok(())
    }

    fn integration_steps(&self) -> u64 {
        self.steps
    }

    fn wheel_friction(&self) -> &[f64] {
        self.friction.as_ref().map_or(&[], |f| f.last())
    }

    fn scene(&self) -> Vec<crate::SceneBody> {
        self.scene.clone()
    }

    fn body_poses(&self) -> Vec<(Vector3<f64>, Attitude)> {
        RapierPlant::body_poses(self)
    }
}
