//! lyra-controller: attitude conventions, the Lyapunov laws of Mashtakov's dissertation, their
//! realisation with reaction wheels, and their accuracy bounds.
//!
//! Pure computation: no I/O, and no allocation on the per-sample path.
//!
//! Without the `std` feature (on by default) the crate is `#![no_std]` with no allocator and
//! holds the sample path only: [`attitude`], [`three_axis`], [`wheels`], [`step`], [`mekf`],
//! [`estimator`], the keep-out law on a given plan ([`keepout`]), fixed references
//! ([`guidance`]) and [`inertia`]; the `libm` feature then supplies f64's square root and
//! trigonometry.
//! The planners (keep-out heights and certificate, saddle search, desaturation,
//! routes), [`bounds`] and [`solar_pressure`] need `std`: they run before the loop, never in
//! a step.
//!
//! - [`attitude`]: frames, quaternion order and sign conventions for all of lyra;
//! - [`three_axis`]: the DCM (1.5), quaternion (1.6) and MRP tracking laws;
//! - [`wheels`]: the wheel realisation (1.7)–(1.8) with limits and distribution;
//! - [`bounds`]: accuracy under bounded disturbance (sec. 1.5–1.6) and gain design;
//! - [`keepout`]: keep-out cones and the slew law of sec. 2.4 (errata 1 sign);
//! - [`mekf`]: the attitude and gyro-bias estimator (multiplicative EKF), allocation-free;
//! - [`estimator`]: the MEKF fed by the gyro, with the tracker samples in flight;
//! - [`clock`]: when two sums of periods stand for one instant;
//! - [`single_axis`]: single-axis pointing, the standard (2.3) and half-angle (2.4) laws;
//! - [`guidance`]: references over time;
//! - [`inertia`]: admissibility of an inertia tensor;
//! - [`eigen`]: eigenvalues of symmetric 3×3 matrices in closed form;
//! - [`figure`]: numbers as messages show them, short at any magnitude;
//! - [`solar_pressure`]: solar radiation pressure on flat panels, exact (4.1) and simplified (4.4);
//! - [`step`]: the controller's sample step, guidance, law and realisation together.
//!
//! The small functions the plant and the simulation call at every step (the attitude
//! conventions, the realisation, the sample step) are `#[inline]`: across crates they are not
//! inlined otherwise, and without them the peer scenario costs measurably more per step
//! (`scripts/cli-us-per-step.sh` against a build without them). Within the other crates the
//! compiler inlines on its own, and they carry no such attributes.

#![cfg_attr(not(feature = "std"), no_std)]

#[cfg(not(any(feature = "std", feature = "libm")))]
compile_error!("lyra-controller needs `std` or `libm` for f64's square root and trigonometry");

pub mod attitude;
#[cfg(feature = "std")]
pub mod bounds;
pub mod clock;
pub mod eigen;
pub mod estimator;
pub mod figure;
pub mod guidance;
pub mod inertia;
#[cfg(feature = "std")]
pub mod jet;
pub mod keepout;
pub mod mekf;
pub mod single_axis;
#[cfg(feature = "std")]
pub mod solar_pressure;
pub mod step;
pub mod three_axis;
pub mod wheels;

/// A `#[panic_handler]` for a final artifact (a flight staticlib) whose crate graph has no std:
/// it expands to one exactly when this crate is built without std, which is when nothing in
/// the graph links std (std here would mean std's own handler, and a second one is an error).
/// No panic is reachable from the flight library's entry points (its symbol check), so the
/// handler only satisfies the linker.
#[cfg(not(feature = "std"))]
#[macro_export]
macro_rules! panic_handler_without_std {
    () => {
        #[panic_handler]
        fn panic(_: &core::panic::PanicInfo) -> ! {
            loop {
                core::hint::spin_loop();
            }
        }
    };
}

/// With std, std's handler stands.
#[cfg(feature = "std")]
#[macro_export]
macro_rules! panic_handler_without_std {
    () => {};
}

pub use attitude::Attitude;
pub use three_axis::{
    BodyState, GainError, LawOutput, LawTorque, Reference, ThreeAxisLaw, Unwinding,
};
pub use wheels::{MinimumTorque, Realisation, Saturation, Wheel, WheelArray};
