//! Inputs `cargo fuzz run scenario_overrides` (fuzz/) found to panic in
//! `PhySettings::validate` with overflow checks on: each is now an error
//! naming the key.

use isac_phy::{PhyError, PhySettings, PhyStage};
use isac_scenario::Scenario;

const BASE: &str = include_str!("../../../scenarios/single-target-ideal.toml");

fn settings() -> PhySettings {
    Scenario::from_toml_str(
        BASE,
        "single-target-ideal.toml",
        &isac_scenario::Overrides::default(),
    )
    .unwrap()
    .phy_settings()
}

fn field_of(edit: fn(&mut PhySettings)) -> (String, String) {
    let mut s = settings();
    edit(&mut s);
    match PhyStage::new(&s) {
        Err(PhyError::Config { field, message }) => (field, message),
        other => panic!("accepted: {:?}", other.err()),
    }
}

#[test]
fn a_gate_of_1e300_m_is_refused_not_an_overflow() {
    // `--set detector.range_gate_max_m=1e300`: (hi - lo) / bin saturated to
    // usize::MAX and `+ 1` overflowed (the release CLI went on and panicked
    // in the CFAR).
    let (field, message) = field_of(|s| s.range_gate_m.1 = 1e300);
    assert_eq!(field, "detector.range_gate_max_m");
    assert!(
        message.contains("range bins") && message.contains("range transform"),
        "{message}"
    );
}

#[test]
fn cfar_windows_of_i64_max_cells_are_refused_not_an_overflow() {
    // `--set detector.cfar_train_range=9223372036854775807`: `2 * half` overflowed.
    let (field, message) = field_of(|s| s.detector.cfar_train_range = i64::MAX as usize);
    assert_eq!(field, "detector.cfar_train_range");
    assert!(
        message.contains("more than the 4096-point range transform"),
        "{message}"
    );
    let (field, _) = field_of(|s| {
        s.detector.cfar_train_range = i64::MAX as usize;
        s.detector.cfar_guard_range = i64::MAX as usize;
    });
    assert_eq!(field, "detector.cfar_train_range");
    // `cfar_train_doppler` and `cfar_guard_doppler` both i64::MAX.
    let (field, message) = field_of(|s| {
        s.detector.cfar_train_doppler = i64::MAX as usize;
        s.detector.cfar_guard_doppler = i64::MAX as usize;
    });
    assert_eq!(field, "detector.cfar_train_doppler");
    assert!(
        message.contains("36893488147419103229 Doppler rows"),
        "{message}"
    );
}
