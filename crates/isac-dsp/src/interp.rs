//! Sub-bin peak interpolation.

/// Offset of a peak from its centre bin, in bins (within `[-0.5, 0.5]`), by a
/// parabola through the logarithms of three neighbouring powers (exact for a
/// Gaussian main lobe, close for Hann). Returns 0 when any power is not
/// positive or the centre is not a local maximum.
pub fn log_parabolic_offset(left: f32, centre: f32, right: f32) -> f64 {
    if !(left > 0.0 && centre > 0.0 && right > 0.0) {
        return 0.0;
    }
    let (l, c, r) = (
        (left as f64).ln(),
        (centre as f64).ln(),
        (right as f64).ln(),
    );
    let den = l - 2.0 * c + r;
    if den >= 0.0 {
        return 0.0;
    }
    (0.5 * (l - r) / den).clamp(-0.5, 0.5)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_for_a_gaussian() {
        let g = |x: f64| (-(x - 0.3f64).powi(2) / 2.0).exp() as f32;
        assert!((log_parabolic_offset(g(-1.0), g(0.0), g(1.0)) - 0.3).abs() < 1e-6);
        assert_eq!(log_parabolic_offset(1.0, 0.5, 1.0), 0.0);
        assert_eq!(log_parabolic_offset(0.0, 1.0, 1.0), 0.0);
    }
}
