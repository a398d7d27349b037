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
//! - `fmi2_overhead_paired`: the difference itself, from alternating blocks of the two.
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
use std::time::{Duration, Instant};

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

/// The controller FMU's model, written and read directly: the baseline.
struct DirectModel {
    model: lyra_ffi::models::controller::ControllerModel,
    first_input: usize,
    first_output: usize,
}

impl DirectModel {
    fn new() -> Self {
        use lyra_ffi::models::Model;
        let table = Fmu::Controller.table();
        let first_input = index(table, "q[1]");
        let first_output = index(table, "hdot[1]");
        assert_eq!(index(table, "h[3]"), first_input + 9);
        let mut model = lyra_ffi::models::controller::ControllerModel::default();
        model.initialise(0.0).unwrap();
        Self {
            model,
            first_input,
            first_output,
        }
    }

    /// One sample: q, w and h written (consecutive in the table, as the FMI path writes
    /// them), the outputs computed, hdot read.
    #[inline(always)]
    fn sample(&mut self, s: &[f64; 10]) -> [f64; 3] {
        use lyra_ffi::models::Model;
        let (i, o) = (self.first_input, self.first_output);
        self.model.values_mut()[i..i + 10].copy_from_slice(s);
        self.model.refresh_outputs().unwrap();
        let v = self.model.values();
        [v[o], v[o + 1], v[o + 2]]
    }
}

/// A LyraController instance in step mode, called through the exported functions.
struct ThroughFmi {
    inst: Fmi2Component,
    inputs: Vec<u32>,
    outputs: Vec<u32>,
    t: f64,
}

impl ThroughFmi {
    fn new() -> Self {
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
            assert!(!inst.is_null());
            assert_eq!(fmi2SetupExperiment(inst, 0, 0.0, 0.0, 0, 0.0), FMI2_OK);
            assert_eq!(fmi2EnterInitializationMode(inst), FMI2_OK);
            assert_eq!(fmi2ExitInitializationMode(inst), FMI2_OK);
            Self {
                inst,
                inputs,
                outputs,
                t: 0.0,
            }
        }
    }

    /// One sample as a master takes it: the 10 inputs set, one step, hdot read.
    #[inline(always)]
    fn sample(&mut self, s: &[f64; 10]) -> [f64; 3] {
        let mut hdot = [0.0; 3];
        unsafe {
            fmi2SetReal(self.inst, self.inputs.as_ptr(), 10, s.as_ptr());
            fmi2DoStep(self.inst, self.t, 0.1, 1);
            self.t += 0.1;
            fmi2GetReal(self.inst, self.outputs.as_ptr(), 3, hdot.as_mut_ptr());
        }
        hdot
    }
}

impl Drop for ThroughFmi {
    fn drop(&mut self) {
        unsafe { fmi2FreeInstance(self.inst) }
    }
}

fn model(c: &mut Criterion) {
    let mut direct = DirectModel::new();
    c.bench_function("controller_model", |b| {
        b.iter(|| black_box(direct.sample(&black_box(STATE))))
    });
}

fn through_fmi(c: &mut Criterion) {
    let mut fmi = ThroughFmi::new();
    c.bench_function("fmi2_sample", |b| {
        b.iter(|| black_box(fmi.sample(&black_box(STATE))))
    });
}

/// Samples in each block of the paired measurement: long enough (about 15 µs a block) that
/// the clock's reading costs little against it, short enough that what else the machine does
/// weighs alike on the two blocks of a pair.
const BLOCK: usize = 64;

/// The overhead itself, measured in pairs: a block of samples through the model, then a block
/// through the FMI path (the order alternating from pair to pair, so that neither always comes
/// second to a warm cache), and each criterion sample reports the median of its pairs'
/// differences per sample. A pair that an interrupt or another process hit is an outlier
/// the median ignores; on a quiet machine the figure is `fmi2_sample` − `controller_model`.
fn overhead(c: &mut Criterion) {
    let mut direct = DirectModel::new();
    let mut fmi = ThroughFmi::new();
    c.bench_function("fmi2_overhead_paired", |b| {
        b.iter_custom(|iters| {
            let pairs = (iters as usize).div_ceil(BLOCK);
            let mut gaps = Vec::with_capacity(pairs);
            for pair in 0..pairs {
                let mut time_model = || {
                    let t0 = Instant::now();
                    for _ in 0..BLOCK {
                        black_box(direct.sample(&black_box(STATE)));
                    }
                    t0.elapsed().as_secs_f64()
                };
                let mut time_fmi = || {
                    let t0 = Instant::now();
                    for _ in 0..BLOCK {
                        black_box(fmi.sample(&black_box(STATE)));
                    }
                    t0.elapsed().as_secs_f64()
                };
                let (model, through) = if pair % 2 == 0 {
                    let m = time_model();
                    (m, time_fmi())
                } else {
                    let f = time_fmi();
                    (time_model(), f)
                };
                gaps.push((through - model) / BLOCK as f64);
            }
            gaps.sort_by(f64::total_cmp);
            // A negative median (no overhead the clock can see) reports as zero.
            let per_sample = gaps[gaps.len() / 2].max(0.0);
            Duration::from_secs_f64(per_sample * iters as f64)
        })
    });
}

criterion_group!(benches, core, model, through_fmi, overhead);
criterion_main!(benches);
