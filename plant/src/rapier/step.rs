//! One `advance` of the Rapier plant: the period cut into equal Rapier steps no longer than the
//! scene's dt, and before each step the external torque on the bus and, for the torque drives,
//! each wheel's motor torque from (1.7), `τ_i = ḣ_i + I_a a_iᵀ ω̇` (see the parent module).

use super::*;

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
            if matches!(self.drive, WheelDrive::Torque | WheelDrive::JointMotor) {
                let w_dot =
                    self.inertia_inv * (m_ext - cmd.hdot - w.cross(&(self.inertia * w + h)));
                let mount_rot = *self.world.bodies[self.mount].rotation();
                let to_bus = bus_rot.inverse() * mount_rot;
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
        let (_, w, _) = self.attitude_and_rate();
        if !(w.iter().all(|x| x.is_finite()) && self.wheel_momenta.iter().all(|x| x.is_finite())) {
            return Err(PlantError::NonFinite { t: self.t });
        }
        Ok(())
    }

    fn integration_steps(&self) -> u64 {
        self.steps
    }

    fn scene(&self) -> Vec<crate::SceneBody> {
        self.scene.clone()
    }

    fn body_poses(&self) -> Vec<(Vector3<f64>, Attitude)> {
        RapierPlant::body_poses(self)
    }
}
