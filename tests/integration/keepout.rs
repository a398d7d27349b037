//! Chapter 2 keep-out slews through the wheels and the analytic plant: the shipped scenarios of
//! Figs. 2.4–2.6, 2.8 and 2.9 against the seed's claims, V never rising, the worked example's
//! torque budget, the outputs, bad input, and the 10,000-case Monte Carlo.

use crate::cli_run::{lyra_run, lyra_run_ok};
use crate::refused;

use lyra::observe::slew::LINGER_S;
use lyra::observe::tally::RunStats;
use lyra::recording::Recording;
use lyra::scenario::Scenario;
use lyra::simulation::Simulation;
use std::path::{Path, PathBuf};

fn scenario(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name)
}

fn run(name: &str) -> (Recording, RunStats) {
    let s = Scenario::load(&scenario(name)).unwrap();
    Simulation::from_scenario(s).unwrap().run(|_| {}).unwrap()
}

fn deg(x: f64) -> f64 {
    x.to_degrees()
}

/// Without M_add V never rises beyond the sampled loop's round-off (1e-7 of V(0)); with it, V
/// never exceeds V(0), the gate that keeps every zone out of reach.
fn assert_lyapunov(name: &str, stats: &RunStats) {
    let s = stats.slew.as_ref().unwrap();
    assert!(
        s.lyapunov_max_rise_without_m_add <= 1e-7 * stats.lyapunov_initial,
        "{name}: V rose by {:e} without M_add (V0 = {:e})",
        s.lyapunov_max_rise_without_m_add,
        stats.lyapunov_initial
    );
    assert!(
        s.lyapunov_peak_over_initial <= 1.0 + 1e-6,
        "{name}: V reached {} V(0)",
        s.lyapunov_peak_over_initial
    );
}

fn assert_outside(name: &str, stats: &RunStats) {
    let s = stats.slew.as_ref().unwrap();
    assert_eq!(s.violation_samples, 0, "{name}");
    for (zone, m) in &s.min_margin_rad {
        assert!(*m > 0.0, "{name}: entered {zone} (margin {m})");
    }
}

/// Fig. 2.4: on the stable manifold (φ = 0) the axis runs into the saddle and stays there.
#[test]
fn fig2_4_start_on_the_stable_manifold_stalls_at_the_saddle() {
    let (rec, stats) = run("keepout_fig2_4.toml");
    let s = stats.slew.as_ref().unwrap();
    assert_outside("fig2_4", &stats);
    assert_lyapunov("fig2_4", &stats);
    assert!(
        deg(stats.final_err_angle_rad) > 100.0,
        "{}",
        deg(stats.final_err_angle_rad)
    );
    assert!(
        s.lingered_near_saddle && s.near_saddle_s > 3000.0,
        "{}",
        s.near_saddle_s
    );
    // It ends at the saddle the planner located, at rest.
    let saddle = s.plan.saddles[0].0;
    let last = rec.rows() - 1;
    let n = [
        rec.column("n_x").unwrap()[last],
        rec.column("n_y").unwrap()[last],
        rec.column("n_z").unwrap()[last],
    ];
    let cos: f64 = (0..3).map(|i| n[i] * saddle[i]).sum();
    assert!(
        deg(cos.clamp(-1.0, 1.0).acos()) < 0.5,
        "{n:?} vs {saddle:?}"
    );
    assert!(stats.final_w_rel_rad_s < 1e-5);
}

/// Fig. 2.5: a 1° offset lingers near the saddle, then slides off and converges; Fig. 2.6: the
/// escape torque cuts the time near the saddle, from either start. The times are measured.
#[test]
fn fig2_5_lingers_and_fig2_6_escapes_with_m_add() {
    let (_, lingering) = run("keepout_fig2_5.toml");
    let l = lingering.slew.as_ref().unwrap();
    assert_outside("fig2_5", &lingering);
    assert_lyapunov("fig2_5", &lingering);
    assert!(l.converged_0p1deg_s.is_some());
    assert!(
        l.lingered_near_saddle && l.near_saddle_s > LINGER_S,
        "{}",
        l.near_saddle_s
    );
    for name in ["keepout_fig2_6.toml", "keepout_fig2_6_phi0.toml"] {
        let (_, esc) = run(name);
        let e = esc.slew.as_ref().unwrap();
        assert_outside(name, &esc);
        assert_lyapunov(name, &esc);
        assert!(e.m_add_active_s > 0.0);
        assert!(!e.lingered_near_saddle);
        assert!(
            e.near_saddle_s < 0.25 * l.near_saddle_s,
            "{name}: {} s near the saddle against {} s without M_add",
            e.near_saddle_s,
            l.near_saddle_s
        );
        let t = e.converged_0p1deg_s.expect("converges");
        assert!(t < l.converged_0p1deg_s.unwrap(), "{name}: {t}");
        println!(
            "{name}: {:.1} s near the saddle, converged (0.1°) at {t:.0} s; without M_add (φ = 1°) {:.1} s and {:.0} s",
            e.near_saddle_s,
            l.near_saddle_s,
            l.converged_0p1deg_s.unwrap()
        );
    }
}

/// The documented gain and height choice keeps the worked example within its torque limit:
/// 0.05 N·m, asked for and delivered without saturation.
#[test]
fn worked_example_stays_within_its_torque_limit() {
    for name in [
        "keepout_fig2_4.toml",
        "keepout_fig2_5.toml",
        "keepout_fig2_6.toml",
        "keepout_fig2_6_phi0.toml",
    ] {
        let (_, stats) = run(name);
        assert!(
            stats.max_requested_torque < 0.05,
            "{name}: {}",
            stats.max_requested_torque
        );
        assert_eq!(stats.torque_demand_over_limit_samples, 0, "{name}");
        assert_eq!(stats.torque_saturation_samples, 0, "{name}");
    }
}

/// Fig. 2.8: unmerged, the two intersecting zones hold a stable spurious equilibrium that even
/// M_add cannot leave; merged into one ellipse, the same slew converges without entering
/// either cone.
#[test]
fn fig2_8_intersecting_zones_trap_the_slew_unless_merged() {
    let (rec, apart) = run("keepout_fig2_8.toml");
    let a = apart.slew.as_ref().unwrap();
    assert_outside("fig2_8", &apart);
    let stable = a
        .plan
        .saddles
        .iter()
        .find(|s| s.2)
        .expect("the planner finds the stable point")
        .0;
    assert!(
        deg(apart.final_err_angle_rad) > 60.0,
        "{}",
        deg(apart.final_err_angle_rad)
    );
    // Over the last 1000 s M_add only rocks the axis about that point (its radius is 5°).
    let t = rec.column("t").unwrap();
    let (x, y, z) = (
        rec.column("n_x").unwrap(),
        rec.column("n_y").unwrap(),
        rec.column("n_z").unwrap(),
    );
    for i in (0..rec.rows()).filter(|&i| t[i] > 3000.0) {
        let cos = (x[i] * stable[0] + y[i] * stable[1] + z[i] * stable[2]).clamp(-1.0, 1.0);
        assert!(
            deg(cos.acos()) < 10.0,
            "t = {}: {}° from the stable point",
            t[i],
            deg(cos.acos())
        );
    }
    let (_, merged) = run("keepout_fig2_8_merged.toml");
    let m = merged.slew.as_ref().unwrap();
    assert_eq!(m.plan.merged.len(), 1);
    assert_outside("fig2_8_merged", &merged);
    assert_lyapunov("fig2_8_merged", &merged);
    assert!(m.converged_0p1deg_s.is_some());
    assert!(m.plan.saddles.iter().all(|s| !s.2));
}

/// Fig. 2.9: cones, an ellipse and a moving Sun together; the slew converges and never enters.
#[test]
fn fig2_9_general_case_converges_outside_every_zone() {
    let (_, stats) = run("keepout_fig2_9.toml");
    let s = stats.slew.as_ref().unwrap();
    assert_outside("fig2_9", &stats);
    assert!(s.converged_0p1deg_s.is_some());
    assert!(s.plan.safe_time_s.unwrap() > 4000.0);
    // The Sun's motion is the only source of rise in V without M_add, within its bound.
    assert!(s.lyapunov_peak_over_initial <= 1.0 + 1e-6);
}

/// The columns of a slew: the axis, M_add, and a margin per user zone that matches the axis.
#[test]
fn slew_outputs_carry_axis_and_margin_columns() {
    let (rec, _) = run("keepout_fig2_9.toml");
    for c in [
        "n_x",
        "n_y",
        "n_z",
        "m_add_x",
        "near_saddle",
        "margin_sun",
        "margin_moon",
        "margin_earth",
    ] {
        assert!(
            rec.columns.iter().any(|x| x == c),
            "{c} missing: {:?}",
            rec.columns
        );
    }
    let (x, z, m) = (
        rec.column("n_x").unwrap(),
        rec.column("n_z").unwrap(),
        rec.column("margin_moon").unwrap(),
    );
    let y = rec.column("n_y").unwrap();
    let h = [-0.492403876506, 0.852868531952, -0.173648177667];
    for i in 0..rec.rows() {
        let cos = (x[i] * h[0] + y[i] * h[1] + z[i] * h[2]).clamp(-1.0, 1.0);
        assert!((cos.acos() - 10f64.to_radians() - m[i]).abs() < 1e-9);
        assert!(((x[i] * x[i] + y[i] * y[i] + z[i] * z[i]).sqrt() - 1.0).abs() < 1e-12);
    }
}

/// `lyra run` draws the sky map and the margins plot for a slew.
#[test]
fn slew_run_writes_a_sky_map() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("res");
    lyra_run_ok(&scenario("keepout_fig2_6.toml"), &out);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let plots: Vec<&str> = summary["plots"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p.as_str().unwrap())
        .collect();
    if plots.iter().any(|p| p.starts_with("skipped")) {
        return; // No font on this machine: the summary says so.
    }
    for png in ["sky_map.png", "zone_margins.png"] {
        assert!(plots.contains(&png), "{plots:?}");
        let bytes = std::fs::read(out.join(png)).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
    }
}

#[test]
fn bad_zones_are_refused_clearly_and_write_nothing() {
    let base = std::fs::read_to_string(scenario("keepout_fig2_9.toml")).unwrap();
    let cone = "half_angle_deg = 15.0\ninfluence_deg = 25.0";
    let ellipse = "size_deg = 70.0\ninfluence_deg = 90.0";
    let cases: [(&str, &str, &[&str]); 10] = [
        (
            cone,
            "half_angle_deg = 15.0\ninfluence_deg = 15.0",
            &["keepout.zones[0].influence_deg", "15 must exceed"],
        ),
        (
            cone,
            "half_angle_deg = 0.0\ninfluence_deg = 25.0",
            &["keepout.zones[0].half_angle_deg", "(0, 180)"],
        ),
        (
            cone,
            "half_angle_deg = 180.0\ninfluence_deg = 190.0",
            &["keepout.zones[0].half_angle_deg", "180"],
        ),
        (
            "axis = [1.0, 0.0, 0.0]\nhalf",
            "axis = [0.0, 0.0, 0.0]\nhalf",
            &["keepout.zones[0].axis", "zero length"],
        ),
        (
            "focus2 = [-0.078989928337, -0.902859012285, -0.422618261741]",
            "focus2 = [-0.791240115236, -0.554032293222, -0.258819045103]",
            &["keepout.zones[2].focus2", "coincident"],
        ),
        (
            "focus2 = [-0.078989928337, -0.902859012285, -0.422618261741]",
            "focus2 = [0.791240115236, 0.554032293222, 0.258819045103]",
            &["keepout.zones[2].focus2", "antipodal"],
        ),
        (
            ellipse,
            "size_deg = 30.0\ninfluence_deg = 90.0",
            &["keepout.zones[2].size_deg", "distance between the foci"],
        ),
        (
            "points_to_polar_deg = [170.0, 20.0]",
            "points_to_polar_deg = [95.0, 5.0]",
            &["initial.attitude", "inside zone `sun`"],
        ),
        (
            "target = [0.0, 0.0, 1.0]",
            "target = [0.99, 0.1, 0.05]",
            &["reference.target", "inside zone `sun`"],
        ),
        (
            "name = \"moon\"",
            "name = \"sun\"",
            &["keepout.zones[1].name", "already used"],
        ),
    ];
    let dir = tempfile::tempdir().unwrap();
    for (from, to, needles) in cases {
        refused::assert_refused(dir.path(), &base, from, to, needles);
    }
}

/// The keep-out Monte Carlo with hard cases (`sim/src/keepout_mc.rs`: starts 0.01° outside a
/// cone, initial rates up to 1°/s, periods up to 1 s, wheels down to 0.005 N·m, the antipode,
/// ellipses near the target): every case is either refused up front, with its reason counted,
/// or flies without entering a zone at any integration step, and the hard kinds other than
/// starts near a cone are among the flown cases. Results do not depend on the thread count. The 10,000-case run is the benchmark
/// command that BENCHMARKS.md quotes (`lyra keepout-mc --cases 10000`).
#[test]
fn keepout_monte_carlo_thousand_cases() {
    let (results, report) =
        lyra::keepout_mc::run(1_000, 1, 0, lyra::keepout_mc::Cases::Random, |_| {}).unwrap();
    println!("{}", serde_json::to_string_pretty(&report).unwrap());
    assert_eq!(report.refused_cases + report.flown_cases, 1_000);
    // The analytic plant of these cases fails none of them; a failure would be counted.
    assert_eq!(report.failed_cases, 0);
    assert!(results.iter().all(|r| r.failed.is_none()));
    assert_eq!(
        report.refusals.values().sum::<usize>(),
        report.refused_cases
    );
    assert_eq!(report.violating_cases, 0, "{report:?}");
    for r in results.iter().filter(|r| r.refused.is_none()) {
        assert_eq!(r.violation_samples, 0, "case {}", r.index);
        assert!(r.min_margin_rad > 0.0, "case {}", r.index);
    }
    // Starts within 2° of a cone need stiff rings, which these wheels and periods never
    // certify: they are all refused, and the clear and antipodal starts fly.
    for kind in ["clear", "antipode"] {
        assert!(
            report.flown_by_start.get(kind).is_some_and(|n| *n > 0),
            "no {kind} start flown: {report:?}"
        );
    }
    assert!(results
        .iter()
        .any(|r| r.start == lyra::keepout_mc::StartKind::NearCone && r.refused.is_some()));
    assert!(report.flown_with_ellipse > 0, "{report:?}");
    assert!(report.flown_with_rate > 0, "{report:?}");
    assert!(report.flown_with_long_period > 0, "{report:?}");
    assert!(report.flown_with_weak_wheels > 0, "{report:?}");
    // The hardest starts are refused, each for a stated reason.
    assert!(report.refusals.len() >= 3, "{:?}", report.refusals);
    let (again, _) =
        lyra::keepout_mc::run(64, 1, 1, lyra::keepout_mc::Cases::Random, |_| {}).unwrap();
    // Debug text, since a refused case's flight figures are NaN.
    assert_eq!(format!("{:?}", &results[..64]), format!("{again:?}"));
}

/// The Monte Carlo holds every case's result until it writes them: cases past 1 GiB of
/// results are refused before the first is drawn (1e11 cases once aborted on their
/// allocation, and usize::MAX panicked), naming --cases; the limit falls where the results
/// reach 2^30 bytes. A pool never has more threads than cases, so `--threads 100000` on three
/// cases starts three.
#[test]
fn the_monte_carlos_size_and_threads_are_bounded() {
    use lyra::keepout_mc::{run, CaseResult, Cases};
    let most = (1usize << 30) / std::mem::size_of::<CaseResult>();
    for cases in [most + 1, 100_000_000_000, usize::MAX] {
        match run(cases, 1, 1, Cases::Random, |_| panic!("a case was drawn")) {
            Err(e @ lyra::error::CampaignError::TooManyCases { .. }) => {
                assert!(
                    e.to_string()
                        .starts_with(&format!("--cases: {cases} cases")),
                    "{e}"
                )
            }
            other => panic!("{cases}: {:?}", other.map(|r| r.1)),
        }
    }
    let (results, report) = run(3, 1, 100_000, Cases::Random, |_| {}).unwrap();
    assert_eq!((results.len(), report.threads), (3, 3));
    let out = tempfile::tempdir().unwrap();
    let st = crate::cli::lyra()
        .args(["keepout-mc", "--cases", "100000000000", "--out"])
        .arg(out.path().join("mc"))
        .output()
        .unwrap();
    crate::cli::refused(&st, &["--cases: 100000000000 cases", "GiB"]);
    assert!(!out.path().join("mc").exists());
}

/// The hard feasible cases (`sim/src/keepout_mc/hard.rs`: grazing starts at most 0.5° outside
/// a ring, 4–5 cones, a zone moving in 30 % of them, off-diagonal inertia, wheels of
/// 0.005–0.02 N·m), every gain "auto": at most 10 % are refused, each naming the limit that
/// binds, and none of the flown cases enters a zone at any integration step. The 1000-case run
/// is `lyra keepout-mc --hard --cases 1000` (README).
#[test]
fn hard_cases_with_auto_gains_are_rarely_refused_and_never_violated() {
    let cases = 80;
    let (results, report) =
        lyra::keepout_mc::run(cases, 1, 0, lyra::keepout_mc::Cases::Hard, |_| {}).unwrap();
    println!("{}", serde_json::to_string_pretty(&report).unwrap());
    assert_eq!(report.failed_cases, 0);
    assert!(
        report.refused_cases * 10 <= cases,
        "{} of {cases} refused: {:?}",
        report.refused_cases,
        report.refusals
    );
    for reason in report.refusals.keys() {
        assert!(
            ["torque", "momentum", "period", "clearance"].contains(reason),
            "a refusal that names no binding limit: {reason}"
        );
    }
    assert_eq!(report.violating_cases, 0, "{report:?}");
    for r in results.iter().filter(|r| r.refused.is_none()) {
        assert_eq!(r.violation_samples, 0, "case {}", r.index);
        assert!(r.min_margin_rad > 0.0, "case {}", r.index);
        assert!(r.k_r > 0.0, "case {}", r.index);
        assert_eq!(r.start, lyra::keepout_mc::StartKind::GrazingRing);
    }
}

/// No silent violation: a slew the sampled, saturating loop cannot keep out of its zone (a
/// start 0.03° outside, on the far side from the target) runs to its end, writes its outputs,
/// and exits with code 3, naming the zone, the first instant and the depth. The monitor's
/// figures agree with the recorded margin column: the first recorded negative margin is no
/// earlier than the first violation, and the deepest is no deeper than the monitor's.
#[test]
fn a_violated_keep_out_guarantee_exits_with_code_3_and_says_where() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let (code, err) = lyra_run(&scenario("keepout_violation.toml"), &out);
    assert_eq!(code, Some(3), "{err}");
    for needle in ["entered keep-out zone `cone`", "at t = ", "deep"] {
        assert!(err.contains(needle), "`{err}` lacks `{needle}`");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let first = &summary["slew"]["first_violation"];
    assert_eq!(first["zone"], "cone", "{summary}");
    let t_first = first["t"].as_f64().unwrap();
    let (rec, stats) = run("keepout_violation.toml");
    let slew = stats.slew.unwrap();
    assert_eq!(slew.first_violation.as_ref().unwrap().t, t_first);
    let deepest = -slew.min_margin_rad[0].1;
    assert!(deepest > 0.0);
    let t = rec.column("t").unwrap();
    let margin = rec.column("margin_cone").unwrap();
    let recorded_first = t
        .iter()
        .zip(&margin)
        .find(|(_, m)| **m < 0.0)
        .map(|(t, _)| *t)
        .unwrap();
    assert!(recorded_first >= t_first, "{recorded_first} < {t_first}");
    let recorded_deepest = margin.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(-recorded_deepest <= deepest + 1e-12);
}
