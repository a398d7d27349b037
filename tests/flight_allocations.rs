//! The flight step allocates nothing: 10⁶ steps of lyra-flight with the MEKF on, flying a
//! keep-out slew (escape torque included) then holding, counted by a global allocator.
//!
//! Its own test binary, because the counting allocator is global to the binary. The count is
//! per thread, and it is read only around the flight calls, so the plant and the sensor
//! models that feed them (lyra-sim's) may allocate as they like.

use lyra::flight_config::flight_config;
use lyra::scenario::Scenario;
use lyra::simulation::Simulation;
use lyra_flight::*;
use lyra_plant::WheelCommand;
use lyra_sim::sensors::{stream, Gyro, GyroSpec, StarTracker, StarTrackerSpec};
use nalgebra::Vector3;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::Path;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

struct Counting;

// SAFETY: System's own methods, with a count beside.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        // SAFETY: the caller's contract, passed on.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        // SAFETY: as above.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        // SAFETY: as above.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static COUNTING: Counting = Counting;

fn allocations() -> u64 {
    ALLOCATIONS.with(|c| c.get())
}

#[test]
fn a_million_flight_steps_through_the_mekf_and_a_keepout_slew_allocate_nothing() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/keepout_fig2_6_phi0.toml");
    let s = Scenario::load(&path).unwrap();
    let mut config = flight_config(&s).unwrap();
    let period = s.control_period;
    let (arw, rrw) = (1e-6, 1e-9);
    config.estimator = LyraFlightEstimator {
        kind: LYRA_FLIGHT_KNOWLEDGE_MEKF,
        arw,
        rrw,
        q0: s.attitude0.scalar_first(),
        bias0: [0.0; 3],
        attitude_sigma: 1e-4,
        bias_sigma: 1e-6,
    };
    assert!(config.keepout.escape != 0 && config.keepout.saddle_count > 0);
    let mut sim = Simulation::from_scenario(s).unwrap();
    let mut gyro = Gyro::new(
        GyroSpec {
            rate_hz: 1.0 / period,
            arw,
            rrw,
            bias: Vector3::new(1e-6, -2e-6, 5e-7),
            scale_factor: Vector3::zeros(),
        },
        stream(7, 1, 0),
    )
    .unwrap();
    // A tracker at half the control rate whose samples arrive one period after their epoch:
    // every one of them is re-flown from the interval that holds it.
    let mut tracker = StarTracker::new(
        StarTrackerSpec {
            boresight: Vector3::z(),
            x_axis: None,
            noise_cross: 2.5e-5,
            noise_about: 2e-4,
            rate_hz: 0.5 / period,
            latency: period,
            exclusions: Vec::new(),
        },
        stream(7, 2, 0),
    )
    .unwrap();
    let covariance: [f64; 9] = {
        let r = tracker.covariance();
        std::array::from_fn(|i| r[(i / 3, i % 3)])
    };
    let mut state = Box::new(LyraFlightState {
        opaque: [0; LYRA_FLIGHT_STATE_WORDS],
    });
    let before = allocations();
    // SAFETY: valid pointers to live values.
    let status = unsafe { lyra_flight_init(&config, &mut *state) };
    assert_eq!(allocations(), before, "init allocated");
    assert_eq!(status, LyraFlightStatus::OK, "{}", status.field_name());

    let steps = 1_000_000u64;
    let mut in_steps = 0;
    let mut commands = LyraFlightCommands::default();
    let mut previous = sim.plant.as_plant().body_state().attitude;
    let mut epoch_attitude = previous;
    let (mut taken, mut near_saddle) = (0u64, 0u64);
    let mut least_margin = f64::INFINITY;
    for k in 0..steps {
        let t = (k as i64) as f64 * period;
        let plant = sim.plant.as_plant_mut();
        let body = plant.body_state();
        let mut m = LyraFlightMeasurements::default();
        m.wheel_momentum[..3].copy_from_slice(plant.wheel_momenta());
        if k > 0 {
            m.gyro_count = 1;
            m.gyro[0] = LyraFlightGyroSample {
                t,
                rate: gyro.sample(&previous, &body.attitude, period).into(),
            };
        }
        if k % 2 == 1 {
            // The sample describing the attitude one period ago arrives now.
            let seen = tracker.measure(&epoch_attitude, t - period);
            m.tracker_count = 1;
            m.trackers[0] = LyraFlightTrackerSample {
                tracker: 0,
                valid: seen.is_some() as u32,
                epoch: t - period,
                arrival: t,
                q: seen.map_or([1.0, 0.0, 0.0, 0.0], |a| a.scalar_first()),
                covariance,
            };
            taken += seen.is_some() as u64;
        }
        previous = body.attitude;
        epoch_attitude = body.attitude;
        let before = allocations();
        // SAFETY: valid, non-overlapping pointers.
        let status = unsafe { lyra_flight_step(&mut *state, &m, t, &mut commands) };
        in_steps += allocations() - before;
        assert_eq!(
            status,
            LyraFlightStatus::OK,
            "t = {t}: {}",
            status.field_name()
        );
        near_saddle += (commands.flags & LYRA_FLIGHT_NEAR_SADDLE != 0) as u64;
        least_margin = least_margin.min(commands.keepout_margin);
        let cmd = WheelCommand {
            hdot: Vector3::from(commands.hdot),
            wheel_rates: &commands.wheel_torque[..3],
        };
        plant.advance(period, &cmd, &sim.environment).unwrap();
    }
    assert_eq!(in_steps, 0, "{in_steps} allocations in {steps} steps");
    // The steps went through the paths they are meant to: tracker updates (each one late), the
    // escape torque near the saddle, and a slew that kept out of the planned zone.
    assert!(taken > steps / 3, "{taken} tracker samples");
    assert!(near_saddle > 0, "never near the saddle");
    assert!(least_margin > 0.0, "least margin {least_margin} rad");
    let final_error = commands.err_angle;
    assert!(
        final_error < 1e-3,
        "the slew ended {final_error} rad from the target"
    );
}
