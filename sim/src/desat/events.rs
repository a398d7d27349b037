//! Finding the planner's events on the orbit (the regime radius's crossings) as sign changes
//! of a function of time, once before the run.

/// Times in (t0, t1] where `f` changes sign, by scanning at `step` and bisecting each change
/// to 1e-6 s.
pub(super) fn sign_changes(f: impl Fn(f64) -> f64, t0: f64, t1: f64, step: f64) -> Vec<f64> {
    let mut out = Vec::new();
    let (mut a, mut fa) = (t0, f(t0));
    while a < t1 {
        let b = (a + step).min(t1);
        let fb = f(b);
        if (fa < 0.0) != (fb < 0.0) {
            let (mut lo, mut hi) = (a, b);
            while hi - lo > 1e-6 {
                let mid = 0.5 * (lo + hi);
                if (f(mid) < 0.0) == (fa < 0.0) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            out.push(hi);
        }
        (a, fa) = (b, fb);
    }
    out
}
