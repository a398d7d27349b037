//! The flight library from C, as the flight build makes it (`target/flight/liblyra_flight.a`,
//! built by the test command before the tests):
//! - its header compiles as C99 with every warning an error, and as C++17;
//! - a minimal C caller of `lyra_flight_init` and `lyra_flight_step` linked with
//!   `--gc-sections` keeps no panicking or allocating symbol (`nm`), beyond those
//!   `flight/ALLOWED_SYMBOLS` lists with a reason;
//! - the C flight loop (`examples/flight/run.sh`, C99 with the same flags) flies the peer
//!   scenario and a keep-out slew against lyra's C plant to within 1e-12 of `lyra run`.

use std::path::{Path, PathBuf};
use std::process::Command;

const STRICT_C: [&str; 5] = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror"];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The flight build's staticlib; the test command builds it before the tests.
fn staticlib() -> PathBuf {
    let lib = root().join("target/flight/liblyra_flight.a");
    assert!(
        lib.exists(),
        "{} is missing: build it with `cargo build --profile flight -p lyra-flight`",
        lib.display()
    );
    lib
}

fn run(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap_or_else(|e| panic!("{cmd:?}: {e}"));
    assert!(
        out.status.success(),
        "{cmd:?} failed:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
fn header_compiles_as_strict_c99_and_as_cpp17() {
    let dir = tempfile::tempdir().unwrap();
    let source = dir.path().join("header.c");
    std::fs::write(
        &source,
        "#include \"lyra_flight.h\"\nint main(void) { return (int)sizeof(LyraFlightState) > 0 ? 0 : 1; }\n",
    )
    .unwrap();
    let include = format!("-I{}", root().join("flight/include").display());
    run(Command::new("cc")
        .args(STRICT_C)
        .arg(&include)
        .arg("-fsyntax-only")
        .arg(&source));
    run(Command::new("c++")
        .args(["-std=c++17", "-Wall", "-Wextra", "-Wpedantic", "-Werror"])
        .arg(&include)
        .args(["-x", "c++", "-fsyntax-only"])
        .arg(&source));
}

/// The patterns a panicking or allocating symbol's name matches.
const FORBIDDEN: [&str; 14] = [
    "panic",
    "unwind",
    "unwrap_failed",
    "expect_failed",
    "slice_index",
    "bounds_check",
    "assert_failed",
    "rust_alloc",
    "rg_alloc",
    "malloc",
    "calloc",
    "realloc",
    "free",
    "oom",
];

#[test]
fn init_and_step_reach_no_panic_and_no_allocation() {
    let lib = staticlib();
    let dir = tempfile::tempdir().unwrap();
    let exe = dir.path().join("minimal");
    run(Command::new("cc")
        .args(STRICT_C)
        .arg("-O2")
        .arg(format!("-I{}", root().join("flight/include").display()))
        .arg(root().join("examples/flight/minimal.c"))
        .arg(&lib)
        .arg("-Wl,--gc-sections")
        .arg("-o")
        .arg(&exe));
    let allowed: Vec<String> = std::fs::read_to_string(root().join("flight/ALLOWED_SYMBOLS"))
        .unwrap()
        .lines()
        .map(|l| l.split('#').next().unwrap_or("").trim().to_string())
        .filter(|l| !l.is_empty())
        .collect();
    let symbols = run(Command::new("nm").arg("-C").arg(&exe));
    let names: Vec<&str> = symbols
        .lines()
        .filter_map(|l| l.splitn(3, ' ').nth(2))
        .collect();
    // The two entry points are there: the check looks at a real link.
    for entry in ["lyra_flight_init", "lyra_flight_step"] {
        assert!(names.contains(&entry), "{entry} is not in the link");
    }
    let forbidden: Vec<&&str> = names
        .iter()
        .filter(|n| {
            let lower = n.to_lowercase();
            FORBIDDEN.iter().any(|p| lower.contains(p))
                && !allowed.iter().any(|a| a == *n)
                // libc's own start-up and exit code, linked into every C program.
                && !n.contains("@GLIBC")
                && !n.starts_with("__libc")
        })
        .collect();
    assert!(
        forbidden.is_empty(),
        "symbols reachable from init or step that panic or allocate (list any that must stay in flight/ALLOWED_SYMBOLS with the reason): {forbidden:?}"
    );
}

/// `lyra run`'s and the C flight loop's records of `scenario`, compared column by column.
fn c_loop_matches_lyra_run(scenario: &str) {
    staticlib();
    let dir = tempfile::tempdir().unwrap();
    let file = root().join(format!("scenarios/{scenario}.toml"));
    let c_out = dir.path().join("c");
    run(Command::new("bash")
        .arg(root().join("examples/flight/run.sh"))
        .arg(&file)
        .arg(&c_out));
    let sim_out = dir.path().join("sim");
    run(Command::new(env!("CARGO_BIN_EXE_lyra"))
        .arg("run")
        .arg(&file)
        .arg("--out")
        .arg(&sim_out));
    let read = |p: &Path| -> (Vec<String>, Vec<Vec<f64>>) {
        let text = std::fs::read_to_string(p).unwrap();
        let mut lines = text.lines();
        let header = lines.next().unwrap().split(',').map(String::from).collect();
        let rows = lines
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
            .collect();
        (header, rows)
    };
    let (c_header, c_rows) = read(&c_out.join("timeseries.csv"));
    let (s_header, s_rows) = read(&sim_out.join("timeseries.csv"));
    assert_eq!(c_rows.len(), s_rows.len(), "{scenario}: rows");
    let mut worst: f64 = 0.0;
    for (c, name) in c_header.iter().enumerate() {
        let s = s_header.iter().position(|h| h == name).unwrap();
        for (a, b) in c_rows.iter().zip(&s_rows) {
            let d = (a[c] - b[s]).abs();
            assert!(
                d <= 1e-12,
                "{scenario}: {name} at t = {}: {} against {}",
                b[0],
                a[c],
                b[s]
            );
            worst = worst.max(d);
        }
    }
    println!("{scenario}: the C flight loop within {worst:.1e} of lyra run");
}

#[test]
fn c_flight_loop_flies_the_peer_scenario_as_lyra_run_does() {
    c_loop_matches_lyra_run("peer_basilisk");
}

#[test]
fn c_flight_loop_flies_a_keepout_slew_as_lyra_run_does() {
    c_loop_matches_lyra_run("keepout_fig2_6_phi0");
}
