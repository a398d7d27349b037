//! Errors a user sees. Each names what is wrong, where, and the value.

use thiserror::Error;

/// A scenario file is invalid. Displayed as `file:line: field: message`.
#[derive(Debug, Error, Clone, PartialEq)]
pub struct ScenarioError {
    /// The file's path as given.
    pub file: String,
    /// 1-based line of the offending field, when known.
    pub line: Option<usize>,
    /// Dotted path of the field, like `wheels[1].axis` (empty for syntax errors).
    pub field: String,
    /// What is wrong, with the value.
    pub message: String,
}

impl std::fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some(l) = self.line {
            write!(f, ":{l}")?;
        }
        if !self.field.is_empty() {
            write!(f, ": {}", self.field)?;
        }
        write!(f, ": {}", self.message)
    }
}

/// Anything that stops `lyra run`.
#[derive(Debug, Error)]
pub enum RunError {
    #[error("{0}")]
    Scenario(#[from] ScenarioError),
    #[error("plant: {0}")]
    Plant(#[from] lyra_plant::PlantError),
    #[error("output: {0}")]
    Output(String),
}
