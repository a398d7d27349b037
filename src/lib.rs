//! lyra: Lyapunov-based spacecraft attitude control (after Y. V. Mashtakov's dissertation).
//!
//! This crate is the command line. The simulation core is [`lyra_sim`], the writers
//! [`lyra_writers`], the laws [`lyra_controller`], the plants [`lyra_plant`]; their modules
//! are re-exported here so one path serves users of the CLI's library.

pub use lyra_controller as controller;
pub use lyra_plant as plant;
pub use lyra_sim::{
    answers, campaign, control, desat, error, keepout_mc, knowledge_bound, observe, recording, run,
    scenario, simulation,
};
pub use lyra_writers::{output, plots, scene_export, Outputs};

pub mod flight_config;
