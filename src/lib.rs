//! lyra: Lyapunov-based spacecraft attitude control (after Y. V. Mashtakov's dissertation).
//!
//! This crate is the command line and its writers (CSV, GeoJSON, glTF, summary.json, PNG).
//! The simulation core is [`lyra_sim`], the laws are [`lyra_controller`], the plants
//! [`lyra_plant`]; their modules are re-exported here so one path serves users of the CLI's
//! library.

pub mod answers;
pub mod output;
pub mod plots;
pub mod run;
pub mod scene_export;

pub use lyra_controller as controller;
pub use lyra_plant as plant;
pub use lyra_sim::{
    campaign, control, desat, error, keepout_mc, observe, recording, scenario, simulation,
};
