//! lyra-sim: the core every front end calls (the CLI, campaigns, the FMUs where they need
//! more than the controller, and the Python package).
//!
//! Data flows one way: a [`scenario`] (TOML or values) is validated once into objects; a
//! [`simulation::Simulation`] runs the one closed loop (the controller's sample step, the
//! plant, the clock), and [`observe`]rs watch every sample and integration step (the
//! recorder, the run's figures, monitors, stop rules, progress). [`run`] takes a scenario
//! from its file to its finished results; the writers (`lyra-writers`) turn those into files.
//!
//! - [`control`]: what a run controls by (a tracking law or a planned keep-out slew);
//! - [`recording`]: the output columns and the recorded rows;
//! - [`desat`]: chapter 4's event-driven loop (continuous control, adaptive clock), with its
//!   Sun-keeping turns and its Sun-angle watcher;
//! - [`campaign`], [`keepout_mc`]: dispersed runs on all cores;
//! - [`ground_track`]: routes and ground tracks as GeoJSON (geodetic WGS-84 by default);
//! - [`answers`]: the accuracy bounds and gains `lyra bounds` and `lyra design` print;
//! - [`error`]: the errors a user sees.

pub mod actuation;
pub mod answers;
pub mod campaign;
pub use lyra_controller::clock;
pub mod control;
pub mod desat;
pub mod error;
pub mod ground_track;
pub mod keepout_mc;
pub mod knowledge;
pub mod knowledge_bound;
pub mod observe;
pub mod plant;
pub mod recording;
pub mod run;
pub mod scenario;
pub mod sensors;
pub mod simulation;
