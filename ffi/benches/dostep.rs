//! What a co-simulation sample of LyraController costs through the FMI C ABI beyond the
//! controller's own computation. `cargo bench -p lyra-ffi --bench dostep`.
//!
//! - `controller_core`: the controller's computation written out with its law, wheels, inertia
//!   and reference as constants: the controller step (the law and the wheel realisation), then
//!   V and the error angle;
//! - `controller_model`: the controller FMU's model called directly (the baseline): the 10
//!   state values written into it, its outputs computed, the 3 hdot values read. It computes
//!   what `controller_core` does, from parameters and a reference it reads at run time, as
//!   the FMU must;
//! - `fmi2_sample`: fmi2SetReal of the 10 state inputs, fmi2DoStep, fmi2GetReal of the 3 hdot
//!   outputs, through the exported `extern "C"` functions, as a master calls them.
//!
//! Overhead of the C ABI = fmi2_sample − controller_model (BENCHMARKS.md).

use criterion::{criterion_group, criterion_main, Criterion};
use lyra_controller::step::{ControllerStep, Guidance, LawSample};
use lyra_controller::{
    Attitude, BodyState, MinimumTorque, Reference, ThreeAxisLaw, Unwinding, WheelArray,
};
use lyra_ffi::fmi2::exports::*;
use lyra_ffi::fmi2::types::*;
use lyra_ffi::fmi2::Fmu;
use lyra_ffi::variables::index;
use nalgebra::{Matrix3, Vector3};
use std::ffi::CString;
use std::hint::black_box;

const STATE: [f64; 10] = [0.9, 0.3, -0.2, 0.24, 0.01, -0.02, 0.005, 0.1, 0.0, -0.05];

fn core(c: &mut Criterion) {
    let law = ThreeAxisLaw::Quaternion {
        k_q: 0.2,
        k_w: 1.0,
        unwinding: Unwinding::PositiveScalar,
    };
    let wheels = WheelArray::orthogonal(1.0, 0.2, 50.0, MinimumTorque::None).unwrap();
    let j = Matrix3::from_diagonal(&Vector3::new(2.0, 3.0, 4.0));
    let r = Reference::inertial(Attitude::identity());
    c.bench_function("controller_core", |b| {
        b.iter(|| {
            let s = black_box(STATE);
            let state = BodyState {
                attitude: Attitude::from_scalar_first([s[0], s[1], s[2], s[3]]).unwrap(),
                w: Vector3::new(s[4], s[5], s[6]),
                h: Vector3::new(s[7], s[8], s[9]),
            };
            // What LyraController's outputs are: the one controller step, then V and the
            // error angle.
            let step = ControllerStep {
                guidance: Guidance::track(&law, &r),
                inertia: &j,
                wheels: &wheels,
                hold: 0.1,
            };
            let mut rates = [0.0; 3];
            let (sample, real) = step.sample(
                0.0,
                &state,
                &[s[7], s[8], s[9]],
                &Vector3::zeros(),
                &mut rates,
            );
            let LawSample::Track(torque) = sample else {
                unreachable!("a tracking law")
            };
            black_box((law.diagnose(&torque, &j), real))
        })
    });
}

fn model(c: &mut Criterion) {
    use lyra_ffi::models::{controller::ControllerModel, Model};
    let table = Fmu::Controller.table();
    let first_input = index(table, "q[1]");
    let first_output = index(table, "hdot[1]");
    assert_eq!(index(table, "h[3]"), first_input + 9);
    let mut m = ControllerModel::default();
    m.initialise(0.0).unwrap();
    c.bench_function("controller_model", |b| {
        b.iter(|| {
            let s = black_box(STATE);
            // q, w and h are consecutive in the table, as the FMI path writes them.
            m.values_mut()[first_input..first_input + 10].copy_from_slice(&s);
            m.refresh_outputs().unwrap();
            let v = m.values();
            black_box([v[first_output], v[first_output + 1], v[first_output + 2]])
        })
    });
}

fn through_fmi(c: &mut Criterion) {
    let name = CString::new("bench").unwrap();
    let guid = CString::new(Fmu::Controller.guid()).unwrap();
    let table = Fmu::Controller.table();
    let inputs: Vec<u32> = [
        "q[1]", "q[2]", "q[3]", "q[4]", "w[1]", "w[2]", "w[3]", "h[1]", "h[2]", "h[3]",
    ]
    .iter()
    .map(|n| index(table, n) as u32)
    .collect();
    let outputs: Vec<u32> = (1..=3)
        .map(|i| index(table, &format!("hdot[{i}]")) as u32)
        .collect();
    unsafe {
        let inst = fmi2Instantiate(
            name.as_ptr(),
            FMI2_CO_SIMULATION,
            guid.as_ptr(),
            std::ptr::null(),
            std::ptr::null(),
            0,
            0,
        );
        fmi2SetupExperiment(inst, 0, 0.0, 0.0, 0, 0.0);
        fmi2EnterInitializationMode(inst);
        fmi2ExitInitializationMode(inst);
        let mut t = 0.0;
        let mut hdot = [0.0; 3];
        c.bench_function("fmi2_sample", |b| {
            b.iter(|| {
                let s = black_box(STATE);
                fmi2SetReal(inst, inputs.as_ptr(), 10, s.as_ptr());
                fmi2DoStep(inst, t, 0.1, 1);
                t += 0.1;
                fmi2GetReal(inst, outputs.as_ptr(), 3, hdot.as_mut_ptr());
                black_box(hdot)
            })
        });
        fmi2FreeInstance(inst);
    }
}

criterion_group!(benches, core, model, through_fmi);
criterion_main!(benches);
