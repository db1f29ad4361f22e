//! Scenario text and `--set` overrides that `cargo fuzz run
//! scenario_overrides` (fuzz/) showed to panic with overflow checks on, or to
//! pass validation with wrapped sizes without them: each is now one error
//! naming the file and the field.

use isac_scenario::{Scenario, MAX_CARRIER_PRBS, MAX_FFT_SIZE};

const BASE: &str = include_str!("../../../scenarios/single-target.toml");

fn err_of(overrides: &[&str]) -> String {
    match isac_scenario::Overrides::parse(overrides)
        .and_then(|o| Scenario::from_toml_str(BASE, "fz.toml", &o))
    {
        Ok(_) => panic!("accepted {overrides:?}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn an_srs_of_2e18_prbs_is_refused_not_an_overflow() {
    // `12 * srs_prbs` overflowed; without overflow checks it wrapped into a
    // bogus "must be at least the 2776627963145224192 SRS tones".
    let e = err_of(&[
        "waveform.carrier_prbs=9000000000000000000",
        "waveform.srs_prbs=2000000000000000000",
    ]);
    assert!(
        e.starts_with("fz.toml") && e.contains("waveform.carrier_prbs"),
        "{e}"
    );
    assert!(e.contains(&MAX_CARRIER_PRBS.to_string()), "{e}");
    let e = err_of(&[
        "waveform.srs_start_prb=9223372036854775807",
        "waveform.srs_prbs=9223372036854775807",
    ]);
    assert!(
        e.contains("waveform.srs_prbs") && e.contains("18446744073709551614"),
        "{e}"
    );
    // The largest carrier still loads.
    let o = [
        format!("waveform.carrier_prbs={MAX_CARRIER_PRBS}"),
        "waveform.srs_start_prb=0".to_string(),
    ];
    let o = isac_scenario::Overrides::parse(&o).unwrap();
    Scenario::from_toml_str(BASE, "fz.toml", &o).unwrap();
}

#[test]
fn absurd_gates_and_cfar_windows_are_errors_naming_the_key() {
    for (sets, key) in [
        (
            &["detector.range_gate_max_m=1e300"][..],
            "detector.range_gate_max_m",
        ),
        (
            &["detector.cfar_train_range=9223372036854775807"][..],
            "detector.cfar_train_range",
        ),
        (
            &[
                "detector.cfar_train_doppler=9223372036854775807",
                "detector.cfar_guard_doppler=9223372036854775807",
            ][..],
            "detector.cfar_train_doppler",
        ),
    ] {
        let e = err_of(sets);
        assert!(e.starts_with("fz.toml") && e.contains(key), "{sets:?}: {e}");
    }
}

#[test]
fn transform_sizes_past_any_cpi_are_refused() {
    // Unbounded sizes let the PHY's per-Doppler-bin notch check (and every
    // map allocation) run for as long as the number asked.
    for key in ["waveform.range_fft_size", "waveform.doppler_fft_size"] {
        let e = err_of(&[&format!("{key}=1000000000000")]);
        assert!(
            e.contains(key) && e.contains(&MAX_FFT_SIZE.to_string()),
            "{e}"
        );
    }
}
