//! The transform of one windowed point echo, for successive cancellation:
//! the centred kernel of a cosine-sum window and its range x Doppler
//! response with range migration.
//!
//! A cosine-sum window of the "no zero end-points" form of [`crate::window`],
//! `w[k] = sum_m c_m cos(2 pi m k' / (K + 1))` with `k' = k - (K - 1) / 2`
//! (Hann: `c = [0.5, 0.5]`), has the centred transform
//!
//! ```text
//! W(x) = sum_k w[k] e^{j x k'} = c_0 D(x) + sum_{m>0} c_m (D(x + a_m) + D(x - a_m)) / 2,
//! D(x) = sin(K x / 2) / sin(x / 2),   a_m = 2 pi m / (K + 1),
//! ```
//!
//! real for every `x`. The range transform of a point echo whose absolute
//! (fractional) bin is `b_n` at occasion `n` is, at bin `b`,
//! `e^{j pi (K-1) b / N} W(2 pi (b - b_n) / N)` times the echo's phase at the
//! centre tone, so its range x Doppler response at map cell `(b, d)` is
//!
//! ```text
//! M(b, d) = e^{j pi (K-1) b / N} sum_n w_d[n] W(2 pi (b - b_n) / N) e^{j 2 pi n d_0 / N_d} e^{-j 2 pi n d / N_d}
//! ```
//!
//! with `b_n = b_c + beta (n - (occasions - 1) / 2)`: the migration `beta`
//! (bins per occasion) follows from the range rate. [`RangeKernel`] tabulates
//! `W` once per plan (linear interpolation on 1/64 bin, error below 1e-5 of
//! the peak for a main lobe of several bins).

use std::f64::consts::PI;

/// The centred kernel `W` of a cosine-sum window over `len` samples.
pub fn cosine_sum_kernel(coefficients: &[f64], len: usize, x: f64) -> f64 {
    let k = len as f64;
    let d = |x: f64| -> f64 {
        let s = (x / 2.0).sin();
        if s.abs() < 1e-12 {
            // The limit, with the sign of the alias lobe.
            let m = (x / (2.0 * PI)).round();
            if (m as i64 * (len as i64 - 1)) % 2 == 0 {
                k
            } else {
                -k
            }
        } else {
            (k * x / 2.0).sin() / s
        }
    };
    let mut w = coefficients.first().copied().unwrap_or(0.0) * d(x);
    for (m, &c) in coefficients.iter().enumerate().skip(1) {
        let a = 2.0 * PI * m as f64 / (k + 1.0);
        w += c * 0.5 * (d(x + a) + d(x - a));
    }
    w
}

/// The cosine-sum coefficients (centred form) of the windows of
/// [`crate::window::Window`].
pub fn window_coefficients(window: crate::window::Window) -> &'static [f64] {
    match window {
        crate::window::Window::Rect => &[1.0],
        crate::window::Window::Hann => &[0.5, 0.5],
        crate::window::Window::BlackmanHarris => &[0.35875, 0.48829, 0.14128, 0.01168],
    }
}

/// `W(2 pi u / N)` tabulated over `|u| <= half_width` bins of an `N`-point transform.
pub struct RangeKernel {
    step: f64,
    half_width: f64,
    table: Vec<f32>,
    phase_per_bin: f64,
}

const PER_BIN: f64 = 64.0;

impl RangeKernel {
    /// Tabulate the kernel of `window` over `len` tones, `size`-point transform,
    /// out to `half_width` bins.
    pub fn new(window: crate::window::Window, len: usize, size: usize, half_width: f64) -> Self {
        let coeffs = window_coefficients(window);
        let n = (half_width * PER_BIN).ceil() as usize;
        let table = (0..=2 * n + 1)
            .map(|i| {
                let u = (i as f64 - n as f64) / PER_BIN;
                cosine_sum_kernel(coeffs, len, 2.0 * PI * u / size as f64) as f32
            })
            .collect();
        RangeKernel {
            step: 1.0 / PER_BIN,
            half_width: n as f64 / PER_BIN,
            table,
            phase_per_bin: PI * (len as f64 - 1.0) / size as f64,
        }
    }

    /// The centred kernel at `u` bins off the echo (0 beyond the table).
    #[inline]
    pub fn at(&self, u: f64) -> f32 {
        if u.abs() >= self.half_width {
            return 0.0;
        }
        let p = (u + self.half_width) / self.step;
        let i = p.floor() as usize;
        let f = (p - i as f64) as f32;
        self.table[i] * (1.0 - f) + self.table[i + 1] * f
    }

    /// Half-width of the table, bins.
    pub fn half_width(&self) -> f64 {
        self.half_width
    }

    /// The linear phase of absolute bin `b`: `pi (K-1) b / N`, rad.
    pub fn bin_phase(&self, b: f64) -> f64 {
        self.phase_per_bin * b
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::window::Window;
    use num_complex::Complex64;

    fn direct(window: Window, len: usize, x: f64) -> f64 {
        let w = window.coefficients(len);
        let c = (len as f64 - 1.0) / 2.0;
        let s: Complex64 = w
            .iter()
            .enumerate()
            .map(|(k, &wk)| Complex64::from_polar(wk as f64, x * (k as f64 - c)))
            .sum();
        assert!(
            s.im.abs() < 1e-3 * s.norm().max(1.0),
            "centred kernel is real"
        );
        s.re
    }

    #[test]
    fn the_closed_form_kernel_is_the_windowed_sum() {
        for window in [Window::Rect, Window::Hann, Window::BlackmanHarris] {
            for len in [64usize, 624, 7] {
                for i in 0..200 {
                    let x = -3.0 + 6.0 * i as f64 / 199.0;
                    let got = cosine_sum_kernel(window_coefficients(window), len, x);
                    let want = direct(window, len, x);
                    assert!(
                        (got - want).abs() < 1e-3,
                        "{window:?} {len} {x}: {got} vs {want}"
                    );
                }
                let at0 = cosine_sum_kernel(window_coefficients(window), len, 0.0);
                assert!((at0 - direct(window, len, 0.0)).abs() < 1e-3);
            }
        }
    }

    #[test]
    fn the_table_interpolates_the_kernel() {
        let t = RangeKernel::new(Window::Hann, 624, 4096, 40.0);
        let peak = t.at(0.0) as f64;
        for i in 0..1000 {
            let u = -39.0 + 78.0 * i as f64 / 999.0;
            let want = cosine_sum_kernel(&[0.5, 0.5], 624, 2.0 * PI * u / 4096.0);
            assert!((t.at(u) as f64 - want).abs() < 1e-5 * peak, "{u}");
        }
        // Hann: first null at two cells (2 * 4096 / 625 bins), sidelobe about -31 dB.
        let null = 2.0 * 4096.0 / 625.0;
        assert!((t.at(null) as f64).abs() < 1e-3 * peak);
        let side = (t.at(2.36 * 4096.0 / 625.0) as f64 / peak).abs();
        assert!((20.0 * side.log10() + 31.5).abs() < 0.3, "{side}");
        assert_eq!(t.at(45.0), 0.0);
    }
}
