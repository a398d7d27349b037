//! No code: this crate only unifies dependency features between the workspace build and
//! maturin's build of the Python extension (see its Cargo.toml).
