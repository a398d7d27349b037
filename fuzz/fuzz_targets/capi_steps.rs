//! Coverage-guided fuzzing of lyra's C API (`ffi/include/lyra.h`): libFuzzer's bytes overwrite
//! any 64-bit words of the default controller and plant configurations, then drive both through
//! a sequence of controller steps (any state, references present or null) and plant steps (any
//! duration and commanded ḣ, a disturbance or none). A finding is a panic caught at the boundary
//! (`LYRA_INTERNAL`), an abort, a sanitizer report, a call over 2 s or libFuzzer's -timeout, a
//! create that succeeds without a handle, or an accepted step whose outputs are not finite.
#![no_main]

use libfuzzer_sys::arbitrary::{Result, Unstructured};
use libfuzzer_sys::fuzz_target;
use lyra_ffi::capi::*;
use std::ptr::{null, null_mut};
use std::time::Instant;

#[path = "../common/draws.rs"]
#[allow(dead_code)] // the FMI targets' sequence and counts
mod draws;
use draws::number;

/// `value` with some of its 64-bit words overwritten by numbers from the edges.
fn scribbled<T: Copy>(u: &mut Unstructured, mut value: T) -> Result<T> {
    let size = std::mem::size_of::<T>() / 8;
    // SAFETY: T is a `#[repr(C)]` struct of f64 and i32 fields, for which any bit pattern is a
    // value (an out-of-range law the library refuses).
    let slots = unsafe { std::slice::from_raw_parts_mut(&mut value as *mut T as *mut u64, size) };
    for _ in 0..u.int_in_range(0..=6)? {
        let at = u.int_in_range(0..=size - 1)?;
        slots[at] = if u.ratio(1, 4)? {
            u.arbitrary()?
        } else {
            number(u)?.to_bits()
        };
    }
    Ok(value)
}

fn numbers<const N: usize>(u: &mut Unstructured) -> Result<[f64; N]> {
    let mut v = [0.0; N];
    for x in &mut v {
        *x = number(u)?;
    }
    Ok(v)
}

/// `call`'s status, checked to be one a caller can act on, within 2 s.
fn checked(what: &str, call: impl FnOnce() -> LyraStatus) -> LyraStatus {
    let began = Instant::now();
    let status = call();
    let took = began.elapsed();
    assert!(took.as_secs_f64() < 2.0, "{what} took {took:?}");
    assert_ne!(
        status,
        LyraStatus::LyraInternal,
        "{what}: a panic reached the boundary"
    );
    status
}

fn fly(u: &mut Unstructured) -> Result<()> {
    let controller_config = scribbled(u, lyra_controller_default_config())?;
    let plant_config = scribbled(u, lyra_plant_default_config())?;
    let (mut ctrl, mut plant): (*mut LyraController, *mut LyraPlant) = (null_mut(), null_mut());
    // SAFETY: valid pointers to live values.
    let made = checked("lyra_controller_create", || unsafe {
        lyra_controller_create(&controller_config, &mut ctrl)
    });
    assert_eq!(made == LyraStatus::LyraOk, !ctrl.is_null());
    let made = checked("lyra_plant_create", || unsafe {
        lyra_plant_create(&plant_config, &mut plant)
    });
    assert_eq!(made == LyraStatus::LyraOk, !plant.is_null());
    let mut state = plant_config.initial;
    let mut hdot = [0.0; 3];
    for _ in 0..u.int_in_range(1..=30u32)? {
        if !ctrl.is_null() {
            if u.ratio(1, 4)? {
                state = scribbled(u, state)?;
            }
            let refs: Option<([f64; 4], [f64; 3], [f64; 3], [f64; 3])> = if u.arbitrary()? {
                Some((numbers(u)?, numbers(u)?, numbers(u)?, numbers(u)?))
            } else {
                None
            };
            let mut out = LyraControllerOutput::default();
            let (q, w, dw, m) = refs.as_ref().map_or((null(), null(), null(), null()), |r| {
                (r.0.as_ptr(), r.1.as_ptr(), r.2.as_ptr(), r.3.as_ptr())
            });
            // SAFETY: a live handle, valid arrays of the sizes the header states, or null.
            let s = checked("lyra_controller_step", || unsafe {
                lyra_controller_step(ctrl, &state, q, w, dw, m, &mut out)
            });
            if s == LyraStatus::LyraOk {
                assert!(
                    out.hdot.iter().all(|v| v.is_finite()),
                    "hdot {:?} from {state:?}, references {refs:?}, config {controller_config:?}",
                    out.hdot
                );
                hdot = out.hdot;
            }
        }
        if !plant.is_null() {
            let duration = if u.ratio(1, 3)? {
                number(u)?
            } else {
                plant_config.dt
            };
            let dist: Option<[f64; 3]> = if u.arbitrary()? {
                Some(numbers(u)?)
            } else {
                None
            };
            let commanded = if u.ratio(1, 4)? { numbers(u)? } else { hdot };
            let mut out = LyraBodyState::default();
            let m = dist.as_ref().map_or(null(), |d| d.as_ptr());
            // SAFETY: a live handle, three doubles, a disturbance or null, a live output.
            let s = checked("lyra_plant_step", || unsafe {
                lyra_plant_step(plant, duration, commanded.as_ptr(), m, &mut out)
            });
            if s == LyraStatus::LyraOk {
                let all = out.q.iter().chain(&out.w).chain(&out.h);
                assert!(all.clone().all(|v| v.is_finite()), "state {out:?}");
                state = out;
            }
        }
    }
    // SAFETY: handles from create (or null, which destroy ignores), not used afterwards.
    unsafe {
        lyra_controller_destroy(ctrl);
        lyra_plant_destroy(plant);
    }
    Ok(())
}

fuzz_target!(|data: &[u8]| {
    let _ = fly(&mut Unstructured::new(data));
});
