//! How `lyra run` ends, and what it keeps: `summary.json`'s `status` ("complete", "failed",
//! "interrupted", "violated") with its reason and time, the exit code (0, 1, 130 on SIGINT, 143
//! on SIGTERM, 3), and the samples recorded up to a failure or an interruption.

use crate::cli::scenario;
use crate::cli_run::lyra_run;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap()
}

fn rows(out: &Path) -> usize {
    std::fs::read_to_string(out.join("timeseries.csv"))
        .unwrap()
        .lines()
        .count()
        - 1
}

#[test]
fn a_complete_run_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("peer");
    let (code, err) = lyra_run(&scenario("peer_basilisk.toml"), &out);
    assert_eq!(code, Some(0), "{err}");
    let s = summary(&out);
    assert_eq!(s["status"], "complete");
    assert!(s["status_reason"].is_null() && s["status_t_s"].is_null());
}

/// A disturbance far past the wheels' torque limit saturates them from the first samples and
/// spins the body up until the state overflows: exit 1, the message names the saturation, and
/// the samples recorded until then are written with `status = "failed"`.
#[test]
fn a_failed_run_keeps_its_records_and_names_the_saturation() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(scenario("peer_basilisk.toml"))
        .unwrap()
        .replace("every = 10", "every = 1")
        + "\n[[disturbance]]\nkind = \"constant\"\ntorque = [1.0e3, 2.0e3, -1.5e3]\n";
    let file = dir.path().join("spin.toml");
    std::fs::write(&file, text).unwrap();
    let out = dir.path().join("out");
    let (code, err) = lyra_run(&file, &out);
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("non-finite") && err.contains("torque limit"),
        "{err}"
    );
    let s = summary(&out);
    assert_eq!(s["status"], "failed");
    let reason = s["status_reason"].as_str().unwrap();
    assert!(reason.contains("torque limit since t = 0.1 s"), "{reason}");
    let t = s["status_t_s"].as_f64().unwrap();
    // Every sample up to the hold that failed is recorded (one per 0.1 s from 0).
    assert!(t > 0.0, "{t}");
    assert_eq!(rows(&out), (t / 0.1).round() as usize, "t = {t}");
}

/// Start `lyra run FILE --out OUT`, send it `signal` (INT, TERM) half a second in, and wait:
/// its exit code and what it printed on stderr.
#[cfg(unix)]
fn signalled(file: &Path, out: &Path, signal: &str) -> (Option<i32>, String) {
    let child = Command::new(env!("CARGO_BIN_EXE_lyra"))
        .args([
            "run",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(500));
    let kill = Command::new("kill")
        .args([&format!("-{signal}"), &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let started = Instant::now();
    let finished = child.wait_with_output().unwrap();
    assert!(
        started.elapsed() < Duration::from_secs(60),
        "it did not stop"
    );
    let err = String::from_utf8_lossy(&finished.stderr).into_owned();
    (finished.status.code(), err)
}

/// SIGINT and SIGTERM stop a long run at its next sample: exit 130 and 143, with what it had
/// recorded written and marked "interrupted" at the time it stopped.
#[cfg(unix)]
#[test]
fn a_signal_stops_the_run_and_keeps_its_records() {
    let dir = tempfile::tempdir().unwrap();
    // A thousand hours of the peer scenario: far longer than the test waits.
    let text = std::fs::read_to_string(scenario("peer_basilisk.toml"))
        .unwrap()
        .replace("duration = 3600.0", "duration = 3600000.0")
        .replace("every = 10", "every = 10000");
    let file = dir.path().join("long.toml");
    std::fs::write(&file, text).unwrap();
    for (signal, name, code) in [("INT", "SIGINT", 130), ("TERM", "SIGTERM", 143)] {
        let out = dir.path().join(name);
        let (status, err) = signalled(&file, &out, signal);
        assert_eq!(status, Some(code), "{err}");
        assert!(err.contains("interrupted at t ="), "{err}");
        let s = summary(&out);
        assert_eq!(s["status"], "interrupted");
        assert_eq!(s["status_reason"], format!("stopped by {name}"));
        let t = s["status_t_s"].as_f64().unwrap();
        assert!(t > 0.0 && t < 3600000.0, "{t}");
        // One row per 1000 s up to the interruption, and its last sample.
        let expected = (t / 1000.0).floor() as usize + 1 + usize::from(t % 1000.0 > 1e-6);
        assert_eq!(rows(&out), expected, "t = {t}");
    }
}

/// A slew that enters a zone finishes, writes everything, and says "violated" with when.
#[test]
fn a_violated_guarantee_is_the_status() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("v");
    let (code, err) = lyra_run(&scenario("keepout_violation.toml"), &out);
    assert_eq!(code, Some(3), "{err}");
    let s = summary(&out);
    assert_eq!(s["status"], "violated");
    assert!(s["status_reason"]
        .as_str()
        .unwrap()
        .contains("entered keep-out zone"));
    assert!(s["status_t_s"].as_f64().unwrap() > 0.0);
}

/// A desaturation run stops on SIGINT like every run: exit 130, its rows kept and marked, the
/// last one at the time it stopped.
#[cfg(unix)]
#[test]
fn a_signal_stops_a_desaturation_run_and_keeps_its_rows() {
    let dir = tempfile::tempdir().unwrap();
    // Two hundred times the shipped 60 days: far longer than the test waits.
    let text = std::fs::read_to_string(scenario("desat_geo.toml"))
        .unwrap()
        .replace("duration = 5184000.0", "duration = 1036800000.0")
        .replace("every = 180 ", "every = 8640 ");
    let file = dir.path().join("long_desat.toml");
    std::fs::write(&file, text).unwrap();
    let out = dir.path().join("out");
    let (status, err) = signalled(&file, &out, "INT");
    assert_eq!(status, Some(130), "{err}");
    let s = summary(&out);
    assert_eq!(s["status"], "interrupted");
    assert_eq!(s["status_reason"], "stopped by SIGINT");
    let t = s["status_t_s"].as_f64().unwrap();
    assert!((0.0..1036800000.0).contains(&t), "{t}");
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let last: f64 = csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(last, t);
    assert!(rows(&out) >= 1);
}

/// Output into a closed pipe (`lyra … | head` once head has gone) is no panic: the command
/// ends as it would have, with nothing on stderr about stdout.
#[test]
fn a_closed_stdout_is_no_panic() {
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_lyra"))
        .args([
            "bounds",
            "--inertia",
            "2,3,4",
            "--k-a",
            "0.1",
            "--k-w",
            "1",
            "--m-max",
            "1e-4",
        ])
        .stdout(writer)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}
