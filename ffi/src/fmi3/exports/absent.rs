//! The FMI 3.0 functions of what these FMUs do not have: variable types without variables
//! (an empty request is answered, any other refused) and capabilities the model description
//! declares false (clocks, configuration mode, derivatives, per-element dependencies,
//! evaluateDiscreteStates, Scheduled Execution: always refused).

use super::*;

/// A type the FMUs have no variables of: an empty request is fine where the call is legal, any
/// other refused.
unsafe fn no_variables(
    c: Fmi3Instance,
    function: &'static str,
    vr: *const Fmi3ValueReference,
    n_vr: usize,
) -> Fmi3Status {
    with(c, |inst| {
        // Clocks are read and set in event mode only (§2.3.5); in continuous-time mode only
        // continuous inputs change, and only Float32 and Float64 variables can be continuous.
        let mask = if function.ends_with("Clock") {
            EVENT
        } else if function.starts_with("fmi3Get") {
            READ
        } else if function == "fmi3SetFloat32" {
            INSTANTIATED | INITIALIZATION | INITIALIZED
        } else {
            INSTANTIATED | INITIALIZATION | STEP_COMPLETE | EVENT
        };
        try_status!(inst.allow(function, mask));
        let limit = values_limit(inst);
        let vr = try_status!(array(inst, function, "valueReferences", vr, n_vr, limit));
        match vr.first() {
            None => FMI3_OK,
            Some(vr) => inst.fail(
                function,
                &format!("value reference {vr} is not of this type (the FMU has none)"),
            ),
        }
    })
}

/// The getters and setters of the types the FMUs have none of. `$value` is the type of one
/// value; all take (instance, vr, nvr, values, nValues).
macro_rules! absent_type {
    ($get:ident, $set:ident, $value:ty) => {
        #[no_mangle]
        pub unsafe extern "C" fn $get(
            c: Fmi3Instance,
            vr: *const Fmi3ValueReference,
            n_vr: usize,
            _values: *mut $value,
            _n_values: usize,
        ) -> Fmi3Status {
            no_variables(c, stringify!($get), vr, n_vr)
        }

        #[no_mangle]
        pub unsafe extern "C" fn $set(
            c: Fmi3Instance,
            vr: *const Fmi3ValueReference,
            n_vr: usize,
            _values: *const $value,
            _n_values: usize,
        ) -> Fmi3Status {
            no_variables(c, stringify!($set), vr, n_vr)
        }
    };
}

absent_type!(fmi3GetFloat32, fmi3SetFloat32, f32);
absent_type!(fmi3GetInt8, fmi3SetInt8, i8);
absent_type!(fmi3GetUInt8, fmi3SetUInt8, u8);
absent_type!(fmi3GetInt16, fmi3SetInt16, i16);
absent_type!(fmi3GetUInt16, fmi3SetUInt16, u16);
absent_type!(fmi3GetUInt32, fmi3SetUInt32, u32);
absent_type!(fmi3GetUInt64, fmi3SetUInt64, u64);
absent_type!(fmi3GetBoolean, fmi3SetBoolean, bool);
absent_type!(fmi3GetString, fmi3SetString, Fmi3String);

#[no_mangle]
pub unsafe extern "C" fn fmi3GetBinary(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    n_vr: usize,
    _sizes: *mut usize,
    _values: *mut *const u8,
    _n_values: usize,
) -> Fmi3Status {
    no_variables(c, "fmi3GetBinary", vr, n_vr)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetBinary(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    n_vr: usize,
    _sizes: *const usize,
    _values: *const *const u8,
    _n_values: usize,
) -> Fmi3Status {
    no_variables(c, "fmi3SetBinary", vr, n_vr)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetClock(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    n_vr: usize,
    _values: *mut bool,
) -> Fmi3Status {
    no_variables(c, "fmi3GetClock", vr, n_vr)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetClock(
    c: Fmi3Instance,
    vr: *const Fmi3ValueReference,
    n_vr: usize,
    _values: *const bool,
) -> Fmi3Status {
    no_variables(c, "fmi3SetClock", vr, n_vr)
}

/// The functions of features these FMUs do not offer; each takes the instance first and
/// refuses the call. `$why` says which capability is missing.
macro_rules! refused {
    ($name:ident, $why:literal $(, $arg:ident : $ty:ty)*) => {
        #[no_mangle]
        pub unsafe extern "C" fn $name(c: Fmi3Instance $(, $arg: $ty)*) -> Fmi3Status {
            $(let _ = $arg;)*
            with(c, |inst| unsupported(inst, stringify!($name), $why))
        }
    };
}

refused!(fmi3GetNumberOfVariableDependencies, "providesPerElementDependencies = false",
    vr: Fmi3ValueReference, n: *mut usize);
refused!(fmi3GetVariableDependencies, "providesPerElementDependencies = false",
    dependent: Fmi3ValueReference, element_of_dependent: *mut usize,
    independents: *mut Fmi3ValueReference, element_of_independents: *mut usize,
    kinds: *mut i32, n: usize);
refused!(fmi3GetDirectionalDerivative, "providesDirectionalDerivative = false",
    unknowns: *const Fmi3ValueReference, n_unknowns: usize,
    knowns: *const Fmi3ValueReference, n_knowns: usize, seed: *const f64, n_seed: usize,
    sensitivity: *mut f64, n_sensitivity: usize);
refused!(fmi3GetAdjointDerivative, "providesAdjointDerivatives = false",
    unknowns: *const Fmi3ValueReference, n_unknowns: usize,
    knowns: *const Fmi3ValueReference, n_knowns: usize, seed: *const f64, n_seed: usize,
    sensitivity: *mut f64, n_sensitivity: usize);
refused!(
    fmi3EnterConfigurationMode,
    "it has no structural parameters"
);
refused!(fmi3ExitConfigurationMode, "it has no structural parameters");
refused!(fmi3GetIntervalDecimal, "it has no clocks",
    vr: *const Fmi3ValueReference, n: usize, intervals: *mut f64, qualifiers: *mut i32);
refused!(fmi3GetIntervalFraction, "it has no clocks",
    vr: *const Fmi3ValueReference, n: usize, counters: *mut u64, resolutions: *mut u64,
    qualifiers: *mut i32);
refused!(fmi3GetShiftDecimal, "it has no clocks",
    vr: *const Fmi3ValueReference, n: usize, shifts: *mut f64);
refused!(fmi3GetShiftFraction, "it has no clocks",
    vr: *const Fmi3ValueReference, n: usize, counters: *mut u64, resolutions: *mut u64);
refused!(fmi3SetIntervalDecimal, "it has no clocks",
    vr: *const Fmi3ValueReference, n: usize, intervals: *const f64);
refused!(fmi3SetIntervalFraction, "it has no clocks",
    vr: *const Fmi3ValueReference, n: usize, counters: *const u64, resolutions: *const u64);
refused!(fmi3SetShiftDecimal, "it has no clocks",
    vr: *const Fmi3ValueReference, n: usize, shifts: *const f64);
refused!(fmi3SetShiftFraction, "it has no clocks",
    vr: *const Fmi3ValueReference, n: usize, counters: *const u64, resolutions: *const u64);
refused!(
    fmi3EvaluateDiscreteStates,
    "providesEvaluateDiscreteStates = false"
);
refused!(fmi3ActivateModelPartition, "it offers no Scheduled Execution",
    clock: Fmi3ValueReference, time: f64);
