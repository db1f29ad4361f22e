use super::*;
use crate::detector::{DetectionSummary, DetectorFacts, NmsRule, SummaryTarget};
use crate::ScoringSettings;
use isac_types::{
    BistaticGeometry, DetectionReport, DetectorOperatingData, MeasurementSigmas, Vec3,
};

/// The paper's 2 x 4 half-wavelength UPA, 25 dB floor.
fn upa() -> ArrayResolution {
    ArrayResolution::of(
        &DetectorOperatingData::paper_reference().array,
        ARRAY_FLOOR_DB,
    )
}

use crate::detector::resolvable::tests::lim;

fn echo(s: f64, az: f64, el: f64) -> Echo {
    Echo {
        excess_range_m: 40.0,
        range_rate_mps: 2.0,
        strength: s,
        azimuth_deg: az,
        elevation_deg: el,
    }
}

#[test]
fn rayleigh_widths_of_the_2x4_half_wavelength_upa() {
    let a = upa();
    // 1 / (4 x 0.5) in u, 1 / (2 x 0.5) in w.
    assert!((a.rayleigh_u() - 0.5).abs() < 1e-12);
    assert!((a.rayleigh_w() - 1.0).abs() < 1e-12);
    // +-15.5 deg: du = 2 sin 15.5 deg = 0.53447 -> 1.0689 widths; +-14 deg
    // 0.48384 -> 0.9677.
    let w = |x: f64| a.separation_beamwidths((x, 0.0), (-x, 0.0));
    assert!((w(15.5) - 1.06894).abs() < 1e-4, "{}", w(15.5));
    assert!((w(14.0) - 0.96768).abs() < 1e-4, "{}", w(14.0));
    // One column: no azimuth resolution at all.
    let mut line = a;
    line.columns = 1;
    assert_eq!(line.separation_beamwidths((-60.0, 0.0), (60.0, 0.0)), 0.0);
}

#[test]
fn the_array_keeps_an_echo_the_window_merges_when_a_beamwidth_apart() {
    // Same range and range rate, equal strength: the window rule keeps one.
    let e = [echo(1.0, 16.4, 20.0), echo(1.0, -16.4, 20.0)];
    let base = crate::detector::resolvable::resolvable(&e, &lim());
    assert_eq!(base, vec![true, false]);
    assert_eq!(
        resolvable_with_array(&e, &lim(), &base, &upa()),
        vec![true, true]
    );
    // 24 deg apart (du 0.416, 0.83 widths): still one.
    let e = [echo(1.0, 12.0, 20.0), echo(1.0, -12.0, 20.0)];
    let base = crate::detector::resolvable::resolvable(&e, &lim());
    assert_eq!(
        resolvable_with_array(&e, &lim(), &base, &upa()),
        vec![true, false]
    );
    // Both axes at once: du 0.4 (0.8 widths) and dw 0.65 (0.65): 1.03.
    let (az, el) = (0.4f64.asin().to_degrees(), 0.65f64.asin().to_degrees());
    let e = [echo(1.0, 0.0, 0.0), echo(1.0, az, el)];
    let base = crate::detector::resolvable::resolvable(&e, &lim());
    assert_eq!(
        resolvable_with_array(&e, &lim(), &base, &upa()),
        vec![true, true]
    );
}

#[test]
fn the_weaker_echo_must_stand_within_the_floor() {
    // 40 deg apart: 20 dB weaker is fitted, 30 dB weaker is below the
    // array model's 25 dB floor.
    for (ratio, want) in [(100.0, true), (1000.0, false)] {
        let e = [echo(ratio, 20.0, 10.0), echo(1.0, -20.0, 10.0)];
        let base = crate::detector::resolvable::resolvable(&e, &lim());
        assert_eq!(
            resolvable_with_array(&e, &lim(), &base, &upa()),
            vec![true, want]
        );
    }
    // The gate and the notch still hold.
    let mut notched = echo(1.0, -20.0, 10.0);
    notched.range_rate_mps = 0.1;
    let e = [echo(1.0, 20.0, 10.0), notched];
    assert_eq!(
        resolvable_with_array(&e, &lim(), &[true, false], &upa()),
        vec![true, false]
    );
}

/// Two UAVs mirror-imaged about the baseline (gNB at (-75, 0, 10), UE at
/// (55, 0, 1.5), boresight +x): at (0, +-25, 50) with mirrored velocities
/// they share the bistatic range and range rate exactly, and the gNB sees
/// them at cone azimuths +-asin(25 / 88.600) = +-16.39 deg (du 0.5643,
/// 1.13 Rayleigh widths). The summary's `resolvable` keeps one under the
/// range-Doppler rule and both when the array resolves.
#[test]
fn mirror_images_about_the_baseline_are_resolvable_only_by_the_array() {
    let g = BistaticGeometry::new(Vec3::new(-75.0, 0.0, 10.0), Vec3::new(55.0, 0.0, 1.5));
    let a = (Vec3::new(0.0, 25.0, 50.0), Vec3::new(3.0, 1.0, 0.0));
    let b = (Vec3::new(0.0, -25.0, 50.0), Vec3::new(3.0, -1.0, 0.0));
    assert!((g.excess_range_m(a.0) - g.excess_range_m(b.0)).abs() < 1e-9);
    assert!((g.range_rate_mps(a.0, a.1) - g.range_rate_mps(b.0, b.1)).abs() < 1e-9);
    let az = g.azimuth_rad(a.0).to_degrees();
    assert!((az - 16.390).abs() < 1e-3, "{az}");
    assert!((g.azimuth_rad(b.0).to_degrees() + az).abs() < 1e-9);
    let report = DetectionReport::empty(
        "gnb-1",
        0,
        0,
        0.0,
        g,
        DetectorOperatingData::paper_reference(),
    );
    let targets = [
        SummaryTarget {
            name: "A".into(),
            rcs_dbsm: -10.0,
        },
        SummaryTarget {
            name: "B".into(),
            rcs_dbsm: -10.0,
        },
    ];
    let resolvable = |array_floor_db| {
        let mut sum = DetectionSummary::new(
            &targets,
            DetectorFacts {
                nms_range_bins: 14,
                nms_doppler_bins: 5,
                doppler_fft_size: 128,
                rule: NmsRule::Window,
                array_floor_db,
            },
            ScoringSettings::new(MeasurementSigmas::PAPER, 0.0, 20.0),
        );
        sum.add(&report, &[0, 1], &[a, b]);
        sum.rows().iter().map(|r| r.resolvable).collect::<Vec<_>>()
    };
    assert_eq!(resolvable(None), vec![1.0, 0.0]);
    assert_eq!(resolvable(Some(ARRAY_FLOOR_DB)), vec![1.0, 1.0]);
}
