//! `modelDescription.xml`, generated from the same variable tables the code reads and writes.

use super::instance::CATEGORIES;
use super::Fmu;
use crate::variables::{Causality, Kind, Variability, Variable};
use std::fmt::Write as _;

/// SI base-unit exponents (kg, m, s, rad) of every unit the tables use.
pub(crate) const UNITS: [(&str, [i32; 4]); 15] = [
    ("kg", [1, 0, 0, 0]),
    ("m", [0, 1, 0, 0]),
    ("kg.m2", [1, 2, 0, 0]),
    ("N/m", [1, 0, -2, 0]),
    ("N.s/m", [1, 0, -1, 0]),
    ("N.m/rad", [1, 2, -2, -1]),
    ("N.m.s/rad", [1, 2, -1, -1]),
    ("N.m", [1, 2, -2, 0]),
    ("N.m.s", [1, 2, -1, 0]),
    ("kg.m2/s2", [1, 2, -2, 0]),
    ("rad", [0, 0, 0, 1]),
    ("rad/s", [0, 0, -1, 1]),
    ("rad/s2", [0, 0, -2, 1]),
    ("s", [0, 0, 1, 0]),
    ("1/s", [0, 0, -1, 0]),
];

/// The physical quantity a unit measures (FMI 2.0 §2.2.7 `quantity`), by the names of
/// Modelica's SI library.
pub(crate) fn quantity(unit: &str) -> Option<&'static str> {
    Some(match unit {
        "kg" => "Mass",
        "m" => "Length",
        "kg.m2" => "MomentOfInertia",
        "N/m" => "TranslationalSpringConstant",
        "N.s/m" => "TranslationalDampingConstant",
        "N.m/rad" => "RotationalSpringConstant",
        "N.m.s/rad" => "RotationalDampingConstant",
        "N.m" => "Torque",
        "N.m.s" => "AngularMomentum",
        "kg.m2/s2" => "Energy",
        "rad" => "Angle",
        "rad/s" => "AngularVelocity",
        "rad/s2" => "AngularAcceleration",
        "s" => "Time",
        _ => return None,
    })
}

/// The unit an engineer reads angles in, with its factor from the SI unit (FMI 2.0 §2.2.2:
/// display value = factor × value): degrees for angles and angular rates.
pub(crate) fn display_unit(unit: &str) -> Option<(&'static str, f64)> {
    let deg = 180.0 / std::f64::consts::PI;
    match unit {
        "rad" => Some(("deg", deg)),
        "rad/s" => Some(("deg/s", deg)),
        "rad/s2" => Some(("deg/s2", deg)),
        _ => None,
    }
}

pub(crate) fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Shortest round-trip text of a number (Rust's `{}` for f64 is exact).
pub(crate) fn num(x: f64) -> String {
    format!("{x:?}")
}

/// A variable's causality, variability and `initial` attribute as both generations write them.
pub(crate) fn attributes(v: &Variable) -> (&'static str, &'static str, &'static str) {
    let causality = match v.causality {
        Causality::Parameter => "parameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
    };
    let variability = match v.variability {
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Continuous => "continuous",
        Variability::Discrete => "discrete",
    };
    let initial = match v.causality {
        Causality::Parameter => " initial=\"exact\"",
        Causality::Output | Causality::Local => " initial=\"calculated\"",
        Causality::Input => "",
    };
    (causality, variability, initial)
}

fn variable_xml(out: &mut String, vr: usize, v: &Variable) {
    let (causality, variability, initial) = attributes(v);
    let _ = write!(
        out,
        "    <ScalarVariable name=\"{}\" valueReference=\"{vr}\" causality=\"{causality}\" variability=\"{variability}\"{initial} description=\"{}\">\n      ",
        escape(&v.name),
        escape(&v.description)
    );
    let start = match v.causality {
        Causality::Parameter | Causality::Input => match v.kind {
            Kind::Real => format!(" start=\"{}\"", num(v.start)),
            Kind::Integer => format!(" start=\"{}\"", v.start as i64),
        },
        _ => String::new(),
    };
    match v.kind {
        Kind::Real => {
            let unit = v.unit.map(|u| format!(" unit=\"{u}\"")).unwrap_or_default();
            let display = v
                .unit
                .and_then(display_unit)
                .map(|(d, _)| format!(" displayUnit=\"{d}\""))
                .unwrap_or_default();
            let quantity = v
                .unit
                .and_then(quantity)
                .map(|q| format!(" quantity=\"{q}\""))
                .unwrap_or_default();
            let nominal = v
                .nominal
                .map(|n| format!(" nominal=\"{}\"", num(n)))
                .unwrap_or_default();
            let unit = quantity + &unit + &display + &nominal;
            let der = v
                .derivative_of
                .map(|i| format!(" derivative=\"{}\"", i + 1))
                .unwrap_or_default();
            let _ = writeln!(out, "<Real{start}{unit}{der}/>");
        }
        Kind::Integer => match v.enumeration {
            Some(e) => {
                let _ = writeln!(
                    out,
                    "<Enumeration declaredType=\"{}\"{start}/>",
                    e.type_name
                );
            }
            None => {
                let _ = writeln!(out, "<Integer{start}/>");
            }
        },
    }
    out.push_str("    </ScalarVariable>\n");
}

/// `<UnitDefinitions>` for the units `table` uses (the same element in FMI 2.0 and 3.0).
pub(crate) fn unit_definitions(table: &[Variable]) -> String {
    let mut x = String::new();
    x.push_str("  <UnitDefinitions>\n");
    for (name, [kg, m, s, rad]) in UNITS {
        if table.iter().any(|v| v.unit == Some(name)) {
            let mut attrs = String::new();
            for (k, e) in [("kg", kg), ("m", m), ("s", s), ("rad", rad)] {
                if e != 0 {
                    let _ = write!(attrs, " {k}=\"{e}\"");
                }
            }
            let display = display_unit(name)
                .map(|(d, factor)| {
                    format!("<DisplayUnit name=\"{d}\" factor=\"{}\"/>", num(factor))
                })
                .unwrap_or_default();
            let _ = writeln!(
                x,
                "    <Unit name=\"{name}\"><BaseUnit{attrs}/>{display}</Unit>"
            );
        }
    }
    x.push_str("  </UnitDefinitions>\n");
    x
}

/// `<LogCategories>` and `<DefaultExperiment>` (the same elements in FMI 2.0 and 3.0): 0 to
/// 600 s, step 0.1 s, tolerance 1e-10.
pub(crate) fn categories_and_experiment() -> String {
    let mut x = String::from("  <LogCategories>\n");
    for c in CATEGORIES {
        let _ = writeln!(x, "    <Category name=\"{c}\"/>");
    }
    x.push_str("  </LogCategories>\n");
    x.push_str("  <DefaultExperiment startTime=\"0.0\" stopTime=\"600.0\" tolerance=\"1e-10\" stepSize=\"0.1\"/>\n");
    x
}

/// The whole `modelDescription.xml` of an FMU.
pub fn model_description(fmu: Fmu) -> String {
    let table = fmu.table();
    let id = fmu.model_identifier();
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let (description, n_states) = match fmu {
        Fmu::Controller => ("lyra three-axis Lyapunov controller (Mashtakov, ch. 1) with reaction-wheel realisation", 0),
        Fmu::Plant => ("lyra analytic rigid body with three orthogonal reaction wheels, equations (1.2) and (1.7)", 10),
    };
    let _ = writeln!(
        x,
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{id}\" guid=\"{}\" description=\"{description}\" author=\"lyra\" version=\"{}\" generationTool=\"lyra-ffi {}\" variableNamingConvention=\"structured\" numberOfEventIndicators=\"0\">",
        fmu.guid(),
        env!("CARGO_PKG_VERSION"),
        env!("CARGO_PKG_VERSION"),
    );
    if fmu.model_exchange() {
        let _ = writeln!(x, "  <ModelExchange modelIdentifier=\"{id}\" completedIntegratorStepNotNeeded=\"false\" canNotUseMemoryManagementFunctions=\"true\" canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"true\"/>");
    }
    let _ = writeln!(x, "  <CoSimulation modelIdentifier=\"{id}\" canHandleVariableCommunicationStepSize=\"true\" canNotUseMemoryManagementFunctions=\"true\" canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"true\"/>");
    x.push_str(&unit_definitions(table));
    let types = crate::variables::enumeration_types(table);
    if !types.is_empty() {
        x.push_str("  <TypeDefinitions>\n");
        for e in types {
            let _ = writeln!(
                x,
                "    <SimpleType name=\"{}\">\n      <Enumeration>",
                e.type_name
            );
            for (k, (name, description)) in e.items.iter().enumerate() {
                let _ = writeln!(
                    x,
                    "        <Item name=\"{name}\" value=\"{k}\" description=\"{}\"/>",
                    escape(description)
                );
            }
            x.push_str("      </Enumeration>\n    </SimpleType>\n");
        }
        x.push_str("  </TypeDefinitions>\n");
    }
    x.push_str(&categories_and_experiment());
    x.push_str("  <ModelVariables>\n");
    for (vr, v) in table.iter().enumerate() {
        variable_xml(&mut x, vr, v);
    }
    x.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    // An output that is itself a continuous state (the plant's q, w, h) depends on that state
    // alone, with a constant partial derivative of 1: no input feeds it through, so a master
    // coupling the plant to the controller sees no algebraic loop. The plant's other outputs
    // (its sensors' samples, taken within a step) depend on no input either. Every other
    // unknown keeps the default, a dependency on everything.
    let is_state = |i: usize| table.iter().any(|d| d.derivative_of == Some(i));
    let list = |x: &mut String, tag: &str, pick: &dyn Fn(&Variable) -> bool, own: bool| {
        let idx: Vec<usize> = table
            .iter()
            .enumerate()
            .filter(|(_, v)| pick(v))
            .map(|(i, _)| i)
            .collect();
        if !idx.is_empty() {
            let _ = writeln!(x, "    <{tag}>");
            for i in idx {
                let deps = if own && is_state(i) {
                    format!(" dependencies=\"{}\" dependenciesKind=\"constant\"", i + 1)
                } else if own && n_states > 0 {
                    " dependencies=\"\"".to_string()
                } else {
                    String::new()
                };
                let _ = writeln!(x, "      <Unknown index=\"{}\"{deps}/>", i + 1);
            }
            let _ = writeln!(x, "    </{tag}>");
        }
    };
    list(
        &mut x,
        "Outputs",
        &|v| v.causality == Causality::Output,
        true,
    );
    if n_states > 0 {
        list(&mut x, "Derivatives", &|v| v.derivative_of.is_some(), false);
    }
    list(
        &mut x,
        "InitialUnknowns",
        &|v| matches!(v.causality, Causality::Output | Causality::Local),
        false,
    );
    x.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    x
}
