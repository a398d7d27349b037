//! What the FMI fuzz targets draw their arguments from: numbers from the edges as well as from
//! sense, and counts that are small or past every variable count.

use libfuzzer_sys::arbitrary::{Result, Unstructured};

/// A number: any f64 bit pattern, or one of the edges.
pub fn number(u: &mut Unstructured) -> Result<f64> {
    Ok(match u.int_in_range(0..=8u8)? {
        0 => u.arbitrary::<f64>()?,
        1 => 0.0,
        2 => 0.1,
        3 => f64::NAN,
        4 => f64::INFINITY,
        5 => -1e30,
        6 => 1e-300,
        7 => 1e30,
        _ => f64::from(u.int_in_range(-100..=100i32)?) / 10.0,
    })
}

/// A count: up to `most`, or 2^20 (past every variable count, with a NULL array).
pub fn count(u: &mut Unstructured, most: usize) -> Result<usize> {
    Ok(if u.ratio(1, 16)? {
        1 << 20
    } else {
        u.int_in_range(0..=most)?
    })
}

/// A sequence for an FMI target: which of its three instances (0 to 2), whether it starts
/// initialised, and up to 200 calls drawn by `call` until the bytes run out.
pub fn sequence<C>(
    data: &[u8],
    call: impl Fn(&mut Unstructured) -> Result<C>,
) -> Option<(usize, bool, Vec<C>)> {
    let mut u = Unstructured::new(data);
    let (which, initialised) = (
        u.int_in_range(0..=2usize).ok()?,
        u.arbitrary::<bool>().ok()?,
    );
    let mut calls = Vec::new();
    while calls.len() < 200 {
        match call(&mut u) {
            Ok(c) => calls.push(c),
            Err(_) => break,
        }
    }
    Some((which, initialised, calls))
}
