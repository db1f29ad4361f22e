//! The range-Doppler map of any recorded CPI, rebuilt from the run's
//! manifest. Run directories do not store maps ([`isac_phy::RdMap`] is the
//! PHY's display product): neither the channel nor the PHY keeps state
//! between CPIs (each CPI's noise is keyed by seed, CPI and port), so
//! [`recompute`] gives the map of one CPI exactly.

use crate::engine::{ChainError, Sensing, StageSeconds};
use isac_phy::RdMap;
use isac_scenario::Scenario;

/// Rebuild the map of CPI `cpi` of `scenario` run with `seed` (channel and
/// PHY of that CPI alone: exact, as neither keeps state between CPIs).
pub fn recompute(scenario: &Scenario, seed: u64, cpi: u64) -> Result<RdMap, ChainError> {
    if cpi >= scenario.cpi_count {
        return Err(isac_runtime::RuntimeError::stage(
            "rdmap",
            format!("cpi {cpi} is past the run's {} CPIs", scenario.cpi_count),
        )
        .into());
    }
    let mut sensing = Sensing::new(scenario, seed)?;
    let report = sensing.step(cpi, &mut StageSeconds::default())?;
    Ok(RdMap::from_phy(sensing.phy(), &report))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recomputed_map_matches_the_run_and_holds_its_detections() {
        let text = include_str!("../../../scenarios/paper-3uav.toml");
        let s = Scenario::from_toml_str(
            text,
            "paper-3uav.toml",
            &isac_scenario::Overrides::default(),
        )
        .unwrap();
        let k = 20;
        let mut sensing = Sensing::new(&s, 1).unwrap();
        let mut times = StageSeconds::default();
        let mut live = None;
        for cpi in 0..=k {
            let r = sensing.step(cpi, &mut times).unwrap();
            if cpi == k {
                live = Some(RdMap::from_phy(sensing.phy(), &r));
            }
        }
        let live = live.unwrap();
        let again = recompute(&s, 1, k).unwrap();
        assert_eq!(
            live, again,
            "the map of one CPI does not depend on the CPIs before it"
        );
        assert!(live.rows <= RdMap::MAX_ROWS && live.cols <= RdMap::MAX_COLS);
        assert_eq!(live.power_db.len(), live.rows * live.cols);
        let (lo, hi) = live.db_range();
        assert!(
            hi - lo > 10.0,
            "a map with echoes spans more than 10 dB: {lo}..{hi}"
        );
        assert!(live.range_rate_step_mps > 0.0 && live.excess_range_step_m > 0.0);
        // Every detection lies inside the map's axes.
        let r_end = live.excess_range_m0 + live.cols as f64 * live.excess_range_step_m;
        let v_end = live.range_rate_mps0 + live.rows as f64 * live.range_rate_step_mps;
        assert!(!live.detections.is_empty());
        for d in &live.detections {
            assert!(d[0] >= live.excess_range_m0 - live.excess_range_step_m && d[0] <= r_end);
            assert!(d[1] >= live.range_rate_mps0 - live.range_rate_step_mps && d[1] <= v_end);
        }
        assert!(recompute(&s, 1, s.cpi_count).is_err());
    }
}
