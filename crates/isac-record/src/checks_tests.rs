use super::*;
use isac_types::{
    AltitudeSource, BistaticGeometry, Detection, DetectorOperatingData, TrackStatus, Vec3,
};

const GRID: CpiGrid = CpiGrid {
    cpis: 3,
    first_s: 0.315,
    step_s: 0.64,
};

fn report(k: u64) -> DetectionReport {
    let g = BistaticGeometry::new(Vec3::new(-75.0, 0.0, 10.0), Vec3::new(55.0, 0.0, 1.5));
    let mut r = DetectionReport::empty(
        "gnb-1",
        k,
        k,
        GRID.time_s(k),
        g,
        DetectorOperatingData::paper_reference(),
    );
    r.detections.push(Detection {
        excess_range_m: 41.25,
        range_rate_mps: -1.5,
        azimuth_deg: 3.0,
        elevation_deg: 23.0,
        snr_db: 18.0,
        power_db: -40.0,
        range_bin: 140,
        doppler_bin: 3,
        resolution: None,
        hover: false,
        unfolded: None,
    });
    r
}

fn track(t: f64) -> TrackRecord {
    let mut cov = [[0.0; 6]; 6];
    for (i, row) in cov.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    TrackRecord {
        t,
        id: 1,
        state: [1.0, 2.0, 30.0, 0.1, 2.0, 0.0],
        covariance: cov,
        status: TrackStatus::Confirmed,
        coasted: false,
        altitude_source: AltitudeSource::Measured,
        last_snr_db: 12.0,
    }
}

fn err_of(r: Result<(), RecordError>) -> String {
    r.expect_err("expected a refusal").to_string()
}

#[test]
fn the_grid_finds_cpis_within_tolerance_only() {
    assert_eq!(GRID.index_of(0.955, 1e-6), Some(1));
    assert_eq!(GRID.index_of(0.9554, CSV_TIME_TOLERANCE_S), Some(1));
    assert_eq!(GRID.index_of(0.96, CSV_TIME_TOLERANCE_S), None);
    assert_eq!(
        GRID.index_of(0.315 + 3.0 * 0.64, 1e-6),
        None,
        "past the last CPI"
    );
    assert_eq!(GRID.index_of(-0.325, 1e-6), None);
    assert_eq!(GRID.index_of(f64::NAN, 1e-6), None);
}

#[test]
fn out_of_range_detection_values_are_refused_naming_the_field() {
    assert!(check_report(&report(0), "d.jsonl", 1).is_ok());
    type Edit = fn(&mut Detection);
    let cases: [(Edit, &str); 5] = [
        (|d| d.excess_range_m = 1e308, "detections[0].excess_range_m"),
        (|d| d.azimuth_deg = 9999.0, "detections[0].azimuth_deg"),
        (|d| d.elevation_deg = -91.0, "detections[0].elevation_deg"),
        (|d| d.range_rate_mps = 1e9, "detections[0].range_rate_mps"),
        (|d| d.snr_db = f64::INFINITY, "detections[0].snr_db"),
    ];
    for (edit, field) in cases {
        let mut r = report(0);
        edit(&mut r.detections[0]);
        let e = err_of(check_report(&r, "d.jsonl", 7));
        assert!(
            e.starts_with("d.jsonl: line 7:") && e.contains(&format!("`{field}`")),
            "{e}"
        );
    }
}

#[test]
fn a_non_positive_or_non_finite_covariance_is_refused() {
    assert!(check_track(&track(0.315), "t.jsonl", 1).is_ok());
    for (i, j, v) in [(0, 0, -1.0), (2, 2, 0.0), (1, 3, f64::NAN)] {
        let mut r = track(0.315);
        r.covariance[i][j] = v;
        let e = err_of(check_track(&r, "t.jsonl", 4));
        assert!(
            e.contains("t.jsonl: line 4") && e.contains(&format!("covariance[{i}][{j}]")),
            "{e}"
        );
    }
    let mut r = track(0.315);
    r.state[0] = 1e308;
    assert!(err_of(check_track(&r, "t.jsonl", 1)).contains("`state[0]`"));
}

#[test]
fn reports_must_be_every_cpi_in_order() {
    let all: Vec<_> = (0..3).map(report).collect();
    assert!(check_reports_on_grid(&all, "d.jsonl", &GRID).is_ok());
    let e = err_of(check_reports_on_grid(&all[..2], "d.jsonl", &GRID));
    assert!(e.contains("line 3") && e.contains("truncated run"), "{e}");
    // A missing middle CPI: line 2 holds CPI 2.
    let gap = vec![report(0), report(2)];
    let e = err_of(check_reports_on_grid(&gap, "d.jsonl", &GRID));
    assert!(e.contains("line 2") && e.contains("is not CPI 1"), "{e}");
    let mut renumbered = all.clone();
    renumbered[1].cpi = 7;
    let e = err_of(check_reports_on_grid(&renumbered, "d.jsonl", &GRID));
    assert!(e.contains("line 2") && e.contains("cpi 7"), "{e}");
}

#[test]
fn tracks_and_truth_off_the_grid_or_backwards_are_refused() {
    let ok = vec![track(0.315), track(0.955), track(0.955)];
    assert!(check_tracks_on_grid(&ok, "t.jsonl", &GRID).is_ok());
    let off = vec![track(0.315), track(0.5)];
    let e = err_of(check_tracks_on_grid(&off, "t.jsonl", &GRID));
    assert!(
        e.contains("line 2") && e.contains("not the time of any"),
        "{e}"
    );
    let back = vec![track(0.955), track(0.315)];
    let e = err_of(check_tracks_on_grid(&back, "t.jsonl", &GRID));
    assert!(e.contains("line 2") && e.contains("backwards"), "{e}");

    let sample = |t: f64| TruthSample {
        t,
        target: "A".into(),
        position_m: Vec3::new(0.0, 0.0, 30.0),
        velocity_mps: Vec3::new(0.0, 2.0, 0.0),
    };
    // truth.csv holds milliseconds: 0.955 and 1.595 as written.
    let truth = vec![sample(0.315), sample(0.955), sample(1.595)];
    assert!(check_truth_on_grid(&truth, "truth.csv", &GRID).is_ok());
    let e = err_of(check_truth_on_grid(
        &[sample(0.315), sample(0.7)],
        "truth.csv",
        &GRID,
    ));
    assert!(e.contains("truth.csv: line 3"), "{e}");
}

#[test]
fn empty_lines_are_refused_by_both_jsonl_readers() {
    let line = serde_json::to_string(&report(0)).unwrap();
    let e = crate::parse_reports(&format!("{line}\n\n{line}\n"), "d.jsonl")
        .unwrap_err()
        .to_string();
    assert!(e.contains("line 2") && e.contains("empty line"), "{e}");
    let t = serde_json::to_string(&track(0.315)).unwrap();
    let e = crate::parse_tracks_jsonl(&format!("\n{t}\n"), "t.jsonl")
        .unwrap_err()
        .to_string();
    assert!(e.contains("line 1") && e.contains("empty line"), "{e}");
    assert_eq!(crate::parse_tracks_jsonl("", "t.jsonl").unwrap(), vec![]);
}
