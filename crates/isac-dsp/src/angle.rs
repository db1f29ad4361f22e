//! Interferometric angles on a planar array of `rows x columns` ports
//! (port index `row * columns + column`).
//!
//! For one dominant scatterer the phase step between neighbouring elements is
//! `2 pi s sin(theta)` with `s` the spacing in wavelengths (`pi sin(theta)` at
//! half wavelength). Summing the neighbour products over every baseline of
//! one direction and taking one argument,
//!
//! ```text
//! az = asin( arg( sum_rows sum_c a[r][c+1] conj(a[r][c]) ) / (2 pi s) )
//! el = asin( arg( sum_cols sum_r a[r+1][c] conj(a[r][c]) ) / (2 pi s) )
//! ```
//!
//! gives the closed-form least-squares phase step (the single-snapshot ESPRIT
//! solution for one source). Two sources in one cell give one blended angle:
//! the estimator is rank one by construction.

use num_complex::Complex32;
use std::f64::consts::PI;

/// Cone-angle azimuth (along columns) and elevation (along rows), radians.
/// A direction with a single element along it (`columns == 1` or `rows == 1`)
/// has no baseline and gives `None` for that angle.
///
/// # Panics
/// If `values.len() != rows * columns`.
pub fn interferometric_angles(
    values: &[Complex32],
    rows: usize,
    columns: usize,
    spacing_wavelengths: f64,
) -> (Option<f64>, Option<f64>) {
    assert_eq!(
        values.len(),
        rows * columns,
        "interferometric_angles: {} values for {rows} x {columns}",
        values.len()
    );
    let step = |sum: num_complex::Complex64| -> f64 {
        let s = sum.arg() / (2.0 * PI * spacing_wavelengths);
        s.clamp(-1.0, 1.0).asin()
    };
    let c64 = |z: Complex32| num_complex::Complex64::new(z.re as f64, z.im as f64);
    let az = (columns > 1).then(|| {
        let mut s = num_complex::Complex64::new(0.0, 0.0);
        for r in 0..rows {
            for c in 0..columns - 1 {
                s += c64(values[r * columns + c + 1]) * c64(values[r * columns + c]).conj();
            }
        }
        step(s)
    });
    let el = (rows > 1).then(|| {
        let mut s = num_complex::Complex64::new(0.0, 0.0);
        for r in 0..rows - 1 {
            for c in 0..columns {
                s += c64(values[(r + 1) * columns + c]) * c64(values[r * columns + c]).conj();
            }
        }
        step(s)
    });
    (az, el)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn steer(az: f64, el: f64, amp: f32, phase: f64) -> Vec<Complex32> {
        (0..2)
            .flat_map(|r| {
                (0..4).map(move |c| {
                    let ph = phase + PI * (c as f64 * az.sin() + r as f64 * el.sin());
                    Complex32::new((ph.cos() as f32) * amp, (ph.sin() as f32) * amp)
                })
            })
            .collect()
    }

    #[test]
    fn one_source_is_recovered() {
        for &(az, el) in &[(0.0, 0.3), (0.5, -0.2), (-1.1, 0.9)] {
            let (a, e) = interferometric_angles(&steer(az, el, 2.0, 0.7), 2, 4, 0.5);
            assert!((a.unwrap() - az).abs() < 1e-6 && (e.unwrap() - el).abs() < 1e-6);
        }
    }

    #[test]
    fn no_baseline_gives_none() {
        let v = vec![Complex32::new(1.0, 0.0); 4];
        assert_eq!(interferometric_angles(&v, 1, 4, 0.5).1, None);
        assert_eq!(interferometric_angles(&v, 4, 1, 0.5).0, None);
    }
}
