//! The FMI 3.0 `modelDescription.xml`, generated from the same variable tables as FMI 2.0's,
//! with the tables' vectors and matrices as arrays ([`super::variables`]) and the independent
//! variable `time` at value reference 0 (FMI 3.0 requires one); the arrays follow from 1.

use super::variables::{array_variables, fmi3_type, ArrayVariable, Fmi3Type};
use crate::fmi2::description::{
    attributes, categories_and_experiment, display_unit, escape, num, quantity, unit_definitions,
};
use crate::fmi2::Fmu;
use crate::variables::{Causality, Variable};
use std::fmt::Write as _;

/// The value reference of time.
pub const TIME_VR: u32 = 0;

/// The FMI 3.0 value reference of the array variable at `index` in [`array_variables`].
pub fn value_reference(index: usize) -> u32 {
    index as u32 + 1
}

fn variable_xml(
    out: &mut String,
    vr: u32,
    a: &ArrayVariable,
    table: &[Variable],
    vars: &[ArrayVariable],
) {
    let v = &table[a.first];
    let (causality, variability, initial) = attributes(v);
    // The description of the whole array: the element's without its ", component k".
    let description = v
        .description
        .split(", component ")
        .next()
        .unwrap_or_default();
    let description = description.split(", row ").next().unwrap_or_default();
    let starts: Vec<String> = a
        .elements()
        .map(|e| match fmi3_type(&table[e]) {
            Fmi3Type::Float64 => num(table[e].start),
            _ => format!("{}", table[e].start as i64),
        })
        .collect();
    let start = match v.causality {
        Causality::Parameter | Causality::Input => format!(" start=\"{}\"", starts.join(" ")),
        _ => String::new(),
    };
    let (tag, extra) = match fmi3_type(v) {
        Fmi3Type::Float64 => {
            let mut extra = String::new();
            if let Some(u) = v.unit {
                if let Some(q) = quantity(u) {
                    let _ = write!(extra, " quantity=\"{q}\"");
                }
                let _ = write!(extra, " unit=\"{u}\"");
                if let Some((d, _)) = display_unit(u) {
                    let _ = write!(extra, " displayUnit=\"{d}\"");
                }
            }
            if let Some(n) = v.nominal {
                let _ = write!(extra, " nominal=\"{}\"", num(n));
            }
            if let Some(state) = v.derivative_of {
                let of = vars
                    .iter()
                    .position(|s| s.first == state)
                    .unwrap_or_default();
                let _ = write!(extra, " derivative=\"{}\"", value_reference(of));
            }
            ("Float64", extra)
        }
        Fmi3Type::Int64 => {
            let e = v.enumeration.map(|e| e.type_name).unwrap_or_default();
            ("Enumeration", format!(" declaredType=\"{e}\""))
        }
        Fmi3Type::Int32 => ("Int32", String::new()),
    };
    let _ = write!(
        out,
        "    <{tag} name=\"{}\" valueReference=\"{vr}\" causality=\"{causality}\" variability=\"{variability}\"{initial} description=\"{}\"{extra}{start}",
        escape(&a.name),
        escape(description),
    );
    if a.dimensions.is_empty() {
        out.push_str("/>\n");
    } else {
        out.push_str(">\n");
        for d in &a.dimensions {
            let _ = writeln!(out, "      <Dimension start=\"{d}\"/>");
        }
        let _ = writeln!(out, "    </{tag}>");
    }
}

/// The whole FMI 3.0 `modelDescription.xml` of an FMU.
pub fn model_description(fmu: Fmu) -> String {
    let table = fmu.table();
    let vars = array_variables(table);
    let id = fmu.model_identifier();
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let description = match fmu {
        Fmu::Controller => "lyra three-axis Lyapunov controller (Mashtakov, ch. 1) with reaction-wheel realisation",
        Fmu::Plant => "lyra analytic rigid body with three orthogonal reaction wheels, equations (1.2) and (1.7)",
    };
    let _ = writeln!(
        x,
        "<fmiModelDescription fmiVersion=\"3.0\" modelName=\"{id}\" instantiationToken=\"{}\" description=\"{description}\" author=\"lyra\" version=\"{}\" generationTool=\"lyra-ffi {}\" variableNamingConvention=\"structured\">",
        fmu.guid(),
        env!("CARGO_PKG_VERSION"),
        env!("CARGO_PKG_VERSION"),
    );
    if fmu.model_exchange() {
        let _ = writeln!(x, "  <ModelExchange modelIdentifier=\"{id}\" canGetAndSetFMUState=\"true\" canSerializeFMUState=\"true\" needsCompletedIntegratorStep=\"true\"/>");
    }
    let _ = writeln!(x, "  <CoSimulation modelIdentifier=\"{id}\" canHandleVariableCommunicationStepSize=\"true\" canGetAndSetFMUState=\"true\" canSerializeFMUState=\"true\" hasEventMode=\"false\"/>");
    x.push_str(&unit_definitions(table));
    let types = crate::variables::enumeration_types(table);
    if !types.is_empty() {
        x.push_str("  <TypeDefinitions>\n");
        for e in types {
            let _ = writeln!(x, "    <EnumerationType name=\"{}\">", e.type_name);
            for (k, (name, description)) in e.items.iter().enumerate() {
                let _ = writeln!(
                    x,
                    "      <Item name=\"{name}\" value=\"{k}\" description=\"{}\"/>",
                    escape(description)
                );
            }
            x.push_str("    </EnumerationType>\n");
        }
        x.push_str("  </TypeDefinitions>\n");
    }
    x.push_str(&categories_and_experiment());
    x.push_str("  <ModelVariables>\n");
    let _ = writeln!(x, "    <Float64 name=\"time\" valueReference=\"{TIME_VR}\" causality=\"independent\" variability=\"continuous\" quantity=\"Time\" unit=\"s\" description=\"simulation time\"/>");
    for (k, a) in vars.iter().enumerate() {
        variable_xml(&mut x, value_reference(k), a, table, &vars);
    }
    x.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    // As in FMI 2.0: an output that is a continuous state depends on that state alone, so a
    // master coupling plant and controller sees no algebraic loop; the plant's other outputs
    // (its sensors' samples) depend on no input; other unknowns keep the default (dependence
    // on everything).
    let is_state = |a: &ArrayVariable| table.iter().any(|d| d.derivative_of == Some(a.first));
    let has_states = table.iter().any(|d| d.derivative_of.is_some());
    for (k, a) in vars.iter().enumerate() {
        let v = &table[a.first];
        let vr = value_reference(k);
        if v.causality == Causality::Output {
            let deps = if is_state(a) {
                format!(" dependencies=\"{vr}\" dependenciesKind=\"constant\"")
            } else if has_states {
                " dependencies=\"\"".to_string()
            } else {
                String::new()
            };
            let _ = writeln!(x, "    <Output valueReference=\"{vr}\"{deps}/>");
        }
    }
    for (k, a) in vars.iter().enumerate() {
        if table[a.first].derivative_of.is_some() {
            let _ = writeln!(
                x,
                "    <ContinuousStateDerivative valueReference=\"{}\"/>",
                value_reference(k)
            );
        }
    }
    for (k, a) in vars.iter().enumerate() {
        if matches!(
            table[a.first].causality,
            Causality::Output | Causality::Local
        ) {
            let _ = writeln!(
                x,
                "    <InitialUnknown valueReference=\"{}\"/>",
                value_reference(k)
            );
        }
    }
    x.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    x
}
