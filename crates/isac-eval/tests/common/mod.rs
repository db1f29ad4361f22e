//! Builders shared by the integration tests.
#![allow(dead_code)]

use isac_eval::ScoringSettings;
use isac_types::{
    AltitudeSource, BistaticGeometry, Detection, DetectionReport, TrackRecord, TrackStatus,
    TruthSample, Vec3,
};

pub const CPI_S: f64 = 0.64;

pub fn t(k: usize) -> f64 {
    0.315 + k as f64 * CPI_S
}

pub fn geometry() -> BistaticGeometry {
    BistaticGeometry::new(Vec3::new(-75.0, 0.0, 10.0), Vec3::new(55.0, 0.0, 1.5))
}

/// The scoring settings the tracker's defaults give (paper sigmas, gate 20).
pub fn tracker() -> ScoringSettings {
    ScoringSettings::default()
}

/// UAV-A and UAV-B positions at frame k (67 m apart in x, flying north).
pub fn pos_a(k: usize) -> Vec3 {
    Vec3::new(27.0, -10.0 + 1.28 * k as f64, 55.0)
}
pub fn pos_b(k: usize) -> Vec3 {
    Vec3::new(-40.0, -10.0 + 1.28 * k as f64, 50.0)
}
pub const VEL: Vec3 = Vec3::new(0.0, 2.0, 0.0);

pub fn truth(name: &str, k: usize, p: Vec3) -> TruthSample {
    TruthSample {
        t: t(k),
        target: name.to_string(),
        position_m: p,
        velocity_mps: VEL,
    }
}

/// A confirmed, measured track record at `p` with diagonal covariance `var`.
pub fn track(id: u64, k: usize, p: Vec3, var: f64) -> TrackRecord {
    let mut cov = [[0.0; 6]; 6];
    for (i, row) in cov.iter_mut().enumerate() {
        row[i] = var;
    }
    TrackRecord {
        t: t(k),
        id,
        state: [p.x, p.y, p.z, VEL.x, VEL.y, VEL.z],
        covariance: cov,
        status: TrackStatus::Confirmed,
        coasted: false,
        altitude_source: AltitudeSource::Measured,
        last_snr_db: 20.0,
    }
}

/// A detection exactly at the true state.
pub fn detection_at(p: Vec3) -> Detection {
    let g = geometry();
    let m = g.measure(p, VEL);
    Detection {
        excess_range_m: m.total_range_m - g.baseline_m(),
        range_rate_mps: m.range_rate_mps,
        azimuth_deg: m.azimuth_rad.to_degrees(),
        elevation_deg: m.elevation_rad.to_degrees(),
        snr_db: 20.0,
        power_db: 0.0,
        range_bin: 0,
        doppler_bin: 0,
        resolution: None,
        hover: false,
        unfolded: None,
    }
}

pub fn report(k: usize, detections: Vec<Detection>) -> DetectionReport {
    DetectionReport {
        schema_version: isac_types::DETECTION_SCHEMA_VERSION,
        node_id: "gnb-1".to_string(),
        sequence: k as u64,
        cpi: k as u64,
        t: t(k),
        detections,
        crossers: 0,
        dropped: 0,
        geometry: geometry(),
        pair: None,
        operating: isac_types::DetectorOperatingData::paper_reference(),
        wall_s: None,
    }
}

pub fn close(a: Option<f64>, b: f64) {
    let a = a.expect("metric defined");
    assert!((a - b).abs() < 1e-9, "{a} vs {b}");
}
