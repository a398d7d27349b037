//! FMU states of the Rapier plant (plant = 1): got, set and serialized like the analytic
//! plant's, and restored bit for bit. The state is Rapier's snapshot of the world
//! (`ffi/src/models/plant.rs`), so a rolled-back instance, and a fresh instance given the
//! serialized bytes, must continue exactly as the original did, and the state's size does not
//! grow with the time flown.

use super::support::{initializing, instantiate};
use lyra_ffi::fmi2::exports::*;
use lyra_ffi::fmi2::types::*;
use lyra_ffi::fmi2::Fmu;
use lyra_ffi::variables::index;
use std::ptr::null_mut;

fn vr(name: &str) -> u32 {
    index(Fmu::Plant.table(), name) as u32
}

unsafe fn rapier_instance() -> Fmi2Component {
    let c = initializing(Fmu::Plant, FMI2_CO_SIMULATION);
    // The flexible scene: the wheels on a spring-mounted platform, so that the state includes
    // the platform's motion as well as the bus's and the wheels'.
    for (name, value) in [("plant", 1), ("rapier_mount", 1)] {
        assert_eq!(fmi2SetInteger(c, &vr(name), 1, &value), FMI2_OK);
    }
    let w0 = [0.02, -0.03, 0.01];
    let first = vr("w0[1]");
    let vrs = [first, first + 1, first + 2];
    assert_eq!(fmi2SetReal(c, vrs.as_ptr(), 3, w0.as_ptr()), FMI2_OK);
    assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
    c
}

/// Steps `k0..k1` of 0.1 s with wheel torques that change every step; the outputs after each.
unsafe fn run(c: Fmi2Component, k0: usize, k1: usize) -> Vec<[f64; 10]> {
    let hdot = vr("hdot[1]");
    let q = vr("q[1]");
    let outputs: Vec<u32> = (0..10).map(|i| q + i).collect();
    (k0..k1)
        .map(|k| {
            let t = k as f64 * 0.1;
            let u = [1e-3 * (0.7 * t).sin(), -2e-3 * (0.3 * t).cos(), 5e-4];
            let vrs = [hdot, hdot + 1, hdot + 2];
            assert_eq!(fmi2SetReal(c, vrs.as_ptr(), 3, u.as_ptr()), FMI2_OK);
            assert_eq!(fmi2DoStep(c, t, 0.1, 1), FMI2_OK);
            let mut y = [0.0; 10];
            assert_eq!(
                fmi2GetReal(c, outputs.as_ptr(), 10, y.as_mut_ptr()),
                FMI2_OK
            );
            y
        })
        .collect()
}

#[test]
fn a_rapier_plant_state_restores_bit_for_bit() {
    unsafe {
        let c = rapier_instance();
        run(c, 0, 20);
        let mut state: Fmi2FmuState = null_mut();
        assert_eq!(fmi2GetFMUstate(c, &mut state), FMI2_OK);
        let ahead = run(c, 20, 40);
        assert!(ahead[19] != ahead[0], "the scene moved");

        // Rolled back, the instance takes the same steps to the same numbers.
        assert_eq!(fmi2SetFMUstate(c, state), FMI2_OK);
        assert_eq!(run(c, 20, 40), ahead);

        // Serialized, and given to a fresh instance that was never initialised.
        let mut size = 0;
        assert_eq!(fmi2SerializedFMUstateSize(c, state, &mut size), FMI2_OK);
        let mut bytes = vec![0 as Fmi2Byte; size];
        assert_eq!(
            fmi2SerializeFMUstate(c, state, bytes.as_mut_ptr(), size),
            FMI2_OK
        );
        assert_eq!(fmi2FreeFMUstate(c, &mut state), FMI2_OK);
        fmi2FreeInstance(c);

        let fresh = instantiate(Fmu::Plant, FMI2_CO_SIMULATION);
        let mut copy: Fmi2FmuState = null_mut();
        assert_eq!(
            fmi2DeSerializeFMUstate(fresh, bytes.as_ptr(), size, &mut copy),
            FMI2_OK
        );
        assert_eq!(fmi2SetFMUstate(fresh, copy), FMI2_OK);
        assert_eq!(run(fresh, 20, 40), ahead);
        assert_eq!(fmi2FreeFMUstate(fresh, &mut copy), FMI2_OK);
        fmi2FreeInstance(fresh);
    }
}

/// A Rapier plant's FMU state is its world, not its history: serialized after 20 steps and
/// after 400 (each of 0.1 s, 50 Rapier steps), it is the same size to a few bytes (a history
/// would have grown by the 380 steps' lengths and torques, 7 numbers each).
#[test]
fn a_rapier_plant_state_does_not_grow_with_the_time_flown() {
    unsafe {
        let c = rapier_instance();
        let mut sizes = Vec::new();
        for (k0, k1) in [(0, 20), (20, 400)] {
            run(c, k0, k1);
            let mut state: Fmi2FmuState = null_mut();
            assert_eq!(fmi2GetFMUstate(c, &mut state), FMI2_OK);
            let mut size = 0;
            assert_eq!(fmi2SerializedFMUstateSize(c, state, &mut size), FMI2_OK);
            sizes.push(size);
            assert_eq!(fmi2FreeFMUstate(c, &mut state), FMI2_OK);
        }
        println!("the Rapier plant's serialized FMU state: {sizes:?} bytes");
        assert!(sizes[1].abs_diff(sizes[0]) < 380 * 7, "{sizes:?}");
        fmi2FreeInstance(c);
    }
}

/// fmi2Reset forgets the Rapier scene as well as the values: the state an instance saves right
/// after a reset serializes, deserializes and sets back (it once kept the scene, and refused
/// its own state), and the reset instance then flies the analytic plant exactly as a fresh
/// instance does.
#[test]
fn a_reset_forgets_the_rapier_scene() {
    for kind in [FMI2_CO_SIMULATION, FMI2_MODEL_EXCHANGE] {
        unsafe {
            let c = initializing(Fmu::Plant, kind);
            assert_eq!(fmi2SetInteger(c, &vr("plant"), 1, &1), FMI2_OK);
            assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
            if kind == FMI2_CO_SIMULATION {
                run(c, 0, 3);
            }
            assert_eq!(fmi2Reset(c), FMI2_OK);
            let mut saved: Fmi2FmuState = null_mut();
            assert_eq!(fmi2GetFMUstate(c, &mut saved), FMI2_OK);
            let mut size = 0;
            assert_eq!(fmi2SerializedFMUstateSize(c, saved, &mut size), FMI2_OK);
            let mut bytes = vec![0u8; size];
            assert_eq!(
                fmi2SerializeFMUstate(c, saved, bytes.as_mut_ptr().cast(), size),
                FMI2_OK
            );
            let mut back: Fmi2FmuState = null_mut();
            assert_eq!(
                fmi2DeSerializeFMUstate(c, bytes.as_ptr().cast(), size, &mut back),
                FMI2_OK
            );
            assert_eq!(fmi2SetFMUstate(c, back), FMI2_OK, "kind {kind}");
            for s in [&mut saved, &mut back] {
                assert_eq!(fmi2FreeFMUstate(c, s), FMI2_OK);
            }
            if kind == FMI2_CO_SIMULATION {
                let fresh = initializing(Fmu::Plant, kind);
                assert_eq!(fmi2ExitInitializationMode(fresh), FMI2_OK);
                assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), FMI2_OK);
                assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
                assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
                assert_eq!(run(c, 0, 5), run(fresh, 0, 5));
                fmi2FreeInstance(fresh);
            }
            fmi2FreeInstance(c);
        }
    }
}
