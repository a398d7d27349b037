//! The FMI 3.0 C types (fmi3PlatformTypes.h, fmi3FunctionTypes.h), written out for Rust. The
//! status values are FMI 2.0's (fmi3OK = 0 … fmi3Fatal = 4), so the shared instance's statuses
//! pass through unchanged.
#![allow(missing_docs)]

use std::ffi::{c_char, c_void};

pub type Fmi3Instance = *mut c_void;
pub type Fmi3InstanceEnvironment = *mut c_void;
pub type Fmi3FmuState = *mut c_void;
pub type Fmi3ValueReference = u32;
pub type Fmi3Float64 = f64;
pub type Fmi3Int32 = i32;
pub type Fmi3Int64 = i64;
/// fmi3Boolean is C's `bool` (fmi3PlatformTypes.h), one byte.
pub type Fmi3Boolean = bool;
pub type Fmi3String = *const c_char;
pub type Fmi3Byte = u8;
pub type Fmi3Status = i32;

pub const FMI3_OK: Fmi3Status = 0;
pub const FMI3_DISCARD: Fmi3Status = 2;
pub const FMI3_ERROR: Fmi3Status = 3;
pub const FMI3_FATAL: Fmi3Status = 4;

/// `void logMessage(instanceEnvironment, status, category, message)`.
pub type Fmi3LogMessage =
    unsafe extern "C" fn(Fmi3InstanceEnvironment, Fmi3Status, Fmi3String, Fmi3String);
/// The intermediate-update callback of co-simulation; this FMU never calls it.
pub type Fmi3IntermediateUpdate = Option<
    unsafe extern "C" fn(Fmi3InstanceEnvironment, f64, bool, bool, bool, bool, *mut bool, *mut f64),
>;
