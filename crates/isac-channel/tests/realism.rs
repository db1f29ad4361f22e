//! The paper profile: every effect off is the ideal channel bit for bit; the
//! draws are seeded; a dropout removes every echo of the CPI.

mod common;
use common::{scenario, settings};
use isac_channel::ChannelEmulator;
use isac_scenario::Scenario;
use isac_types::CpiFrame;

fn frame(s: &Scenario, seed: u64, cpi: u64) -> CpiFrame {
    let mut emu = ChannelEmulator::new(&s.channel_settings(), seed).unwrap();
    let mut f = emu.new_frame(cpi);
    emu.synthesize(cpi, &mut f);
    f
}

const ALL_OFF: [&str; 4] = [
    "channel.realism.fluctuation=steady",
    "channel.realism.power_reference=comb",
    "channel.realism.dropout_probability=0.0",
    "channel.realism.timing_walk_step_s=0.0",
];

#[test]
fn paper_profile_with_every_effect_off_is_the_ideal_channel_bit_for_bit() {
    let ideal = scenario("single-target-ideal", &[]);
    let mut o: Vec<&str> = ALL_OFF.to_vec();
    o.push("channel.realism.sphere_radius_m.UAV-A=0.0");
    let off = scenario("single-target", &o);
    for cpi in [10, 40] {
        assert_eq!(frame(&ideal, 3, cpi).data, frame(&off, 3, cpi).data);
    }
    // The paper profile itself differs, and is a pure function of the seed.
    let paper = scenario("single-target", &[]);
    let a = frame(&paper, 3, 10);
    assert_ne!(a.data, frame(&ideal, 3, 10).data);
    assert_eq!(a.data, frame(&paper, 3, 10).data);
    assert_ne!(a.data, frame(&paper, 4, 10).data);
}

#[test]
fn a_dropped_cpi_has_no_echo_and_keeps_the_noise() {
    let mut o: Vec<&str> = ALL_OFF.to_vec();
    o[2] = "channel.realism.dropout_probability=0.999999";
    o.push("channel.realism.sphere_radius_m.UAV-A=0.0");
    let dropped = scenario("single-target", &o);
    let no_echo = scenario(
        "single-target-ideal",
        &[
            "channel.target_paths=false",
            "channel.ground_target_paths=false",
            "channel.target_ground_paths=false",
        ],
    );
    assert_eq!(frame(&dropped, 5, 20).data, frame(&no_echo, 5, 20).data);
}

#[test]
fn full_carrier_reference_lowers_the_snr_by_1272_over_624() {
    let comb = ChannelEmulator::new(&settings("single-target-ideal", &[]), 1).unwrap();
    let full = ChannelEmulator::new(
        &settings(
            "single-target-ideal",
            &["channel.realism.power_reference=full-carrier"],
        ),
        1,
    )
    .unwrap();
    let ratio_db = 20.0 * (full.noise_sigma() as f64 / comb.noise_sigma() as f64).log10();
    assert!(
        (ratio_db - 10.0 * (1272.0f64 / 624.0).log10()).abs() < 1e-4,
        "{ratio_db}"
    );
}
