//! What every run reports about its own speed: the per-stage wall time the
//! chain sums ([`StageSeconds`]) and one [`Speed`] with a fixed stage list,
//! printed, written into `summary.json` (`realtime_factor`,
//! `stage_ms_per_cpi`) and, whole, as `timing.json`.

use serde::{Deserialize, Serialize};

/// Wall time spent in each stage of a run, summed over its CPIs, s. The
/// stage list is fixed: every run reports every stage (zero where it had none).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct StageSeconds {
    /// Channel synthesis.
    pub channel_s: f64,
    /// PHY sensing.
    pub phy_s: f64,
    /// Handing reports to the E2 link.
    pub e2_s: f64,
    /// Tracker.
    pub tracker_s: f64,
    /// Track sinks: the track store, SAPIENT export and any other consumer.
    pub export_s: f64,
    /// The run directory and the incremental scoring.
    pub record_s: f64,
    /// Waiting for the pace (a paced run), s.
    pub paced_s: f64,
}

/// Wall time per CPI of each stage, ms (summed wall time / CPIs). Every run
/// reports every stage; a stage a run did not have reads 0.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct StageMs {
    /// Channel synthesis.
    pub channel: f64,
    /// PHY sensing.
    pub phy: f64,
    /// Handing reports to the E2 link.
    pub e2: f64,
    /// Tracker.
    pub tracker: f64,
    /// Track store, SAPIENT and other track consumers.
    pub export: f64,
    /// Run directory and incremental scoring.
    pub record: f64,
    /// Waiting for the pace.
    pub paced: f64,
}

/// Speed of one run.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Speed {
    /// CPIs processed (fewer than planned after an interrupt).
    pub cpis: u64,
    /// Sensor time covered by those CPIs, s.
    pub sensor_s: f64,
    /// Wall time of the whole run, set-up, scoring and writing included, s.
    pub wall_s: f64,
    /// Sensor time / wall time (> 1: faster than real time).
    pub realtime_factor: f64,
    /// Wall time per CPI of each stage, ms.
    pub stage_ms_per_cpi: StageMs,
}

impl Speed {
    /// The speed of `cpis` CPIs covering `sensor_s` with per-stage totals `t`.
    pub fn from_stages(cpis: u64, sensor_s: f64, t: &StageSeconds, wall_s: f64) -> Speed {
        let ms = |s: f64| {
            if cpis > 0 {
                1e3 * s / cpis as f64
            } else {
                0.0
            }
        };
        Speed {
            cpis,
            sensor_s,
            wall_s,
            realtime_factor: sensor_s / wall_s.max(1e-9),
            stage_ms_per_cpi: StageMs {
                channel: ms(t.channel_s),
                phy: ms(t.phy_s),
                e2: ms(t.e2_s),
                tracker: ms(t.tracker_s),
                export: ms(t.export_s),
                record: ms(t.record_s),
                paced: ms(t.paced_s),
            },
        }
    }

    /// One line: RTF and every stage's ms per CPI.
    pub fn line(&self) -> String {
        let m = &self.stage_ms_per_cpi;
        format!(
            "{} CPIs ({:.1} s of sensor time) in {:.2} s: {:.1}x real time; ms per CPI: \
             channel {:.2}, phy {:.2}, e2 {:.2}, tracker {:.3}, export {:.2}, record {:.2}{}",
            self.cpis,
            self.sensor_s,
            self.wall_s,
            self.realtime_factor,
            m.channel,
            m.phy,
            m.e2,
            m.tracker,
            m.export,
            m.record,
            if m.paced > 0.0 {
                format!(", paced {:.2}", m.paced)
            } else {
                String::new()
            }
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn per_cpi_figures_are_totals_over_cpis() {
        let t = StageSeconds {
            phy_s: 0.05,
            tracker_s: 0.001,
            ..StageSeconds::default()
        };
        let sp = Speed::from_stages(10, 6.4, &t, 0.1);
        assert!((sp.realtime_factor - 64.0).abs() < 1e-9);
        assert!((sp.stage_ms_per_cpi.phy - 5.0).abs() < 1e-12);
        assert!((sp.stage_ms_per_cpi.tracker - 0.1).abs() < 1e-12);
        assert_eq!(sp.stage_ms_per_cpi.channel, 0.0);
        assert!(sp.line().contains("64.0x real time"), "{}", sp.line());
        assert_eq!(
            Speed::from_stages(0, 0.0, &t, 1.0).stage_ms_per_cpi.phy,
            0.0
        );
        let v = serde_json::to_value(&sp).unwrap();
        assert_eq!(v["stage_ms_per_cpi"]["phy"], 5.0);
    }
}
