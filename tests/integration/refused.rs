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

/// A refused value of any magnitude is shown short, as the file could have written it: `lyra
/// run` on `peer_estimated.toml` with a key set to ±1e300 or 1e-300 names the key, its line
/// and the figure in exponent form, and no number in the message runs past an f64's 17
/// significant digits and a few zeros (Rust writes every f64 plainly, 301 digits for 1e300).
/// The inertia's moments are found at that scale too, not as inf and NaN.
#[test]
fn a_refused_figure_of_any_magnitude_is_shown_short() {
    let base = include_str!("../../scenarios/peer_estimated.toml");
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "inertia = [2.0, 3.0, 4.0]",
            "inertia = [2.0, 3.0, -1e300]",
            "-1e300",
        ),
        ("max_momentum = 50.0", "max_momentum = -1e300", "-1e300"),
        ("k = 0.05", "k = -1e300", "-1e300"),
        ("dt = 0.1", "dt = 1e300", "1e300"),
        ("control_period = 0.1", "control_period = 1e-300", "1e-300"),
        ("rate_hz = 5.0", "rate_hz = -1e300", "-1e300"),
        ("latency_s = 0.05", "latency_s = 1e300", "1e300"),
    ];
    for (from, to, shown) in cases {
        let err = assert_refused(dir.path(), base, from, to, &[shown]);
        let longest = err
            .split(|c: char| !c.is_ascii_digit())
            .map(str::len)
            .max()
            .unwrap_or(0);
        assert!(longest <= 21, "{to}: a {longest}-digit number in `{err}`");
        assert!(
            !err.contains("NaN") && !err.contains("inf"),
            "{to}: `{err}`"
        );
    }
}
