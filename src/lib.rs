//! lyra: Lyapunov-based spacecraft attitude control (after Y. V. Mashtakov's dissertation).
//!
//! This crate is the scenario runner and CLI. The laws live in [`lyra_controller`], the plants in
//! [`lyra_plant`].

pub mod campaign;
pub mod desat;
pub mod error;
pub mod keepout_mc;
pub mod output;
pub mod plots;
pub mod runner;
pub mod scenario;
pub mod scene_export;

pub use lyra_controller as controller;
pub use lyra_plant as plant;
