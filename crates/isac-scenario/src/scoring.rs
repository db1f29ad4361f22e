//! The evaluation's measurement-model settings, built from a scenario's
//! tracker block (the sigmas it assumes, its range-bias correction and gate).

use crate::TrackerConfig;
use isac_eval::ScoringSettings;
use isac_types::MeasurementSigmas;

/// [`ScoringSettings`] with the tracker's sigmas, range bias and gate.
pub fn scoring_settings(t: &TrackerConfig) -> ScoringSettings {
    ScoringSettings::new(
        MeasurementSigmas {
            range_m: t.sigma_range_m,
            range_rate_mps: t.sigma_range_rate_mps,
            azimuth_deg: t.sigma_azimuth_deg,
            elevation_deg: t.sigma_elevation_deg,
        },
        t.range_bias_m,
        t.gate,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tracker_defaults_give_the_evaluations_defaults() {
        assert_eq!(
            scoring_settings(&TrackerConfig::default()),
            ScoringSettings::default()
        );
        let t = TrackerConfig {
            sigma_elevation_deg: 3.0,
            range_bias_m: 7.5,
            gate: 9.0,
            ..TrackerConfig::default()
        };
        let s = scoring_settings(&t);
        assert_eq!(
            (s.sigmas.elevation_deg, s.range_bias_m, s.gate),
            (3.0, 7.5, 9.0)
        );
    }
}
