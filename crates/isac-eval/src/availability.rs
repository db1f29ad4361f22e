//! The failure chain's first links, scored from detections alone: does each
//! target get a detection of its own (availability), and do two targets share
//! one nearest detection (contention)?
//!
//! A detection `z` and a true state `x` are compared in measurement space at
//! the truth: `d^2 = sum_k ((z_k - h_k(x)) / sigma_k)^2` over total range,
//! range rate, azimuth and (unless excluded) elevation, with the
//! measurement sigmas of [`crate::ScoringSettings`] (degrees converted to
//! radians here). A pair gates when `d^2 <= gate` (squared sigma units).
//! The range-rate difference is taken on the report's fold (wrapped into its
//! unambiguous interval `lambda / T_SRS` when the report states one): the
//! detector reports a fast target's rate aliased, and that detection is
//! still the target's.

use crate::assign::gated_min_cost;
use isac_types::{DetectionReport, MeasurementSigmas, Vec3};

/// Availability and contention of one CPI.
#[derive(Debug, Clone, PartialEq)]
pub struct AvailabilityFrame {
    /// Per true state (input order): holds its own gating detection under the one-to-one assignment.
    pub available: Vec<bool>,
    /// Same, with elevation left out of the distance.
    pub available_no_elevation: Vec<bool>,
    /// With two or more targets: whether two targets' nearest gating detection is the same.
    pub contested: Option<bool>,
    /// Same, with elevation left out.
    pub contested_no_elevation: Option<bool>,
    /// Per true state, its nearest gating detection (shared or not): what
    /// `contested` is decided on, kept so several pairs' frames of one CPI
    /// can be fused ([`fused_contested`]).
    pub nearest: Vec<Option<usize>>,
    /// Same, with elevation left out.
    pub nearest_no_elevation: Vec<Option<usize>>,
}

/// Squared normalised distances, `truth x detection` row-major.
fn distances(
    states: &[(Vec3, Vec3)],
    report: &DetectionReport,
    sigmas: &MeasurementSigmas,
    range_bias_m: f64,
    with_elevation: bool,
) -> Vec<f64> {
    let g = &report.geometry;
    let z: Vec<_> = report
        .detections
        .iter()
        .map(|d| d.to_measurement(g, range_bias_m))
        .collect();
    let (az_rad, el_rad) = (
        sigmas.azimuth_deg.to_radians(),
        sigmas.elevation_deg.to_radians(),
    );
    let mut out = Vec::with_capacity(states.len() * z.len());
    for &(p, v) in states {
        let h = g.measure(p, v);
        for m in &z {
            let mut d2 = ((m.total_range_m - h.total_range_m) / sigmas.range_m).powi(2)
                + (report
                    .operating
                    .wrap_range_rate_mps(m.range_rate_mps - h.range_rate_mps)
                    / sigmas.range_rate_mps)
                    .powi(2)
                + ((m.azimuth_rad - h.azimuth_rad) / az_rad).powi(2);
            if with_elevation {
                d2 += ((m.elevation_rad - h.elevation_rad) / el_rad).powi(2);
            }
            // A NaN (corrupt detection) never gates.
            out.push(if d2.is_nan() { f64::INFINITY } else { d2 });
        }
    }
    out
}

/// The one-to-one assignment of detections to true states: as many gating
/// pairs as possible, then the cheapest (`None` = no detection of its own).
fn assign(d2: &[f64], n: usize, m: usize, gate: f64) -> Vec<Option<usize>> {
    let feasible: Vec<bool> = d2.iter().map(|&d| d <= gate).collect();
    let cost: Vec<f64> = d2
        .iter()
        .map(|&d| if d.is_finite() { d } else { 0.0 })
        .collect();
    gated_min_cost(&cost, &feasible, n, m)
}

/// Which detection of `report` each true state owns under the one-to-one
/// assignment that defines availability (elevation included): index per
/// state, `None` when it has no gating detection of its own.
pub fn assign_detections(
    states: &[(Vec3, Vec3)],
    report: &DetectionReport,
    sigmas: &MeasurementSigmas,
    range_bias_m: f64,
    gate: f64,
) -> Vec<Option<usize>> {
    let d2 = distances(states, report, sigmas, range_bias_m, true);
    assign(&d2, states.len(), report.detections.len(), gate)
}

/// Each true state's nearest gating detection (elevation included), shared
/// or not: with merged echoes one detection may serve several targets, which
/// the one-to-one [`assign_detections`] does not allow.
pub fn nearest_detections(
    states: &[(Vec3, Vec3)],
    report: &DetectionReport,
    sigmas: &MeasurementSigmas,
    range_bias_m: f64,
    gate: f64,
) -> Vec<Option<usize>> {
    let d2 = distances(states, report, sigmas, range_bias_m, true);
    nearest(&d2, states.len(), report.detections.len(), gate)
}

/// Per row of the `n x m` distances, the nearest column within `gate`.
fn nearest(d2: &[f64], n: usize, m: usize, gate: f64) -> Vec<Option<usize>> {
    (0..n)
        .map(|i| {
            (0..m)
                .filter(|&k| d2[i * m + k] <= gate)
                .min_by(|&a, &b| d2[i * m + a].total_cmp(&d2[i * m + b]))
        })
        .collect()
}

type Side = (Vec<bool>, Option<bool>, Vec<Option<usize>>);

fn one_side(d2: &[f64], n: usize, m: usize, gate: f64) -> Side {
    let a = assign(d2, n, m, gate);
    let available = a.iter().map(|s| s.is_some()).collect();
    let nearest = nearest(d2, n, m, gate);
    let contested = (n >= 2).then(|| {
        (0..n).any(|i| nearest[i].is_some() && (i + 1..n).any(|j| nearest[j] == nearest[i]))
    });
    (available, contested, nearest)
}

/// Whether one CPI is contested across several bistatic pairs, from each
/// pair's nearest gating detection per true state (`nearest[k][i]`: pair
/// `k`, state `i`, every pair with the same states in the same order): two
/// targets are contested when some pair gives them one nearest detection
/// and no pair separates them (gives each a nearest detection of its own,
/// different ones). `None` below two targets or without a pair. With one
/// pair this is that pair's `contested`.
pub fn fused_contested(nearest: &[&[Option<usize>]]) -> Option<bool> {
    let n = nearest.first()?.len();
    if n < 2 {
        return None;
    }
    let shared = |p: &[Option<usize>], i: usize, j: usize| p[i].is_some() && p[i] == p[j];
    let apart =
        |p: &[Option<usize>], i: usize, j: usize| p[i].is_some() && p[j].is_some() && p[i] != p[j];
    Some((0..n).any(|i| {
        (i + 1..n).any(|j| {
            nearest.iter().any(|p| shared(p, i, j)) && !nearest.iter().any(|p| apart(p, i, j))
        })
    }))
}

/// Score one CPI: `states` are the present targets' true `(position, velocity)`.
pub fn availability_frame(
    states: &[(Vec3, Vec3)],
    report: &DetectionReport,
    sigmas: &MeasurementSigmas,
    range_bias_m: f64,
    gate: f64,
) -> AvailabilityFrame {
    let n = states.len();
    let m = report.detections.len();
    let d_el = distances(states, report, sigmas, range_bias_m, true);
    let d_no = distances(states, report, sigmas, range_bias_m, false);
    let (available, contested, nearest) = one_side(&d_el, n, m, gate);
    let (available_no_elevation, contested_no_elevation, nearest_no_elevation) =
        one_side(&d_no, n, m, gate);
    AvailabilityFrame {
        available,
        available_no_elevation,
        contested,
        contested_no_elevation,
        nearest,
        nearest_no_elevation,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use isac_types::{BistaticGeometry, Detection};

    fn geom() -> BistaticGeometry {
        BistaticGeometry::new(Vec3::new(-75.0, 0.0, 10.0), Vec3::new(55.0, 0.0, 1.5))
    }

    fn det_at(g: &BistaticGeometry, p: Vec3, v: Vec3, d_el_deg: f64) -> Detection {
        let m = g.measure(p, v);
        Detection {
            excess_range_m: m.total_range_m - g.baseline_m(),
            range_rate_mps: m.range_rate_mps,
            azimuth_deg: m.azimuth_rad.to_degrees(),
            elevation_deg: m.elevation_rad.to_degrees() + d_el_deg,
            snr_db: 20.0,
            power_db: 0.0,
            range_bin: 0,
            doppler_bin: 0,
            resolution: None,
            hover: false,
            unfolded: None,
        }
    }

    fn report(dets: Vec<Detection>) -> DetectionReport {
        DetectionReport {
            schema_version: isac_types::DETECTION_SCHEMA_VERSION,
            node_id: "gnb-1".to_string(),
            sequence: 0,
            cpi: 0,
            t: 0.0,
            detections: dets,
            crossers: 0,
            dropped: 0,
            geometry: geom(),
            pair: None,
            operating: isac_types::DetectorOperatingData::paper_reference(),
            wall_s: None,
        }
    }

    #[test]
    fn nearest_shares_one_detection_where_the_assignment_gives_it_to_one() {
        let g = geom();
        let sig = MeasurementSigmas::PAPER;
        let v = Vec3::new(0.0, 2.0, 0.0);
        let a = (Vec3::new(27.0, 0.0, 55.0), v);
        let b = (Vec3::new(27.0, 1.0, 55.0), v);
        let far = (Vec3::new(-20.0, -60.0, 40.0), v);
        // Detection 0 on b (gates a too), detection 1 far from both.
        let r = report(vec![
            det_at(&g, b.0, b.1, 0.0),
            det_at(&g, Vec3::new(60.0, 80.0, 30.0), v, 0.0),
        ]);
        let own = assign_detections(&[a, b, far], &r, &sig, 0.0, 20.0);
        assert_eq!(own.iter().filter(|x| **x == Some(0)).count(), 1);
        assert_eq!(own[2], None);
        let near = nearest_detections(&[a, b, far], &r, &sig, 0.0, 20.0);
        assert_eq!(near, vec![Some(0), Some(0), None]);
        // With two detections each target takes the one nearer to it.
        let r = report(vec![det_at(&g, b.0, b.1, 0.0), det_at(&g, a.0, a.1, 0.0)]);
        let near = nearest_detections(&[a, b], &r, &sig, 0.0, 20.0);
        assert_eq!(near, vec![Some(1), Some(0)]);
    }

    #[test]
    fn one_detection_two_targets_is_contested_and_serves_one() {
        let g = geom();
        let sig = MeasurementSigmas::PAPER;
        let v = Vec3::new(0.0, 2.0, 0.0);
        // Two targets 1 m apart: one detection on the first gates both.
        let a = (Vec3::new(27.0, 0.0, 55.0), v);
        let b = (Vec3::new(27.0, 1.0, 55.0), v);
        let r = report(vec![det_at(&g, a.0, a.1, 0.0)]);
        let f = availability_frame(&[a, b], &r, &sig, 0.0, 20.0);
        assert_eq!(f.available.iter().filter(|x| **x).count(), 1);
        assert_eq!(f.contested, Some(true));
        // A second detection on the second target resolves it.
        let r = report(vec![det_at(&g, a.0, a.1, 0.0), det_at(&g, b.0, b.1, 0.0)]);
        let f = availability_frame(&[a, b], &r, &sig, 0.0, 20.0);
        assert_eq!(f.available, vec![true, true]);
        assert_eq!(f.contested, Some(false));
        // One target alone: never contested.
        let f = availability_frame(&[a], &r, &sig, 0.0, 20.0);
        assert_eq!(f.contested, None);
    }

    #[test]
    fn elevation_term_by_hand() {
        let g = geom();
        let sig = MeasurementSigmas::PAPER;
        let a = (Vec3::new(27.0, 0.0, 55.0), Vec3::ZERO);
        // Elevation off by 5 sigma: d^2 = 25 > 20 with elevation, 0 without.
        let r = report(vec![det_at(&g, a.0, a.1, 5.0 * 9.3)]);
        let f = availability_frame(&[a], &r, &sig, 0.0, 20.0);
        assert_eq!(f.available, vec![false]);
        assert_eq!(f.available_no_elevation, vec![true]);
        // 4 sigma: d^2 = 16 <= 20 gates.
        let r = report(vec![det_at(&g, a.0, a.1, 4.0 * 9.3)]);
        assert_eq!(
            availability_frame(&[a], &r, &sig, 0.0, 20.0).available,
            vec![true]
        );
    }

    #[test]
    fn a_folded_detection_is_the_fast_targets_own() {
        let g = geom();
        let sig = MeasurementSigmas::PAPER;
        // 12 m/s north on UAV-A's line: its range rate is reported one or
        // more intervals down, as the PHY folds it.
        let a = (Vec3::new(27.0, -60.0, 55.0), Vec3::new(0.0, 12.0, 0.0));
        let mut d = det_at(&g, a.0, a.1, 0.0);
        let i = isac_types::DetectorOperatingData::paper_reference()
            .range_rate_interval_mps
            .expect("the reference states its interval");
        assert!(
            d.range_rate_mps.abs() > 0.5 * i,
            "folds: {}",
            d.range_rate_mps
        );
        d.range_rate_mps = isac_types::wrap_into_interval(d.range_rate_mps, i);
        let mut r = report(vec![d]);
        assert_eq!(
            availability_frame(&[a], &r, &sig, 0.0, 20.0).available,
            vec![true]
        );
        // A report that states no interval compares the rates as they are.
        r.operating.range_rate_interval_mps = None;
        assert_eq!(
            availability_frame(&[a], &r, &sig, 0.0, 20.0).available,
            vec![false]
        );
    }
}
