//! The ffi crate's tests, one binary (a binary per file, and the library's own test build,
//! each cost the test command a compile and a link): the C API, the C example, misuse of the
//! FMI exports and random call sequences, the packaged FMUs as a host loads them, and the
//! tunable gains.

mod c_example;
mod call_sequences;
mod call_sequences3;
mod calls;
mod calls3;
mod capi;
mod description;
mod fmi3_arrays;
mod fmu_state;
mod misuse;
mod packaged_fmu;
mod sensors;
mod state_walk;
mod state_walk3;
mod support;
mod tunable;
