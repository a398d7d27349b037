//! The closed loop as an SSP 1.0 system structure (`SystemStructure.ssd` of
//! `target/fmu/LyraLoop.ssp`): the two FMI 2.0 FMUs as components, every plant output that is a
//! controller input connected to it and back (q, w, h to the controller; hdot to the plant),
//! and each FMU's parameters bound to the values it starts from, which are the loop of
//! `scenarios/fmu_loop.toml`. Generated from the same variable tables as the model
//! descriptions.

use crate::fmi2::description::{escape, UNITS};
use crate::fmi2::Fmu;
use crate::variables::{Causality, Kind, Variable};
use std::fmt::Write as _;

/// A component's name in the system, and where its FMU sits in the archive.
pub fn component(fmu: Fmu) -> (&'static str, String) {
    let name = match fmu {
        Fmu::Controller => "controller",
        Fmu::Plant => "plant",
    };
    (name, format!("resources/{}.fmu", fmu.model_identifier()))
}

/// The connections (from component, variable; to component, variable): each output of one FMU
/// that the other takes as an input of the same name.
pub fn connections() -> Vec<(Fmu, &'static str, Fmu, &'static str)> {
    let mut out = Vec::new();
    for (from, to) in [(Fmu::Plant, Fmu::Controller), (Fmu::Controller, Fmu::Plant)] {
        for v in from
            .table()
            .iter()
            .filter(|v| v.causality == Causality::Output)
        {
            let takes = to
                .table()
                .iter()
                .any(|u| u.causality == Causality::Input && u.name == v.name);
            if takes {
                out.push((from, v.name.as_str(), to, v.name.as_str()));
            }
        }
    }
    out
}

fn connector_xml(x: &mut String, v: &Variable, kind: &str) {
    let unit = v.unit.map(|u| format!(" unit=\"{u}\"")).unwrap_or_default();
    let _ = writeln!(
        x,
        "          <ssd:Connector name=\"{}\" kind=\"{kind}\"><ssc:Real{unit}/></ssd:Connector>",
        escape(&v.name)
    );
}

fn parameter_xml(x: &mut String, v: &Variable) {
    let value = match (v.kind, v.enumeration) {
        (Kind::Real, _) => format!("<ssv:Real value=\"{:?}\"/>", v.start),
        (Kind::Integer, Some(e)) => {
            let item = e.items.get(v.start as usize).map_or("", |(n, _)| n);
            format!("<ssv:Enumeration value=\"{item}\"/>")
        }
        (Kind::Integer, None) => format!("<ssv:Integer value=\"{}\"/>", v.start as i64),
    };
    let _ = writeln!(
        x,
        "                <ssv:Parameter name=\"{}\">{value}</ssv:Parameter>",
        escape(&v.name)
    );
}

/// The units the system's connectors name, each once, in the order of the unit table.
pub fn referenced_units() -> Vec<&'static str> {
    let links = connections();
    let named = |unit: &str| {
        Fmu::ALL.iter().any(|fmu| {
            fmu.table().iter().any(|v| {
                v.unit == Some(unit)
                    && links
                        .iter()
                        .any(|l| (l.0 == *fmu && l.1 == v.name) || (l.2 == *fmu && l.3 == v.name))
            })
        })
    };
    UNITS
        .iter()
        .map(|(name, _)| *name)
        .filter(|u| named(u))
        .collect()
}

/// `<ssd:Units>`: SSP 1.0.1 §4.4.2 requires every unit a file references to be defined there,
/// by its SI base-unit exponents (the same ones the model descriptions give).
fn units_xml(units: &[&str]) -> String {
    let mut x = String::from("  <ssd:Units>\n");
    for (name, [kg, m, s, rad]) in UNITS.iter().filter(|(n, _)| units.contains(n)) {
        let mut attrs = String::new();
        for (k, e) in [("kg", kg), ("m", m), ("s", s), ("rad", rad)] {
            if *e != 0 {
                let _ = write!(attrs, " {k}=\"{e}\"");
            }
        }
        let _ = writeln!(
            x,
            "    <ssc:Unit name=\"{}\"><ssc:BaseUnit{attrs}/></ssc:Unit>",
            escape(name)
        );
    }
    x.push_str("  </ssd:Units>\n");
    x
}

/// `SystemStructure.ssd`.
pub fn system_structure() -> String {
    let links = connections();
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    x.push_str("<ssd:SystemStructureDescription xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\" xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\" xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" version=\"1.0\" name=\"LyraLoop\" generationTool=\"lyra-ffi\">\n");
    x.push_str("  <ssd:System name=\"LyraLoop\" description=\"lyra's closed loop of scenarios/fmu_loop.toml: the controller samples the plant every 0.1 s and holds hdot\">\n");
    x.push_str("    <ssd:Elements>\n");
    for fmu in Fmu::ALL {
        let (name, source) = component(fmu);
        let _ = writeln!(
            x,
            "      <ssd:Component name=\"{name}\" type=\"application/x-fmu-sharedlibrary\" source=\"{source}\">"
        );
        x.push_str("        <ssd:Connectors>\n");
        for v in fmu.table() {
            let input = links.iter().any(|l| l.2 == fmu && l.3 == v.name);
            let output = links.iter().any(|l| l.0 == fmu && l.1 == v.name);
            if input {
                connector_xml(&mut x, v, "input");
            } else if output {
                connector_xml(&mut x, v, "output");
            }
        }
        x.push_str("        </ssd:Connectors>\n");
        x.push_str("        <ssd:ParameterBindings>\n          <ssd:ParameterBinding>\n            <ssd:ParameterValues>\n");
        let _ = writeln!(
            x,
            "              <ssv:ParameterSet version=\"1.0\" name=\"{name}\">\n              <ssv:Parameters>"
        );
        for v in fmu
            .table()
            .iter()
            .filter(|v| v.causality == Causality::Parameter)
        {
            parameter_xml(&mut x, v);
        }
        x.push_str("              </ssv:Parameters>\n              </ssv:ParameterSet>\n");
        x.push_str("            </ssd:ParameterValues>\n          </ssd:ParameterBinding>\n        </ssd:ParameterBindings>\n");
        x.push_str("      </ssd:Component>\n");
    }
    x.push_str("    </ssd:Elements>\n    <ssd:Connections>\n");
    for (from, a, to, b) in &links {
        let _ = writeln!(
            x,
            "      <ssd:Connection startElement=\"{}\" startConnector=\"{}\" endElement=\"{}\" endConnector=\"{}\"/>",
            component(*from).0,
            escape(a),
            component(*to).0,
            escape(b)
        );
    }
    x.push_str("    </ssd:Connections>\n  </ssd:System>\n");
    x.push_str(&units_xml(&referenced_units()));
    x.push_str("  <ssd:DefaultExperiment startTime=\"0.0\" stopTime=\"600.0\"/>\n");
    x.push_str("</ssd:SystemStructureDescription>\n");
    x
}
