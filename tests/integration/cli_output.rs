//! `lyra run`'s output folder and size checks, made before the run, and `lyra bounds` for the
//! MRP law.

use crate::cli::{json, lyra, scenario};
use crate::cli_run::lyra_run;

/// `lyra run` into a folder that holds results refuses before running (exit 2, naming the
/// folder and `--force`) and leaves them as they were; `--force` replaces them. An output
/// folder that cannot be written is found before the run, not after it.
#[test]
fn run_checks_its_output_folder_before_it_runs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("peer");
    let file = scenario("peer_basilisk.toml");
    let (code, err) = lyra_run(&file, &out);
    assert_eq!(code, Some(0), "{err}");
    let summary = std::fs::read(out.join("summary.json")).unwrap();
    let (code, err) = lyra_run(&file, &out);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("--force") && err.contains(&out.display().to_string()),
        "{err}"
    );
    assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), summary);
    let forced = lyra()
        .args([
            "run",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--force",
        ])
        .output()
        .unwrap();
    assert_eq!(forced.status.code(), Some(0));
    // A folder under a regular file cannot be made.
    let blocker = dir.path().join("a_file");
    std::fs::write(&blocker, b"x").unwrap();
    let (code, err) = lyra_run(&file, &blocker.join("out"));
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("cannot write there"), "{err}");
    assert!(
        !err.contains("steps in"),
        "the run must not have started: {err}"
    );
}

/// Records past the output limit are refused before the run, naming the size and the key that
/// spaces them, and nothing is written: a ten-year slew no longer asks for all its memory at
/// once (it once aborted on a 757 GB allocation). `--max-output` moves the limit.
#[test]
fn records_past_the_output_limit_are_refused_before_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string(scenario("peer_basilisk.toml")).unwrap();
    let out = dir.path().join("out");
    // (duration, every, what the refusal names): ten years at every 10th sample passes the
    // size; more samples than u64 rows can count, recording each, are refused by the clock
    // first (2^53 samples at most, past which f64 times k·T run together), never let through
    // by an overflowed row count; 9e14 s at 0.1 s is within the clock, refused by its size.
    for (duration, every, needles) in [
        ("315576000.0", "10", ["[output] every", "GiB"]),
        ("1e300", "1", [":6: duration:", "more than 2^53"]),
        ("1e15", "1", [":6: duration:", "more than 2^53"]),
        ("9.0e14", "1", ["[output] every", "GiB"]),
    ] {
        let long = dir.path().join(format!("long_{duration}.toml"));
        std::fs::write(
            &long,
            base.replace("duration = 3600.0", &format!("duration = {duration}"))
                .replace("every = 10", &format!("every = {every}")),
        )
        .unwrap();
        let (code, err) = lyra_run(&long, &out);
        assert_eq!(code, Some(2), "{duration}: {err}");
        assert!(needles.iter().all(|n| err.contains(n)), "{duration}: {err}");
        assert!(!out.exists(), "{duration}: nothing is written");
    }
    // 3602 rows of 30 columns are about 2.6 MiB: refused under 1 MiB, flown under 10 MiB.
    let file = scenario("peer_basilisk.toml");
    for (limit, code) in [("1M", 2), ("10M", 0)] {
        let st = lyra()
            .args(["run", file.to_str().unwrap(), "--out"])
            .arg(dir.path().join(limit))
            .args(["--max-output", limit])
            .output()
            .unwrap();
        assert_eq!(st.status.code(), Some(code), "{limit}");
    }
}

/// `lyra bounds --law mrp` takes the scenario's K and P: the README's main scenario
/// (peer_basilisk, K = 0.05, P = 0.5) is bounded at k_a = K/8, whose closed-loop truth
/// tests/integration/bounds.rs holds; a missing P is named.
#[test]
fn bounds_command_takes_the_mrp_gains() {
    let out = lyra()
        .args([
            "bounds",
            "--inertia",
            "2,3,4",
            "--law",
            "mrp",
            "--k",
            "0.05",
            "--p",
            "0.5",
        ])
        .args(["--m-max", "1e-4"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let v = json(&out);
    assert_eq!(v["law"], "mrp");
    assert_eq!(v["k_a_equivalent"], 0.05 / 8.0);
    // A constant disturbance's steady error is M/(2k_a) = 4M/K on every axis.
    for a in v["attitude_rad"].as_array().unwrap() {
        assert!(a.as_f64().unwrap() >= 4.0 * 1e-4 / 0.05 * (1.0 - 1e-12));
    }
    let missing = lyra()
        .args([
            "bounds",
            "--inertia",
            "2,3,4",
            "--law",
            "mrp",
            "--k",
            "0.05",
            "--m-max",
            "1e-4",
        ])
        .output()
        .unwrap();
    assert_eq!(missing.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&missing.stderr).contains("--p"));
}
