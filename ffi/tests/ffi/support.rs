//! What the FMI test files share: an instance of an FMU, and one taken into initialization
//! mode, by the calls a master makes.

use lyra_ffi::fmi2::exports::*;
use lyra_ffi::fmi2::types::*;
use lyra_ffi::fmi2::Fmu;
use std::ffi::CString;
use std::ptr::null;

/// A fresh instance of `fmu` as `kind` (no logger).
pub unsafe fn instantiate(fmu: Fmu, kind: Fmi2Type) -> Fmi2Component {
    let name = CString::new("test").unwrap();
    let guid = CString::new(fmu.guid()).unwrap();
    let c = fmi2Instantiate(name.as_ptr(), kind, guid.as_ptr(), null(), null(), 0, 0);
    assert!(!c.is_null());
    c
}

/// A fresh instance set up at t = 0 and in initialization mode, for parameters to be set.
pub unsafe fn initializing(fmu: Fmu, kind: Fmi2Type) -> Fmi2Component {
    let c = instantiate(fmu, kind);
    assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), FMI2_OK);
    assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
    c
}
