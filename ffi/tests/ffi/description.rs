//! What modelDescription.xml declares beyond names and units, and the calls that must agree
//! with it: each Real with a unit names its physical quantity, and the continuous states'
//! nominals (the scales of a Model Exchange master's absolute tolerance) are what
//! fmi2GetNominalsOfContinuousStates reports.

use super::support::instantiate;
use lyra_ffi::fmi2::exports::*;
use lyra_ffi::fmi2::types::*;
use lyra_ffi::fmi2::Fmu;

/// The value of `attribute` in an XML line, if it has one.
fn attribute<'a>(line: &'a str, attribute: &str) -> Option<&'a str> {
    let key = format!(" {attribute}=\"");
    let start = line.find(&key)? + key.len();
    line[start..].split('"').next()
}

#[test]
fn reals_with_a_unit_name_their_quantity() {
    for fmu in Fmu::ALL {
        let xml = lyra_ffi::fmi2::description::model_description(fmu);
        for line in xml.lines().filter(|l| l.trim_start().starts_with("<Real")) {
            match attribute(line, "unit") {
                // A quaternion's rate (1/s) is no named quantity.
                Some("1/s") | None => assert!(attribute(line, "quantity").is_none(), "{line}"),
                Some(unit) => {
                    let quantity = attribute(line, "quantity").unwrap_or_else(|| panic!("{line}"));
                    let expected = match unit {
                        "rad" => "Angle",
                        "rad/s" => "AngularVelocity",
                        "N.m" => "Torque",
                        "N.m.s" => "AngularMomentum",
                        "kg.m2" => "MomentOfInertia",
                        _ => quantity,
                    };
                    assert_eq!(quantity, expected, "{line}");
                }
            }
        }
    }
}

#[test]
fn state_nominals_are_the_declared_ones() {
    let xml = lyra_ffi::fmi2::description::model_description(Fmu::Plant);
    // The states in state-vector order: the variables the derivatives name, in their order.
    let lines: Vec<&str> = xml.lines().collect();
    let variable_line = |name: &str| {
        let at = lines
            .iter()
            .position(|l| l.contains(&format!("name=\"{name}\"")))
            .unwrap();
        lines[at + 1]
    };
    let states = [
        "q[1]", "q[2]", "q[3]", "q[4]", "w[1]", "w[2]", "w[3]", "h[1]", "h[2]", "h[3]",
    ];
    for s in states {
        assert!(xml.contains(&format!("name=\"der({s})\"")), "{s}");
    }
    let declared: Vec<f64> = states
        .iter()
        .map(|s| attribute(variable_line(s), "nominal").map_or(1.0, |n| n.parse().unwrap()))
        .collect();
    assert_eq!(declared, [1.0, 1.0, 1.0, 1.0, 0.1, 0.1, 0.1, 1.0, 1.0, 1.0]);

    unsafe {
        let c = instantiate(Fmu::Plant, FMI2_MODEL_EXCHANGE);
        let mut reported = [0.0; 10];
        assert_eq!(
            fmi2GetNominalsOfContinuousStates(c, reported.as_mut_ptr(), 10),
            FMI2_OK
        );
        assert_eq!(reported.to_vec(), declared);
        fmi2FreeInstance(c);
    }
}

/// The packed access bytes the getters and setters check (`lyra_ffi::models::Access`) say
/// exactly what the plain form says: the variable's kind, and `settable` in each phase, for
/// every value reference of both tables and one past the end.
#[test]
fn packed_access_equals_the_plain_form_for_every_variable_kind_and_phase() {
    use lyra_ffi::models::{settable, Access, Phase};
    use lyra_ffi::variables::{Causality, Kind};
    for fmu in Fmu::ALL {
        let table = fmu.table();
        let access = Access::of(table);
        for vr in 0..=table.len() as u32 {
            let v = table.get(vr as usize);
            for kind in [Kind::Real, Kind::Integer] {
                assert_eq!(access.is(vr, kind), v.is_some_and(|v| v.kind == kind));
                for phase in [Phase::Initialising, Phase::BetweenSteps, Phase::Continuous] {
                    let plain = v.is_some_and(|v| v.kind == kind && settable(v, phase));
                    assert_eq!(
                        access.allows(vr, kind, phase),
                        plain,
                        "{fmu:?} {vr} {kind:?} {phase:?}"
                    );
                }
            }
            let parameter = v.is_some_and(|v| v.causality == Causality::Parameter);
            assert_eq!(access.is_parameter(vr), parameter);
            assert_eq!(
                access.is_enumeration(vr),
                v.is_some_and(|v| v.enumeration.is_some())
            );
        }
    }
}

/// SSP 1.0.1 §4.4.2: every unit the system structure references is defined in its
/// `ssd:Units`, once, with the base-unit exponents the model descriptions give it.
#[test]
fn the_system_structure_defines_every_unit_it_references() {
    for system in lyra_ffi::ssp::systems() {
        units_defined(&lyra_ffi::ssp::system_structure(&system));
    }
}

fn units_defined(ssd: &str) {
    let referenced: std::collections::BTreeSet<&str> = ssd
        .lines()
        .filter(|l| l.contains("<ssd:Connector "))
        .filter_map(|l| attribute(l, "unit"))
        .collect();
    assert!(referenced.contains("rad/s"), "{referenced:?}");
    let defined: Vec<&str> = ssd
        .lines()
        .filter(|l| l.contains("<ssc:Unit "))
        .filter_map(|l| attribute(l, "name"))
        .collect();
    let unique: std::collections::BTreeSet<&str> = defined.iter().copied().collect();
    assert_eq!(
        defined.len(),
        unique.len(),
        "a unit defined twice: {defined:?}"
    );
    assert_eq!(unique, referenced);
    // Each unit's base-unit exponents are the ones the controller's model description gives.
    let exponents = |xml: &str, opening: &str, base: &str| -> String {
        let line = xml
            .lines()
            .find(|l| l.contains(opening))
            .unwrap_or_default();
        let at = line.find(base).map_or(line.len(), |k| k + base.len());
        line[at..]
            .split("/>")
            .next()
            .unwrap_or_default()
            .to_string()
    };
    let controller = lyra_ffi::fmi2::description::model_description(Fmu::Controller);
    for unit in &referenced {
        let here = exponents(ssd, &format!("<ssc:Unit name=\"{unit}\""), "<ssc:BaseUnit");
        let there = exponents(&controller, &format!("<Unit name=\"{unit}\""), "<BaseUnit");
        assert!(!here.is_empty(), "{unit}");
        assert_eq!(here, there, "{unit}");
    }
}
