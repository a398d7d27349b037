//! Fuel-free wheel desaturation with solar-pressure and gravity-gradient torques (chapter 4).

pub mod solver;
