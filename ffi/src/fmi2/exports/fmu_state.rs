//! The six FMU-state entry points of FMI 2.0 (§2.1.8), whose work FMI 3.0's fmi3…FMUState
//! functions share (each takes the calling function's name for its messages).

use super::*;
use crate::fmi2::instance::{model_fingerprint, Snapshot};

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: Fmi2Component, state: *mut Fmi2FmuState) -> Fmi2Status {
    get_fmu_state(c, "fmi2GetFMUstate", state)
}

/// fmi2GetFMUstate's work, shared with FMI 3.0's fmi3GetFMUState: `function` names the call in messages.
pub(crate) unsafe fn get_fmu_state(
    c: Fmi2Component,
    function: &str,
    state: *mut Fmi2FmuState,
) -> Fmi2Status {
    with(c, |inst| {
        try_status!(inst.allow(function, ALIVE));
        if state.is_null() {
            return inst.fail(function, "FMUstate pointer is null");
        }
        let snap = match inst.snapshot() {
            Ok(snap) => snap,
            Err(e) => return inst.fail(function, &e.to_string()),
        };
        if (*state).is_null() {
            *state = Box::into_raw(Box::new(snap)) as Fmi2FmuState;
        } else {
            *((*state) as *mut Snapshot) = snap;
        }
        FMI2_OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: Fmi2Component, state: Fmi2FmuState) -> Fmi2Status {
    set_fmu_state(c, "fmi2SetFMUstate", state)
}

/// fmi2SetFMUstate's work, shared with FMI 3.0's fmi3SetFMUState: `function` names the call in messages.
pub(crate) unsafe fn set_fmu_state(
    c: Fmi2Component,
    function: &str,
    state: Fmi2FmuState,
) -> Fmi2Status {
    with(c, |inst| {
        try_status!(inst.allow(function, ALIVE));
        if state.is_null() {
            return inst.fail(function, "FMUstate is null");
        }
        let snap = (*(state as *const Snapshot)).clone();
        match inst.restore(&snap) {
            Ok(()) => FMI2_OK,
            Err(e) => inst.fail(function, &e.to_string()),
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(
    c: Fmi2Component,
    state: *mut Fmi2FmuState,
) -> Fmi2Status {
    free_fmu_state(c, "fmi2FreeFMUstate", state)
}

/// fmi2FreeFMUstate's work, shared with FMI 3.0's fmi3FreeFMUState: `function` names the call in messages.
pub(crate) unsafe fn free_fmu_state(
    c: Fmi2Component,
    function: &str,
    state: *mut Fmi2FmuState,
) -> Fmi2Status {
    with(c, |inst| {
        try_status!(inst.allow(function, ALIVE));
        if !state.is_null() && !(*state).is_null() {
            drop(Box::from_raw(*state as *mut Snapshot));
            *state = std::ptr::null_mut();
        }
        FMI2_OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: Fmi2Component,
    state: Fmi2FmuState,
    size: *mut usize,
) -> Fmi2Status {
    serialized_fmu_state_size(c, "fmi2SerializedFMUstateSize", state, size)
}

/// fmi2SerializedFMUstateSize's work, shared with FMI 3.0's fmi3SerializedFMUStateSize: `function` names the call in messages.
pub(crate) unsafe fn serialized_fmu_state_size(
    c: Fmi2Component,
    function: &str,
    state: Fmi2FmuState,
    size: *mut usize,
) -> Fmi2Status {
    with(c, |inst| {
        try_status!(inst.allow(function, ALIVE));
        if state.is_null() || size.is_null() {
            return inst.fail(function, "null argument");
        }
        let model = model_fingerprint(inst.model.table());
        *size = (*(state as *const Snapshot)).to_bytes(model).len();
        FMI2_OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: Fmi2Component,
    state: Fmi2FmuState,
    bytes: *mut Fmi2Byte,
    size: usize,
) -> Fmi2Status {
    serialize_fmu_state(c, "fmi2SerializeFMUstate", state, bytes, size)
}

/// fmi2SerializeFMUstate's work, shared with FMI 3.0's fmi3SerializeFMUState: `function` names the call in messages.
pub(crate) unsafe fn serialize_fmu_state(
    c: Fmi2Component,
    function: &str,
    state: Fmi2FmuState,
    bytes: *mut Fmi2Byte,
    size: usize,
) -> Fmi2Status {
    with(c, |inst| {
        try_status!(inst.allow(function, ALIVE));
        if state.is_null() || bytes.is_null() {
            return inst.fail(function, "null argument");
        }
        let model = model_fingerprint(inst.model.table());
        let data = (*(state as *const Snapshot)).to_bytes(model);
        if data.len() != size {
            return inst.fail(
                function,
                &format!("buffer of {size} bytes, the state needs {}", data.len()),
            );
        }
        std::ptr::copy_nonoverlapping(data.as_ptr() as *const Fmi2Byte, bytes, size);
        FMI2_OK
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: Fmi2Component,
    bytes: *const Fmi2Byte,
    size: usize,
    state: *mut Fmi2FmuState,
) -> Fmi2Status {
    deserialize_fmu_state(c, "fmi2DeSerializeFMUstate", bytes, size, state)
}

/// fmi2DeSerializeFMUstate's work, shared with FMI 3.0's fmi3DeserializeFMUState: `function` names the call in messages.
pub(crate) unsafe fn deserialize_fmu_state(
    c: Fmi2Component,
    function: &str,
    bytes: *const Fmi2Byte,
    size: usize,
    state: *mut Fmi2FmuState,
) -> Fmi2Status {
    with(c, |inst| {
        try_status!(inst.allow(function, ALIVE));
        if state.is_null() {
            return inst.fail(function, "null FMUstate pointer");
        }
        // This FMU's serialized states are a few kB; a size past 1 MiB is the caller's error.
        let data = try_status!(array(
            inst,
            function,
            "bytes",
            bytes as *const u8,
            size,
            1 << 20
        ));
        let snap = match Snapshot::from_bytes(data, model_fingerprint(inst.model.table())) {
            Ok(snap) => snap,
            Err(why) => return inst.fail(function, why),
        };
        if snap.values.len() != inst.model.values().len() {
            return inst.fail(function, "the serialized state belongs to another model");
        }
        if !(*state).is_null() {
            drop(Box::from_raw(*state as *mut Snapshot));
        }
        *state = Box::into_raw(Box::new(snap)) as Fmi2FmuState;
        FMI2_OK
    })
}
