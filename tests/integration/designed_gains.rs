//! A three-axis law's gains set to "auto" with a `controller.requirement` are designed to
//! certify it in the loop the scenario flies (`lyra_controller::bounds::held_design`): the
//! shipped bounds demonstration (quaternion law, every axis's unmodelled disturbance within
//! 5e-4 N·m, sampled at 0.05 s) asked for 0.1° and 0.05°/s, on the true state and on an
//! estimate. The gains are the library's design for the scenario's own figures, the flown
//! error stays within the requirement, `summary.json` carries the design, and what cannot be
//! certified is refused naming the field and the limit.

use lyra::scenario::Scenario;
use lyra::simulation::Simulation;
use lyra_controller::bounds::{held_design, AxisKnowledge};
use std::path::Path;

const BOUNDS_DEMO: &str = include_str!("../../scenarios/bounds_demo.toml");
const GIVEN: &str = "k_q = 0.4\nk_w = 1.2\n";
const AUTO: &str =
    "k_q = \"auto\"\nk_w = \"auto\"\nrequirement = { attitude_deg = 0.1, rate_deg_s = 0.05 }\n";
const M_MAX: f64 = 5e-4;

fn attitude_req() -> f64 {
    0.1_f64.to_radians()
}

fn rate_req() -> f64 {
    0.05_f64.to_radians()
}

fn auto(text: &str) -> String {
    assert!(text.contains(GIVEN));
    text.replacen(GIVEN, AUTO, 1)
}

/// The shipped `designed_gains.toml` is the demo with its gains set so, and runs.
#[test]
fn the_shipped_scenario_is_the_demo_with_auto_gains() {
    let shipped = include_str!("../../scenarios/designed_gains.toml");
    let body = |text: &str| text[text.find("duration").unwrap()..].to_string();
    assert_eq!(body(shipped), body(&auto(BOUNDS_DEMO)));
    let dir = tempfile::tempdir().unwrap();
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/designed_gains.toml");
    crate::cli_run::lyra_run_ok(&file, &dir.path().join("out"));
}

fn load(text: &str) -> Result<Scenario, lyra::error::ScenarioError> {
    Scenario::from_toml(text, "auto.toml", Path::new("."))
}

/// Fly `s` with its design `d`: each axis's largest |err| (returned) within the design's
/// pointing bound and that within `attitude`, and its rate within the held rate bound and
/// the rate requirement.
fn flies_within(s: Scenario, d: &lyra::control::GainDesign, attitude: f64) -> [f64; 3] {
    let (err, rate) = flown(s);
    for i in 0..3 {
        assert!(
            err[i] <= d.pointing_rad[i] && d.pointing_rad[i] <= attitude,
            "axis {i}: {err:?} {d:?}"
        );
        assert!(rate[i] <= d.held_rate_rad_s[i] && d.held_rate_rad_s[i] <= rate_req());
    }
    err
}

/// Each axis's largest |err| and |ω_rel| over the run.
fn flown(s: Scenario) -> ([f64; 3], [f64; 3]) {
    let (rec, _) = Simulation::from_scenario(s).unwrap().run(|_| {}).unwrap();
    let peak = |c: &str| {
        rec.column(c)
            .unwrap()
            .iter()
            .map(|v| v.abs())
            .fold(0.0, f64::max)
    };
    (
        ["err_x", "err_y", "err_z"].map(peak),
        ["w_rel_x", "w_rel_y", "w_rel_z"].map(peak),
    )
}

/// On the true state the demo, which starts on its reference, flies the library's design for
/// its own figures (J, M = 5e-4, T = 0.05 s), and its error and rate stay within the
/// requirement on every axis, where the shipped gains' sampled-loop bound does not.
#[test]
fn auto_gains_certify_the_requirement_on_the_true_state() {
    let s = load(&auto(BOUNDS_DEMO)).unwrap();
    let d = s.gain_design.clone().expect("a design");
    let expected = held_design(
        [2.0, 3.0, 4.0],
        [M_MAX; 3],
        attitude_req(),
        rate_req(),
        0.05,
        0.0,
        &[AxisKnowledge::default(); 3],
    )
    .unwrap();
    assert_eq!((d.k_a, d.k_w), (expected.k_a, expected.k_w));
    assert_eq!(d.m_max_n_m, [M_MAX; 3]);
    let shipped = lyra_controller::bounds::AxisLoop {
        inertia: 4.0,
        k_a: 0.1,
        k_w: 1.2,
    };
    assert!(shipped.held_attitude_bound(M_MAX, 0.05, 0.0).unwrap() > attitude_req());
    let (err, rate) = flown(s);
    for i in 0..3 {
        assert!(
            err[i] <= d.pointing_rad[i] && d.pointing_rad[i] <= attitude_req(),
            "axis {i}: {err:?} {d:?}"
        );
        assert!(
            rate[i] <= d.held_rate_rad_s[i] && d.held_rate_rad_s[i] <= rate_req(),
            "axis {i}: {rate:?}"
        );
    }
    println!(
        "true state: k_a {:.4} k_w {:.4}, flown {err:?} rad against {:?}",
        d.k_a, d.k_w, d.pointing_rad
    );
}

/// On an estimate the requirement is the true error's: the design takes each axis's steady
/// 3σ filter errors and the gyro, the run's own pointing bound at the designed gains is the
/// design's, axis by axis, and within the requirement, and once the filter has settled one
/// seed's true error stays within it.
#[test]
fn auto_gains_certify_the_pointing_on_an_estimate() {
    let text = auto(BOUNDS_DEMO).replacen(
        "control_period = 0.05",
        "control_period = 0.05\nknowledge = \"estimated\"\nseed = 3",
        1,
    ) + "
[[star_tracker]]
boresight = [0.0, 0.0, 1.0]
noise_cross_arcsec = 5.0
noise_about_arcsec = 40.0
rate_hz = 5.0
latency_s = 0.05
" + &crate::common::gyro_and_filter(20.0, 0.05, 2.0);
    let s = load(&text).unwrap();
    let d = s.gain_design.clone().expect("a design");
    let pointing = s
        .knowledge
        .as_ref()
        .and_then(|k| k.pointing.clone())
        .expect("a pointing bound");
    for i in 0..3 {
        let (run, design) = (pointing.pointing_bound_rad[i], d.pointing_rad[i]);
        assert!(
            (run - design).abs() <= 1e-12 * design,
            "axis {i}: {run} {design}"
        );
        assert!(d.pointing_rad[i] <= attitude_req());
    }
    let (rec, _) = Simulation::from_scenario(s).unwrap().run(|_| {}).unwrap();
    let t = rec.column("t").unwrap();
    let settled = t.iter().position(|&t| t >= 300.0).unwrap();
    for c in ["err_x", "err_y", "err_z"] {
        let worst = rec.column(c).unwrap()[settled..]
            .iter()
            .map(|v| v.abs())
            .fold(0.0, f64::max);
        assert!(worst <= attitude_req(), "{c}: {worst}");
    }
}

/// `lyra run` writes the design into `summary.json` (`gain_design`).
#[test]
fn summary_json_carries_the_design() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("auto.toml");
    std::fs::write(
        &file,
        auto(BOUNDS_DEMO).replacen("duration = 600.0", "duration = 20.0", 1),
    )
    .unwrap();
    crate::cli_run::lyra_run_ok(&file, &dir.path().join("out"));
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("out/summary.json")).unwrap(),
    )
    .unwrap();
    let d = &summary["gain_design"];
    assert!(d["k_a"].as_f64().unwrap() > 0.1, "{summary}");
    assert_eq!(d["attitude_rad"].as_f64().unwrap(), attitude_req());
}

/// What cannot be designed is refused naming the field: "auto" without a requirement, a
/// requirement beside numbers, one "auto" beside a number, a requirement past what the hold
/// allows (the design's limit, and its typed cause), nothing unknown to certify against, an
/// inertia with products of inertia, and a requirement on the keep-out law.
#[test]
fn what_cannot_be_designed_is_refused_naming_the_field() {
    let refusal = |text: &str| load(text).err().expect("refused");
    let e = refusal(&BOUNDS_DEMO.replacen(GIVEN, "k_q = \"auto\"\nk_w = \"auto\"\n", 1));
    assert!(
        e.field == "controller.k_q" && e.message.contains("controller.requirement"),
        "{e}"
    );
    let e = refusal(&BOUNDS_DEMO.replacen(
        GIVEN,
        &format!("{GIVEN}requirement = {{ attitude_deg = 0.1, rate_deg_s = 0.05 }}\n"),
        1,
    ));
    assert_eq!(e.field, "controller.requirement", "{e}");
    let e = refusal(&auto(BOUNDS_DEMO).replacen("k_w = \"auto\"", "k_w = 1.2", 1));
    assert!(
        e.field == "controller.k_q" && e.message.contains("a number for k_w"),
        "{e}"
    );
    let tight = auto(BOUNDS_DEMO).replacen("attitude_deg = 0.1", "attitude_deg = 0.001", 1);
    let e = refusal(&tight);
    assert_eq!(e.field, "controller.requirement", "{e}");
    assert!(e.message.contains("period_s = 0.05"), "{e}");
    assert!(
        matches!(e.cause.as_deref(), Some(lyra::error::Cause::GainDesign(_))),
        "{e:?}"
    );
    let calm = auto(BOUNDS_DEMO).replace("[[disturbance]]", "[[ignored]]");
    let calm = calm.split("[[ignored]]").next().unwrap().to_string()
        + "[integrator]\nkind = \"rk4\"\ndt = 0.01\n";
    let e = refusal(&calm);
    assert!(
        e.field == "controller.requirement" && e.message.contains("nothing the law does not know"),
        "{e}"
    );
    let coupled = auto(BOUNDS_DEMO).replacen(
        "inertia = [2.0, 3.0, 4.0]",
        "inertia = [[2.0, 0.1, 0.0], [0.1, 3.0, 0.0], [0.0, 0.0, 4.0]]",
        1,
    );
    let e = refusal(&coupled);
    assert!(
        e.field == "controller.requirement" && e.message.contains("principal"),
        "{e}"
    );
    let keepout = include_str!("../../scenarios/keepout_fig2_6.toml").replacen(
        "[controller]\n",
        "[controller]\nrequirement = { attitude_deg = 0.1, rate_deg_s = 0.05 }\n",
        1,
    );
    assert_eq!(refusal(&keepout).field, "controller.requirement");
}

/// A campaign that disperses the requirement about what the hold allows: a draw no gains
/// certify is rejected as `uncertified` by the design's typed error, and exactly the draws the
/// library's design refuses at those figures are; the others fly.
#[test]
fn a_campaign_counts_uncertified_draws_by_their_cause() {
    let dir = tempfile::tempdir().unwrap();
    let base = auto(BOUNDS_DEMO)
        .replacen("duration = 600.0", "duration = 30.0", 1)
        .replacen("attitude_deg = 0.1", "attitude_deg = 0.0021", 1);
    std::fs::write(dir.path().join("base.toml"), base).unwrap();
    let file = dir.path().join("c.toml");
    std::fs::write(
        &file,
        "name = \"requirement_mc\"\nbase = \"base.toml\"\nruns = 8\nseed = 4\n\n[[dispersion]]\nfield = \"controller.requirement.attitude_deg\"\nkind = \"uniform\"\nhalf_width = 0.0006\n",
    )
    .unwrap();
    let spec = lyra::scenario::campaign::load(&file).unwrap();
    let (runs, _) = lyra::campaign::run(&spec, 2, |_| {}).unwrap();
    let mut counts = (0, 0);
    for r in &runs {
        let attitude_deg = r.values[0];
        let certifiable = held_design(
            [2.0, 3.0, 4.0],
            [M_MAX; 3],
            attitude_deg.to_radians(),
            rate_req(),
            0.05,
            0.0,
            &[AxisKnowledge::default(); 3],
        )
        .is_ok();
        match &r.outcome {
            Ok(_) => {
                assert!(certifiable, "run {}: {attitude_deg}", r.index);
                counts.0 += 1;
            }
            Err(lyra::campaign::Rejection::Uncertified(refusal)) => {
                assert!(
                    !certifiable && refusal.field == "controller.requirement",
                    "{refusal}"
                );
                assert!(
                    matches!(
                        refusal.cause.as_deref(),
                        Some(lyra::error::Cause::GainDesign(_))
                    ),
                    "{refusal:?}"
                );
                counts.1 += 1;
            }
            Err(other) => panic!("run {}: {other}", r.index),
        }
    }
    println!("{} flown, {} uncertified", counts.0, counts.1);
    assert!(counts.0 > 0 && counts.1 > 0, "{counts:?}");
}

/// Each axis is held to its own disturbance bound: with the demo's disturbance cut to a tenth
/// about x and y (M = [5e-5, 5e-5, 5e-4] N·m), 0.0015° is designed and certified, where the
/// design that takes the largest bound on every axis finds no gains, damped or not; the flown
/// error and rate stay within the requirement on every axis.
#[test]
fn each_axis_is_designed_for_its_own_disturbance() {
    let lopsided = auto(BOUNDS_DEMO)
        .replacen("attitude_deg = 0.1", "attitude_deg = 0.0015", 1)
        .replacen(
            "torque = [2.0e-4, -2.0e-4, 2.0e-4]",
            "torque = [2.0e-5, -2.0e-5, 2.0e-4]",
            1,
        )
        .replacen(
            "amplitude = [3.0e-4, 3.0e-4, 3.0e-4]",
            "amplitude = [3.0e-5, 3.0e-5, 3.0e-4]",
            1,
        );
    let s = load(&lopsided).unwrap();
    let d = s.gain_design.clone().expect("a design");
    for (got, m) in d.m_max_n_m.into_iter().zip([5e-5, 5e-5, 5e-4]) {
        assert!((got - m).abs() <= 1e-18, "{:?}", d.m_max_n_m);
    }
    let attitude = 0.0015_f64.to_radians();
    let design = |m_max: [f64; 3]| {
        held_design(
            [2.0, 3.0, 4.0],
            m_max,
            attitude,
            rate_req(),
            0.05,
            0.0,
            &[AxisKnowledge::default(); 3],
        )
    };
    let own = design(d.m_max_n_m).unwrap();
    assert_eq!((d.k_a, d.k_w), (own.k_a, own.k_w));
    assert!(design([M_MAX; 3]).is_err());
    let err = flies_within(s, &d, attitude);
    println!(
        "k_a {:.4} k_w {:.4}: flown {err:?} rad within {:?}",
        own.k_a, own.k_w, d.pointing_rad
    );
}

/// Where no gains from critical damping up certify, the design flies an under-damped pair:
/// the demo asked for 0.003° (no damped pair reaches below about 0.0078° at 0.05 s under
/// 5e-4 N·m) gets gains with every axis under-damped, `summary.json` says so, and the flown
/// error and rate stay within the requirement on every axis.
#[test]
fn an_under_damped_design_certifies_what_no_damped_one_can() {
    let tight = auto(BOUNDS_DEMO).replacen("attitude_deg = 0.1", "attitude_deg = 0.003", 1);
    let s = load(&tight).unwrap();
    let d = s.gain_design.clone().expect("a design");
    assert_eq!(d.damping, ["under"; 3]);
    let attitude = 0.003_f64.to_radians();
    // No pair at or above critical damping on J = 4 meets it: scan k_a and k_ω there.
    let damped_meets = (0..120).any(|i| {
        let k_a = 5e-4 / (2.0 * attitude) * 1.05_f64.powi(i);
        (0..60).any(|j| {
            let k_w = (8.0 * k_a * 4.0_f64).sqrt() * 1.05_f64.powi(j);
            [2.0, 3.0, 4.0].iter().all(|&inertia| {
                let axis = lyra_controller::bounds::AxisLoop { inertia, k_a, k_w };
                axis.held_attitude_bound(M_MAX, 0.05, 0.0)
                    .is_some_and(|b| b <= attitude)
                    && axis
                        .held_rate_bound(M_MAX, 0.05, 0.0)
                        .is_some_and(|b| b <= rate_req())
            })
        })
    });
    assert!(!damped_meets);
    let err = flies_within(s, &d, attitude);
    println!(
        "k_a {:.4} k_w {:.4} ({:?}): flown {err:?} rad within {:?}",
        d.k_a, d.k_w, d.damping, d.pointing_rad
    );
}
