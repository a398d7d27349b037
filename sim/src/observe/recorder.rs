//! The recorder: one row every `every` control samples and at the last, in the columns of
//! [`crate::recording`]; with a scene, each body's pose at the same instants.

use super::slew::{near_saddle, region_at};
use super::{Flow, Observer, SampleView};
use crate::control::Slew;
use crate::recording::{push_state_columns, Recording, Stream};
use lyra_controller::guidance::ReferenceGenerator;
use lyra_controller::step::LawSample;
use lyra_plant::Plant;

/// The most rows a recorder allocates before the run.
const PREALLOCATED_ROWS: u64 = 1 << 17;

/// Records the loop's samples.
pub struct Recorder<'a> {
    /// Record the samples k that are multiples of this, and the last.
    every: u64,
    next: u64,
    /// The three-axis reference, which may add columns of its own (chapter 3).
    reference: Option<&'a dyn ReferenceGenerator>,
    /// The slew, whose axis, M_add and margins are columns.
    slew: Option<&'a Slew>,
    /// Record the plant's bodies' poses too.
    scene: bool,
    /// What was recorded.
    pub recording: Recording,
    /// Where a streamed run's rows go.
    stream: Option<Stream<'a>>,
    /// The sink refused a row: the run stops.
    pub refused: bool,
}

impl<'a> Recorder<'a> {
    /// A recorder of every `every`-th sample into `columns`, for about `samples` samples;
    /// with a `stream`, every row goes to its sink and memory keeps only some (see
    /// [`crate::recording`]).
    pub fn new(
        columns: Vec<String>,
        every: u64,
        samples: u64,
        reference: Option<&'a dyn ReferenceGenerator>,
        slew: Option<&'a Slew>,
        scene: bool,
        mut stream: Option<Stream<'a>>,
    ) -> Self {
        let every = every.max(1);
        let width = columns.len();
        let mut recording = Recording::new(columns);
        // Allocated and touched before the loop's clock starts: first-touch page faults depend
        // on what the allocator did before, not on the simulation. At most PREALLOCATED_ROWS:
        // a run of years must not ask for all of its memory at once (the fronts refuse records
        // past their output limit before running; beyond this the recording grows as it goes).
        let mut rows = (samples / every + 2).min(PREALLOCATED_ROWS);
        if let Some(stream) = &stream {
            rows = rows.min(stream.keep_rows as u64 + 1);
        }
        recording.data.resize(width * rows as usize, 0.0);
        recording.data.clear();
        let refused = match stream.as_mut() {
            Some(stream) => !recording.start_stream(stream),
            None => false,
        };
        Self {
            every,
            next: 0,
            reference,
            slew,
            scene,
            recording,
            stream,
            refused,
        }
    }

    #[inline(never)]
    fn record<P: Plant + ?Sized>(&mut self, at: &SampleView, plant: &P) {
        let f = at.figures();
        let data = &mut self.recording.data;
        // Under a delay or torque noise, the commands recorded are those acting now.
        let (m_ctrl, hdot) = match at.actuation {
            None => (f.m_ctrl, at.real.hdot),
            Some(a) => (a.acting().m_ctrl, a.acting().hdot),
        };
        push_state_columns(data, at.t, at.state, &m_ctrl, f.err_angle);
        data.extend_from_slice(&[
            f.lyapunov,
            f.w_rel.x,
            f.w_rel.y,
            f.w_rel.z,
            hdot.x,
            hdot.y,
            hdot.z,
            at.real.saturation.torque as u8 as f64,
            at.real.saturation.momentum as u8 as f64,
            f.err.x,
            f.err.y,
            f.err.z,
        ]);
        data.extend_from_slice(at.wheel_momenta);
        if let Some(reference) = self.reference {
            reference.record(at.t, at.state, data);
        }
        if let (Some(slew), LawSample::KeepOut(out)) = (self.slew, at.law) {
            // The true axis (the law's is its estimate's on estimated knowledge).
            let n = match at.knowledge {
                None => out.axis_inertial,
                Some(_) => at.state.attitude.to_inertial(&slew.law.body_axis),
            };
            let near = near_saddle(slew, out, at.t) as u8 as f64;
            let m_add = out.m_add;
            data.extend_from_slice(&[n.x, n.y, n.z, m_add.x, m_add.y, m_add.z, near]);
            for z in &slew.user_zones {
                data.push(region_at(z, at.t).margin(&n));
            }
        }
        if at.actuation.is_some() {
            // What the controller asked for: before the delay and the noise.
            let c = at.real.hdot;
            data.extend_from_slice(&[c.x, c.y, c.z]);
        }
        if let Some(k) = at.knowledge {
            let e = k.estimate();
            let q = e.attitude.scalar_first();
            let err = e.error_against(&at.state.attitude, &k.true_bias());
            let (g, sa, b, sb, tb) = (
                k.gyro_reading(),
                e.attitude_sigma(),
                e.bias,
                e.bias_sigma(),
                k.true_bias(),
            );
            data.extend_from_slice(&[g.x, g.y, g.z, q[0], q[1], q[2], q[3]]);
            data.extend_from_slice(&[err[0], err[1], err[2], sa.x, sa.y, sa.z]);
            data.extend_from_slice(&[b.x, b.y, b.z, sb.x, sb.y, sb.z, tb.x, tb.y, tb.z]);
            for i in 0..k.trackers() {
                let (valid, seen, epoch) = k.tracker_view(i, at.t);
                let q = seen.map_or([f64::NAN; 4], |a| a.scalar_first());
                let margin = k.tracker_margin(i, &at.state.attitude, at.t);
                data.extend_from_slice(&[
                    valid as u8 as f64,
                    q[0],
                    q[1],
                    q[2],
                    q[3],
                    epoch,
                    margin,
                ]);
            }
        }
        // Each wheel's bearing torque, when the plant has friction.
        data.extend_from_slice(plant.wheel_friction());
        if self.scene {
            self.recording.frames.push((at.t, plant.body_poses()));
        }
        if !self.recording.commit_row(at.last, self.stream.as_mut()) {
            self.refused = true;
        }
    }
}

impl Observer for Recorder<'_> {
    fn sample<P: Plant + ?Sized>(&mut self, at: &SampleView, plant: &P) -> Flow {
        if at.k == self.next || at.last {
            if at.k == self.next {
                self.next = self.next.saturating_add(self.every);
            }
            self.record(at, plant);
        }
        if self.refused {
            Flow::Stop
        } else {
            Flow::Continue
        }
    }
}
