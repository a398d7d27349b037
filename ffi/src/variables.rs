//! The one table of FMU variables. Getters, setters, defaults and the generated
//! `modelDescription.xml` all read it; a test checks the XML against it.

/// FMI causality.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    Input,
    Output,
    /// A state derivative (Model Exchange).
    Local,
}

/// FMI variability.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    Fixed,
    /// A parameter the master may change between steps (co-simulation) or in event mode
    /// (Model Exchange); the model rebuilds what depends on it ([`crate::models::Model::retune`]).
    Tunable,
    Continuous,
    Discrete,
}

/// FMI base type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Real,
    Integer,
}

/// One scalar variable. Its value reference is its index in the model's table.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    /// FMI structured name, 1-based: `q[1]`, `J[2,3]`.
    pub name: String,
    pub kind: Kind,
    pub causality: Causality,
    pub variability: Variability,
    /// Unit name as declared in the model description (`None` for dimensionless).
    pub unit: Option<&'static str>,
    /// Start value (Integer variables hold whole numbers).
    pub start: f64,
    pub description: String,
    /// For a state derivative: the value reference of its state.
    pub derivative_of: Option<usize>,
    /// For an Integer that picks one of named choices: its FMI Enumeration type.
    pub enumeration: Option<Enumeration>,
    /// The magnitude a Real typically has (FMI's `nominal`; None: the standard's 1). For a
    /// continuous state it scales the master's absolute tolerance (fmpy's CVode takes
    /// rtol × nominal).
    pub nominal: Option<f64>,
}

/// An FMI 2.0 Enumeration type: its items take the values 0, 1, … in order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Enumeration {
    /// The declared type's name in `TypeDefinitions`.
    pub type_name: &'static str,
    /// (item name, its description), value = position.
    pub items: &'static [(&'static str, &'static str)],
}

/// The enumeration types `table`'s variables use, each once, in the order of first use (both
/// generations' `TypeDefinitions`).
pub fn enumeration_types(table: &[Variable]) -> Vec<Enumeration> {
    let mut types: Vec<Enumeration> = Vec::new();
    for e in table.iter().filter_map(|v| v.enumeration) {
        if !types.iter().any(|t| t.type_name == e.type_name) {
            types.push(e);
        }
    }
    types
}

impl Enumeration {
    /// True when `value` is one of the items' values.
    pub fn admits(&self, value: f64) -> bool {
        value >= 0.0 && value < self.items.len() as f64 && value.fract() == 0.0
    }
}

/// Parameters are fixed; inputs and outputs vary continuously.
fn variability_of(causality: Causality) -> Variability {
    match causality {
        Causality::Parameter => Variability::Fixed,
        _ => Variability::Continuous,
    }
}

/// Builds a table in value-reference order.
#[derive(Default)]
pub struct TableBuilder {
    vars: Vec<Variable>,
}

impl TableBuilder {
    /// Add the elements `name[1..n]`, one per start value.
    pub fn vector(
        mut self,
        name: &str,
        starts: &[f64],
        causality: Causality,
        unit: Option<&'static str>,
        description: &str,
    ) -> Self {
        let variability = variability_of(causality);
        for (i, s) in starts.iter().enumerate() {
            self.vars.push(Variable {
                name: format!("{name}[{}]", i + 1),
                kind: Kind::Real,
                causality,
                variability,
                unit,
                start: *s,
                description: format!("{description}, component {}", i + 1),
                derivative_of: None,
                enumeration: None,
                nominal: None,
            });
        }
        self
    }

    /// Add one Real scalar.
    pub fn scalar(
        mut self,
        name: &str,
        start: f64,
        causality: Causality,
        unit: Option<&'static str>,
        description: &str,
    ) -> Self {
        let variability = variability_of(causality);
        self.vars.push(Variable {
            name: name.to_string(),
            kind: Kind::Real,
            causality,
            variability,
            unit,
            start,
            description: description.to_string(),
            derivative_of: None,
            enumeration: None,
            nominal: None,
        });
        self
    }

    /// Make the last variable added a tunable parameter.
    pub fn tunable(mut self) -> Self {
        if let Some(v) = self.vars.last_mut() {
            debug_assert_eq!(v.causality, Causality::Parameter);
            v.variability = Variability::Tunable;
        }
        self
    }

    /// Give every element of the vector `name` (`name[1]`, `name[2]`, …) the nominal value
    /// `nominal`.
    pub fn nominal(mut self, name: &str, nominal: f64) -> Self {
        let prefix = format!("{name}[");
        for v in self.vars.iter_mut().filter(|v| v.name.starts_with(&prefix)) {
            v.nominal = Some(nominal);
        }
        self
    }

    /// An Integer parameter that picks one of `kind`'s items (an FMI Enumeration).
    pub fn enumeration(
        mut self,
        name: &str,
        start: i32,
        kind: Enumeration,
        description: &str,
    ) -> Self {
        self = self.integer(name, start, description);
        if let Some(v) = self.vars.last_mut() {
            v.enumeration = Some(kind);
        }
        self
    }

    /// Add one Integer parameter.
    pub fn integer(mut self, name: &str, start: i32, description: &str) -> Self {
        self.vars.push(Variable {
            name: name.to_string(),
            kind: Kind::Integer,
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            unit: None,
            start: start as f64,
            description: description.to_string(),
            derivative_of: None,
            enumeration: None,
            nominal: None,
        });
        self
    }

    /// The 3×3 matrix `name[i,j]`, row-major.
    pub fn matrix(
        mut self,
        name: &str,
        start: [[f64; 3]; 3],
        unit: &'static str,
        description: &str,
    ) -> Self {
        for (i, row) in start.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                self.vars.push(Variable {
                    name: format!("{name}[{},{}]", i + 1, j + 1),
                    kind: Kind::Real,
                    causality: Causality::Parameter,
                    variability: Variability::Fixed,
                    unit: Some(unit),
                    start: *v,
                    description: format!("{description}, row {}, column {}", i + 1, j + 1),
                    derivative_of: None,
                    enumeration: None,
                    nominal: None,
                });
            }
        }
        self
    }

    /// Add `der(x)` for every variable `x` already in the table whose name starts with one of
    /// `states` followed by `[` (the continuous states, in table order).
    pub fn derivatives(
        mut self,
        states: &[&str],
        unit_of: impl Fn(&str) -> Option<&'static str>,
    ) -> Self {
        let found: Vec<(usize, String)> = self
            .vars
            .iter()
            .enumerate()
            .filter(|(_, v)| states.iter().any(|s| v.name.starts_with(&format!("{s}["))))
            .map(|(i, v)| (i, v.name.clone()))
            .collect();
        for (i, name) in found {
            self.vars.push(Variable {
                name: format!("der({name})"),
                kind: Kind::Real,
                causality: Causality::Local,
                variability: Variability::Continuous,
                unit: unit_of(&name),
                start: 0.0,
                description: format!("time derivative of {name}"),
                derivative_of: Some(i),
                enumeration: None,
                nominal: None,
            });
        }
        self
    }

    pub fn build(self) -> Vec<Variable> {
        self.vars
    }
}

/// Index of the variable named `name` (panics if absent: tables are static and tested).
pub fn index(table: &[Variable], name: &str) -> usize {
    table
        .iter()
        .position(|v| v.name == name)
        .unwrap_or_else(|| panic!("no FMU variable {name}"))
}
