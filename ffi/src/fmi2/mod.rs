//! FMI 2.0 (Co-Simulation, and Model Exchange for the plant), hand-written over the models.
//!
//! - [`types`]: the C types;
//! - [`instance`]: the state machine (one bit per state, one mask per function, after the
//!   standard's tables of legal calls), logging and the checks;
//! - [`states`]: the state bits and shared masks;
//! - [`snapshot`]: FMU states and their serialized bytes;
//! - [`exports`]: the 44 `fmi2…` symbols, each catching panics (a panic becomes fmi2Fatal);
//! - [`description`]: `modelDescription.xml`, generated from the variable tables.
//!
//! One shared library serves both FMUs: `fmi2Instantiate` picks the model by its GUID.
//! An FMI 3.0 front would sit beside this module over the same [`crate::models`].

pub mod description;
pub mod exports;
pub mod instance;
pub mod snapshot;
pub mod states;
pub mod types;

use crate::models::{controller::ControllerModel, plant::PlantModel, Model};

/// The FMUs this library provides.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fmu {
    Controller,
    Plant,
}

impl Fmu {
    pub const ALL: [Fmu; 2] = [Fmu::Controller, Fmu::Plant];

    /// The model identifier (and the .so's file name).
    pub fn model_identifier(self) -> &'static str {
        match self {
            Fmu::Controller => "LyraController",
            Fmu::Plant => "LyraPlant",
        }
    }

    /// The GUID, fixed per model and version.
    pub fn guid(self) -> &'static str {
        match self {
            Fmu::Controller => {
                concat!("{lyra-controller-", env!("CARGO_PKG_VERSION"), "-6b1f3c2a}")
            }
            Fmu::Plant => concat!("{lyra-plant-", env!("CARGO_PKG_VERSION"), "-9e4d7a10}"),
        }
    }

    /// Whether it offers Model Exchange.
    pub fn model_exchange(self) -> bool {
        self == Fmu::Plant
    }

    pub fn from_guid(guid: &str) -> Option<Fmu> {
        Fmu::ALL.into_iter().find(|f| f.guid() == guid)
    }

    pub fn new_model(self) -> Box<dyn Model> {
        match self {
            Fmu::Controller => Box::new(ControllerModel::default()),
            Fmu::Plant => Box::new(PlantModel::default()),
        }
    }

    pub fn table(self) -> &'static [crate::variables::Variable] {
        match self {
            Fmu::Controller => crate::models::controller::table(),
            Fmu::Plant => crate::models::plant::table(),
        }
    }
}
