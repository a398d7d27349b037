//! Every FMI 2.0 function in every state an instance can reach, for each FMU and interface,
//! against the standard's tables of legal calls (Co-Simulation §4.2.4, Model Exchange §3.2.3,
//! as amended up to FMI 2.0.4). The legal states below are transcribed from those tables, not
//! from the exports' masks. Each case is a fresh instance driven into the state, one call with
//! valid arguments, and a free: a legal call returns the standard's answer, an illegal one
//! fmi2Error, and no call may take the process down (the cases run in this test binary).
//!
//! Unreachable here: stepInProgress and stepCanceled (doStep is synchronous), stepFailed (no
//! step returns fmi2Discard) and fatal (only a panic reaches it; `misuse.rs` tests that with a
//! model of its own).

use super::support::{initializing, instantiate};
use lyra_ffi::fmi2::exports::*;
use lyra_ffi::fmi2::types::*;
use lyra_ffi::fmi2::Fmu;
use std::ptr::null_mut;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum State {
    Instantiated,
    InitializationMode,
    /// Co-Simulation.
    StepComplete,
    /// Model Exchange.
    EventMode,
    /// Model Exchange.
    ContinuousTimeMode,
    Terminated,
    Error,
}
use State::*;

const CO_SIMULATION_STATES: [State; 5] = [
    Instantiated,
    InitializationMode,
    StepComplete,
    Terminated,
    Error,
];
const MODEL_EXCHANGE_STATES: [State; 6] = [
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    Error,
];

/// Every state (of either interface) but start/end and fatal.
const ANY: &[State] = &[
    Instantiated,
    InitializationMode,
    StepComplete,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    Error,
];
/// Where values can be read: from initialization mode on.
const INITIALIZED: &[State] = &[
    InitializationMode,
    StepComplete,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    Error,
];
/// Never: the capability flags say the FMU does not provide the function.
const NEVER: &[State] = &[];

#[derive(Clone, Copy, PartialEq)]
enum Interface {
    Both,
    CoSimulation,
    ModelExchange,
}

type Call = unsafe fn(Fmi2Component, Fmu, Fmi2Type) -> Fmi2Status;

/// One FMI function with valid arguments: where the standard allows it, and its answer there.
struct Function {
    name: &'static str,
    interface: Interface,
    legal: &'static [State],
    /// The answer where legal: fmi2OK, or fmi2Discard for a status query this slave cannot
    /// answer (§2.1.3).
    answer: Fmi2Status,
    call: Call,
}

/// The first variable of `fmu` matching `pick`, as a value reference.
fn first(fmu: Fmu, pick: impl Fn(&lyra_ffi::variables::Variable) -> bool) -> (u32, f64) {
    let (i, v) = fmu
        .table()
        .iter()
        .enumerate()
        .find(|(_, v)| pick(v))
        .unwrap();
    (i as u32, v.start)
}

mod routes;
use routes::{reach_by, ROUTES};

/// A fresh instance of `fmu` as `kind`, driven into `state` by legal calls (and one illegal
/// read for the error state).
unsafe fn reach(fmu: Fmu, kind: Fmi2Type, state: State) -> Fmi2Component {
    if state == Instantiated {
        return instantiate(fmu, kind);
    }
    let c = initializing(fmu, kind);
    if state == InitializationMode {
        return c;
    }
    assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
    match state {
        ContinuousTimeMode => assert_eq!(fmi2EnterContinuousTimeMode(c), FMI2_OK),
        Terminated => assert_eq!(fmi2Terminate(c), FMI2_OK),
        Error => {
            let unknown = fmu.table().len() as u32;
            let mut v = 0.0;
            assert_eq!(fmi2GetReal(c, &unknown, 1, &mut v), FMI2_ERROR);
        }
        _ => {}
    }
    c
}

/// An FMU state of a running instance of the same FMU and interface.
unsafe fn donor_state(fmu: Fmu, kind: Fmi2Type) -> (Fmi2Component, Fmi2FmuState) {
    let donor = reach(
        fmu,
        kind,
        if kind == FMI2_CO_SIMULATION {
            StepComplete
        } else {
            EventMode
        },
    );
    let mut state: Fmi2FmuState = null_mut();
    assert_eq!(fmi2GetFMUstate(donor, &mut state), FMI2_OK);
    (donor, state)
}

unsafe fn donor_bytes(fmu: Fmu, kind: Fmi2Type) -> Vec<u8> {
    let (donor, mut state) = donor_state(fmu, kind);
    let mut size = 0;
    assert_eq!(fmi2SerializedFMUstateSize(donor, state, &mut size), FMI2_OK);
    let mut bytes = vec![0u8; size];
    assert_eq!(
        fmi2SerializeFMUstate(donor, state, bytes.as_mut_ptr().cast(), size),
        FMI2_OK
    );
    assert_eq!(fmi2FreeFMUstate(donor, &mut state), FMI2_OK);
    fmi2FreeInstance(donor);
    bytes
}

mod functions;
use functions::functions;

#[test]
fn every_function_in_every_state_answers_as_the_standard_says() {
    let functions = functions();
    // The 44 functions of FMI 2.0 less fmi2GetTypesPlatform, fmi2GetVersion (no instance),
    // fmi2Instantiate and fmi2FreeInstance (below), and three setters with references.
    assert_eq!(functions.len(), 43);
    let mut wrong = Vec::new();
    let mut cases = 0;
    for (fmu, kind) in [
        (Fmu::Controller, FMI2_CO_SIMULATION),
        (Fmu::Plant, FMI2_CO_SIMULATION),
        (Fmu::Plant, FMI2_MODEL_EXCHANGE),
    ] {
        let (states, interface): (&[State], _) = if kind == FMI2_CO_SIMULATION {
            (&CO_SIMULATION_STATES, Interface::CoSimulation)
        } else {
            (&MODEL_EXCHANGE_STATES, Interface::ModelExchange)
        };
        for (&state, route) in states
            .iter()
            .flat_map(|s| ROUTES.iter().map(move |r| (s, *r)))
        {
            for function in &functions {
                let serves =
                    function.interface == Interface::Both || function.interface == interface;
                let expected = if serves && function.legal.contains(&state) {
                    function.answer
                } else {
                    FMI2_ERROR
                };
                let got = unsafe {
                    let c = reach_by(fmu, kind, state, route);
                    let got = (function.call)(c, fmu, kind);
                    fmi2FreeInstance(c);
                    got
                };
                cases += 1;
                if got != expected {
                    wrong.push(format!(
                        "{} of {:?} ({}) in {state:?} ({route:?}): {got}, the standard's answer is {expected}",
                        function.name,
                        fmu,
                        if kind == FMI2_CO_SIMULATION {
                            "CS"
                        } else {
                            "ME"
                        },
                    ));
                }
            }
            // fmi2FreeInstance is legal in every state here, and frees.
            unsafe { fmi2FreeInstance(reach(fmu, kind, state)) };
        }
    }
    assert_eq!(cases, 43 * (5 + 5 + 6) * ROUTES.len());
    assert!(
        wrong.is_empty(),
        "{} of {cases} calls:\n{}",
        wrong.len(),
        wrong.join("\n")
    );
}

/// In initialization mode a Model Exchange master may read the states and their derivatives
/// (§3.2.3): they are the ones the parameters set so far start from, the same numbers the
/// instance reports once initialised.
#[test]
fn model_exchange_reads_the_initial_states_in_initialization_mode() {
    let table = Fmu::Plant.table();
    let vr = |name: &str| lyra_ffi::variables::index(table, name) as u32;
    unsafe {
        let c = reach(Fmu::Plant, FMI2_MODEL_EXCHANGE, InitializationMode);
        let names = [
            "q0[1]", "q0[2]", "q0[3]", "q0[4]", "w0[2]", "h0[3]", "hdot[1]",
        ];
        let values = [0.6, 0.8, 0.0, 0.0, 0.05, 0.3, 0.01];
        let vrs: Vec<u32> = names.iter().map(|n| vr(n)).collect();
        assert_eq!(fmi2SetReal(c, vrs.as_ptr(), 7, values.as_ptr()), FMI2_OK);
        let (mut x, mut dx) = ([0.0; 10], [0.0; 10]);
        assert_eq!(fmi2GetContinuousStates(c, x.as_mut_ptr(), 10), FMI2_OK);
        assert_eq!(fmi2GetDerivatives(c, dx.as_mut_ptr(), 10), FMI2_OK);
        assert_eq!(&x[..4], &[0.6, 0.8, 0.0, 0.0]);
        assert!(dx.iter().any(|d| *d != 0.0), "{dx:?}");
        assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
        let (mut x1, mut dx1) = ([0.0; 10], [0.0; 10]);
        assert_eq!(fmi2GetContinuousStates(c, x1.as_mut_ptr(), 10), FMI2_OK);
        assert_eq!(fmi2GetDerivatives(c, dx1.as_mut_ptr(), 10), FMI2_OK);
        assert_eq!((x, dx), (x1, dx1));
        fmi2FreeInstance(c);
    }
}

/// The controller's outputs can be read in initialization mode too (§3.2.3 lets a master do
/// so): they are the ones its parameters and inputs set so far give, the same numbers it
/// reports once initialised. A Jacobi master (fmpy's container FMU) hands them to the plant
/// for its first step.
#[test]
fn the_controller_computes_its_outputs_in_initialization_mode() {
    let table = Fmu::Controller.table();
    let vr = |name: &str| lyra_ffi::variables::index(table, name) as u32;
    unsafe {
        let c = reach(Fmu::Controller, FMI2_CO_SIMULATION, InitializationMode);
        let names = ["q[1]", "q[2]", "q[3]", "q[4]", "w[2]"];
        let values = [0.6, 0.8, 0.0, 0.0, 0.05];
        let vrs: Vec<u32> = names.iter().map(|n| vr(n)).collect();
        assert_eq!(fmi2SetReal(c, vrs.as_ptr(), 5, values.as_ptr()), FMI2_OK);
        let hdot: Vec<u32> = (1..=3).map(|i| vr(&format!("hdot[{i}]"))).collect();
        let mut during = [0.0; 3];
        assert_eq!(
            fmi2GetReal(c, hdot.as_ptr(), 3, during.as_mut_ptr()),
            FMI2_OK
        );
        // Law (1.6) at the default gains k_q = 0.2, k_ω = 1, the wheels at rest: the control
        // torque is −k_q q_v − k_ω ω = (−0.16, −0.05, 0) N·m, within the 0.2 N·m limit, and
        // the wheels take ḣ = −m.
        let expected = [0.16, 0.05, 0.0];
        for (got, want) in during.iter().zip(expected) {
            assert!((got - want).abs() < 1e-12, "{during:?}");
        }
        assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
        let mut after = [0.0; 3];
        assert_eq!(
            fmi2GetReal(c, hdot.as_ptr(), 3, after.as_mut_ptr()),
            FMI2_OK
        );
        assert_eq!(during, after);
        fmi2FreeInstance(c);
    }
}
