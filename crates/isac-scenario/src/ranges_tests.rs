use crate::Scenario;

/// Load the embedded paper scene with `set`; the error's text, or "" when accepted.
fn refused(set: &[&str]) -> String {
    match crate::Overrides::parse(set).and_then(|o| crate::catalog::load("paper-3uav", &o)) {
        Ok(_) => String::new(),
        Err(e) => e.to_string(),
    }
}

fn expect(set: &[&str], field: &str, words: &[&str]) {
    let e = refused(set);
    assert!(e.contains(&format!("field `{field}`")), "{set:?}: {e}");
    for w in words {
        assert!(e.contains(w), "{set:?}: `{w}` not in: {e}");
    }
}

#[test]
fn the_paper_scene_and_both_frequency_ranges_are_accepted() {
    assert_eq!(refused(&[]), "");
    // FR2-1 at 120 kHz, FR2-2 at 960 kHz with a 2 GHz-class channel.
    assert_eq!(
        refused(&["waveform.carrier_hz=28e9", "waveform.scs_hz=120e3"]),
        ""
    );
    assert_eq!(
        refused(&[
            "waveform.carrier_hz=60e9",
            "waveform.scs_hz=960e3",
            "waveform.srs_period_s=1e-3",
            "detector.range_gate_max_m=100"
        ]),
        ""
    );
    // The edges of FR1.
    assert_eq!(refused(&["waveform.carrier_hz=410e6"]), "");
    assert_eq!(refused(&["waveform.carrier_hz=7.125e9"]), "");
}

#[test]
fn a_carrier_outside_fr1_and_fr2_is_refused_and_a_unit_slip_named() {
    expect(
        &["waveform.carrier_hz=3.31968"],
        "waveform.carrier_hz",
        &["outside NR FR1", "3.31968 GHz is carrier_hz = 3.31968e9"],
    );
    expect(
        &["waveform.carrier_hz=3319.68"],
        "waveform.carrier_hz",
        &["3319.68 MHz is carrier_hz = 3.31968e9"],
    );
    expect(
        &["waveform.carrier_hz=1e-320"],
        "waveform.carrier_hz",
        &["outside NR FR1"],
    );
    // Between FR1 and FR2, and above FR2.
    expect(
        &["waveform.carrier_hz=12e9"],
        "waveform.carrier_hz",
        &["FR2"],
    );
    expect(
        &["waveform.carrier_hz=100e9"],
        "waveform.carrier_hz",
        &["FR2"],
    );
}

#[test]
fn subcarrier_spacing_bandwidth_and_period_follow_the_numerology() {
    expect(
        &["waveform.scs_hz=30"],
        "waveform.scs_hz",
        &[
            "not an NR subcarrier spacing of FR1",
            "30 kHz is scs_hz = 3e4",
        ],
    );
    expect(&["waveform.scs_hz=45e3"], "waveform.scs_hz", &["FR1"]);
    // 120 kHz is FR2 only.
    expect(&["waveform.scs_hz=120e3"], "waveform.scs_hz", &["FR1"]);
    // 275 PRBs of 60 kHz is 198 MHz: wider than any FR1 channel.
    expect(
        &[
            "waveform.scs_hz=60e3",
            "waveform.carrier_prbs=275",
            "waveform.srs_prbs=272",
        ],
        "waveform.carrier_prbs",
        &["198 MHz", "100 MHz"],
    );
    expect(
        &["waveform.srs_period_s=1e-6"],
        "waveform.srs_period_s",
        &["1 .. 2560 slots"],
    );
    expect(
        &["waveform.srs_period_s=10"],
        "waveform.srs_period_s",
        &["1 .. 2560 slots"],
    );
}

#[test]
fn absurd_array_sizes_are_refused_before_any_allocation() {
    for v in ["9223372036854775807", "4294967296", "100000", "17"] {
        expect(
            &[&format!("gnb.rows={v}")],
            "gnb.rows",
            &["more than the 16"],
        );
    }
    // 16 x 8 = 128 ports: each side fits, the port count does not.
    expect(
        &["gnb.rows=16", "gnb.columns=8"],
        "gnb.rows",
        &["128 receive ports", "more than the 64"],
    );
    expect(&["gnb.columns=1000"], "gnb.columns", &["more than the 16"]);
    assert_eq!(refused(&["gnb.rows=8", "gnb.columns=8"]), "");
}

#[test]
fn a_cpi_working_set_beyond_the_limit_names_the_transform() {
    expect(
        &[
            "waveform.range_fft_size=1048576",
            "waveform.doppler_fft_size=1024",
        ],
        "waveform.range_fft_size",
        &["GB", "range-Doppler cells per port"],
    );
    expect(
        &["waveform.doppler_fft_size=1048576"],
        "waveform.doppler_fft_size",
        &["GB"],
    );
}

#[test]
fn plain_physical_fields_have_ranges() {
    let cases: &[(&str, &str)] = &[
        ("gnb.noise_figure_db=1e300", "gnb.noise_figure_db"),
        ("gnb.spacing_wavelengths=1e9", "gnb.spacing_wavelengths"),
        ("gnb.boresight_deg=1e300", "gnb.boresight_deg"),
        ("ue.tx_power_dbm=1e300", "ue.tx_power_dbm"),
        ("ue.tx_power_dbm=-1e300", "ue.tx_power_dbm"),
        ("gnb.position_m=[-75.0, 0.0, 1e9]", "gnb.position_m.z"),
        ("ue.position_m=[1e9, 0.0, 1.5]", "ue.position_m.x"),
        ("scene.z_max_m=1e9", "scene.z_max_m"),
        ("scene.x_min_m=-1e300", "scene.x_min_m"),
        ("targets.0.rcs_dbsm=1e300", "targets[0].rcs_dbsm"),
        ("targets.0.speed_mps=1e300", "targets[0].speed_mps"),
        ("targets.0.start_time_s=1e300", "targets[0].start_time_s"),
        (
            "channel.ground_relative_permittivity=0.5",
            "channel.ground_relative_permittivity",
        ),
        (
            "channel.ground_conductivity_s_per_m=1e9",
            "channel.ground_conductivity_s_per_m",
        ),
        (
            "channel.impairments.cfo_sigma_hz=1e12",
            "channel.impairments.cfo_sigma_hz",
        ),
        (
            "channel.scatterers=[{ position_m = [0.0, 1e9, 5.0], rcs_dbsm = 10.0 }]",
            "channel.scatterers[0].position_m.y",
        ),
        ("detector.cfar_offset_db=1e300", "detector.cfar_offset_db"),
        (
            "detector.power_iterations=1000000000000",
            "detector.power_iterations",
        ),
        ("tracker.range_bias_m=1e300", "tracker.range_bias_m"),
        (
            "channel.impairments.timing_sigma_s=1",
            "channel.impairments.timing_sigma_s",
        ),
    ];
    for (set, field) in cases {
        expect(&[set], field, &["outside the supported range"]);
    }
}

#[test]
fn every_derived_quantity_of_an_accepted_edge_is_finite_and_positive() {
    // The extremes the ranges allow still give finite, non-zero derived values.
    for set in [
        vec![
            "waveform.carrier_hz=410e6",
            "waveform.srs_period_s=1.28",
            "detector.notch_halfwidth_mps=0.01",
            "scene.duration_s=100",
        ],
        vec![
            "waveform.carrier_hz=71e9",
            "waveform.scs_hz=960e3",
            "waveform.srs_period_s=1.5625e-5",
            "detector.range_gate_max_m=100",
            "scene.duration_s=0.5",
        ],
    ] {
        let over = crate::Overrides::parse(&set).unwrap();
        let s: Scenario = crate::catalog::load("paper-3uav", &over)
            .map(|(s, _)| s)
            .unwrap_or_else(|e| panic!("{set:?}: {e}"));
        let w = &s.waveform;
        for v in [
            w.wavelength_m,
            w.range_resolution_m,
            w.range_bin_m,
            w.cpi_duration_s,
            w.doppler_resolution_mps,
            w.doppler_bin_mps,
            w.range_rate_nyquist_mps,
        ] {
            assert!(v.is_finite() && v > 0.0, "{set:?}: {v}");
        }
    }
}

#[test]
fn range_walk_keys_are_checked_with_the_key_at_fault() {
    assert_eq!(refused(&["detector.range_walk=keystone"]), "");
    assert_eq!(
        refused(&[
            "detector.range_walk=keystone",
            "detector.range_walk_folds=3"
        ]),
        ""
    );
    expect(
        &["detector.range_walk=sideways"],
        "detector.range_walk",
        &["unknown variant"],
    );
    expect(
        &["detector.range_walk_folds=1"],
        "detector.range_walk_folds",
        &["keystone"],
    );
    expect(
        &[
            "detector.range_walk=keystone",
            "detector.range_walk_folds=11",
        ],
        "detector.range_walk_folds",
        &["at most 10"],
    );
    expect(
        &[
            "detector.range_walk=keystone",
            "detector.range_walk_folds=10",
            "detector.cfar_train_range=4",
        ],
        "detector.range_walk_folds",
        &["CFAR support"],
    );
    expect(
        &["detector.range_walk=keystone", "detector.domain=angle"],
        "detector.range_walk",
        &["angle domain"],
    );
}
