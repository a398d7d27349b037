//! A number as lyra's messages show it: the shortest digits that read back to it, laid out
//! plainly (`0.05`, `3600`) where that is short, and in exponent form (`1e300`, `2.5e-9`)
//! where plain digits would run to dozens of places. Rust's `{}` writes every f64 plainly, so
//! a refused `1e300` would print 301 digits.

use core::fmt;

/// Magnitudes shown plainly: from 1e-4 up to 1e15, where a plain layout has at most 21
/// characters beyond the digits' own.
const PLAIN: core::ops::Range<f64> = 1e-4..1e15;

/// `f64` shown for a message (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Figure(pub f64);

impl Figure {
    /// The figure of a field, as thiserror's format arguments hand it (`.field`).
    pub fn of(value: &f64) -> Self {
        Self(*value)
    }
}

impl fmt::Display for Figure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        if v == 0.0 || !v.is_finite() || PLAIN.contains(&v.abs()) {
            write!(f, "{v}")
        } else {
            write!(f, "{v:e}")
        }
    }
}

/// Plain digits past which [`shortened`] rewrites a number: more than an f64's 17
/// significant digits and a few zeros can need, so no short figure is touched.
#[cfg(feature = "std")]
const LONGEST_PLAIN: usize = 21;

/// `text` with every plainly written number longer than [`LONGEST_PLAIN`] digits rewritten as
/// [`Figure`] shows it: for messages assembled with `{}` from values of any magnitude (a
/// scenario check's, where a refused `1e300` would otherwise print 301 digits). The rewrite
/// is exact: the plain digits are f64's shortest round-trip text, read back to the same value.
#[cfg(feature = "std")]
pub fn shortened(text: &str) -> std::borrow::Cow<'_, str> {
    let bytes = text.as_bytes();
    let is_digit = |i: usize| bytes.get(i).is_some_and(u8::is_ascii_digit);
    let mut out = String::new();
    let (mut copied, mut i) = (0, 0);
    while i < bytes.len() {
        let starts = is_digit(i)
            && (i == 0 || !(bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'.'));
        if !starts {
            i += 1;
            continue;
        }
        let mut end = i;
        while is_digit(end) {
            end += 1;
        }
        if bytes.get(end) == Some(&b'.') && is_digit(end + 1) {
            end += 1;
            while is_digit(end) {
                end += 1;
            }
        }
        let token = &text[i..end];
        let digits = token.bytes().filter(u8::is_ascii_digit).count();
        let exponent_follows = matches!(bytes.get(end), Some(b'e' | b'E'));
        if digits > LONGEST_PLAIN && !exponent_follows {
            if let Ok(v) = token.parse::<f64>() {
                out.push_str(&text[copied..i]);
                out.push_str(&Figure(v).to_string());
                copied = end;
            }
        }
        i = end;
    }
    if copied == 0 {
        return std::borrow::Cow::Borrowed(text);
    }
    out.push_str(&text[copied..]);
    std::borrow::Cow::Owned(out)
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::*;

    /// A message's long numbers become short figures of the same value, wherever they sit
    /// (after a sign, inside a matrix's layout, at the end); short ones, exponent forms,
    /// names with digits and integers up to u64's 20 digits are left as written.
    #[test]
    fn a_messages_long_numbers_are_shortened_to_the_same_value() {
        let huge = format!("{}", 1e300);
        let tiny = format!("{}", 1.5e-300);
        let text = format!(
            "x = -{huge} s, |{tiny} 0.05 |, st2 = 1e300, seed 18446744073709551615, {huge}"
        );
        assert_eq!(
            shortened(&text),
            "x = -1e300 s, |1.5e-300 0.05 |, st2 = 1e300, seed 18446744073709551615, 1e300"
        );
        assert!(matches!(
            shortened("k = 0.05 N.m"),
            std::borrow::Cow::Borrowed(_)
        ));
        for v in [
            1e22,
            123456789012345678901234.0,
            1.0000000000000002e-25,
            7.3e307,
        ] {
            let plain = format!("{v}");
            let short = shortened(&plain);
            assert!(short.len() < plain.len(), "{plain}");
            assert_eq!(short.parse::<f64>().unwrap(), v);
        }
    }

    /// Plain where it is short, exponent form outside, and both read back to the value.
    #[test]
    fn a_figure_is_short_and_reads_back() {
        let shown = |v: f64| Figure(v).to_string();
        assert_eq!(shown(0.05), "0.05");
        assert_eq!(shown(3600.0), "3600");
        assert_eq!(shown(-2.5), "-2.5");
        assert_eq!(shown(0.0), "0");
        assert_eq!(shown(1e300), "1e300");
        assert_eq!(shown(-1e300), "-1e300");
        assert_eq!(shown(9.424777945645677e-17), "9.424777945645677e-17");
        assert_eq!(shown(1e15), "1e15");
        assert_eq!(shown(f64::INFINITY), "inf");
        assert_eq!(shown(f64::NAN), "NaN");
        for k in -320..=308 {
            for m in [1.0, 2.5, 7.123456789] {
                let v = m * 10f64.powi(k);
                let text = shown(v);
                assert!(text.len() <= 24, "{v:e}: {text}");
                assert_eq!(text.parse::<f64>().unwrap(), v, "{text}");
            }
        }
    }
}
