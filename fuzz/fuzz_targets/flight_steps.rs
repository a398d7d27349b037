//! Coverage-guided fuzzing of the flight library's C ABI (`lyra_flight_init`, `lyra_flight_step`),
//! with its flight features (libm). libFuzzer's bytes pick a shipped scenario's flight
//! configuration (`lyra flight-config`'s), overwrite any of its 64-bit words with any bits, and
//! drive the instance through a sequence of steps: times that go forward, stand still or go
//! back, gyro and tracker samples in and out of order, each measurement with words overwritten
//! too. A finding is a panic (cargo fuzz builds with overflow checks and debug assertions), a
//! sanitizer report, a step over 2 s or libFuzzer's -timeout, or an answer outside the contract
//! (`flight/src/io.rs`): a step on a state whose init failed is `NOT_INITIALISED`; an accepted
//! step commands finite torques; a refused one commands zero.
#![no_main]

use libfuzzer_sys::arbitrary::{Result, Unstructured};
use libfuzzer_sys::fuzz_target;
use lyra::flight_config::flight_config;
use lyra::scenario::Scenario;
use lyra_flight::*;
use std::path::Path;
use std::sync::OnceLock;
use std::time::Instant;

/// Every shipped scenario whose controller the flight library flies.
fn configs() -> &'static [LyraFlightConfig] {
    static CONFIGS: OnceLock<Vec<LyraFlightConfig>> = OnceLock::new();
    CONFIGS.get_or_init(|| {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
        let mut paths: Vec<_> = std::fs::read_dir(dir)
            .expect("the shipped scenarios")
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        paths.sort();
        let configs: Vec<_> = paths
            .iter()
            .filter_map(|p| Scenario::load(p).ok())
            .filter_map(|s| flight_config(&s).ok())
            .collect();
        assert!(configs.len() >= 4, "too few flight configurations");
        configs
    })
}

/// A 64-bit word: any bits, or a number from the edges.
fn word(u: &mut Unstructured) -> Result<u64> {
    Ok(match u.int_in_range(0..=7u8)? {
        0 => u.arbitrary()?,
        1 => f64::NAN.to_bits(),
        2 => f64::INFINITY.to_bits(),
        3 => 0,
        4 => 1,
        5 => u64::MAX,
        6 => 1e300f64.to_bits(),
        _ => (f64::from(u.int_in_range(-100..=100i32)?) / 10.0).to_bits(),
    })
}

/// `value` with some of its 64-bit words overwritten.
fn scribbled<T: Copy>(u: &mut Unstructured, mut value: T, most: usize) -> Result<T> {
    let size = std::mem::size_of::<T>() / 8;
    // SAFETY: T is a plain `#[repr(C)]` struct of f64 and u32 fields, for which any bit pattern
    // is a value (a NaN, an infinity, an out-of-range enumeration or count the library refuses).
    let slots = unsafe { std::slice::from_raw_parts_mut(&mut value as *mut T as *mut u64, size) };
    for _ in 0..u.int_in_range(0..=most)? {
        let at = u.int_in_range(0..=size - 1)?;
        slots[at] = word(u)?;
    }
    Ok(value)
}

/// The measurements of a step at `t` after one at `before`: the attitude and rate, gyro samples
/// inside the interval, a tracker sample that describes an earlier time.
fn measurements(u: &mut Unstructured, before: f64, t: f64) -> Result<LyraFlightMeasurements> {
    let mut m = LyraFlightMeasurements {
        q: [0.9, 0.1, 0.3, 0.2],
        w: [0.01, 0.0, -0.01],
        ..Default::default()
    };
    let gyros = u.int_in_range(0..=4u32)?;
    m.gyro_count = gyros;
    for k in 0..gyros as usize {
        let at = before + (t - before) * (k + 1) as f64 / f64::from(gyros);
        m.gyro[k] = LyraFlightGyroSample {
            t: at,
            rate: [0.01, 0.0, -0.01],
        };
    }
    let trackers = u.int_in_range(0..=2u32)?;
    m.tracker_count = trackers;
    for k in 0..trackers as usize {
        m.trackers[k] = LyraFlightTrackerSample {
            tracker: k as u32,
            valid: 1,
            epoch: t - 0.05,
            arrival: t,
            q: [0.9, 0.1, 0.3, 0.2],
            covariance: [1e-9, 0.0, 0.0, 0.0, 1e-9, 0.0, 0.0, 0.0, 1e-9],
        };
    }
    scribbled(u, m, 6)
}

fn fly(u: &mut Unstructured) -> Result<()> {
    let all = configs();
    let base = all[u.choose_index(all.len())?];
    let config = scribbled(u, base, 12)?;
    let mut state = Box::new(LyraFlightState {
        opaque: [0; LYRA_FLIGHT_STATE_WORDS],
    });
    // SAFETY: valid pointers to live values.
    let status = unsafe { lyra_flight_init(&config, &mut *state) };
    let (mut before, mut t) = (0.0, 0.0);
    for _ in 0..u.int_in_range(1..=40u32)? {
        let m = measurements(u, before, t)?;
        let mut out = LyraFlightCommands::default();
        let began = Instant::now();
        // SAFETY: valid, non-overlapping pointers.
        let stepped = unsafe { lyra_flight_step(&mut *state, &m, t, &mut out) };
        let took = began.elapsed();
        assert!(took.as_secs_f64() < 2.0, "a step took {took:?}");
        if status.code != LYRA_FLIGHT_OK {
            assert_eq!(stepped.code, LYRA_FLIGHT_NOT_INITIALISED);
        } else if stepped.code == LYRA_FLIGHT_OK {
            assert!(
                out.wheel_torque
                    .iter()
                    .chain(&out.hdot)
                    .all(|v| v.is_finite()),
                "an accepted step commanded {:?}",
                out.wheel_torque
            );
        } else {
            assert_eq!(out, LyraFlightCommands::default());
        }
        before = t;
        t += match u.int_in_range(0..=7u8)? {
            0 => 0.0,
            1 => -0.1,
            2 => 1e6,
            _ => config.period,
        };
    }
    Ok(())
}

fuzz_target!(|data: &[u8]| {
    let _ = fly(&mut Unstructured::new(data));
});
