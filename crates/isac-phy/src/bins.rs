//! FFT bin arithmetic shared by the stage's planning, its settings checks
//! and the per-CPI path.

/// FFT bin `r` of an `n`-point transform as a signed frequency index in `[-n/2, n/2)`.
pub(crate) fn signed_bin(r: usize, n: usize) -> i64 {
    if r < n.div_ceil(2) {
        r as i64
    } else {
        r as i64 - n as i64
    }
}
