//! Chapter 4 in closed loop: the sec. 4.7 HEO and sec. 4.8 GEO runs, with the seed's claims,
//! an independent-integrator cross-check, conservation, a momentum bias, the Rapier plant, and
//! bad input.

use crate::refused;

use lyra::desat::DesatStats;
use lyra::recording::Recording;
use lyra::scenario::Scenario;
use lyra::simulation::Simulation;
use std::path::Path;

pub(crate) fn text(name: &str) -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenarios")
            .join(name),
    )
    .unwrap()
}

/// A desaturation scenario's text flown by the closed loop: its recording and chapter 4's
/// figures.
pub(crate) fn run_text(text: &str) -> (Recording, DesatStats) {
    let s = Scenario::from_toml(text, "edited.toml", Path::new(".")).unwrap();
    let (rec, stats) = Simulation::from_scenario(s).unwrap().run(|_| {}).unwrap();
    (rec, stats.desaturation.expect("a desaturation run"))
}

/// `text` with the three wheels' initial momenta h_i (N·m·s) set, in the file's order.
pub(crate) fn with_wheel_momenta(text: &str, h: [f64; 3]) -> String {
    assert_eq!(text.matches("momentum0 = 1.0\n").count(), 3);
    h.iter().fold(text.to_string(), |t, h| {
        t.replacen("momentum0 = 1.0\n", &format!("momentum0 = {h:?}\n"), 1)
    })
}

/// θ_max of the shipped scenarios, rad.
pub(crate) const THETA_MAX: f64 = 10.0 * std::f64::consts::PI / 180.0;

/// The desaturation Sun limit: the Sun within θ_max + 0.1° of the panels' mean normal at every
/// integration step once it is inside, through every re-plan and regime switch. The shipped
/// runs start with the Sun 90° off (the body axes inertial, the Sun along x, the normal near
/// z): that start, steered in along the first turn, is the only transient.
pub(crate) fn assert_sun_kept(name: &str, stats: &DesatStats) {
    let sun = &stats.sun;
    println!(
        "{name}: Sun at most {:.3}° once inside (at t = {:.0} s; {:.3}° at the start); {} turns, longest {:.0} s; transients {:?}",
        sun.max_angle_after_start_rad.to_degrees(),
        sun.max_angle_after_start_t_s,
        sun.max_angle_rad.to_degrees(),
        stats.turns,
        stats.longest_turn_s,
        sun.log
    );
    assert!(sun.violation.is_none(), "{name}: {:?}", sun.violation);
    assert!(
        sun.max_angle_after_start_rad <= THETA_MAX + 0.1f64.to_radians(),
        "{name}: {}°",
        sun.max_angle_after_start_rad.to_degrees()
    );
    assert!(sun.log.len() <= 1 && sun.log.iter().all(|t| t.during == "start"));
    // The plans put the Sun on the cone's edge, where SRP is most useful: the watcher is not
    // vacuous.
    assert!(sun.max_angle_after_start_rad > THETA_MAX - 0.01f64.to_radians());
    assert!(stats.turns >= stats.plans.min(2));
}

/// Sec. 4.7 with the exact planner: |K| and |H| fall from each orbit's end to the next, and
/// the Sun keeps its limit through every re-plan and regime switch.
#[test]
fn heo_run_reduces_the_momentum_orbit_over_orbit() {
    let (_, stats) = run_text(&text("desat_heo.toml"));
    let k: Vec<f64> = std::iter::once(stats.initial_k_norm)
        .chain(stats.orbits.iter().map(|o| o.k_norm))
        .collect();
    println!(
        "HEO exact: |K| per orbit {:?}; |H| {:.3} -> {:.3}",
        k.iter().map(|v| format!("{v:.3}")).collect::<Vec<_>>(),
        stats.initial_h_norm,
        stats.final_h_norm,
    );
    assert_sun_kept("desat_heo", &stats);
    assert_eq!(stats.orbits.len(), 10);
    assert!(k.windows(2).all(|w| w[1] < w[0]), "{k:?}");
    assert!(k[10] < 0.6 * k[0], "{k:?}");
    let h: Vec<f64> = std::iter::once(stats.initial_h_norm)
        .chain(stats.orbits.iter().map(|o| o.h_norm))
        .collect();
    assert!(h.windows(2).all(|w| w[1] < w[0]), "{h:?}");
    assert!(stats.final_h_norm < 0.5 * stats.initial_h_norm);
    assert!(stats.gravity_plans >= 10 && stats.gravity_skipped == 0);
}

/// Figs. 4.10–4.15: the approximate solution (4.11) dumps about as well as the exact one.
#[test]
fn approximate_planner_performs_about_as_well_as_the_exact_one() {
    let (_, exact) = run_text(&text("desat_heo.toml"));
    let (_, approx) = run_text(&text("desat_heo_approx.toml"));
    println!(
        "HEO final |K|: exact {:.4}, approximate {:.4} N·m·s",
        exact.final_k_norm, approx.final_k_norm
    );
    assert!((approx.final_k_norm / exact.final_k_norm - 1.0).abs() < 0.1);
    let k: Vec<f64> = approx.orbits.iter().map(|o| o.k_norm).collect();
    assert!(k.windows(2).all(|w| w[1] < w[0]), "{k:?}");
    assert_sun_kept("desat_heo_approx", &approx);
}

/// Sec. 4.8: on GEO the along-Sun momentum is dumped by the high-orbit technique; once the
/// perpendicular bias is built (about 25 days) (K, r_s) falls steadily, ending below half of
/// its start.
#[test]
fn geo_run_dumps_the_along_sun_component() {
    let (rec, stats) = run_text(&text("desat_geo.toml"));
    let k_sun = rec.column("k_sun").unwrap();
    let peak = k_sun.iter().copied().fold(f64::MIN, f64::max);
    let last = *k_sun.last().unwrap();
    println!(
        "GEO: (K, r_s) {:.3} -> peak {peak:.3} -> {last:.3} N·m·s; |K⊥| ends at {:.3}",
        k_sun[0],
        stats.orbits.last().map_or(f64::NAN, |o| o.k_perp)
    );
    assert!(last < 0.5 * k_sun[0] && last < 0.4 * peak, "{last}");
    assert_eq!(stats.gravity_plans, 0);
    assert_sun_kept("desat_geo", &stats);
    // What the run reports as reduced is that component (K0 = 0 here), the recorded one at
    // the start and the end, while |K| grows with the bias it holds.
    assert_eq!(stats.reduced.quantity, "|(K − K0, r_s)|");
    assert_eq!(stats.reduced.initial, k_sun[0].abs());
    assert!((stats.reduced.r#final - last.abs()).abs() < 1e-12);
    assert!(stats.final_k_norm > stats.initial_k_norm);
}

/// Without the high-orbit bias the planner drives |K − K0| itself down, and says so.
#[test]
fn heo_run_reports_the_momentum_it_reduces() {
    let (rec, stats) = run_text(&text("desat_heo.toml"));
    let k = ["k_x", "k_y", "k_z"].map(|c| *rec.column(c).unwrap().last().unwrap());
    assert_eq!(stats.reduced.quantity, "|K − K0|");
    let norm = (k[0] * k[0] + k[1] * k[1] + k[2] * k[2]).sqrt();
    assert!((stats.reduced.r#final - norm).abs() < 1e-12, "{norm}");
    assert!(stats.reduced.r#final < stats.reduced.initial);
}

/// A momentum bias K0 ≠ 0 is reached: |K − K0| falls to under 40 % of its start.
#[test]
fn momentum_bias_is_reached() {
    let base = text("desat_heo.toml");
    let edited = base.replacen(
        "method = \"exact\"\n",
        "method = \"exact\"\ntarget = [0.6, -0.4, 0.5]\n",
        1,
    );
    assert_ne!(base, edited);
    let (rec, stats) = run_text(&edited);
    let k0 = nalgebra::Vector3::new(0.6, -0.4, 0.5);
    let k_at = |i: usize| {
        let c = |n: &str| rec.column(n).unwrap()[i];
        nalgebra::Vector3::new(c("k_x"), c("k_y"), c("k_z"))
    };
    let start = (k_at(0) - k0).norm();
    println!(
        "bias K0 = {k0:?}: |K − K0| {start:.3} -> {:.3}",
        stats.final_k_error
    );
    assert!(stats.final_k_error < 0.4 * start, "{}", stats.final_k_error);
    assert!(((k_at(rec.rows() - 1) - k0).norm() - stats.final_k_error).abs() < 0.05);
}

/// An independent integrator: the adaptive Dormand–Prince pair over each 10 s hold (rtol
/// 1e-10) flies one orbit to the same K and H as the shipped RK4 steps to 1e-6 N·m·s; and with
/// every external torque off, K is conserved through the slews (the wheels only move momentum
/// between themselves and the bus) to each integrator's own error.
#[test]
fn rk4_run_matches_dormand_prince_and_conserves_momentum_without_torques() {
    let one_orbit = text("desat_heo.toml").replacen("orbits = 10", "orbits = 1", 1);
    let rk4 = "kind = \"rk4\"\ndt = 10.0";
    assert!(one_orbit.contains(rk4));
    let (a, _) = run_text(&one_orbit);
    let (b, _) = run_text(&one_orbit.replacen(rk4, "kind = \"dopri5\"", 1));
    assert_eq!(a.rows(), b.rows());
    let worst = ["k_x", "k_y", "k_z", "h_x", "h_y", "h_z"]
        .iter()
        .map(|c| {
            a.column(c)
                .unwrap()
                .iter()
                .zip(b.column(c).unwrap())
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    println!("one HEO orbit: RK4 against Dormand–Prince, largest K/H difference {worst:.2e} N·m·s");
    assert!(worst < 1e-6, "{worst}");
    // Torques off: the gravity gradient by its switch, solar pressure by vanishing panels.
    let free = one_orbit
        .replacen(
            "regime_radius = 1.5e7",
            "regime_radius = 1.5e7\ngravity_gradient = false",
            1,
        )
        .replace("area = 1.5", "area = 1e-300");
    let drift = |text: &str| {
        let (rec, stats) = run_text(text);
        assert!(stats.turns > 0);
        ["k_x", "k_y", "k_z"]
            .iter()
            .map(|c| {
                let c = rec.column(c).unwrap();
                c.iter().map(|v| (v - c[0]).abs()).fold(0.0, f64::max)
            })
            .fold(0.0, f64::max)
    };
    let (rk4_10, rk4_5) = (
        drift(&free),
        drift(&free.replacen("dt = 10.0", "dt = 5.0", 1)),
    );
    let dopri = drift(&free.replacen(rk4, "kind = \"dopri5\"", 1));
    println!("torque-free orbit: K drifts by {rk4_10:.2e} (RK4, 10 s), {rk4_5:.2e} (5 s), {dopri:.2e} N·m·s (Dormand–Prince)");
    // RK4's drift is its fourth-order truncation error (halving the step divides it by 16);
    // Dormand–Prince holds K to its tolerance, rtol = 1e-10 of |K| = √3 N·m·s, ten steps over.
    let ratio = rk4_10 / rk4_5;
    assert!((12.0..20.0).contains(&ratio), "{ratio}");
    assert!(rk4_10 < 1e-6, "{rk4_10}");
    assert!(dopri < 10.0 * 1e-10 * 3f64.sqrt(), "{dopri}");
}

/// The other fidelity: six hours from perigee (the gravity regime, then the switch to the
/// solar one) on the Rapier plant, the bus and the three wheels as bodies with joint motors,
/// stay within 1e-3 rad of the analytic plant's attitude at every recorded row, and end with
/// the same |K| to 1e-4 N·m·s.
#[test]
fn a_desaturation_run_flies_the_rapier_plant_like_the_analytic_one() {
    let analytic = text("desat_heo.toml")
        .replacen("orbits = 10", "duration = 21600.0", 1)
        .replacen("every = 60 ", "every = 6 ", 1);
    let rapier = analytic.replacen(
        "control_period = 10.0",
        "plant = \"rapier\"\ncontrol_period = 10.0",
        1,
    ) + "\n[rapier]\ndt = 0.1\nsubsteps = 4\n";
    let (a, sa) = run_text(&analytic);
    let (r, sr) = run_text(&rapier);
    assert_eq!(a.rows(), r.rows());
    assert_eq!(a.rows(), 361);
    let q = |rec: &Recording, i: usize| {
        let c = |n: &str| rec.column(n).unwrap()[i];
        nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            c("q_w"),
            c("q_x"),
            c("q_y"),
            c("q_z"),
        ))
    };
    let worst = (0..a.rows())
        .map(|i| q(&a, i).angle_to(&q(&r, i)))
        .fold(0.0, f64::max);
    println!(
        "6 h from perigee: Rapier against analytic, attitude within {worst:.2e} rad; |K| {:.6} vs {:.6} N·m·s; {} plans ({} gravity)",
        sr.final_k_norm, sa.final_k_norm, sa.plans, sa.gravity_plans
    );
    assert!(
        sa.gravity_plans >= 1 && sa.plans > sa.gravity_plans,
        "{sa:?}"
    );
    assert!(worst < 1e-3, "{worst}");
    assert!((sr.final_k_norm - sa.final_k_norm).abs() < 1e-4);
}

/// The desaturation scenario's earlier form (a `[wheels]` table with `initial_momentum`) is
/// refused, exit 2, naming what replaced it.
#[test]
fn the_earlier_desaturation_form_is_refused_naming_the_new_keys() {
    let dir = tempfile::tempdir().unwrap();
    let base = text("desat_heo.toml");
    let start = base.find("[[wheels]]").unwrap();
    let end = base.find("[controller]").unwrap();
    let old = format!(
        "{}[wheels]\nmax_torque = 0.01\ninitial_momentum = [1.0, 1.0, 1.0]\n\n{}",
        &base[..start],
        &base[end..]
    );
    let err = refused::assert_refused(
        dir.path(),
        &old,
        "[wheels]\n",
        "[wheels]\n",
        &["wheels", "[[wheels]]", "momentum0"],
    );
    println!("{err}");
}

#[test]
fn bad_desaturation_scenarios_are_refused_naming_the_field_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let base = text("desat_heo.toml");
    let cases: [(&str, &str, &[&str]); 9] = [
        (
            "perigee_radius = 9.0e6\napogee_radius = 1.5e8",
            "semi_major_axis = 7.95e7\neccentricity = 1.0",
            &["orbit.eccentricity", "[0, 1)"],
        ),
        (
            "perigee_radius = 9.0e6",
            "perigee_radius = 6.0e6",
            &["orbit.perigee_radius", "under the body's radius"],
        ),
        (
            "theta_max_deg = 10.0",
            "theta_max_deg = 0.0",
            &["desaturation.theta_max_deg", "(0, 90)"],
        ),
        (
            "theta_max_deg = 10.0",
            "theta_max_deg = 90.0",
            &["desaturation.theta_max_deg", "(0, 90)"],
        ),
        (
            "reflectivity = 0.1",
            "reflectivity = 1.1",
            &["panel[0].reflectivity", "[0, 1]"],
        ),
        (
            "specular = 0.5",
            "specular = -0.5",
            &["panel[0].specular", "[0, 1]"],
        ),
        (
            "normal = [0.075, 0.075, 0.996]",
            "normal = [0.0, 0.0, 0.0]",
            &["panel[0].normal", "unit vector"],
        ),
        (
            "normal = [0.075, 0.075, 0.996]",
            "normal = [0.0, 0.5, 0.5]",
            &["panel[0].normal", "unit vector"],
        ),
        (
            "k_q = 0.1",
            "k_q = nan",
            &["controller.k_q", "not a finite number"],
        ),
    ];
    for (from, to, needles) in cases {
        refused::assert_refused(dir.path(), &base, from, to, needles);
    }
}

/// The analytic ephemeris started at the 2026 March equinox (2026-03-20 14:46 UTC, when the
/// seed's uniform Sun at longitude 0 is where the real one is) gives the uniform Sun's run:
/// |K| falls every orbit and ends within 5 % of the uniform run's.
#[test]
fn ephemeris_sun_gives_the_uniform_suns_result() {
    let base = text("desat_heo.toml");
    let edited = base.replacen(
        "kind = \"uniform\"              # the seed's: one turn a year in the ecliptic\nlongitude_deg = 0.0",
        "kind = \"ephemeris\"\nepoch_jd = 2461120.115",
        1,
    );
    assert_ne!(base, edited);
    let (_, uniform) = run_text(&base);
    let (_, ephemeris) = run_text(&edited);
    let k: Vec<f64> = ephemeris.orbits.iter().map(|o| o.k_norm).collect();
    println!(
        "final |K|: uniform Sun {:.4}, ephemeris {:.4} N·m·s",
        uniform.final_k_norm, ephemeris.final_k_norm
    );
    assert!(k.windows(2).all(|w| w[1] < w[0]), "{k:?}");
    assert!((ephemeris.final_k_norm / uniform.final_k_norm - 1.0).abs() < 0.05);
}

/// The guidance re-plans only at control samples: a re-plan period under the control period
/// is remade at every one, and the scenario says so in a note (the shipped 40 000 s is
/// quiet).
#[test]
fn a_replan_period_under_the_control_period_is_noted() {
    let base = text("desat_heo.toml");
    let notes = |text: &str| {
        Scenario::from_toml(text, "edited.toml", Path::new("."))
            .unwrap()
            .notes
    };
    assert!(!notes(&base).iter().any(|n| n.contains("replan_period")));
    let every = base.replace("replan_period = 40000.0", "replan_period = 1e-300");
    let noted = notes(&every);
    let note = noted
        .iter()
        .find(|n| n.contains("replan_period"))
        .expect("a note");
    assert!(
        note.contains("1e-300 s") && note.contains("control_period = 10 s"),
        "{note}"
    );
}
