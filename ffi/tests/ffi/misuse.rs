//! Misuse of the FMI 2.0 exports that once crashed or hung the host, called in this process: a
//! crash here would end the test binary. Each call must return its status promptly.

use lyra_ffi::fmi2::exports::*;
use lyra_ffi::fmi2::types::*;
use lyra_ffi::fmi2::Fmu;
use lyra_ffi::variables::index;
use std::ffi::CString;
use std::ptr::{null, null_mut};
use std::time::Instant;

/// An instance of `fmu` as `kind`, set up at t = 0 with the integer parameters `integers`
/// (name, value) set before initialisation, and initialised.
fn start(fmu: Fmu, kind: Fmi2Type, integers: &[(&str, i32)]) -> (Fmi2Component, Fmi2Status) {
    let name = CString::new("misuse").unwrap();
    let guid = CString::new(fmu.guid()).unwrap();
    unsafe {
        let c = fmi2Instantiate(name.as_ptr(), kind, guid.as_ptr(), null(), null(), 0, 0);
        assert!(!c.is_null());
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), FMI2_OK);
        assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
        for (n, v) in integers {
            let vr = index(fmu.table(), n) as u32;
            assert_eq!(fmi2SetInteger(c, &vr, 1, v), FMI2_OK);
        }
        (c, fmi2ExitInitializationMode(c))
    }
}

#[test]
fn null_arrays_and_huge_counts_are_errors_not_crashes() {
    let (c, s) = start(Fmu::Plant, FMI2_CO_SIMULATION, &[]);
    assert_eq!(s, FMI2_OK);
    unsafe {
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, 1), FMI2_OK);
        // 2^40 integers into NULL: refused before anything is allocated.
        assert_eq!(fmi2GetInteger(c, null(), 1 << 40, null_mut()), FMI2_ERROR);
        assert_eq!(fmi2Reset(c), FMI2_OK);
    }
    let (c, _) = start(Fmu::Plant, FMI2_CO_SIMULATION, &[]);
    let vr = [0u32, 1, 2];
    let mut out = [0.0; 3];
    unsafe {
        // NULL arrays with n > 0 are errors, whichever array it is.
        assert_eq!(fmi2GetReal(c, vr.as_ptr(), 3, null_mut()), FMI2_ERROR);
        assert_eq!(fmi2Reset(c), FMI2_OK);
        let (c, _) = start(Fmu::Plant, FMI2_CO_SIMULATION, &[]);
        assert_eq!(fmi2GetReal(c, null(), 3, out.as_mut_ptr()), FMI2_ERROR);
        let (c2, _) = start(Fmu::Plant, FMI2_CO_SIMULATION, &[]);
        assert_eq!(fmi2SetReal(c2, vr.as_ptr(), 3, null()), FMI2_ERROR);
        let (c3, _) = start(Fmu::Plant, FMI2_CO_SIMULATION, &[]);
        assert_eq!(fmi2GetBoolean(c3, null(), 1, null_mut()), FMI2_ERROR);
        let (c4, _) = start(Fmu::Plant, FMI2_CO_SIMULATION, &[]);
        assert_eq!(fmi2SetDebugLogging(c4, 1, 2, null()), FMI2_ERROR);
        // Zero counts with NULL arrays are fine.
        let (c5, _) = start(Fmu::Plant, FMI2_CO_SIMULATION, &[]);
        assert_eq!(fmi2GetReal(c5, null(), 0, null_mut()), FMI2_OK);
        for i in [c, c2, c3, c4, c5] {
            fmi2FreeInstance(i);
        }
    }
}

#[test]
fn model_exchange_state_arrays_must_not_be_null() {
    let (c, s) = start(Fmu::Plant, FMI2_MODEL_EXCHANGE, &[]);
    assert_eq!(s, FMI2_OK);
    unsafe {
        assert_eq!(fmi2EnterContinuousTimeMode(c), FMI2_OK);
        // An error, not a panic turned fatal: Reset brings the instance back.
        assert_eq!(fmi2GetContinuousStates(c, null_mut(), 10), FMI2_ERROR);
        assert_eq!(fmi2Reset(c), FMI2_OK);
        fmi2FreeInstance(c);
    }
}

#[test]
fn non_finite_times_and_endless_steps_are_refused_promptly() {
    let (c, _) = start(Fmu::Plant, FMI2_CO_SIMULATION, &[]);
    unsafe {
        assert_eq!(fmi2DoStep(c, f64::NAN, 0.1, 1), FMI2_ERROR);
        fmi2FreeInstance(c);
    }
    // Rapier: a step of 1e30 s at 0.002 s would be 5e32 Rapier steps.
    let (c, s) = start(Fmu::Plant, FMI2_CO_SIMULATION, &[("plant", 1)]);
    assert_eq!(s, FMI2_OK);
    let began = Instant::now();
    unsafe {
        assert_eq!(fmi2DoStep(c, 0.0, 1e30, 1), FMI2_ERROR);
        fmi2FreeInstance(c);
    }
    // The analytic plant's RK4: 1e15 s at 0.1 s a step.
    let (c, _) = start(Fmu::Plant, FMI2_CO_SIMULATION, &[]);
    unsafe {
        assert_eq!(fmi2DoStep(c, 0.0, 1e15, 1), FMI2_ERROR);
        fmi2FreeInstance(c);
    }
    // Two billion solver substeps a step are refused when the scene is built.
    let (c, s) = start(
        Fmu::Plant,
        FMI2_CO_SIMULATION,
        &[("plant", 1), ("rapier_substeps", i32::MAX)],
    );
    assert_eq!(s, FMI2_ERROR);
    unsafe { fmi2FreeInstance(c) };
    // Each refusal is a check, not a computation cut short.
    assert!(began.elapsed().as_secs_f64() < 5.0, "{:?}", began.elapsed());
}

#[test]
fn instances_need_a_name() {
    let guid = CString::new(Fmu::Plant.guid()).unwrap();
    for name in [None, Some(""), Some("  \t")] {
        let name = name.map(|n| CString::new(n).unwrap());
        let p = name.as_ref().map_or(null(), |n| n.as_ptr());
        let c =
            unsafe { fmi2Instantiate(p, FMI2_CO_SIMULATION, guid.as_ptr(), null(), null(), 0, 0) };
        assert!(c.is_null(), "{name:?} was accepted");
    }
}

/// Serialized states are checked before use: damaged bytes, another model's state and a state
/// word no instance can continue from are refused, and the instance stays usable.
#[test]
fn serialized_states_are_validated_before_use() {
    use lyra_ffi::fmi2::instance::{model_fingerprint, Snapshot};
    let (c, _) = start(Fmu::Plant, FMI2_CO_SIMULATION, &[]);
    let (other, _) = start(Fmu::Controller, FMI2_CO_SIMULATION, &[]);
    let serialize = |inst: Fmi2Component| unsafe {
        let mut state: Fmi2FmuState = null_mut();
        assert_eq!(fmi2GetFMUstate(inst, &mut state), FMI2_OK);
        let mut size = 0;
        assert_eq!(fmi2SerializedFMUstateSize(inst, state, &mut size), FMI2_OK);
        let mut bytes = vec![0 as Fmi2Byte; size];
        assert_eq!(
            fmi2SerializeFMUstate(inst, state, bytes.as_mut_ptr(), size),
            FMI2_OK
        );
        assert_eq!(fmi2FreeFMUstate(inst, &mut state), FMI2_OK);
        bytes
    };
    let deserialize = |bytes: &[Fmi2Byte]| unsafe {
        let mut state: Fmi2FmuState = null_mut();
        let s = fmi2DeSerializeFMUstate(c, bytes.as_ptr(), bytes.len(), &mut state);
        if s == FMI2_OK {
            assert_eq!(fmi2SetFMUstate(c, state), FMI2_OK);
            fmi2FreeFMUstate(c, &mut state);
        }
        s
    };
    let good = serialize(c);
    assert_eq!(deserialize(&good), FMI2_OK);
    let mut damaged = good.clone();
    damaged[40] ^= 1;
    let zero_state = Snapshot {
        state: 0,
        time: 0.0,
        values: vec![0.0; Fmu::Plant.table().len()],
        internal: lyra_ffi::models::ModelState::PlantIdle {
            me_states: [0.0; 10],
        },
    }
    .to_bytes(model_fingerprint(Fmu::Plant.table()));
    let zero_state: Vec<Fmi2Byte> = zero_state.iter().map(|b| *b as Fmi2Byte).collect();
    for bad in [
        damaged,
        serialize(other),
        zero_state,
        good[..good.len() - 3].to_vec(),
    ] {
        assert_eq!(deserialize(&bad), FMI2_ERROR);
        unsafe { assert_eq!(fmi2Reset(c), FMI2_OK) };
    }
    // Not bricked: it initialises and steps again.
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), FMI2_OK);
        assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
        assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, 1), FMI2_OK);
        fmi2FreeInstance(c);
        fmi2FreeInstance(other);
    }
}

/// A step the plant refuses (1e15 s, past the steps one call may run) returns fmi2Error and
/// leaves the slave in the error state (§4.2.4): fmi2Terminate is then illegal, and fmi2Reset
/// brings it back.
#[test]
fn a_failed_step_leaves_the_error_state() {
    let (c, _) = start(Fmu::Plant, FMI2_CO_SIMULATION, &[]);
    unsafe {
        assert_eq!(fmi2DoStep(c, 0.0, 1e15, 1), FMI2_ERROR);
        assert_eq!(fmi2Terminate(c), FMI2_ERROR);
        assert_eq!(fmi2Reset(c), FMI2_OK);
        fmi2FreeInstance(c);
    }
}

/// The co-simulation status queries (§4.2.3): a status this slave cannot give is fmi2Discard
/// (§2.1.3) and leaves it stepping on, the last successful time and the terminated flag are given
/// after a step, and a Model Exchange instance has none of these calls.
#[test]
fn status_queries_follow_the_standard() {
    let (c, _) = start(Fmu::Plant, FMI2_CO_SIMULATION, &[]);
    let mut t = -1.0;
    let (mut status, mut int, mut flag) = (0, 0, 1);
    let mut text: Fmi2String = null();
    unsafe {
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, 1), FMI2_OK);
        assert_eq!(
            fmi2GetStatus(c, FMI2_DO_STEP_STATUS, &mut status),
            FMI2_DISCARD
        );
        assert_eq!(
            fmi2GetIntegerStatus(c, FMI2_DO_STEP_STATUS, &mut int),
            FMI2_DISCARD
        );
        assert_eq!(
            fmi2GetStringStatus(c, FMI2_PENDING_STATUS, &mut text),
            FMI2_DISCARD
        );
        assert_eq!(
            fmi2GetRealStatus(c, FMI2_LAST_SUCCESSFUL_TIME, &mut t),
            FMI2_OK
        );
        assert!((t - 0.1).abs() < 1e-15, "{t}");
        assert_eq!(fmi2GetBooleanStatus(c, FMI2_TERMINATED, &mut flag), FMI2_OK);
        assert_eq!(flag, 0);
        // Discard leaves the slave as it was: it steps on.
        assert_eq!(fmi2DoStep(c, 0.1, 0.1, 1), FMI2_OK);
        fmi2FreeInstance(c);
    }
    let (me, _) = start(Fmu::Plant, FMI2_MODEL_EXCHANGE, &[]);
    unsafe {
        assert_eq!(
            fmi2GetRealStatus(me, FMI2_LAST_SUCCESSFUL_TIME, &mut t),
            FMI2_ERROR
        );
        fmi2FreeInstance(me);
    }
}

/// A model that panics in its step: the plant's model in every other respect.
struct PanickingStep(Box<dyn lyra_ffi::models::Model>);

impl lyra_ffi::models::Model for PanickingStep {
    fn table(&self) -> &'static [lyra_ffi::variables::Variable] {
        self.0.table()
    }
    fn values(&self) -> &[f64] {
        self.0.values()
    }
    fn values_mut(&mut self) -> &mut [f64] {
        self.0.values_mut()
    }
    fn refresh_outputs(&mut self) -> Result<(), lyra_ffi::error::ModelError> {
        self.0.refresh_outputs()
    }
    fn initialise(&mut self, start_time: f64) -> Result<(), lyra_ffi::error::ModelError> {
        self.0.initialise(start_time)
    }
    fn reset(&mut self) {
        self.0.reset()
    }
    fn do_step(&mut self, _t: f64, _h: f64) -> Result<(), lyra_ffi::error::ModelError> {
        panic!("a step that panics")
    }
    fn internal_state(&self) -> Result<lyra_ffi::models::ModelState, lyra_ffi::error::ModelError> {
        self.0.internal_state()
    }
    fn restore_internal_state(
        &mut self,
        s: &lyra_ffi::models::ModelState,
    ) -> Result<(), lyra_ffi::error::ModelError> {
        self.0.restore_internal_state(s)
    }
}

/// A panic inside a model never reaches the host: the call returns fmi2Fatal, the instance
/// answers fmi2Fatal from then on, and it can still be freed. The released FMU has no hook that
/// panics on purpose; this test brings its own panicking model.
#[test]
fn a_panic_in_the_model_is_fatal_for_the_instance_only() {
    use lyra_ffi::fmi2::instance::Instance;
    let model = Box::new(PanickingStep(Fmu::Plant.new_model()));
    let inst = Instance::new(
        CString::new("panics").unwrap(),
        FMI2_CO_SIMULATION,
        model,
        None,
        false,
    );
    let c = Box::into_raw(Box::new(inst)) as Fmi2Component;
    let vr = 0u32;
    let mut value = 0.0;
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), FMI2_OK);
        assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK);
        assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, 1), FMI2_FATAL);
        assert_eq!(fmi2GetReal(c, &vr, 1, &mut value), FMI2_FATAL);
        assert_eq!(fmi2Reset(c), FMI2_FATAL);
        fmi2FreeInstance(c);
    }
    // Other instances are untouched.
    let (other, s) = start(Fmu::Plant, FMI2_CO_SIMULATION, &[]);
    assert_eq!(s, FMI2_OK);
    unsafe {
        assert_eq!(fmi2DoStep(other, 0.0, 0.1, 1), FMI2_OK);
        fmi2FreeInstance(other);
    }
}

/// The choice parameters are FMI Enumerations: the model description declares their types and
/// items, and a value that is none of the items is refused when set, before it can reach
/// initialisation.
#[test]
fn enumeration_parameters_take_only_their_items() {
    let xml = lyra_ffi::fmi2::description::model_description(Fmu::Plant);
    assert!(xml.contains("<SimpleType name=\"Plant\">"), "{xml}");
    assert!(xml.contains("<Item name=\"rapier\" value=\"1\""));
    assert!(xml.contains("<Enumeration declaredType=\"Integrator\" start=\"0\"/>"));
    let name = CString::new("enum").unwrap();
    let guid = CString::new(Fmu::Plant.guid()).unwrap();
    let vr = index(Fmu::Plant.table(), "plant") as u32;
    unsafe {
        let c = fmi2Instantiate(
            name.as_ptr(),
            FMI2_CO_SIMULATION,
            guid.as_ptr(),
            null(),
            null(),
            0,
            0,
        );
        assert_eq!(fmi2SetInteger(c, &vr, 1, &1), FMI2_OK);
        assert_eq!(fmi2SetInteger(c, &vr, 1, &2), FMI2_ERROR);
        fmi2FreeInstance(c);
    }
}

/// Angles and rates are shown in degrees: each of their variables names a display unit its
/// unit defines, with the factor 180/π.
#[test]
fn angles_display_in_degrees() {
    for fmu in Fmu::ALL {
        let xml = lyra_ffi::fmi2::description::model_description(fmu);
        let factor = format!("factor=\"{:?}\"", 180.0 / std::f64::consts::PI);
        assert!(
            xml.contains(&format!("<DisplayUnit name=\"deg/s\" {factor}/>")),
            "{xml}"
        );
        for line in xml.lines().filter(|l| l.contains("unit=\"rad/s\"")) {
            assert!(line.contains("displayUnit=\"deg/s\""), "{line}");
        }
        // No unit shares a name with a variable (the inertia is `J`).
        assert!(!xml.contains("<Unit name=\"J\""));
    }
}
