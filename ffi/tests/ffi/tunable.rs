//! Tunable gains: the controller's law gains may be changed between communication steps
//! (FMI 2.0 §2.2.7, variability "tunable"), the law is rebuilt with them at once, and a value
//! the law refuses changes nothing. Every other parameter stays fixed after initialisation.

use super::support::initializing;
use lyra_ffi::fmi2::exports::*;
use lyra_ffi::fmi2::types::*;
use lyra_ffi::fmi2::Fmu;
use lyra_ffi::variables::{index, Causality, Variability};

const TUNABLE: [&str; 5] = ["k_q", "k_a", "k_w", "K", "P"];

fn vr(name: &str) -> u32 {
    index(Fmu::Controller.table(), name) as u32
}

fn read(c: Fmi2Component, name: &str) -> f64 {
    let mut v = f64::NAN;
    assert_eq!(unsafe { fmi2GetReal(c, &vr(name), 1, &mut v) }, FMI2_OK);
    v
}

fn m_ctrl(c: Fmi2Component) -> [f64; 3] {
    let first = vr("m_ctrl[1]");
    let vrs = [first, first + 1, first + 2];
    let mut m = [0.0; 3];
    assert_eq!(
        unsafe { fmi2GetReal(c, vrs.as_ptr(), 3, m.as_mut_ptr()) },
        FMI2_OK
    );
    m
}

fn set(c: Fmi2Component, name: &str, value: f64) -> Fmi2Status {
    unsafe { fmi2SetReal(c, &vr(name), 1, &value) }
}

#[test]
fn the_gains_are_the_only_tunable_parameters() {
    for fmu in Fmu::ALL {
        for v in fmu.table() {
            let tunable = fmu == Fmu::Controller && TUNABLE.contains(&v.name.as_str());
            assert_eq!(v.variability == Variability::Tunable, tunable, "{}", v.name);
            if tunable {
                assert_eq!(v.causality, Causality::Parameter);
            }
        }
    }
    let xml = lyra_ffi::fmi2::description::model_description(Fmu::Controller);
    for name in TUNABLE {
        let line = xml
            .lines()
            .find(|l| l.contains(&format!("name=\"{name}\"")))
            .unwrap();
        assert!(line.contains("variability=\"tunable\""), "{line}");
    }
}

/// Between steps, a new k_q takes effect at the next output: at rest (ω = 0, h = 0, a fixed
/// reference, no modelled torque) the quaternion law (1.6) is −k_q times a function of the
/// attitude error alone, so doubling k_q doubles the control torque exactly. A non-positive
/// gain is refused and the old one kept; the inertia, a fixed parameter, is refused.
#[test]
fn a_gain_set_between_steps_retunes_the_law() {
    unsafe {
        let c = initializing(Fmu::Controller, FMI2_CO_SIMULATION);
        // 60° about an oblique axis, far from the torque limit M0 = 0.2 N·m at k_q = 0.2, 0.4.
        let half = 30f64.to_radians();
        let axis = [1.0, 2.0, -2.0].map(|x: f64| x / 3.0);
        let q = [
            half.cos(),
            axis[0] * half.sin(),
            axis[1] * half.sin(),
            axis[2] * half.sin(),
        ];
        let first = vr("q[1]");
        let vrs = [first, first + 1, first + 2, first + 3];
        assert_eq!(fmi2SetReal(c, vrs.as_ptr(), 4, q.as_ptr()), FMI2_OK);
        assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, 1), FMI2_OK);
        let before = m_ctrl(c);
        assert!(before.iter().any(|m| m.abs() > 1e-3), "{before:?}");

        assert_eq!(set(c, "k_q", 2.0 * read(c, "k_q")), FMI2_OK);
        let after = m_ctrl(c);
        for (a, b) in after.iter().zip(before) {
            assert_eq!(*a, 2.0 * b, "{after:?} against {before:?}");
        }
        assert_eq!(fmi2DoStep(c, 0.1, 0.1, 1), FMI2_OK);
        assert_eq!(m_ctrl(c), after);

        // Refused values change nothing (the instance is then in the error state, where
        // values may still be read).
        assert_eq!(set(c, "k_q", -1.0), FMI2_ERROR);
        assert_eq!(read(c, "k_q"), 0.4);
        assert_eq!(m_ctrl(c), after);
        fmi2FreeInstance(c);

        let c = initializing(Fmu::Controller, FMI2_CO_SIMULATION);
        assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK);
        assert_eq!(set(c, "J[1,1]", 2.5), FMI2_ERROR);
        assert_eq!(read(c, "J[1,1]"), 2.0);
        fmi2FreeInstance(c);
    }
}
