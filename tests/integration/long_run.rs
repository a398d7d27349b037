//! A converging run must never compute on subnormal numbers (which slow x86 by up to 100×):
//! peer_basilisk for 36 000 s drives its errors to zero, through the plant's flush threshold.

use lyra::scenario::Scenario;
use lyra::simulation::Simulation;
use std::path::Path;

/// peer_basilisk lengthened to 36 000 s, recording every `every`-th sample.
fn long_peer(every: u64) -> Simulation {
    let mut s =
        Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/peer_basilisk.toml"))
            .unwrap();
    s.duration = 36000.0;
    s.record_every = every;
    Simulation::from_scenario(s).unwrap()
}

#[test]
fn state_never_holds_subnormal_numbers_as_errors_decay() {
    let (rec, stats) = long_peer(100).run(|_| {}).unwrap();
    assert_eq!(
        stats.final_err_angle_rad, 0.0,
        "the error decays below every normal number"
    );
    let mut subnormal = 0;
    for name in [
        "q_x",
        "q_y",
        "q_z",
        "w_x",
        "w_y",
        "w_z",
        "h_x",
        "h_y",
        "h_z",
        "h_wheel_1",
        "h_wheel_2",
        "h_wheel_3",
    ] {
        subnormal += rec
            .column(name)
            .unwrap()
            .iter()
            .filter(|v| **v != 0.0 && !v.is_normal())
            .count();
    }
    assert_eq!(subnormal, 0);
}

/// The x86 MXCSR's sticky flags: denormal operand (bit 1) and underflow (bit 4).
#[cfg(target_arch = "x86_64")]
mod fp_flags {
    const DENORMAL: u32 = 1 << 1;
    const UNDERFLOW: u32 = 1 << 4;

    fn read() -> u32 {
        let mut csr = 0u32;
        // SAFETY: stmxcsr stores the thread's 32-bit MXCSR into `csr` and nothing else.
        unsafe { std::arch::asm!("stmxcsr [{}]", in(reg) &mut csr, options(nostack)) };
        csr
    }

    fn write(csr: u32) {
        // SAFETY: ldmxcsr loads `csr`, which comes from `read` with only sticky flags cleared,
        // so rounding and exception masks are unchanged.
        unsafe { std::arch::asm!("ldmxcsr [{}]", in(reg) &csr, options(nostack, readonly)) };
    }

    /// Clear the flags; return which of them were raised since.
    pub fn watch() -> impl FnOnce() -> (bool, bool) {
        write(read() & !(DENORMAL | UNDERFLOW));
        || {
            let csr = read();
            (csr & DENORMAL != 0, csr & UNDERFLOW != 0)
        }
    }
}

/// Not only the state: no operation anywhere in the loop (law, wheels, every RK4 stage, the
/// recorded samples' diagnostics) may take or produce a subnormal number, or underflow to zero,
/// as the errors decay to zero. Each such operation costs x86 a microcode
/// assist; a flush threshold that only kept the stored state normal let ½ ω⊗Λ in the stages
/// underflow, and peer_basilisk ran 1.6× slower over a quarter of this run.
#[cfg(target_arch = "x86_64")]
#[test]
fn no_operation_underflows_as_errors_decay() {
    // As shipped, every 10th sample recorded, so the rows' diagnostics are watched too.
    let mut sim = long_peer(10);
    let raised = fp_flags::watch();
    let (_, stats) = sim.run(|_| {}).unwrap();
    let (denormal, underflow) = raised();
    assert_eq!(stats.final_err_angle_rad, 0.0, "the run decays to zero");
    assert!(!denormal, "an operation took a subnormal operand");
    assert!(!underflow, "an operation underflowed");
}
