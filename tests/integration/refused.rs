//! The one check every bad-input test makes: `lyra run` on a scenario edited from a good one
//! exits with code 2, names what the needles say, gives the file and line, and writes nothing.

use crate::cli_run::lyra_run;
use std::path::Path;

/// Write `base` with `from` replaced by `to` as `dir/bad.toml`, run it, assert the refusal and
/// return the error text.
pub fn assert_refused(dir: &Path, base: &str, from: &str, to: &str, needles: &[&str]) -> String {
    assert!(base.contains(from), "{from}");
    let file = dir.join("bad.toml");
    std::fs::write(&file, base.replacen(from, to, 1)).unwrap();
    let out = dir.join("out");
    let (code, err) = lyra_run(&file, &out);
    assert_eq!(code, Some(2), "{to}: {err}");
    for n in needles {
        assert!(err.contains(n), "{to}: `{err}` lacks `{n}`");
    }
    assert!(err.contains("bad.toml:"), "{to}: no line in `{err}`");
    assert!(!out.exists(), "{to}: output written");
    err
}
