//! The ways the FMI 2.0 walk brings an instance to a state: directly, after a step and a
//! reset, by setting back a saved FMU state, and through that state's serialized bytes.

use super::reach;
use super::State::{self, *};
use lyra_ffi::fmi2::exports::*;
use lyra_ffi::fmi2::types::*;
use lyra_ffi::fmi2::Fmu;
use std::ptr::null_mut;

/// How a case's instance comes to its state: the standard does not make the state depend on
/// the way there, so every route must give the same answers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Route {
    /// A fresh instance, by the calls a master makes.
    Direct,
    /// An instance that ran a step first and was then reset (fmi2Reset).
    AfterReset,
    /// An instance that saved its FMU state there, was reset, and set the state back.
    Restored,
    /// The same through the state's bytes (serialize, reset, deserialize, set).
    Deserialized,
}
pub(super) const ROUTES: [Route; 4] = [
    Route::Direct,
    Route::AfterReset,
    Route::Restored,
    Route::Deserialized,
];

/// A fresh instance of `fmu` as `kind`, driven into `state` along `route` (the error state is
/// then entered by one illegal read: no FMU state holds it).
pub(super) unsafe fn reach_by(
    fmu: Fmu,
    kind: Fmi2Type,
    state: State,
    route: Route,
) -> Fmi2Component {
    let target = if state == Error { running(kind) } else { state };
    let c = match route {
        Route::Direct => reach(fmu, kind, target),
        Route::AfterReset => {
            let c = reach(fmu, kind, running(kind));
            if kind == FMI2_CO_SIMULATION {
                assert_eq!(fmi2DoStep(c, 0.0, 0.1, 1), FMI2_OK);
            }
            assert_eq!(fmi2Reset(c), FMI2_OK);
            drive(c, target);
            c
        }
        Route::Restored | Route::Deserialized => {
            let c = reach(fmu, kind, target);
            let mut saved: Fmi2FmuState = null_mut();
            assert_eq!(fmi2GetFMUstate(c, &mut saved), FMI2_OK);
            if route == Route::Deserialized {
                let mut size = 0;
                assert_eq!(fmi2SerializedFMUstateSize(c, saved, &mut size), FMI2_OK);
                let mut bytes = vec![0u8; size];
                assert_eq!(
                    fmi2SerializeFMUstate(c, saved, bytes.as_mut_ptr().cast(), size),
                    FMI2_OK
                );
                assert_eq!(fmi2FreeFMUstate(c, &mut saved), FMI2_OK);
                assert_eq!(fmi2Reset(c), FMI2_OK);
                assert_eq!(
                    fmi2DeSerializeFMUstate(c, bytes.as_ptr().cast(), size, &mut saved),
                    FMI2_OK,
                    "{fmu:?} deserializing a state it serialized in {target:?}"
                );
            } else {
                assert_eq!(fmi2Reset(c), FMI2_OK);
            }
            assert_eq!(fmi2SetFMUstate(c, saved), FMI2_OK);
            assert_eq!(fmi2FreeFMUstate(c, &mut saved), FMI2_OK);
            c
        }
    };
    if state == Error {
        let unknown = fmu.table().len() as u32;
        let mut v = 0.0;
        assert_eq!(fmi2GetReal(c, &unknown, 1, &mut v), FMI2_ERROR);
    }
    c
}

/// The running state of an interface: stepComplete (CS) or event mode (ME).
fn running(kind: Fmi2Type) -> State {
    if kind == FMI2_CO_SIMULATION {
        StepComplete
    } else {
        EventMode
    }
}

/// Drive a just-instantiated (or reset) instance into `state` by legal calls.
unsafe fn drive(c: Fmi2Component, state: State) {
    if state == Instantiated {
        return;
    }
    assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), FMI2_OK);
    assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
    if state == InitializationMode {
        return;
    }
    assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
    match state {
        ContinuousTimeMode => assert_eq!(fmi2EnterContinuousTimeMode(c), FMI2_OK),
        Terminated => assert_eq!(fmi2Terminate(c), FMI2_OK),
        _ => {}
    }
}
