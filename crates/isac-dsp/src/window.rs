//! Tapers applied before a transform.
//!
//! All windows are the "no zero end-points" symmetric form
//! `w[n] = f((n + 1) / (N + 1))`, `n = 0..N`, so that no sample of a short
//! aperture (64 occasions, 624 tones) is thrown away. They are not normalised:
//! every consumer (CFAR, SNR) works with ratios of cells of the same map.

use std::f64::consts::PI;

/// Window family.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Window {
    /// No taper: narrowest main lobe, -13 dB first sidelobe.
    Rect,
    /// Hann: -31 dB first sidelobe, main lobe 1.5x wider than rect.
    Hann,
    /// 4-term Blackman-Harris: -92 dB sidelobes, main lobe about 2x wider than rect.
    BlackmanHarris,
}

impl Window {
    /// The `len` coefficients of this window.
    pub fn coefficients(self, len: usize) -> Vec<f32> {
        let denom = (len + 1) as f64;
        (0..len)
            .map(|n| {
                let x = (n + 1) as f64 / denom;
                let w = match self {
                    Window::Rect => 1.0,
                    Window::Hann => 0.5 - 0.5 * (2.0 * PI * x).cos(),
                    Window::BlackmanHarris => {
                        0.35875 - 0.48829 * (2.0 * PI * x).cos() + 0.14128 * (4.0 * PI * x).cos()
                            - 0.01168 * (6.0 * PI * x).cos()
                    }
                };
                w as f32
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hann_is_symmetric_positive_and_peaks_at_centre() {
        let w = Window::Hann.coefficients(63);
        assert!(w.iter().all(|&x| x > 0.0 && x <= 1.0));
        for n in 0..63 {
            assert!((w[n] - w[62 - n]).abs() < 1e-6);
        }
        assert!((w[31] - 1.0).abs() < 1e-6);
        // First sample: 0.5 - 0.5 cos(2 pi / 64).
        let want = 0.5 - 0.5 * (2.0 * PI / 64.0).cos();
        assert!((w[0] as f64 - want).abs() < 1e-7);
    }

    #[test]
    fn rect_is_ones_and_blackman_harris_sums_to_one_at_centre() {
        assert!(Window::Rect.coefficients(5).iter().all(|&x| x == 1.0));
        let b = Window::BlackmanHarris.coefficients(7);
        // Centre x = 1/2: 0.35875 + 0.48829 + 0.14128 + 0.01168 = 1.
        assert!((b[3] - 1.0).abs() < 1e-6);
    }
}
