//! The loop's clock: instants computed by different sums of periods (a control sample, a
//! sensor's epoch, a command's arrival) that stand for the same time.

/// True if `a` and `b` are one instant: within 1e-9 relative, far above the rounding of the
/// sums that form them and far below any period a scenario can set.
#[inline]
pub fn same_time(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs()))
}
