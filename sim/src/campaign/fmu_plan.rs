//! A campaign's runs in the form of the two FMUs (`fmu_plan.json`): per run, the parameters
//! and inputs of LyraController and LyraPlant that make the same loop under a master coupling
//! them at the control period. `python/lyra_dask --fmu` runs them, as the cross-check of the
//! native campaign.

use super::{base, draw, is_desaturation, METRICS};
use crate::control::Control;
use crate::error::CampaignError;
use crate::scenario::campaign::{lookup, CampaignSpec};
use crate::scenario::Scenario;
use lyra_controller::{Attitude, ThreeAxisLaw};
use nalgebra::Vector3;

/// The FMU form of every run: parameters and inputs of LyraController and LyraPlant that make
/// the same loop under a master coupling them at the control period. Err when the base
/// scenario has something the FMUs do not (a keep-out slew, a moving reference, non-orthogonal
/// wheels, a dead band, non-constant or known disturbances, the Rapier plant).
pub fn fmu_plan(spec: &CampaignSpec) -> Result<serde_json::Value, CampaignError> {
    super::check_size(spec)?;
    let (base_table, nominal) = base(spec)?;
    let mut runs = Vec::new();
    for i in 0..spec.runs {
        let d = draw(spec, &base_table, &nominal, i);
        let entry = match d.scenario {
            Err(why) => {
                serde_json::json!({"run": i, "status": "rejected", "reason": why.to_string()})
            }
            Ok(_) if is_desaturation(spec) => {
                return Err(CampaignError::NotFmu(
                    "a desaturation run (the FMUs hold the three-axis loop only)",
                ))
            }
            Ok(s) => {
                let mut e = fmu_run(&s, &d.table)?;
                e["run"] = i.into();
                e["status"] = "ok".into();
                e
            }
        };
        runs.push(entry);
    }
    Ok(serde_json::json!({"campaign": spec.name, "metrics": &METRICS[..6], "runs": runs}))
}

fn fmu_run(s: &Scenario, table: &toml::Table) -> Result<serde_json::Value, CampaignError> {
    let no = |why: &'static str| Err(CampaignError::NotFmu(why));
    if s.rapier.is_some() {
        return no("the Rapier plant (the plant FMU's parameter is not dispersed here)");
    }
    let Control::ThreeAxis { law, reference } = &s.control else {
        return no("a keep-out slew (the controller FMU has the three-axis laws only)");
    };
    let kind = lookup(table, "reference.kind")
        .and_then(|v| v.as_str())
        .unwrap_or("inertial");
    if kind != "inertial" {
        return no("a moving reference");
    }
    if lookup(table, "actuator.min_torque").is_some() {
        return no("a minimum torque");
    }
    let wheels = s.wheels.wheels();
    let axes = [Vector3::x(), Vector3::y(), Vector3::z()];
    if wheels.len() != 3
        || wheels
            .iter()
            .zip(&axes)
            .any(|(w, a)| (w.axis - a).norm() > 1e-12)
        || wheels.iter().any(|w| {
            w.axial_inertia != wheels[0].axial_inertia
                || w.max_momentum != wheels[0].max_momentum
                || w.max_torque != s.wheels.body_torque_limit()
        })
    {
        return no("the wheels must be three alike along the body axes with the actuator's limit");
    }
    let mut m_dist = Vector3::zeros();
    if let Some(list) = table.get("disturbance").and_then(|v| v.as_array()) {
        for d in list {
            let kind = d.get("kind").and_then(|k| k.as_str()).unwrap_or("");
            let known = d.get("known").and_then(|k| k.as_bool()).unwrap_or(false);
            if kind != "constant" || known {
                return no("only unknown constant disturbances map to the plant's m_dist");
            }
        }
        for dist in &s.disturbances {
            m_dist += dist
                .model
                .torque(0.0, &Attitude::identity(), &Vector3::zeros());
        }
    }
    let (law_id, gains) = match *law {
        ThreeAxisLaw::Quaternion { k_q, k_w, .. } => {
            (0, serde_json::json!({"k_q": k_q, "k_w": k_w}))
        }
        ThreeAxisLaw::Dcm { k_a, k_w } => (1, serde_json::json!({"k_a": k_a, "k_w": k_w})),
        ThreeAxisLaw::Mrp { k, p } => (2, serde_json::json!({"K": k, "P": p})),
    };
    let (integrator, step) = match s.integrator {
        lyra_plant::analytic::Integrator::Rk4 { dt } => (0, serde_json::json!({"dt": dt})),
        lyra_plant::analytic::Integrator::Adaptive(ref dp) => {
            (1, serde_json::json!({"rtol": dp.rtol}))
        }
    };
    let j = s.inertia;
    let mut controller = serde_json::json!({
        "law": law_id,
        "M0": s.wheels.body_torque_limit(),
        "H_max": wheels[0].max_momentum,
        "hold": s.control_period,
    });
    let mut plant = serde_json::json!({
        "integrator": integrator,
        "wheel_inertia": wheels[0].axial_inertia,
    });
    for r in 0..3 {
        for c in 0..3 {
            let name = format!("J[{},{}]", r + 1, c + 1);
            controller[&name] = j[(r, c)].into();
            plant[&name] = j[(r, c)].into();
        }
    }
    for (k, v) in gains.as_object().into_iter().flatten() {
        controller[k] = v.clone();
    }
    for (k, v) in step.as_object().into_iter().flatten() {
        plant[k] = v.clone();
    }
    let q0 = s.attitude0.scalar_first();
    let h0 = s.wheels.body_momentum(&s.wheel_momenta0);
    for i in 0..4 {
        plant[&format!("q0[{}]", i + 1)] = q0[i].into();
    }
    for i in 0..3 {
        plant[&format!("w0[{}]", i + 1)] = s.w0[i].into();
        plant[&format!("h0[{}]", i + 1)] = h0[i].into();
    }
    let q_ref = reference.at(0.0).attitude.scalar_first();
    Ok(serde_json::json!({
        "duration": s.duration,
        "period": s.control_period,
        "controller": controller,
        "plant": plant,
        "inputs": {"q_ref": q_ref, "m_dist": [m_dist.x, m_dist.y, m_dist.z]},
    }))
}
