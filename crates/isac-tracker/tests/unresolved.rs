//! Unresolved targets (`tracker.unresolved_aware`): a track inside the
//! detector's suppression window of a stronger confirmed track expects no
//! detection of its own, so its missed weight and existence treat the miss
//! as expected (hand-built tracks on the paper geometry).

use isac_scenario::TrackerConfig;
use isac_tracker::synth::paper_geometry;
use isac_tracker::unresolved::mainlobe_reach_cells;
use isac_tracker::{
    Bistatic3d, BistaticModel, ConstantVelocity, DistanceHypothesiser, ExtendedKalmanUpdater,
    GaussianState, Hypothesiser, Matrix, MeasurementModel, Observations, Track, TrackHypotheses,
    UnresolvedModel, Vector,
};
use isac_types::TrackStatus;
use std::sync::Arc;

const LAMBDA: f64 = 1e-4;
const PD: f64 = 0.8;
const PG: f64 = 0.9995;
/// The paper profile's report: 1.2199 m range bins, 0.0706 m/s rate bins.
const BINS: (f64, f64) = (1.219_858_634_440_104_1, 0.070_552_841_783_696_02);

fn hypothesiser() -> DistanceHypothesiser<6, 4> {
    DistanceHypothesiser {
        predictor: Arc::new(ConstantVelocity {
            sigma_accel_mps2: 0.5,
        }),
        updater: Arc::new(ExtendedKalmanUpdater::plain(true)),
        gate: 20.0,
        pd: PD,
        clutter_density: LAMBDA,
        gate_probability: PG,
        fingerprint_sigma_db: None,
        notch: None,
        survival_probability: None,
        expected_pd: None,
    }
}

fn model_for_detector() -> UnresolvedModel {
    UnresolvedModel {
        range_bins: 14.0,
        range_rate_bins: 5.0,
        mainlobe_reach: true,
        array_window: false,
        clutter_density: LAMBDA,
    }
}

/// A confirmed track at `(x, y, z)` moving with `v`, echo strength `snr_db`.
fn track(id: u64, p: [f64; 3], v: [f64; 3], snr_db: f64) -> Track<6> {
    let x = Vector::<6>::from_column_slice(&[p[0], p[1], p[2], v[0], v[1], v[2]]);
    // Converged: 0.1 m per position axis, 0.01 m/s per velocity axis.
    let mut cov = Matrix::<6, 6>::identity() * 0.01;
    for i in 3..6 {
        cov[(i, i)] = 1e-4;
    }
    let mut t = Track::born(id, GaussianState::new(x, cov, 0.0), snr_db, 0.0);
    t.status = TrackStatus::Confirmed;
    t
}

fn hypotheses(tracks: &[Track<6>], obs: &Observations<4>) -> Vec<TrackHypotheses<6, 4>> {
    let model = Bistatic3d::new(paper_geometry(), &TrackerConfig::baseline());
    tracks
        .iter()
        .map(|t| hypothesiser().hypothesise(t, &model, obs, 0.0))
        .collect()
}

/// Predicted (total range, range rate) of a track's state.
fn range_and_rate(t: &Track<6>) -> (f64, f64) {
    let model = Bistatic3d::new(paper_geometry(), &TrackerConfig::baseline());
    let z = model.function(&t.state.mean);
    (z[0], z[1])
}

fn report() -> Observations<4> {
    Observations {
        hover: Vec::new(),
        bins: Some(BINS),
        ..Observations::default()
    }
}

/// UAV-A and UAV-B of the diagonal scene at 9.9 s (seed 2 of
/// `isac campaign scenarios/paper-3uav-diagonal.toml`): B 13.1 m nearer in
/// range, 0.19 m/s apart in range rate, both inside one NMS neighbourhood
/// (17.1 m, 0.35 m/s), A the stronger echo.
fn merged_pair() -> Vec<Track<6>> {
    vec![
        track(1, [27.0, -19.5, 55.0], [0.0, 2.0, 0.0], 23.0),
        track(2, [-14.3, -22.3, 50.0], [2.1213, 2.1213, 0.0], 17.0),
    ]
}

#[test]
fn the_weaker_of_a_merged_pair_expects_no_detection() {
    let tracks = merged_pair();
    let (ra, va) = range_and_rate(&tracks[0]);
    let (rb, vb) = range_and_rate(&tracks[1]);
    let (w_r, w_v) = (14.0 * BINS.0, 5.0 * BINS.1);
    assert!(
        (ra - rb).abs() < w_r - 3.0 && (va - vb).abs() < w_v - 0.15,
        "the pair is not inside one window: dR {} dv {}",
        ra - rb,
        va - vb
    );
    let obs = report();
    let mut hyps = hypotheses(&tracks, &obs);
    let plain = hyps.clone();
    let u = model_for_detector();
    let p = u.resolved_probabilities(&tracks, &hyps, &obs);
    assert_eq!(p[0], 1.0, "the stronger track is never shadowed");
    assert!(
        p[1] < 1e-6,
        "resolution probability of the weaker: {}",
        p[1]
    );
    u.apply(&tracks, &mut hyps, &obs);
    assert_eq!(hyps[0], plain[0]);
    assert!(hyps[1].blind && !plain[1].blind);
    assert!(hyps[1].pd_effective < 1e-6);
    let missed = hyps[1].hypotheses[0].weight();
    assert!((missed - LAMBDA).abs() < 1e-9 * LAMBDA, "{missed}");
    assert!((plain[1].hypotheses[0].weight() - LAMBDA * (1.0 - PD * PG)).abs() < 1e-15);
    // The existence update (JIPDA) keeps the weaker one through the miss
    // (`r- = 0.9`): 0.9 instead of 0.9 x 0.2 / 0.28 = 0.643.
    let mut with_prior = hyps[1].clone();
    with_prior.existence_prior = 0.9;
    assert!((with_prior.posterior_existence(1.0) - 0.9).abs() < 1e-6);
    let mut without = plain[1].clone();
    without.existence_prior = 0.9;
    let pd = PD * PG;
    let expected = 0.9 * (1.0 - pd) / (1.0 - 0.9 * pd);
    assert!((without.posterior_existence(1.0) - expected).abs() < 1e-12);
}

#[test]
fn the_stronger_echo_decides_and_separation_resolves() {
    // Swap the echo strengths: now track 1 is the shadowed one.
    let mut tracks = merged_pair();
    tracks[0].snr_db = 10.0;
    let obs = report();
    let hyps = hypotheses(&tracks, &obs);
    let u = model_for_detector();
    let p = u.resolved_probabilities(&tracks, &hyps, &obs);
    assert!(p[0] < 1e-6 && p[1] == 1.0, "{p:?}");
    // A tentative stronger track shadows nothing (it may be clutter).
    tracks[1].status = TrackStatus::Tentative;
    let p = u.resolved_probabilities(&tracks, &hypotheses(&tracks, &obs), &obs);
    assert_eq!(p, vec![1.0, 1.0]);
    // Far apart in range rate (B flying the other way): resolved.
    let mut apart = merged_pair();
    apart[1].state.mean[3] = -2.12;
    apart[1].state.mean[4] = -2.12;
    let hyps = hypotheses(&apart, &obs);
    let p = u.resolved_probabilities(&apart, &hyps, &obs);
    assert!(p[1] > 1.0 - 1e-9, "{p:?}");
    // A report without bin sizes: no model.
    let none = Observations::<4>::default();
    let p = u.resolved_probabilities(&tracks, &hypotheses(&tracks, &none), &none);
    assert_eq!(p, vec![1.0, 1.0]);
}

#[test]
fn the_window_is_validated_and_only_the_default_preset_models_it() {
    let d = TrackerConfig::default();
    assert!(d.unresolved_aware);
    assert!(!TrackerConfig::paper().unresolved_aware);
    assert!(!TrackerConfig::baseline().unresolved_aware);
    for (key, cfg) in [
        (
            "unresolved_range_bins",
            TrackerConfig {
                unresolved_range_bins: -1.0,
                ..d.clone()
            },
        ),
        (
            "unresolved_range_rate_bins",
            TrackerConfig {
                unresolved_range_rate_bins: f64::NAN,
                ..d.clone()
            },
        ),
    ] {
        assert_eq!(cfg.validate().unwrap_err().key, key);
    }
}

/// The paper profile's resolution: `c / B` = 8.007 m, `lambda / T_CPI` = 0.1411 m/s.
const RESOLUTION: (f64, f64) = (8.006_922_856_6, 2.0 * BINS.1);

#[test]
fn a_stronger_main_lobe_reaches_past_the_window() {
    // B at A's position, its velocity moved until the range rates differ by
    // the window (5 x 0.0706 m/s) plus 0.8 resolution cells (0.113 m/s);
    // both tracks 10x tighter than `track`'s (rate sigma under 0.003 m/s).
    let mut pair = merged_pair();
    pair[1].state.mean = pair[0].state.mean;
    for t in pair.iter_mut() {
        t.state.covariance *= 0.01;
    }
    let d = [1.0, -0.5, 0.2];
    let (_, v0) = range_and_rate(&pair[1]);
    for (k, dk) in d.iter().enumerate() {
        pair[1].state.mean[3 + k] += dk;
    }
    let (_, v1) = range_and_rate(&pair[1]);
    let target = 5.0 * BINS.1 + 0.8 * RESOLUTION.1;
    let scale = target / (v1 - v0) - 1.0;
    for (k, dk) in d.iter().enumerate() {
        pair[1].state.mean[3 + k] += scale * dk;
    }
    let (_, va) = range_and_rate(&pair[0]);
    let (_, vb) = range_and_rate(&pair[1]);
    assert!(((vb - va).abs() - target).abs() < 1e-9, "{}", vb - va);
    // A 16 dB stronger (33 against 17 dB): its main lobe stays above B's
    // peak for 1.52 cells past its own centre, so it reaches past 0.8.
    pair[0].snr_db = 33.0;
    assert!((mainlobe_reach_cells(16.0) - 1.522).abs() < 1e-3);
    let u = model_for_detector();
    let obs = Observations {
        hover: Vec::new(),
        resolution: Some(RESOLUTION),
        ..report()
    };
    let hyps = hypotheses(&pair, &obs);
    let p = u.resolved_probabilities(&pair, &hyps, &obs);
    assert_eq!(p[0], 1.0);
    assert!(p[1] < 1e-6, "merged by the main lobe: {p:?}");
    // Without the reach, or without the report's resolution, B is outside
    // the window (0.113 m/s past it).
    let plain = UnresolvedModel {
        mainlobe_reach: false,
        ..u
    };
    assert!(plain.resolved_probabilities(&pair, &hyps, &obs)[1] > 0.999);
    let obs = report();
    let hyps = hypotheses(&pair, &obs);
    assert!(u.resolved_probabilities(&pair, &hyps, &obs)[1] > 0.999);
}

#[test]
fn a_zero_window_is_a_detector_that_suppresses_no_neighbour() {
    // `detector.nms_range_bins = 0` is a valid detector, and the scenario
    // hands its radii to the tracker: the window is valid and shadows nothing.
    let zero = TrackerConfig {
        unresolved_range_bins: 0.0,
        unresolved_range_rate_bins: 0.0,
        ..TrackerConfig::default()
    };
    assert!(zero.validate().is_ok());
    let u = UnresolvedModel {
        range_bins: 0.0,
        range_rate_bins: 0.0,
        ..model_for_detector()
    };
    let tracks = merged_pair();
    let obs = report();
    let p = u.resolved_probabilities(&tracks, &hypotheses(&tracks, &obs), &obs);
    assert_eq!(p, vec![1.0, 1.0]);
    // A one-cell window holds only the peak itself: no main lobe reaches it.
    let obs = Observations {
        hover: Vec::new(),
        resolution: Some(RESOLUTION),
        ..report()
    };
    let p = u.resolved_probabilities(&tracks, &hypotheses(&tracks, &obs), &obs);
    assert_eq!(p, vec![1.0, 1.0]);
}

#[test]
fn the_reports_stated_window_replaces_the_configured_one() {
    // The merged pair (dR 13.1 m, dv 0.19 m/s) under the configured 14 x 5
    // bins is merged. A report that states a 5 x 1 bin window (6.1 m,
    // 0.071 m/s) resolves it; one that states 14 x 5 merges it even when the
    // tracker was configured with no window at all.
    let tracks = merged_pair();
    let u = model_for_detector();
    let stated = |bins: (f64, f64)| Observations {
        hover: Vec::new(),
        nms_window_bins: Some(bins),
        ..report()
    };
    let narrow = stated((5.0, 1.0));
    let p = u.resolved_probabilities(&tracks, &hypotheses(&tracks, &narrow), &narrow);
    assert!(p[1] > 0.999, "{p:?}");
    let none = UnresolvedModel {
        range_bins: 0.0,
        range_rate_bins: 0.0,
        ..u
    };
    let obs = report();
    let p = none.resolved_probabilities(&tracks, &hypotheses(&tracks, &obs), &obs);
    assert_eq!(p, vec![1.0, 1.0]);
    let wide = stated((14.0, 5.0));
    let p = none.resolved_probabilities(&tracks, &hypotheses(&tracks, &wide), &wide);
    assert!(p[1] < 1e-6, "{p:?}");
}

/// Two tracks mirrored about the vertical plane of the baseline (`y -> -y`,
/// `vy -> -vy`): the same bistatic range and range rate at every instant, the
/// azimuth sines `+-s` apart by `du = 2 s` (the mirror-image
/// transits). At `x = 27`, `z = 55` the gNB sees `d_G = (102, y, 45)`, so
/// `s = y / |d_G|` gives `y = s sqrt((102^2 + 45^2) / (1 - s^2))`.
fn mirror_pair(du: f64) -> Vec<Track<6>> {
    let s = du / 2.0;
    let y = s * ((102f64.powi(2) + 45f64.powi(2)) / (1.0 - s * s)).sqrt();
    vec![
        track(1, [27.0, y, 55.0], [0.0, 2.0, 0.0], 23.0),
        track(2, [27.0, -y, 55.0], [0.0, -2.0, 0.0], 17.0),
    ]
}

#[test]
fn an_array_resolving_report_merges_only_within_a_cell_and_a_beamwidth() {
    // The 2 x 4 half-wavelength UPA: w_az = lambda / (4 lambda / 2) = 0.5,
    // w_el = lambda / (2 lambda / 2) = 1.0 in sine space.
    let array = Observations {
        hover: Vec::new(),
        resolution: Some(RESOLUTION),
        array_widths: Some((0.5, 1.0)),
        ..report()
    };
    let u = UnresolvedModel {
        array_window: true,
        ..model_for_detector()
    };
    let model = Bistatic3d::new(paper_geometry(), &TrackerConfig::baseline());
    let near = mirror_pair(0.3);
    let (za, zb) = (
        model.function(&near[0].state.mean),
        model.function(&near[1].state.mean),
    );
    assert!((za[0] - zb[0]).abs() < 1e-9 && (za[1] - zb[1]).abs() < 1e-9);
    assert!((za[2].sin() - zb[2].sin() - 0.3).abs() < 1e-9, "{za} {zb}");
    // 0.3 apart in azimuth sine: one beamwidth holds both, the weaker is
    // merged (existence 1: P_res = 1 - 1 x P_merged ~ 0).
    let p = u.resolved_probabilities(&near, &hypotheses(&near, &array), &array);
    assert_eq!(p[0], 1.0);
    assert!(p[1] < 1e-6, "{p:?}");
    // 0.7 apart: the array separates them although range and rate agree.
    let far = mirror_pair(0.7);
    let p = u.resolved_probabilities(&far, &hypotheses(&far, &array), &array);
    assert!(p[1] > 1.0 - 1e-6, "{p:?}");
    // The NMS window knows no angle: it merges the far pair, as does the
    // array window on a report whose detections carry no resolution.
    let nms = UnresolvedModel {
        array_window: false,
        ..u
    };
    let p = nms.resolved_probabilities(&far, &hypotheses(&far, &array), &array);
    assert!(p[1] < 1e-6, "{p:?}");
    let local_max = Observations {
        hover: Vec::new(),
        resolution: Some(RESOLUTION),
        ..report()
    };
    let p = u.resolved_probabilities(&far, &hypotheses(&far, &local_max), &local_max);
    assert!(p[1] < 1e-6, "{p:?}");
    // The diagonal's merged pair, 13.1 m apart in range: inside the NMS
    // window, more than one 8.0 m resolution cell apart for CLEAN.
    let pair = merged_pair();
    let p = u.resolved_probabilities(&pair, &hypotheses(&pair, &array), &array);
    assert!(p[1] > 0.999, "{p:?}");
}

#[test]
fn a_report_resolved_by_the_array_states_its_beamwidths() {
    use isac_tracker::lifecycle::array_widths;
    use isac_types::{CellResolution, Detection, DetectionReport, DetectorOperatingData};
    let detection = |resolution| Detection {
        excess_range_m: 60.0,
        range_rate_mps: 1.0,
        azimuth_deg: 10.0,
        elevation_deg: 20.0,
        snr_db: 20.0,
        power_db: 0.0,
        range_bin: 49,
        doppler_bin: 14,
        resolution,
        hover: false,
        unfolded: None,
    };
    let report = |detections| DetectionReport {
        schema_version: isac_types::DETECTION_SCHEMA_VERSION,
        node_id: "gnb-1".to_string(),
        sequence: 0,
        cpi: 0,
        t: 0.32,
        detections,
        crossers: 0,
        dropped: 0,
        geometry: paper_geometry(),
        pair: None,
        operating: DetectorOperatingData::paper_reference(),
        wall_s: None,
    };
    let resolved = Some(CellResolution {
        sources: 2,
        residual_db: -1.0,
    });
    // Half-wavelength spacing: lambda / (4 x lambda / 2) and lambda / (2 x lambda / 2).
    let (az, el) = array_widths(&report(vec![detection(None), detection(resolved)])).unwrap();
    assert!(
        (az - 0.5).abs() < 1e-12 && (el - 1.0).abs() < 1e-12,
        "{az} {el}"
    );
    // The one-detection-per-peak rule says nothing of the array: no widths.
    assert_eq!(array_widths(&report(vec![detection(None)])), None);
    assert_eq!(array_widths(&report(vec![])), None);
}
