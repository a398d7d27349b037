//! `lyra run FILE --out DIR`, the one way every subject runs the binary on a scenario file.

use std::path::Path;
use std::process::Command;

/// Run `lyra run file --out out`: its exit code and what it printed on stderr.
pub fn lyra_run(file: &Path, out: &Path) -> (Option<i32>, String) {
    let st = Command::new(env!("CARGO_BIN_EXE_lyra"))
        .args([
            "run",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    (
        st.status.code(),
        String::from_utf8_lossy(&st.stderr).into_owned(),
    )
}

/// [`lyra_run`], which must succeed.
pub fn lyra_run_ok(file: &Path, out: &Path) {
    let (code, err) = lyra_run(file, out);
    assert_eq!(code, Some(0), "{}: {err}", file.display());
}
