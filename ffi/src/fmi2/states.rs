//! The FMI 2.0 states (standard, sec. 3.2.3 and 4.2.4), one bit each so a function's legal
//! states are a mask, and the masks several functions share. FMI 3.0's states map onto the
//! same bits (its step mode is stepComplete).

pub const INSTANTIATED: u32 = 1 << 0;
pub const INITIALIZATION: u32 = 1 << 1;
/// Co-simulation: between steps.
pub const STEP_COMPLETE: u32 = 1 << 2;
/// Model Exchange: event mode.
pub const EVENT: u32 = 1 << 3;
/// Model Exchange: continuous-time mode.
pub const CONTINUOUS: u32 = 1 << 4;
pub const TERMINATED: u32 = 1 << 5;
pub const ERROR: u32 = 1 << 6;
pub const FATAL: u32 = 1 << 7;
/// Co-simulation: a step failed.
pub const STEP_FAILED: u32 = 1 << 8;

/// Everything but FATAL.
pub const ALIVE: u32 = INSTANTIATED
    | INITIALIZATION
    | STEP_COMPLETE
    | EVENT
    | CONTINUOUS
    | TERMINATED
    | ERROR
    | STEP_FAILED;
/// Where variables can be read.
pub const READABLE: u32 =
    INITIALIZATION | STEP_COMPLETE | EVENT | CONTINUOUS | TERMINATED | ERROR | STEP_FAILED;
/// Where Real variables can be written (in continuous-time mode, only continuous Real inputs
/// change: FMI 2.0 §3.2.3).
pub const WRITABLE: u32 = INSTANTIATED | INITIALIZATION | STEP_COMPLETE | EVENT | CONTINUOUS;
/// Where Integer, Boolean and String variables can be written: not in continuous-time mode.
pub const WRITABLE_DISCRETE: u32 = WRITABLE & !CONTINUOUS;

/// Name of a state bit, for messages.
pub fn state_name(state: u32) -> &'static str {
    match state {
        INSTANTIATED => "instantiated",
        INITIALIZATION => "initializationMode",
        STEP_COMPLETE => "stepComplete",
        EVENT => "eventMode",
        CONTINUOUS => "continuousTimeMode",
        TERMINATED => "terminated",
        ERROR => "error",
        FATAL => "fatal",
        STEP_FAILED => "stepFailed",
        _ => "unknown",
    }
}
