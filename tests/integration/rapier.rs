//! Plant fidelity is swappable: the same scenario file flown on the Rapier multibody plant and
//! on the analytic plant, and the Rapier scene's bad input.

use crate::refused;

use lyra::recording::Recording;
use lyra::scenario::Scenario;
use lyra::simulation::Simulation;
use std::path::{Path, PathBuf};

fn scenario(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name)
}

fn run_text(text: &str) -> Recording {
    let s = Scenario::from_toml(text, "inline.toml", Path::new(".")).unwrap();
    Simulation::from_scenario(s).unwrap().run(|_| {}).unwrap().0
}

/// The largest attitude gap (rad) and rate gap (over the peak rate) between two runs.
fn gaps(a: &Recording, b: &Recording) -> (f64, f64) {
    let col = |r: &Recording, c: &str| r.column(c).unwrap();
    let (mut att, mut dw, mut w_peak) = (0.0f64, 0.0f64, 0.0f64);
    for i in 0..a.rows() {
        let dot: f64 = ["q_w", "q_x", "q_y", "q_z"]
            .iter()
            .map(|c| col(a, c)[i] * col(b, c)[i])
            .sum();
        att = att.max(2.0 * dot.abs().min(1.0).acos());
        let (mut d2, mut w2) = (0.0, 0.0);
        for c in ["w_x", "w_y", "w_z"] {
            d2 += (col(a, c)[i] - col(b, c)[i]).powi(2);
            w2 += col(a, c)[i].powi(2);
        }
        dw = dw.max(d2.sqrt());
        w_peak = w_peak.max(w2.sqrt());
    }
    (att, dw / w_peak)
}

/// The chapter-1 slew of 600 s on both plants, from one file changed only in `plant` (its
/// `[rapier]` section stays, ignored with a note): both reach the reference, the outputs have
/// the same columns, and at Rapier's default step and substeps (0.025 s × 16 here) they agree
/// to 1e-4 rad in attitude and 1e-4 of the peak rate.
#[test]
fn rapier_and_analytic_plants_agree_on_a_600_s_slew_with_one_key_swapped() {
    let text = std::fs::read_to_string(scenario("rapier_slew.toml")).unwrap();
    let swapped = text.replacen("plant = \"rapier\"", "plant = \"analytic\"", 1);
    assert!(swapped.contains("[rapier]"));
    let notes = Scenario::from_toml(&swapped, "inline.toml", Path::new("."))
        .unwrap()
        .notes;
    assert!(
        notes
            .iter()
            .any(|n| n.contains("[rapier] section is ignored")),
        "{notes:?}"
    );
    // One build per run: validation builds the scene, and the simulation flies that one.
    let validated = Scenario::from_toml(&text, "inline.toml", Path::new(".")).unwrap();
    assert!(validated.rapier_plant.is_some());
    let rapier = run_text(&text);
    let analytic = run_text(&swapped);
    assert_eq!(rapier.columns, analytic.columns);
    assert_eq!(rapier.rows(), analytic.rows());
    let (att, dw) = gaps(&rapier, &analytic);
    println!(
        "Rapier against analytic over 600 s: attitude {att:.3e} rad, rate {dw:.3e} of the peak"
    );
    assert!(att <= 1e-4, "{att}");
    assert!(dw <= 1e-4, "{dw}");
    for r in [&rapier, &analytic] {
        let err = r.column("err_angle").unwrap();
        assert!(err[0] > 1.0);
        assert!(*err.last().unwrap() < 1e-6);
    }
}

/// At Rapier's defaults (no `dt` or `substeps` keys), a 90° slew agrees with the analytic
/// plant to 1e-4 rad over its first 300 s (the transient, where the gap peaks), with the wheels at the centre and with them 0.4–0.5 m from it, balanced
/// or with a static imbalance of 0.1 g at 5 cm each (a force the analytic plant does not have,
/// at the slew's wheel rates of a few rad/s a small one). The locked inertia about the centre
/// of mass is the analytic plant's in every case ([`lyra_plant::rapier::bus_for_locked_inertia`]).
#[test]
fn rapier_defaults_fly_a_90_deg_slew_and_offset_wheels_within_1e_4_rad_of_the_analytic_plant() {
    let base = std::fs::read_to_string(scenario("rapier_slew.toml"))
        .unwrap()
        .replacen("angle_deg = 60.0", "angle_deg = 90.0", 1)
        .replacen("duration = 600.0", "duration = 300.0", 1);
    let analytic = run_text(&base.replacen("plant = \"rapier\"", "plant = \"analytic\"", 1));
    let wheels = |imbalance: &str| {
        [[0.45, 0.1, 0.0], [0.0, -0.4, 0.2], [0.1, 0.0, 0.5]]
            .iter()
            .map(|p: &[f64; 3]| {
                format!(
                    "\n[[rapier.wheels]]\nposition = [{}, {}, {}]\n{imbalance}",
                    p[0], p[1], p[2]
                )
            })
            .collect::<String>()
    };
    let cases = [
        ("centred", base.clone()),
        ("offset, balanced", base.clone() + &wheels("")),
        (
            "offset, imbalanced",
            base.clone()
                + &wheels("static_imbalance_mass = 1e-4\nstatic_imbalance_radius = 0.05\n"),
        ),
    ];
    for (name, text) in cases {
        let rapier = run_text(&text);
        let (att, dw) = gaps(&rapier, &analytic);
        println!("90° slew, wheels {name}: attitude {att:.3e} rad, rate {dw:.3e} of the peak");
        assert!(att <= 1e-4, "{name}: {att}");
    }
}

/// A bus built from parts gives the spacecraft a J of its own. Swapping only `plant` to
/// "analytic" hands that J to the analytic plant, and says so: here one 84 kg box,
/// 1.0 × 1.2 × 1.4 m, J_box = m/12 (b² + c², a² + c², a² + b²) = (23.8, 20.72, 17.08), plus three
/// thin-disc wheels at the centre (I_a on their axis, I_a/2 across: 0.1592 on every axis). The two
/// plants then fly the same 100 s, to well under 1e-3 rad, though the controller's model stays
/// [spacecraft] inertia.
#[test]
fn the_analytic_plant_takes_the_inertia_of_a_scene_built_from_parts() {
    let text = std::fs::read_to_string(scenario("rapier_slew.toml"))
        .unwrap()
        .replacen("duration = 600.0", "duration = 100.0", 1)
        + "\n[[rapier.bus_parts]]\nshape = \"box\"\nsize = [1.0, 1.2, 1.4]\ndensity = 50.0\n";
    let swapped = text.replacen("plant = \"rapier\"", "plant = \"analytic\"", 1);
    let s = Scenario::from_toml(&swapped, "inline.toml", Path::new(".")).unwrap();
    let wheels = 0.0796 + 2.0 * 0.0398;
    let expected = nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(
        23.8 + wheels,
        20.72 + wheels,
        17.08 + wheels,
    ));
    assert!(
        (s.plant_inertia - expected).norm() < 1e-9 * expected.norm(),
        "{}",
        s.plant_inertia
    );
    assert_eq!(
        s.inertia,
        nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(2.0, 3.0, 4.0))
    );
    assert!(
        s.notes.iter().any(|n| n.contains("locked inertia")),
        "{:?}",
        s.notes
    );
    let analytic = Simulation::from_scenario(s).unwrap().run(|_| {}).unwrap().0;
    let rapier = run_text(&text);
    let (att, dw) = gaps(&rapier, &analytic);
    println!("parts-built bus, Rapier against analytic over 100 s: {att:.3e} rad, {dw:.3e} of the peak rate");
    assert!(att <= 1e-3 && dw <= 1e-3, "{att} {dw}");
}

/// The flexible scenario (spring mount, imbalanced wheels) runs and converges, with a jitter
/// the analytic plant cannot show.
#[test]
fn flexible_scene_converges_with_jitter() {
    let text = std::fs::read_to_string(scenario("rapier_flexible.toml")).unwrap();
    let rec = run_text(&text);
    let err = rec.column("err_angle").unwrap();
    let t = rec.column("t").unwrap();
    assert!(err[0] > 1.0);
    let tail: Vec<f64> = err
        .iter()
        .zip(&t)
        .filter(|(_, t)| **t > 250.0)
        .map(|(e, _)| *e)
        .collect();
    let worst = tail.iter().cloned().fold(0.0, f64::max);
    assert!(worst < 1e-3, "did not settle: {worst}");
    // The imbalanced wheels keep shaking the bus after it has settled; the analytic plant, given
    // the same scene's locked inertia by swapping the one key, settles smoothly. The jitter is
    // the largest rate about the mean over the last 50 s, on every axis.
    let jitter = |rec: &Recording| {
        let t = rec.column("t").unwrap();
        ["w_x", "w_y", "w_z"]
            .iter()
            .map(|c| {
                let tail: Vec<f64> = rec
                    .column(c)
                    .unwrap()
                    .iter()
                    .zip(&t)
                    .filter(|(_, t)| **t > 250.0)
                    .map(|(w, _)| *w)
                    .collect();
                let mean = tail.iter().sum::<f64>() / tail.len() as f64;
                tail.iter().map(|w| (w - mean).abs()).fold(0.0, f64::max)
            })
            .fold(0.0, f64::max)
    };
    let analytic = run_text(&text.replacen("plant = \"rapier\"", "plant = \"analytic\"", 1));
    let (shaken, smooth) = (jitter(&rec), jitter(&analytic));
    println!(
        "rate jitter over the last 50 s: Rapier {shaken:.3e} rad/s, analytic {smooth:.3e} rad/s"
    );
    assert!(
        shaken > 100.0 * smooth,
        "Rapier {shaken:e}, analytic {smooth:e}"
    );
}

#[test]
fn bad_rapier_scenes_are_refused_naming_the_field_and_line() {
    let base = std::fs::read_to_string(scenario("rapier_flexible.toml")).unwrap();
    let cases: [(&str, &str, &[&str]); 5] = [
        (
            "density = 50.0",
            "density = -50.0",
            &["rapier.bus_parts[0].density", "-50"],
        ),
        (
            "size = [1.0, 1.2, 1.4]",
            "size = [1.0, -1.2, 1.4]",
            &["rapier.bus_parts[0].size[1]", "-1.2"],
        ),
        (
            "linear_stiffness = [2.0e4, 2.0e4, 2.0e4]",
            "linear_stiffness = [2.0e4, -1.0, 2.0e4]",
            &["rapier.mount.linear_stiffness[1]", "-1"],
        ),
        (
            "linear_stiffness = [2.0e4, 2.0e4, 2.0e4]",
            "linear_stiffness = [2.0e4, nan, 2.0e4]",
            &["rapier.mount.linear_stiffness[1]", "nan"],
        ),
        (
            "dt = 0.002",
            "dt = 0.05",
            &["rapier.dt", "too large", "use dt ≤"],
        ),
    ];
    let dir = tempfile::tempdir().unwrap();
    for (from, to, needles) in cases {
        refused::assert_refused(dir.path(), &base, from, to, needles);
    }
}

/// The speed servo in the closed loop (`plant/tests/rapier/drives.rs` explains its open-loop
/// error). Each period T the servo sets its motors to the end-of-period rates and reaches them
/// with time constant τ = 1/g, so the control torque acts T/2 − τ early on average, and when
/// the servo settles within the period the attitude gap to the analytic plant scales with that
/// lead. Measured on the first 20 s of the 60° slew, where the gap peaks:
/// - a near-instant servo (g = 2000, τ = 0.5 ms): doubling T doubles the gap, within 10 %;
/// - at T = 0.2 s, the default gain 50 (τ = 20 ms) against g = 2000: the ratio of the leads,
///   (0.1 − 0.02)/(0.1 − 0.0005) = 0.80, within 10 %;
/// - at T = 0.05 s = 2.5 τ the default servo does not settle: it delivers only 1 − e^{−2.5}
///   (92 %) of each period's momentum before the next target replaces it. The lead alone would
///   make its gap a fifth of the fast servo's; it is larger instead. This is why the gap at the
///   default gain is not monotonic in T.
#[test]
fn speed_servo_closed_loop_gap_follows_its_lead() {
    let text = std::fs::read_to_string(scenario("rapier_slew.toml")).unwrap();
    let at = |period: f64, gain: Option<f64>| {
        let mut t = text
            .replacen("duration = 600.0", "duration = 20.0", 1)
            .replacen(
                "control_period = 0.1",
                &format!("control_period = {period}"),
                1,
            )
            .replacen("every = 10", "every = 1", 1);
        match gain {
            Some(g) => {
                // The servo's time constant, down to 0.5 ms, needs a fine step to resolve.
                t = t.replacen(
                    "drive = \"joint_motor\"\n",
                    &format!(
                        "dt = 0.002\nsubsteps = 4\ndrive = \"speed_servo\"\nservo_gain = {g}\n"
                    ),
                    1,
                )
            }
            None => t = t.replacen("plant = \"rapier\"", "plant = \"analytic\"", 1),
        }
        assert!(t.contains("duration = 20.0") && t.contains("every = 1"));
        assert!(gain.is_none() || t.contains("speed_servo"));
        run_text(&t)
    };
    let gap = |period: f64, gain: f64| gaps(&at(period, Some(gain)), &at(period, None)).0;
    let (fast_01, fast_02) = (gap(0.1, 2000.0), gap(0.2, 2000.0));
    let (default_02, fast_005, default_005) = (gap(0.2, 50.0), gap(0.05, 2000.0), gap(0.05, 50.0));
    println!(
        "servo gaps: g 2000: {fast_005:.3e}, {fast_01:.3e}, {fast_02:.3e} at T 0.05, 0.1, 0.2 s; g 50: {default_005:.3e}, {default_02:.3e} at 0.05, 0.2 s"
    );
    let lead = |period: f64, gain: f64| period / 2.0 - 1.0 / gain;
    let doubling = fast_02 / fast_01 / (lead(0.2, 2000.0) / lead(0.1, 2000.0));
    assert!((doubling - 1.0).abs() < 0.1, "{doubling}");
    let slower = default_02 / fast_02 / (lead(0.2, 50.0) / lead(0.2, 2000.0));
    assert!((slower - 1.0).abs() < 0.1, "{slower}");
    // The lead alone predicts lead(0.05, 50)/lead(0.05, 2000) = 0.005/0.0245, a fifth of the
    // fast servo's gap; the unsettled servo's is larger.
    assert!(default_005 > fast_005, "{default_005} vs {fast_005}");
}
