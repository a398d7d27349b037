//! The closed loop as SSP 1.0 system structures (`SystemStructure.ssd` of each
//! `target/fmu/*.ssp`): the two FMI 2.0 FMUs as components, every plant output that is a
//! controller input connected to it and back (q, w, h and the sensors' samples to the
//! controller; hdot to the plant), and each FMU's parameters bound. Generated from the same
//! variable tables as the model descriptions. Two systems ([`systems`]):
//! - `LyraLoop`: every parameter at its start value, the loop of `scenarios/fmu_loop.toml`;
//! - `LyraLoopEstimated`: the same with the plant's sensors on and the controller on the
//!   MEKF, the loop of `scenarios/fmu_loop_estimated.toml`. Its `q_est0` is the initial
//!   estimate that scenario's seed draws (`lyra_sim::knowledge::PriorDraw`).

use crate::fmi2::description::{escape, UNITS};
use crate::fmi2::Fmu;
use crate::variables::{index, Causality, Kind, Variable};
use std::fmt::Write as _;

/// One system: its name (the archive is `NAME.ssp`), what it is, and the parameters bound to
/// other values than their start.
#[derive(Clone, Debug, PartialEq)]
pub struct System {
    /// The system's and the archive's name.
    pub name: &'static str,
    /// What it flies.
    pub description: &'static str,
    /// (component, parameter, value) bound instead of the start value.
    pub overrides: Vec<(Fmu, String, f64)>,
}

impl System {
    /// The value `fmu`'s parameter `v` is bound to.
    fn value(&self, fmu: Fmu, v: &Variable) -> f64 {
        self.overrides
            .iter()
            .find(|(f, name, _)| *f == fmu && *name == v.name)
            .map_or(v.start, |o| o.2)
    }
}

/// The systems lyra ships.
pub fn systems() -> Vec<System> {
    let start = |fmu: Fmu, name: &str| fmu.table()[index(fmu.table(), name)].start;
    let plant_q0 = [1, 2, 3, 4].map(|i| start(Fmu::Plant, &format!("q0[{i}]")));
    let seed = start(Fmu::Plant, "seed") as u64;
    let drawn = lyra_sim::knowledge::PriorDraw::new(
        seed,
        start(Fmu::Controller, "attitude_sigma0"),
        start(Fmu::Controller, "bias_sigma0"),
    );
    let mut overrides = vec![
        (Fmu::Plant, "sensors".to_string(), 1.0),
        (Fmu::Controller, "knowledge".to_string(), 1.0),
    ];
    if let Some(truth) = lyra_controller::Attitude::from_scalar_first(plant_q0) {
        let q = drawn.initial_estimate(&truth).scalar_first();
        for (i, x) in q.iter().enumerate() {
            overrides.push((Fmu::Controller, format!("q_est0[{}]", i + 1), *x));
        }
    }
    vec![
        System {
            name: "LyraLoop",
            description: "lyra's closed loop of scenarios/fmu_loop.toml: the controller samples the plant every 0.1 s and holds hdot",
            overrides: Vec::new(),
        },
        System {
            name: "LyraLoopEstimated",
            description: "lyra's closed loop of scenarios/fmu_loop_estimated.toml: the controller's MEKF takes the plant's gyro and star-tracker samples, and the law samples the estimate every 0.1 s",
            overrides,
        },
    ]
}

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

fn parameter_xml(x: &mut String, v: &Variable, value: f64) {
    let value = match (v.kind, v.enumeration) {
        (Kind::Real, _) => format!("<ssv:Real value=\"{value:?}\"/>"),
        (Kind::Integer, Some(e)) => {
            let item = e.items.get(value as usize).map_or("", |(n, _)| n);
            format!("<ssv:Enumeration value=\"{item}\"/>")
        }
        (Kind::Integer, None) => format!("<ssv:Integer value=\"{}\"/>", value as i64),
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

/// `SystemStructure.ssd` of `system`.
pub fn system_structure(system: &System) -> String {
    let links = connections();
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(x, "<ssd:SystemStructureDescription xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\" xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\" xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" version=\"1.0\" name=\"{}\" generationTool=\"lyra-ffi\">", system.name);
    let _ = writeln!(
        x,
        "  <ssd:System name=\"{}\" description=\"{}\">",
        system.name,
        escape(system.description)
    );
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
            parameter_xml(&mut x, v, system.value(fmu, v));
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
