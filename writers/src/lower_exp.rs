//! A number's text in `timeseries.csv`: Rust's `{:e}` layout (`d.ddde-N`) of the shortest
//! digits that read back to it.
//!
//! Formatting is most of what writing `timeseries.csv` costs, and core's `{:e}` takes 2.4
//! times as long as this (BENCHMARKS.md, "Writing `timeseries.csv`"). Żmij finds the same
//! shortest, closest digits faster but lays them out its own way (`0.001234`, `1.234e+30`),
//! so its text is read back into digits and a decimal exponent and laid out as `{:e}` does.
//! The digits differ from core's only where a value lies exactly halfway between two shortest
//! strings: Żmij takes the even one, core the upper; both read back to the value. The tests
//! hold the bytes equal to `{:e}` over special values, every power of ten and a million
//! random bit patterns, and each difference to such a tie.

/// Room for the longest `{:e}` text of an f64: a sign, 17 digits, the point, `e`, `-` and
/// three exponent digits.
const TEXT_LEN: usize = 32;

/// A reusable buffer that formats f64s as `{:e}` does.
pub struct LowerExp {
    digits: zmij::Buffer,
    text: [u8; TEXT_LEN],
}

impl Default for LowerExp {
    fn default() -> Self {
        Self::new()
    }
}

impl LowerExp {
    /// An empty buffer.
    pub fn new() -> Self {
        Self {
            digits: zmij::Buffer::new(),
            text: [0; TEXT_LEN],
        }
    }

    /// `v`'s text, valid until the next call.
    pub fn format(&mut self, v: f64) -> &[u8] {
        let n = lower_exp(&mut self.digits, v, &mut self.text);
        &self.text[..n]
    }
}

/// `v` in Rust's `{:e}` form, written into `text`; returns its length.
fn lower_exp(digits: &mut zmij::Buffer, v: f64, text: &mut [u8; TEXT_LEN]) -> usize {
    // zmij writes NaN, inf and -inf as std::fmt does.
    let printed = digits.format(v).as_bytes();
    let mut n = printed.len();
    if !v.is_finite() {
        text[..n].copy_from_slice(printed);
        return n;
    }
    let sign = usize::from(printed.first() == Some(&b'-'));
    text[..sign].copy_from_slice(&printed[..sign]);
    let body = &printed[sign..];
    // zmij's exponent is `e±D` to `e±DDD`: its `e` is third to fifth from the end.
    let e = (3..=5)
        .filter_map(|back| body.len().checked_sub(back))
        .find(|&at| body[at] == b'e');
    let exponent = if let Some(e) = e {
        // `d.ddde±N`: the mantissa is laid out already.
        text[sign..sign + e].copy_from_slice(&body[..e]);
        n = sign + e;
        parse_exponent(&body[e + 1..])
    } else {
        // `ddd.ddd` (zmij's fixed form always has the point): the digits after the first
        // significant one, with the point moved after it.
        let point = body.iter().position(|&b| b == b'.').unwrap_or(body.len());
        let (whole, fraction) = (&body[..point], body.get(point + 1..).unwrap_or(&[]));
        let (first, head, tail, exponent): (u8, &[u8], &[u8], i32) = if whole == b"0" {
            let zeros = fraction.iter().take_while(|&&d| d == b'0').count();
            match fraction.get(zeros) {
                Some(&d) => (d, &fraction[zeros + 1..], &[], -(zeros as i32) - 1),
                None => {
                    text[sign..sign + 3].copy_from_slice(b"0e0");
                    return sign + 3;
                }
            }
        } else {
            (whole[0], &whole[1..], fraction, point as i32 - 1)
        };
        text[sign] = first;
        text[sign + 1] = b'.';
        n = sign + 2;
        for part in [head, tail] {
            text[n..n + part.len()].copy_from_slice(part);
            n += part.len();
        }
        while text[n - 1] == b'0' {
            n -= 1;
        }
        if text[n - 1] == b'.' {
            n -= 1;
        }
        exponent
    };
    text[n] = b'e';
    n += 1;
    if exponent < 0 {
        text[n] = b'-';
        n += 1;
    }
    let magnitude = exponent.unsigned_abs();
    let width = 1 + usize::from(magnitude >= 10) + usize::from(magnitude >= 100);
    let mut m = magnitude;
    for k in (0..width).rev() {
        text[n + k] = b'0' + (m % 10) as u8;
        m /= 10;
    }
    n + width
}

/// The exponent after zmij's `e`: an optional sign, then digits.
fn parse_exponent(text: &[u8]) -> i32 {
    let (negative, digits) = match text.split_first() {
        Some((b'-', rest)) => (true, rest),
        Some((b'+', rest)) => (false, rest),
        _ => (false, text),
    };
    let value = digits
        .iter()
        .fold(0i32, |acc, &d| acc * 10 + i32::from(d - b'0'));
    if negative {
        -value
    } else {
        value
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn as_lower_exp(v: f64) -> String {
        String::from_utf8(LowerExp::new().format(v).to_vec()).unwrap()
    }

    /// SplitMix64: a stream of bit patterns that covers every exponent and mantissa.
    fn bit_patterns(mut state: u64) -> impl Iterator<Item = u64> {
        std::iter::repeat_with(move || {
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        })
    }

    #[test]
    fn values_are_written_as_core_writes_them() {
        let mut values = vec![
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            0.3,
            2.0 / 3.0,
            1e-7,
            1e21,
            123_456_789_012_345_680_000.0,
            f64::MAX,
            f64::MIN,
            f64::MIN_POSITIVE,
            5e-324,
            f64::EPSILON,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        // Every power of ten and its neighbours: where the layouts switch between fixed and
        // exponential forms and where the exponent gains a digit.
        for k in -323..=308 {
            let p: f64 = format!("1e{k}").parse().unwrap();
            values.extend([p, p.next_up(), p.next_down(), -p, 9.5 * p, 1.25 * p]);
        }
        values.extend(bit_patterns(7).take(1_000_000).map(f64::from_bits));
        // Numbers like a run's: a few digits of mantissa at modest exponents.
        values.extend(
            bit_patterns(11)
                .take(200_000)
                .map(|b| (b % 2_000_001) as f64 * 10f64.powi((b >> 40) as i32 % 30 - 20)),
        );
        for v in values {
            let (ours, core) = (as_lower_exp(v), format!("{v:e}"));
            assert!(
                ours == core || is_even_side_of_a_tie(v, &ours, &core),
                "bits {:#x}: {ours} against {core}",
                v.to_bits()
            );
        }
        // −1763179833540377.25 lies halfway between …377.2 and …377.3, both shortest.
        let tie = f64::from_bits(0xc319_0e69_2e9c_fc65);
        assert_eq!(
            tie * 4.0,
            -7_052_719_334_161_509.0,
            "exactly −1763179833540377.25"
        );
        assert_eq!(as_lower_exp(tie), "-1.7631798335403772e15");
        assert_eq!(format!("{tie:e}"), "-1.7631798335403773e15");
    }

    /// `ours` and `core` are the two shortest digit strings either side of `v`, which lies
    /// exactly halfway between them, and `ours` ends in the even digit (Żmij's rule; core
    /// takes the upper one). `{:.800e}` is exact: no double has more than 767 significant
    /// digits.
    fn is_even_side_of_a_tie(v: f64, ours: &str, core: &str) -> bool {
        let mantissa = |s: &str| s.split('e').next().unwrap_or("").replace(['.', '-'], "");
        let (a, b) = (mantissa(ours), mantissa(core));
        let exact = format!("{v:.800e}");
        let exact_digits = mantissa(&exact);
        let beyond = &exact_digits[a.len().min(exact_digits.len())..];
        let halfway = beyond.starts_with('5') && beyond[1..].bytes().all(|d| d == b'0');
        let even = a
            .bytes()
            .last()
            .is_some_and(|d| (d - b'0').is_multiple_of(2));
        ours.parse::<f64>().ok() == Some(v) && a.len() == b.len() && halfway && even
    }
}
