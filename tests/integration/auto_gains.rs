//! Gains chosen to certify: `k_r`, `k_w` and `escape_torque` set to "auto" fly the fastest
//! gains the certificate passes, and a slew is refused only when no gain can pass, naming the
//! limit that binds.

use crate::cli::lyra;
use lyra::scenario::Scenario;
use lyra::simulation::Simulation;
use std::path::Path;

fn worked_example() -> String {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/keepout_fig2_6.toml");
    std::fs::read_to_string(file).unwrap()
}

/// The worked example with the gains set as given (`None`: "auto").
fn with_gains(text: &str, k_r: Option<f64>, k_w: Option<f64>, escape: Option<f64>) -> String {
    let value = |v: Option<f64>| v.map_or("\"auto\"".to_string(), |x| format!("{x:e}"));
    let set = |text: String, line: &str, key: &str, v: Option<f64>| {
        assert!(text.contains(line), "{line}");
        text.replacen(line, &format!("\n{key} = {}\n", value(v)), 1)
    };
    let text = set(text.to_string(), "\nk_r = 0.002\n", "k_r", k_r);
    let text = set(text, "\nk_w = 0.2\n", "k_w", k_w);
    set(text, "\nescape_torque = 5e-3\n", "escape_torque", escape)
}

fn load(text: &str) -> Result<Scenario, lyra::error::ScenarioError> {
    Scenario::from_toml(text, "inline.toml", Path::new("."))
}

/// The error a scenario is refused with.
fn refusal(text: &str) -> lyra::error::ScenarioError {
    match load(text) {
        Ok(_) => panic!("accepted"),
        Err(e) => e,
    }
}

fn slew_of(s: &Scenario) -> &lyra::control::Slew {
    s.control.slew().expect("a slew")
}

/// Fly `s`: the axis enters no zone (every margin positive) and ends within `final_error`
/// rad of the target; the slew's statistics.
fn fly_clean_to_target(s: Scenario, final_error: f64) -> lyra::observe::slew::SlewStats {
    let (rec, stats) = Simulation::from_scenario(s).unwrap().run(|_| {}).unwrap();
    let slew = stats.slew.unwrap();
    assert!(slew.first_violation.is_none(), "{:?}", slew.first_violation);
    for (zone, margin) in &slew.min_margin_rad {
        assert!(*margin > 0.0, "{zone}: {margin}");
    }
    let err = *rec.column("err_angle").unwrap().last().unwrap();
    assert!(err < final_error, "{err}");
    slew
}

/// A second cone, the Moon's, 10° wide with a 20° ring, beside the worked example's Sun.
fn with_moon(text: &str) -> String {
    format!(
        "{text}\n[[keepout.zones]]\nname = \"moon\"\nkind = \"cone\"\naxis = [0.0, 1.0, 0.3]\nhalf_angle_deg = 10.0\ninfluence_deg = 20.0\n"
    )
}

/// The chosen k_r is the largest that certifies: with the rules the planner uses for the
/// others (k_ω = 2√(k_r λ_max), critical for J's largest principal inertia, here 4 kg·m²;
/// |M_add| = 2.5 k_r), 2 % more is refused by the certificate and 2 % less passes. The
/// worked example's own gains (k_r = 0.002, k_ω = 0.2, 5e-3 N·m) sit just inside that edge.
#[test]
fn auto_gains_are_the_fastest_that_certify() {
    let auto = load(&with_gains(&worked_example(), None, None, None)).unwrap();
    let gains = slew_of(&auto).gains.clone();
    println!("worked example, auto: {gains:?}");
    assert_eq!(gains.auto, ["k_r", "k_w", "escape_torque"]);
    assert!((gains.k_w - 2.0 * (gains.k_r * 4.0).sqrt()).abs() < 1e-12);
    assert_eq!(gains.escape_torque, Some(2.5 * gains.k_r));
    assert!(slew_of(&auto).report.certificate.as_ref().unwrap().holds());
    for (factor, certifies) in [(1.02, false), (0.98, true)] {
        let k_r = factor * gains.k_r;
        let text = with_gains(
            &worked_example(),
            Some(k_r),
            Some(2.0 * (k_r * 4.0).sqrt()),
            Some(2.5 * k_r),
        );
        assert_eq!(load(&text).is_ok(), certifies, "k_r × {factor}");
    }
    // The example's own k_r certifies with k_ω = 0.2; critical damping asks for less k_ω, so
    // for no more torque: the largest k_r is at least 0.002.
    assert!(gains.k_r >= 0.002, "{}", gains.k_r);
}

/// A Sun-plus-Moon slew that the worked example's gains cannot certify (the law can ask for
/// more torque than the wheels give in the Moon's ring) is certified with "auto" gains, and
/// flown: the axis enters neither zone and reaches the target.
#[test]
fn a_slew_refused_at_fixed_gains_certifies_and_flies_with_auto_gains() {
    let fixed = refusal(&with_moon(&worked_example())).to_string();
    println!("Sun + Moon at the example's gains: {fixed}");
    assert!(
        fixed.contains("torque") && fixed.contains("moon"),
        "{fixed}"
    );
    let s = load(&with_moon(&with_gains(&worked_example(), None, None, None))).unwrap();
    let gains = slew_of(&s).gains.clone();
    println!("Sun + Moon, auto: {gains:?}");
    assert!(slew_of(&s).report.certificate.as_ref().unwrap().holds());
    let slew = fly_clean_to_target(s, 1e-3);
    assert_eq!(slew.plan.gains.k_r, gains.k_r);
}

/// A command delay the worked example's gains cannot hold is met by the gains the planner
/// chooses: with a 0.3 s delay the hold rule's stiffness bound, T + 2d ≤ 2k_ω/κ, refuses the
/// example's k_ω = 0.2; "auto" takes more damping than without the delay (critical damping
/// is not enough), certifies at that delay, and flies clean to the target.
#[test]
fn a_command_delay_is_certified_with_the_damping_the_planner_chooses() {
    let delayed =
        |text: String| text.replacen("[controller]\n", "[controller]\ndelay_s = 0.3\n", 1);
    let fixed = refusal(&delayed(worked_example()));
    assert!(
        fixed.message.contains("hold") && fixed.message.contains("delay"),
        "{fixed}"
    );
    let undelayed = load(&with_gains(&worked_example(), None, None, None)).unwrap();
    let s = load(&delayed(with_gains(&worked_example(), None, None, None))).unwrap();
    let (plain, gains) = (slew_of(&undelayed).gains.clone(), slew_of(&s).gains.clone());
    println!("0.3 s delay, auto: {gains:?} (no delay: {plain:?})");
    assert!(gains.k_w > plain.k_w, "{} against {}", gains.k_w, plain.k_w);
    let certificate = slew_of(&s).report.certificate.clone().unwrap();
    assert!(
        certificate.holds() && certificate.delay == 0.3,
        "{certificate:?}"
    );
    fly_clean_to_target(s, 1e-2);
}

/// Refused only when no gain passes: a start 1° outside the Sun's cone turning at 3°/s needs
/// more torque to stop in the ring than the wheels give, whatever k_r (the heights scale as
/// 1/k_r with the kinetic energy, so the ring's push does not shrink with it). The message
/// begins with the binding limit and its figures, and tells the user to change nothing the
/// planner chose.
#[test]
fn a_slew_no_gain_can_certify_is_refused_naming_the_binding_limit() {
    let text = with_gains(&worked_example(), None, None, None).replacen(
        "points_to_polar_deg = [162.0, 1.0] }",
        "points_to_polar_deg = [90.0, 16.0] }\nw_deg_s = [0.0, 3.0, 0.0]",
        1,
    );
    assert!(text.contains("w_deg_s = [0.0, 3.0, 0.0]"));
    let e = refusal(&text);
    let message = e.to_string();
    assert_eq!(e.field, "keepout");
    assert!(
        e.message.starts_with("binding limit: torque: "),
        "{message}"
    );
    assert!(!message.contains("k_r"), "{message}");
    assert!(message.contains("N·m"), "{message}");
}

/// A three-axis law's "auto" is refused by field unless both its gains are "auto" with a
/// requirement (tests/integration/designed_gains.rs), and any other word is refused by field.
#[test]
fn auto_is_refused_where_no_planner_chooses() {
    let quaternion = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/quaternion_179.toml"),
    )
    .unwrap();
    let k_w = quaternion
        .lines()
        .find(|l| l.starts_with("k_w"))
        .unwrap()
        .to_string();
    let e = refusal(&quaternion.replacen(&k_w, "k_w = \"auto\"", 1));
    assert_eq!(e.field, "controller.k_w", "{e}");
    assert!(e.message.contains("both gains"), "{e}");
    let e = refusal(&worked_example().replacen("\nk_r = 0.002\n", "\nk_r = \"fast\"\n", 1));
    assert!(e.field.starts_with("controller"), "{e}");
}

/// `lyra design --keepout FILE` prints the gains and the certificate; the run's printed line
/// and `summary.json` carry them too.
#[test]
fn lyra_design_keepout_prints_the_chosen_gains() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("auto.toml");
    std::fs::write(&file, with_gains(&worked_example(), None, None, None)).unwrap();
    let out = lyra()
        .args(["design", "--keepout", file.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let k_r = json["gains"]["k_r"].as_f64().unwrap();
    // The command prints the gains the library chooses for the same file.
    let library = load(&with_gains(&worked_example(), None, None, None)).unwrap();
    assert_eq!(k_r, slew_of(&library).gains.k_r, "{json}");
    assert_eq!(json["certificate"]["certified"], true);
    let run = lyra()
        .args(["run", file.to_str().unwrap(), "--out"])
        .arg(dir.path().join("out"))
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(0));
    let line = String::from_utf8_lossy(&run.stdout);
    assert!(line.contains("k_r") && line.contains("(auto)"), "{line}");
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("out/summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["slew"]["plan"]["gains"]["k_r"].as_f64(), Some(k_r));
}
