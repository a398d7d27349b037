//! Errors a user sees. Each names what is wrong, where, and the value.

use thiserror::Error;

/// A scenario file is invalid. Displayed as `file:line: field: message`.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioError {
    /// The file's path as given.
    pub file: String,
    /// 1-based line of the offending field, when known.
    pub line: Option<usize>,
    /// Dotted path of the field, like `wheels[1].axis` (empty for syntax errors).
    pub field: String,
    /// The field's value as the file writes it (like `-0.5` or `[1, 0, 0]`), when the field
    /// is in the file: the message says the same in its own words.
    pub value: Option<String>,
    /// What is wrong, with the value.
    pub message: String,
    /// The typed error behind the message, where one exists (a campaign rejects a draw by it).
    pub cause: Option<Box<Cause>>,
}

/// The typed errors a scenario refusal can come from.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum Cause {
    /// The inertia is no body's.
    #[error(transparent)]
    Inertia(#[from] lyra_controller::inertia::InertiaError),
    /// No "auto" gains certify the requirement.
    #[error(transparent)]
    GainDesign(#[from] lyra_controller::bounds::HeldDesignError),
    /// The Rapier scene cannot be built.
    #[error(transparent)]
    Scene(#[from] lyra_plant::rapier::SceneError),
}

impl Cause {
    /// A non-physical inertia: the spacecraft's, or a Rapier body's.
    pub fn is_inertia(&self) -> bool {
        matches!(
            self,
            Cause::Inertia(_) | Cause::Scene(lyra_plant::rapier::SceneError::Inertia { .. })
        )
    }
}

impl ScenarioError {
    /// This error, caused by `cause`.
    pub fn caused_by(mut self, cause: impl Into<Cause>) -> Self {
        self.cause = Some(Box::new(cause.into()));
        self
    }
}

impl std::error::Error for ScenarioError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.cause
            .as_deref()
            .map(|c| c as &(dyn std::error::Error + 'static))
    }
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

/// Why a campaign or a Monte Carlo could not start.
#[derive(Debug, Error)]
pub enum CampaignError {
    /// The base scenario does not parse or validate (the error names file, line, field).
    #[error("{0}")]
    Base(ScenarioError),
    /// The thread pool could not start.
    #[error("--threads: cannot start {threads} threads: {source}")]
    Threads {
        /// Threads asked for.
        threads: usize,
        /// rayon's refusal.
        source: rayon::ThreadPoolBuildError,
    },
    /// A run asked for that the campaign does not have.
    #[error("runs: run {index} is not in the campaign, which has runs 0 to {} (runs = {runs})", runs.saturating_sub(1))]
    RunIndex {
        /// The index asked for.
        index: usize,
        /// The campaign's number of runs.
        runs: usize,
    },
    /// The campaign's results would pass what it may hold: `runs.csv` and `report.json` are
    /// written all or nothing, so every run's row is held until the end.
    #[error("{}: runs: {runs} runs would make runs.csv about {} of {columns} columns, more than the {} a campaign holds in memory to write its results all or nothing: split it into campaigns of fewer runs with different seeds", match at.1 { Some(line) => format!("{}:{line}", at.0), None => at.0.clone() }, size(*bytes), size(*limit))]
    TooLarge {
        /// The campaign file and the line of its `runs`.
        at: (String, Option<usize>),
        /// The campaign's runs.
        runs: usize,
        /// Columns of runs.csv.
        columns: usize,
        /// Bytes runs.csv would take at the most.
        bytes: u64,
        /// The limit, bytes.
        limit: u64,
    },
    /// The keep-out Monte Carlo's results would pass what it may hold: every case's result
    /// is held until cases.csv and the report are written.
    #[error("--cases: {cases} cases would hold about {} of results until cases.csv is written, more than the {} a Monte Carlo may hold: run fewer cases, with other seeds for more", size(*bytes), size(*limit))]
    TooManyCases {
        /// Cases asked for.
        cases: usize,
        /// Bytes their results take.
        bytes: u64,
        /// The limit, bytes.
        limit: u64,
    },
    /// The base scenario has something the FMUs do not.
    #[error("the base scenario cannot run as FMUs: {0}")]
    NotFmu(&'static str),
}

impl CampaignError {
    /// A thread pool's refusal.
    pub fn threads(threads: usize, source: rayon::ThreadPoolBuildError) -> Self {
        CampaignError::Threads { threads, source }
    }
}

/// A byte count for people.
pub(crate) fn size(bytes: u64) -> String {
    let b = bytes as f64;
    if b >= (1u64 << 30) as f64 {
        format!("{:.1} GiB", b / (1u64 << 30) as f64)
    } else {
        format!("{:.1} MiB", b / (1u64 << 20) as f64)
    }
}
