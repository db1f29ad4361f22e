//! Bistatic geometry conventions (DESIGN.md section 2), each one tested.
//!
//! * The detector reports the **excess** bistatic range
//!   `dR = |p - p_G| + |p - p_U| - L`; the tracker adds the baseline `L` back to
//!   get the **total** range its observation function predicts.
//! * Azimuth is a **direction cosine** (cone angle) along the array's column
//!   axis: `az = asin(d . c / |d|)` with `d = p - p_G` and the full 3-D norm.
//!   It is *not* the ground bearing `atan2(d . c, d . b)`; the two differ by
//!   `cos(el)` inside the sine.
//! * Elevation is `el = asin(d_z / |d|)`.
//! * Range rate is `v . (d_G/|d_G| + d_U/|d_U|)`, Doppler `f = -v_r / lambda`.

use crate::vec3::Vec3;
use serde::{Deserialize, Serialize};

/// The receive array's orientation: boresight (horizontal), the column axis that
/// carries the azimuth baseline, and the row axis (vertical) that carries the
/// elevation baseline. All three are ENU unit vectors.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ArrayFrame {
    /// Boresight unit vector (horizontal).
    pub boresight: Vec3,
    /// Column (azimuth-baseline) unit vector, horizontal, 90 deg left of boresight.
    pub column_axis: Vec3,
    /// Row (elevation-baseline) unit vector: up.
    pub row_axis: Vec3,
}

impl ArrayFrame {
    /// Frame whose boresight points at `boresight_deg` measured in the ground
    /// plane from +x (east) towards +y (north). `0` is the paper's +x boresight
    /// with the azimuth baseline along +y.
    pub fn from_boresight_deg(boresight_deg: f64) -> Self {
        let (s, c) = boresight_deg.to_radians().sin_cos();
        ArrayFrame {
            boresight: Vec3::new(c, s, 0.0),
            column_axis: Vec3::new(-s, c, 0.0),
            row_axis: Vec3::new(0.0, 0.0, 1.0),
        }
    }

    /// ENU unit vector for a cone-angle azimuth and elevation, on the boresight
    /// side of the array. `None` when the two direction cosines do not fit on a
    /// unit sphere (`sin^2 az + sin^2 el > 1`), which noisy angles can produce.
    pub fn direction(&self, azimuth_rad: f64, elevation_rad: f64) -> Option<Vec3> {
        let uc = azimuth_rad.sin();
        let ur = elevation_rad.sin();
        let rest = 1.0 - uc * uc - ur * ur;
        if rest.is_nan() || rest < 0.0 {
            return None;
        }
        let ub = rest.sqrt();
        Some(self.boresight * ub + self.column_axis * uc + self.row_axis * ur)
    }
}

impl Default for ArrayFrame {
    fn default() -> Self {
        ArrayFrame::from_boresight_deg(0.0)
    }
}

/// One bistatic pair: the gNB receive array (phase centre and orientation) and
/// the transmitting UE. Detections carry this so that a second pair fuses
/// without the tracker knowing anything about the scene.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BistaticGeometry {
    /// gNB array phase centre, ENU metres.
    pub gnb_m: Vec3,
    /// UE (SRS transmitter) position, ENU metres.
    pub ue_m: Vec3,
    /// Receive-array orientation.
    pub array: ArrayFrame,
}

/// The four per-detection observables, in the tracker's convention
/// (total range, SI units, radians).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Measurement {
    /// Total bistatic path `|d_G| + |d_U|`, metres.
    pub total_range_m: f64,
    /// Bistatic range rate, m/s.
    pub range_rate_mps: f64,
    /// Cone-angle azimuth, radians.
    pub azimuth_rad: f64,
    /// Elevation, radians.
    pub elevation_rad: f64,
}

impl BistaticGeometry {
    /// Geometry with the paper's default array orientation (boresight +x).
    pub fn new(gnb_m: Vec3, ue_m: Vec3) -> Self {
        BistaticGeometry {
            gnb_m,
            ue_m,
            array: ArrayFrame::default(),
        }
    }

    /// Baseline `L = |p_U - p_G|`, metres.
    pub fn baseline_m(&self) -> f64 {
        (self.ue_m - self.gnb_m).norm()
    }

    /// Total bistatic path `|p - p_G| + |p - p_U|`, metres.
    pub fn total_range_m(&self, p: Vec3) -> f64 {
        (p - self.gnb_m).norm() + (p - self.ue_m).norm()
    }

    /// Excess bistatic path `total - L`, metres (what the detector measures).
    pub fn excess_range_m(&self, p: Vec3) -> f64 {
        self.total_range_m(p) - self.baseline_m()
    }

    /// Bistatic range rate `v . (d_G/|d_G| + d_U/|d_U|)`, m/s.
    pub fn range_rate_mps(&self, p: Vec3, v: Vec3) -> f64 {
        v.dot((p - self.gnb_m).unit() + (p - self.ue_m).unit())
    }

    /// Cone-angle azimuth `asin(d . c / |d|)`, radians.
    pub fn azimuth_rad(&self, p: Vec3) -> f64 {
        let d = p - self.gnb_m;
        (d.dot(self.array.column_axis) / d.norm())
            .clamp(-1.0, 1.0)
            .asin()
    }

    /// Elevation `asin(d . up / |d|)`, radians.
    pub fn elevation_rad(&self, p: Vec3) -> f64 {
        let d = p - self.gnb_m;
        (d.dot(self.array.row_axis) / d.norm())
            .clamp(-1.0, 1.0)
            .asin()
    }

    /// Horizontal distance from the gNB, metres.
    pub fn ground_range_m(&self, p: Vec3) -> f64 {
        (p - self.gnb_m).norm_xy()
    }

    /// Ground-plane bearing from boresight towards the column axis,
    /// `atan2(d . c, d . b)`, radians. Not what the array measures.
    pub fn ground_bearing_rad(&self, p: Vec3) -> f64 {
        let d = p - self.gnb_m;
        d.dot(self.array.column_axis)
            .atan2(d.dot(self.array.boresight))
    }

    /// All four observables of a point moving with velocity `v`.
    pub fn measure(&self, p: Vec3, v: Vec3) -> Measurement {
        Measurement {
            total_range_m: self.total_range_m(p),
            range_rate_mps: self.range_rate_mps(p, v),
            azimuth_rad: self.azimuth_rad(p),
            elevation_rad: self.elevation_rad(p),
        }
    }

    /// Invert (total range, azimuth, elevation) to a position: the point on the
    /// bistatic ellipsoid of that total range along the measured direction.
    ///
    /// With `u` the unit direction from the gNB and `b = p_G - p_U`, the point
    /// `p = p_G + r u` satisfies `r + |r u + b| = R`, giving
    /// `r = (R^2 - L^2) / (2 (R + u . b))`. Returns `None` when the angles do
    /// not form a direction or the range is not beyond the baseline.
    pub fn position_from(
        &self,
        total_range_m: f64,
        azimuth_rad: f64,
        elevation_rad: f64,
    ) -> Option<Vec3> {
        let u = self.array.direction(azimuth_rad, elevation_rad)?;
        let l = self.baseline_m();
        if total_range_m.is_nan() || total_range_m <= l {
            return None;
        }
        let b = self.gnb_m - self.ue_m;
        let den = 2.0 * (total_range_m + u.dot(b));
        if den.is_nan() || den <= 0.0 {
            return None;
        }
        let r = (total_range_m * total_range_m - l * l) / den;
        Some(self.gnb_m + u * r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn paper() -> BistaticGeometry {
        BistaticGeometry::new(Vec3::new(-75.0, 0.0, 10.0), Vec3::new(55.0, 0.0, 1.5))
    }

    #[test]
    fn baseline_matches_paper() {
        let g = paper();
        // sqrt(130^2 + 8.5^2) = 130.2776
        assert!((g.baseline_m() - (130.0f64.powi(2) + 8.5f64.powi(2)).sqrt()).abs() < 1e-12);
        assert!((g.baseline_m() - 130.2776).abs() < 1e-4);
    }

    #[test]
    fn point_on_baseline_has_zero_excess_range() {
        let g = paper();
        let mid = (g.gnb_m + g.ue_m) * 0.5;
        assert!(g.excess_range_m(mid).abs() < 1e-9);
    }

    #[test]
    fn uav_a_closest_approach_closed_form() {
        // UAV-A at (27, 0, 55): d_G = (102, 0, 45), d_U = (-28, 0, 53.5).
        let g = paper();
        let p = Vec3::new(27.0, 0.0, 55.0);
        let rg = (102f64.powi(2) + 45f64.powi(2)).sqrt();
        let ru = (28f64.powi(2) + 53.5f64.powi(2)).sqrt();
        assert!((g.total_range_m(p) - (rg + ru)).abs() < 1e-9);
        assert!((g.excess_range_m(p) - (rg + ru - g.baseline_m())).abs() < 1e-9);
        // excess range 41.59 m: the paper rounds it to a 42 m minimum for UAV-A.
        assert!((g.excess_range_m(p) - 41.592).abs() < 0.001);
        assert!(g.azimuth_rad(p).abs() < 1e-12);
        assert!((g.elevation_rad(p) - (45.0 / rg).asin()).abs() < 1e-12);
    }

    #[test]
    fn range_rate_closed_form() {
        let g = paper();
        let p = Vec3::new(27.0, 10.0, 55.0);
        let v = Vec3::new(0.0, 2.0, 0.0);
        let dg = p - g.gnb_m;
        let du = p - g.ue_m;
        let want = 2.0 * (10.0 / dg.norm() + 10.0 / du.norm());
        assert!((g.range_rate_mps(p, v) - want).abs() < 1e-12);
        // Range rate equals the time derivative of the total range.
        let h = 1e-4;
        let num = (g.total_range_m(p + v * h) - g.total_range_m(p - v * h)) / (2.0 * h);
        assert!((g.range_rate_mps(p, v) - num).abs() < 1e-7);
    }

    #[test]
    fn cone_angle_differs_from_ground_bearing_off_broadside_when_elevated() {
        let g = paper();
        // Elevated and off broadside: d = (40, 40, 40).
        let p = g.gnb_m + Vec3::new(40.0, 40.0, 40.0);
        let cone = g.azimuth_rad(p);
        let bearing = g.ground_bearing_rad(p);
        assert!((bearing.to_degrees() - 45.0).abs() < 1e-9);
        // asin(40 / (40 sqrt 3)) = asin(1/sqrt 3) = 35.264 deg
        assert!((cone.to_degrees() - 35.264_389_682_754_654).abs() < 1e-9);
        // sin(cone) = sin(bearing) cos(el) exactly.
        let el = g.elevation_rad(p);
        assert!((cone.sin() - bearing.sin() * el.cos()).abs() < 1e-12);
        // At the array's own height the two coincide.
        let q = g.gnb_m + Vec3::new(40.0, 40.0, 0.0);
        assert!((g.azimuth_rad(q) - g.ground_bearing_rad(q)).abs() < 1e-12);
    }

    #[test]
    fn rotated_boresight_rotates_azimuth() {
        let mut g = paper();
        g.array = ArrayFrame::from_boresight_deg(90.0);
        // A point due north of the gNB is now on boresight.
        let p = g.gnb_m + Vec3::new(0.0, 50.0, 0.0);
        assert!(g.azimuth_rad(p).abs() < 1e-12);
        // A point to the west is at +90 deg (column axis = -x).
        let q = g.gnb_m + Vec3::new(-50.0, 0.0, 0.0);
        assert!((g.azimuth_rad(q).to_degrees() - 90.0).abs() < 1e-9);
    }

    #[test]
    fn inverse_rejects_impossible_inputs() {
        let g = paper();
        assert!(g.position_from(100.0, 0.0, 0.3).is_none()); // inside the baseline
        assert!(g.position_from(200.0, 1.2, 1.2).is_none()); // not a direction
    }

    proptest! {
        #[test]
        fn inverse_of_forward_is_identity(
            x in -100.0f64..100.0, y in -60.0f64..60.0, z in 11.0f64..150.0,
            bore in -30.0f64..30.0,
        ) {
            let mut g = paper();
            g.array = ArrayFrame::from_boresight_deg(bore);
            let p = Vec3::new(x, y, z);
            // Only points in front of the array are invertible.
            prop_assume!((p - g.gnb_m).dot(g.array.boresight) > 1.0);
            let m = g.measure(p, Vec3::ZERO);
            let q = g.position_from(m.total_range_m, m.azimuth_rad, m.elevation_rad).unwrap();
            prop_assert!((q - p).norm() < 1e-6, "p={:?} q={:?}", p, q);
        }
    }
}
