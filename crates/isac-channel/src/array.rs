//! The gNB's uniform planar array: element positions and per-element phases.
//!
//! # Convention (the PHY reads this)
//!
//! * Port index `p = row * columns + column` (as in the PHY).
//! * Element `(row, column)` sits at
//!   `r = d ((column - (C-1)/2) c + (row - (R-1)/2) z)` from the phase centre
//!   `p_G`, with `c` the array's column axis (+y for boresight +x), `z` its row
//!   axis (up) and `d = spacing_wavelengths * lambda`. Column 0 is the most
//!   negative along `c`, row 0 the lowest.
//! * A plane wave arriving from unit direction `u` (pointing from the gNB towards
//!   the source) reaches element `r` earlier by `u . r / c`, so with the
//!   `exp(-j 2 pi f tau)` delay convention of the synthesis its phase relative
//!   to the phase centre is **`a_p(u) = exp(+j 2 pi (u . r) / lambda)`**.
//! * Consequently, for half-wavelength spacing, the phase step between
//!   neighbouring columns is `pi sin(az)` with `az = asin(u . c)` the cone angle,
//!   and between rows `pi sin(el)` with `el = asin(u . z)`:
//!   `az = asin(arg(sum a_{p+1} a_p^*) / pi)` over column neighbours and
//!   `el = asin(arg(sum a_{p+C} a_p^*) / pi)` over row neighbours return the
//!   cone angle and the elevation (tested below, and in `tests/geometry.rs`).
//!   For other spacings divide the argument by `2 pi d / lambda` instead of `pi`.
//! * Elements are isotropic; the array phase uses the carrier wavelength for
//!   every tone (narrowband: the 38 MHz band is 1.1 % of the carrier).
//!
//! The phase is separable: `a_p = col_phase[column] * row_phase[row]`, which
//! is how [`UpaArray::steering_into`] evaluates it.

use crate::settings::ReceiveArray;
use isac_types::{ArrayFrame, Vec3};
use num_complex::{Complex32, Complex64};
use std::f64::consts::PI;

/// Geometry of the receive UPA.
#[derive(Debug, Clone)]
pub struct UpaArray {
    /// Element rows (along the row axis, up).
    pub rows: usize,
    /// Element columns (along the column axis).
    pub columns: usize,
    /// Element spacing, m.
    pub spacing_m: f64,
    /// Carrier wavelength, m.
    pub wavelength_m: f64,
    /// Orientation.
    pub frame: ArrayFrame,
}

impl UpaArray {
    /// The array `shape` in orientation `frame` at carrier wavelength `wavelength_m`.
    pub fn new(shape: &ReceiveArray, frame: ArrayFrame, wavelength_m: f64) -> Self {
        UpaArray {
            rows: shape.rows,
            columns: shape.columns,
            spacing_m: shape.spacing_wavelengths * wavelength_m,
            wavelength_m,
            frame,
        }
    }

    /// Number of ports `rows * columns`.
    pub fn ports(&self) -> usize {
        self.rows * self.columns
    }

    /// Position of port `p` relative to the phase centre, ENU m.
    pub fn element_position_m(&self, p: usize) -> Vec3 {
        let row = (p / self.columns) as f64 - (self.rows as f64 - 1.0) / 2.0;
        let col = (p % self.columns) as f64 - (self.columns as f64 - 1.0) / 2.0;
        self.frame.column_axis * (col * self.spacing_m)
            + self.frame.row_axis * (row * self.spacing_m)
    }

    /// Per-element phase `exp(+j 2 pi (u . r_p) / lambda)` for arrival direction `u`
    /// (unit, from the gNB towards the source), double precision.
    pub fn phase(&self, u: Vec3, p: usize) -> Complex64 {
        let arg = 2.0 * PI * u.dot(self.element_position_m(p)) / self.wavelength_m;
        Complex64::from_polar(1.0, arg)
    }

    /// Phase of port `p` for the direction cosines `(u . c, u . z)`, double precision.
    pub fn phase_from_cosines(&self, cos_col: f64, cos_row: f64, p: usize) -> Complex64 {
        let r = self.element_position_m(p);
        let arg = 2.0
            * PI
            * (cos_col * r.dot(self.frame.column_axis) + cos_row * r.dot(self.frame.row_axis))
            / self.wavelength_m;
        Complex64::from_polar(1.0, arg)
    }

    /// All ports' phases for the direction cosines `(u . c, u . z)` into `out`
    /// (`out.len() == ports`), multiplied by `scale`, as a product of a
    /// column phase and a row phase.
    ///
    /// # Panics
    /// When `out.len() != self.ports()` (a caller contract).
    pub fn steering_into(
        &self,
        cos_col: f64,
        cos_row: f64,
        scale: Complex64,
        out: &mut [Complex32],
    ) {
        assert_eq!(out.len(), self.ports(), "steering buffer length");
        let k = 2.0 * PI * self.spacing_m / self.wavelength_m;
        let c0 = -(self.columns as f64 - 1.0) / 2.0;
        let r0 = -(self.rows as f64 - 1.0) / 2.0;
        for row in 0..self.rows {
            let rp = Complex64::from_polar(1.0, k * cos_row * (r0 + row as f64)) * scale;
            for col in 0..self.columns {
                let cp = Complex64::from_polar(1.0, k * cos_col * (c0 + col as f64));
                let v = rp * cp;
                out[row * self.columns + col] = Complex32::new(v.re as f32, v.im as f32);
            }
        }
    }

    /// Direction cosines `(u . c, u . z)` of a unit vector.
    pub fn direction_cosines(&self, u: Vec3) -> (f64, f64) {
        (u.dot(self.frame.column_axis), u.dot(self.frame.row_axis))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use isac_types::BistaticGeometry;

    fn array() -> UpaArray {
        UpaArray {
            rows: 2,
            columns: 4,
            spacing_m: 0.5 * 0.09,
            wavelength_m: 0.09,
            frame: ArrayFrame::default(),
        }
    }

    #[test]
    fn element_layout() {
        let a = array();
        let d = 0.045;
        assert!((a.element_position_m(0) - Vec3::new(0.0, -1.5 * d, -0.5 * d)).norm() < 1e-15);
        assert!((a.element_position_m(3) - Vec3::new(0.0, 1.5 * d, -0.5 * d)).norm() < 1e-15);
        assert!((a.element_position_m(4) - Vec3::new(0.0, -1.5 * d, 0.5 * d)).norm() < 1e-15);
    }

    #[test]
    fn estimator_recovers_cone_angle_and_elevation() {
        let a = array();
        let g = BistaticGeometry::new(Vec3::new(-75.0, 0.0, 10.0), Vec3::new(55.0, 0.0, 1.5));
        for p in [
            Vec3::new(27.0, -30.0, 55.0),
            Vec3::new(-37.0, 40.0, 50.0),
            Vec3::new(60.0, 10.0, 30.0),
            Vec3::new(0.0, -60.0, 12.0),
        ] {
            let u = (p - g.gnb_m).unit();
            // The PHY's own estimator, on the single-precision snapshot the
            // frames carry (hence 1e-6, not 1e-12).
            let snap: Vec<Complex32> = (0..8)
                .map(|q| {
                    let z = a.phase(u, q);
                    Complex32::new(z.re as f32, z.im as f32)
                })
                .collect();
            let (az, el) = isac_dsp::angle::interferometric_angles(&snap, 2, 4, 0.5);
            let (az, el) = (az.expect("4 columns"), el.expect("2 rows"));
            assert!(
                (az - g.azimuth_rad(p)).abs() < 1e-6,
                "az {az} vs {}",
                g.azimuth_rad(p)
            );
            assert!((el - g.elevation_rad(p)).abs() < 1e-6);
            // The separable evaluation agrees with the direct one.
            let (cc, cr) = a.direction_cosines(u);
            let mut out = vec![Complex32::new(0.0, 0.0); 8];
            a.steering_into(cc, cr, Complex64::new(1.0, 0.0), &mut out);
            for (q, o) in out.iter().enumerate() {
                let d = a.phase(u, q);
                let e = a.phase_from_cosines(cc, cr, q);
                assert!((o.re as f64 - d.re).abs() < 1e-6 && (o.im as f64 - d.im).abs() < 1e-6);
                assert!((e - d).norm() < 1e-12);
            }
        }
    }
}
