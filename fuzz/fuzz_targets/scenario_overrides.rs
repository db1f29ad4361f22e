//! Untrusted scenario text and `--set` overrides into the scenario reader:
//! an error or a scenario, never a panic or an unbounded allocation. Input:
//! TOML, then a NUL, then one override per line.
#![no_main]
use isac_scenario::Scenario;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let (toml, sets) = text.split_once('\0').unwrap_or((text, ""));
    let overrides: Vec<String> = sets.lines().map(String::from).collect();
    if let Ok(s) = Scenario::from_toml_str(toml, "fuzz.toml", &overrides) {
        assert!(s.cpi_count >= 1 && s.cpi_count <= isac_scenario::MAX_CPIS);
        // What every stage derives from a valid scenario must not panic either.
        let _ = s.phy_settings();
        let _ = s.geometry();
        let _ = s.truth_at_cpi(s.cpi_count - 1);
    }
});
