//! examples/c/closed_loop.c, compiled with the system C compiler against ffi/include/lyra.h and
//! the release library (built by `cargo xtask fmu`, which the test command runs first), runs the
//! same loop as `lyra run scenarios/fmu_loop.toml`.

use std::path::Path;
use std::process::Command;

#[test]
fn c_example_builds_runs_and_matches_lyra_run() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let lib_dir = root.join("target/release");
    assert!(
        lib_dir.join("liblyra_ffi.so").exists(),
        "target/release/liblyra_ffi.so is missing: run `cargo xtask fmu` first"
    );
    let exe = std::env::temp_dir().join(format!("lyra-closed-loop-{}", std::process::id()));
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let build = Command::new(&cc)
        .args(["-O2", "-Wall", "-Wextra", "-Werror", "-std=c99", "-I"])
        .arg(root.join("ffi/include"))
        .arg(root.join("examples/c/closed_loop.c"))
        .arg("-L")
        .arg(&lib_dir)
        .args(["-llyra_ffi", "-lm", "-o"])
        .arg(&exe)
        .output()
        .expect("a C compiler (cc)");
    assert!(
        build.status.success(),
        "{}",
        String::from_utf8_lossy(&build.stderr)
    );
    let run = Command::new(&exe)
        .env("LD_LIBRARY_PATH", &lib_dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        run.status.success(),
        "the C loop did not converge:\n{stdout}{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(
        stdout.contains("refused: k_w = -1 must be positive"),
        "{stdout}"
    );
    let t10: Vec<f64> = stdout
        .lines()
        .find(|l| l.starts_with("t10 "))
        .unwrap()
        .split_whitespace()
        .skip(1)
        .map(|x| x.parse().unwrap())
        .collect();

    let scenario = lyra::scenario::Scenario::load(&root.join("scenarios/fmu_loop.toml")).unwrap();
    let (rec, _) = lyra::simulation::Simulation::from_scenario(scenario)
        .unwrap()
        .run(|_| {})
        .unwrap();
    for (k, c) in [
        "q_w", "q_x", "q_y", "q_z", "w_x", "w_y", "w_z", "h_x", "h_y", "h_z",
    ]
    .iter()
    .enumerate()
    {
        let expected = rec.column(c).unwrap()[100];
        assert!(
            (t10[k] - expected).abs() <= 1e-12,
            "{c} at 10 s: C {} vs lyra run {expected}",
            t10[k]
        );
    }
    let _ = std::fs::remove_file(&exe);
}
