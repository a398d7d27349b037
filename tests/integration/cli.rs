//! The `lyra` command line: outputs, and bad input (exit code 2, the field, the value, the line,
//! and nothing written). The design tools' commands are in `cli_bounds`.

use crate::cli_run::lyra_run;
use std::path::{Path, PathBuf};
use std::process::Command;

pub(crate) fn lyra() -> Command {
    Command::new(env!("CARGO_BIN_EXE_lyra"))
}

pub(crate) fn scenario(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name)
}

pub(crate) fn json(out: &std::process::Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The stderr of a command refused as bad input: it exits with code 2, and its message holds
/// every one of `needles`.
pub(crate) fn refused(out: &std::process::Output, needles: &[&str]) -> String {
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{err}");
    for n in needles {
        assert!(err.contains(n), "`{err}` lacks `{n}`");
    }
    err
}

/// `lyra run scenarios/NAME --out OUT`.
pub(crate) fn run_shipped(name: &str, out: &Path) -> std::process::Output {
    lyra()
        .args([
            "run",
            scenario(name).to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap()
}

#[test]
fn run_writes_the_documented_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("res");
    let st = run_shipped("quaternion_179.toml", &out);
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.starts_with("t,q_w,q_x,q_y,q_z,w_x,w_y,w_z,h_x,h_y,h_z,m_ctrl_x,m_ctrl_y,m_ctrl_z,err_angle,lyapunov,"), "{header}");
    assert_eq!(csv.lines().count(), 1 + 12001);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["scenario"], "quaternion_179");
    assert_eq!(summary["steps"], 24000);
    assert!(summary["sim_wall_s"].as_f64().unwrap() > 0.0);
    for png in [
        "attitude_error.png",
        "rates.png",
        "wheel_momentum.png",
        "lyapunov.png",
    ] {
        let bytes = std::fs::read(out.join(png)).unwrap();
        assert_eq!(&bytes[1..4], b"PNG", "{png}");
    }
    assert!(!out.join(".partial").exists());
}

/// Each bad scenario: (what to replace in peer_basilisk.toml, with what, text the error must hold).
#[test]
fn bad_scenarios_are_refused_clearly_and_write_nothing() {
    let base = std::fs::read_to_string(scenario("peer_basilisk.toml")).unwrap();
    let line_of =
        |text: &str, needle: &str| text.lines().position(|l| l.contains(needle)).unwrap() + 1;
    let cases: [(&str, &str, &[&str]); 15] = [
        // Errors of the file's form name the field too, not only the line.
        (
            "duration = 3600.0",
            "duration = \"600 s\"",
            &["duration", "invalid type"],
        ),
        (
            "duration = 3600.0",
            "duration = 1e400",
            &["duration", "overflow"],
        ),
        (
            "inertia = [2.0, 3.0, 4.0]",
            "inertia = [2.0, 3.0]",
            &["spacecraft.inertia", "three principal moments"],
        ),
        (
            "inertia = [2.0, 3.0, 4.0]",
            "inertia = [[2.0, 2.5, 0.0], [2.5, 3.0, 0.0], [0.0, 0.0, 4.0]]",
            &["spacecraft.inertia", "positive-definite"],
        ),
        (
            "inertia = [2.0, 3.0, 4.0]",
            "inertia = [[2.0, 0.1, 0.0], [0.0, 3.0, 0.0], [0.0, 0.0, 4.0]]",
            &["spacecraft.inertia", "not symmetric"],
        ),
        (
            "inertia = [2.0, 3.0, 4.0]",
            "inertia = [1.0, 1.0, 3.0]",
            &["spacecraft.inertia", "triangle inequality", "3"],
        ),
        ("k = 0.05", "k = nan", &["controller.k", "nan", "finite"]),
        ("p = 0.5", "p = inf", &["controller.p", "inf"]),
        (
            "p = 0.5",
            "p = 0.0",
            &["controller.p", "0 must be positive"],
        ),
        ("p = 0.5", "p = -0.5", &["controller.p", "-0.5"]),
        ("dt = 0.1", "dt = -0.1", &["integrator.dt", "-0.1"]),
        (
            "dt = 0.1",
            "dt = 0.03",
            &["integrator.dt", "does not divide"],
        ),
        (
            "axis = [0.0, 1.0, 0.0]",
            "axis = [0.0, 0.0, 0.0]",
            &["wheels[1].axis", "zero length"],
        ),
        (
            "axis = [0.0, 0.0, 1.0]",
            "axis = [1.0, 1.0, 0.0]",
            &["wheels", "do not span 3-D"],
        ),
        (
            "p = 0.5",
            "p = 0.5\ngain_typo = 3.0",
            &["unknown field", "gain_typo"],
        ),
    ];
    let dir = tempfile::tempdir().unwrap();
    for (from, to, needles) in cases {
        assert!(base.contains(from), "{from}");
        let text = base.replacen(from, to, 1);
        let file = dir.path().join("bad.toml");
        std::fs::write(&file, &text).unwrap();
        let out = dir.path().join("out");
        let (code, err) = lyra_run(&file, &out);
        assert_eq!(code, Some(2), "{to}: {err}");
        for n in needles {
            assert!(err.contains(n), "{to}: `{err}` lacks `{n}`");
        }
        // A set-wide wheel error points at the first wheel; others at the changed line.
        let needle = if needles[0] == "wheels" {
            "[[wheels]]"
        } else {
            to.lines().last().unwrap()
        };
        let line = line_of(&text, needle);
        assert!(
            err.contains(&format!("bad.toml:{line}")),
            "{to}: `{err}` lacks line {line}"
        );
        assert!(!out.exists(), "{to}: output written");
    }
}

/// A torque table's fault is reported at the table's own line, under the scenario field that
/// names the table, and nothing is written: a short row, and a time out of order (found once
/// the table is read, still at its line).
#[test]
fn a_bad_torque_table_names_its_line_and_the_scenario_field() {
    let base = std::fs::read_to_string(scenario("peer_basilisk.toml")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    for (table, at, what) in [
        (
            "t, m_x, m_y, m_z\n0.0, 0, 0, 1e-4\n# a comment\n10.0, 0, 0\n",
            "torque.csv:4",
            "found 3",
        ),
        (
            "t, m_x, m_y, m_z\n0.0, 0, 0, 1e-4\n# a comment\n10.0, 0, 0, 0\n\n5.0, 0, 0, 0\n",
            "torque.csv:6",
            "must increase: sample 3 (t = 5) follows t = 10",
        ),
    ] {
        std::fs::write(dir.path().join("torque.csv"), table).unwrap();
        let text = format!("{base}\n[[disturbance]]\nkind = \"table\"\nfile = \"torque.csv\"\n");
        let file = dir.path().join("bad.toml");
        std::fs::write(&file, &text).unwrap();
        let out = dir.path().join("out");
        let (code, err) = lyra_run(&file, &out);
        assert_eq!(code, Some(2), "{err}");
        let scenario_line = text.lines().position(|l| l.starts_with("file = ")).unwrap() + 1;
        for needle in [
            format!("bad.toml:{scenario_line}"),
            "disturbance[0].file".to_string(),
            at.to_string(),
            what.to_string(),
        ] {
            assert!(err.contains(&needle), "`{err}` lacks `{needle}`");
        }
        assert!(!out.exists(), "output written");
    }
}

#[test]
fn bad_cli_numbers_exit_with_code_2_and_name_the_argument() {
    let cases: [(&[&str], &str); 4] = [
        (
            &[
                "bounds",
                "--inertia",
                "1,1,3",
                "--k-a",
                "0.1",
                "--k-w",
                "1",
                "--m-max",
                "1e-3",
            ],
            "triangle",
        ),
        (
            &[
                "bounds",
                "--inertia",
                "2,3,4",
                "--k-a",
                "0.1",
                "--k-w",
                "-1",
                "--m-max",
                "1e-3",
            ],
            "--k-w = -1",
        ),
        (
            &[
                "bounds",
                "--inertia",
                "2,3",
                "--k-a",
                "0.1",
                "--k-w",
                "1",
                "--m-max",
                "1e-3",
            ],
            "--inertia",
        ),
        (
            &[
                "design",
                "--inertia",
                "2,3,4",
                "--m-max",
                "1e-3",
                "--attitude-rad",
                "0",
                "--rate-rad-s",
                "1e-3",
            ],
            "--attitude-rad = 0",
        ),
    ];
    for (args, needle) in cases {
        refused(&lyra().args(args).output().unwrap(), &[needle]);
    }
}

/// Every numeric option takes a negative number in every float form (`-3.2e-05` among them,
/// which clap's own negative-number test does not know): the value reaches lyra's validation,
/// which either uses it (desat solve's coefficients may be negative) or refuses it with code 2,
/// naming the option. It is never taken for an unknown argument.
#[test]
fn every_numeric_option_takes_negative_numbers_in_every_float_form() {
    let forms = ["-3", "-3.25", "-3.2e-05", "-3.2E+2", "-.5", "-1e1"];
    // (command and valid arguments, option, true when a negative value is valid input)
    let bounds: &[&str] = &[
        "bounds",
        "--inertia",
        "2,3,4",
        "--k-a",
        "0.1",
        "--k-w",
        "1",
        "--m-max",
        "1e-3",
    ];
    let bounds_q: &[&str] = &[
        "bounds",
        "--law",
        "quaternion",
        "--inertia",
        "2,3,4",
        "--k-q",
        "0.4",
        "--k-w",
        "1",
        "--m-max",
        "1e-3",
    ];
    let design: &[&str] = &[
        "design",
        "--inertia",
        "2,3,4",
        "--m-max",
        "1e-3",
        "--attitude-rad",
        "1e-3",
        "--rate-rad-s",
        "1e-3",
    ];
    let solve: &[&str] = &[
        "desat",
        "solve",
        "--f",
        "1e-05",
        "--g",
        "1",
        "--h",
        "0.1",
        "--theta-max-deg",
        "5",
    ];
    let mc: &[&str] = &[
        "keepout-mc",
        "--cases",
        "1",
        "--seed",
        "1",
        "--threads",
        "1",
    ];
    let campaign: &[&str] = &[
        "campaign",
        "scenarios/campaigns/fmu_loop_mc.toml",
        "--plan-only",
        "--threads",
        "1",
    ];
    let cases: &[(&[&str], &str, bool)] = &[
        (bounds, "--inertia", false),
        (bounds, "--k-a", false),
        (bounds, "--k-w", false),
        (bounds, "--m-max", false),
        (bounds_q, "--k-q", false),
        (design, "--inertia", false),
        (design, "--m-max", false),
        (design, "--attitude-rad", false),
        (design, "--rate-rad-s", false),
        (solve, "--f", true),
        (solve, "--g", true),
        (solve, "--h", true),
        (solve, "--theta-max-deg", false),
        (mc, "--cases", false),
        (mc, "--seed", false),
        (mc, "--threads", false),
        (campaign, "--threads", false),
    ];
    for (base, option, valid) in cases {
        for form in forms {
            let mut args: Vec<String> = base.iter().map(|s| s.to_string()).collect();
            let at = args.iter().position(|a| a == option).unwrap() + 1;
            args[at] = if *option == "--inertia" {
                format!("{form},3,4")
            } else {
                form.to_string()
            };
            let out = lyra().args(&args).output().unwrap();
            let err = String::from_utf8_lossy(&out.stderr);
            assert!(!err.contains("unexpected argument"), "{args:?}: {err}");
            if *valid {
                assert!(out.status.success(), "{args:?}: {err}");
                continue;
            }
            assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
            let snake = option.trim_start_matches("--").replace('-', "_");
            assert!(
                err.contains(option) || err.contains(&snake),
                "{args:?}: `{err}` does not name {option}"
            );
        }
    }
}
