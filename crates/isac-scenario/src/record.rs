//! What a run directory records of a scenario: the truth the recorder
//! writes and scores ([`isac_record::RunTruth`]), the manifest, the CPI grid
//! its readers check records against.

use crate::Scenario;
use isac_record::{CpiGrid, InForce, Manifest, RunTruth, StageSettings};
use isac_types::{TruthSample, Vec3};

impl RunTruth for Scenario {
    fn truth_at_cpi(&self, cpi: u64) -> Vec<TruthSample> {
        Scenario::truth_at_cpi(self, cpi)
    }

    fn cpi_time_s(&self, cpi: u64) -> f64 {
        Scenario::cpi_time_s(self, cpi)
    }

    fn live_states_at(&self, t_s: f64) -> (Vec<usize>, Vec<(Vec3, Vec3)>) {
        Scenario::live_states_at(self, t_s)
    }
}

impl Scenario {
    /// Truth of every CPI of the run, in CPI order.
    pub fn all_truth(&self) -> Vec<TruthSample> {
        (0..self.cpi_count)
            .flat_map(|k| self.truth_at_cpi(k))
            .collect()
    }

    /// The CPI grid a run of this scenario records on.
    pub fn cpi_grid(&self) -> CpiGrid {
        CpiGrid {
            cpis: self.cpi_count,
            first_s: self.cpi_time_s(0),
            step_s: self.waveform.cpi_duration_s,
        }
    }

    /// The scenario a run's manifest records: its source with its
    /// overrides (errors name the manifest's file as given).
    pub fn of_manifest(m: &isac_record::Manifest) -> Result<Scenario, crate::ScenarioError> {
        Scenario::from_toml_str(
            &m.scenario_source,
            &m.scenario_file,
            &crate::Overrides::parse(&m.overrides)?,
        )
    }

    /// The manifest of a run of this scenario: the file as given and its
    /// text, the `--set` overrides, the seed, the channel emulator's own
    /// manifest as JSON (a replay passes the recorded one on) and the git
    /// revision of the binary, if known.
    pub fn manifest(
        &self,
        scenario_file: &str,
        scenario_source: &str,
        overrides: &crate::Overrides,
        seed: u64,
        channel: serde_json::Value,
        git_revision: Option<String>,
    ) -> Manifest {
        let json = |v: serde_json::Result<serde_json::Value>| v.unwrap_or(serde_json::Value::Null);
        let name = |v: serde_json::Value| v.as_str().unwrap_or_default().to_string();
        Manifest {
            version: env!("CARGO_PKG_VERSION").to_string(),
            git_revision,
            scenario_file: scenario_file.to_string(),
            scenario_source: scenario_source.to_string(),
            overrides: overrides.texts(),
            seed,
            scenario: json(serde_json::to_value(self)),
            in_force: InForce {
                range_bias_m: self.tracker.range_bias_m,
                tracker_mode: name(serde_json::to_value(self.tracker.mode).unwrap_or_default()),
                baseline_m: self.geometry().baseline_m(),
                clutter_rank: self.detector.clutter_rank,
                capacity_mode: name(
                    serde_json::to_value(self.detector.capacity_mode).unwrap_or_default(),
                ),
            },
            stages: StageSettings {
                channel,
                phy: json(serde_json::to_value(self.phy_settings())),
                tracker: json(serde_json::to_value(&self.tracker)),
                eval: self.eval.clone(),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_grid_and_the_truth_cover_every_cpi() {
        let (s, _) = crate::catalog::load("paper-3uav", &Default::default()).unwrap();
        let grid = s.cpi_grid();
        assert_eq!(grid.cpis, s.cpi_count);
        assert_eq!(grid.first_s, s.cpi_time_s(0));
        let truth = s.all_truth();
        let per_cpi: usize = (0..s.cpi_count).map(|k| s.truth_at_cpi(k).len()).sum();
        assert_eq!(truth.len(), per_cpi);
        assert!(truth.windows(2).all(|w| w[0].t <= w[1].t));
        let m = s.manifest(
            "paper-3uav",
            "text",
            &Default::default(),
            7,
            serde_json::Value::Null,
            None,
        );
        assert_eq!((m.seed, m.scenario_file.as_str()), (7, "paper-3uav"));
        assert_eq!(m.in_force.range_bias_m, s.tracker.range_bias_m);
        assert!(m.scenario.is_object() && m.stages.tracker.is_object());
    }
}
