//! What every run reports about its own speed: the real-time factor and the
//! wall time per CPI of each stage, printed and written into `summary.json`
//! (`realtime_factor`, `stage_ms_per_cpi`).

use anyhow::Result;
use isac_eval::Summary;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// Speed of one run.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Speed {
    /// CPIs processed (fewer than planned after an interrupt).
    pub cpis: u64,
    /// Sensor time covered by those CPIs, s.
    pub sensor_s: f64,
    /// Wall time of the whole run, set-up, scoring and writing included, s.
    pub wall_s: f64,
    /// Wall time per CPI of each stage, ms (summed wall time / CPIs).
    pub stage_ms_per_cpi: BTreeMap<String, f64>,
}

impl Speed {
    /// Sensor time / wall time (> 1: faster than real time).
    pub fn realtime_factor(&self) -> f64 {
        self.sensor_s / self.wall_s.max(1e-9)
    }

    /// Add stage `name` from its total wall time `total_s`.
    pub fn stage(&mut self, name: &str, total_s: f64) {
        let ms = if self.cpis > 0 {
            1e3 * total_s / self.cpis as f64
        } else {
            0.0
        };
        self.stage_ms_per_cpi.insert(name.to_string(), ms);
    }

    /// One line: RTF and every stage's ms per CPI.
    pub fn line(&self) -> String {
        let stages: Vec<String> = self
            .stage_ms_per_cpi
            .iter()
            .map(|(k, v)| format!("{k} {v:.2}"))
            .collect();
        format!(
            "{} CPIs ({:.1} s of sensor time) in {:.2} s: {:.1}x real time; ms per CPI: {}",
            self.cpis,
            self.sensor_s,
            self.wall_s,
            self.realtime_factor(),
            stages.join(", ")
        )
    }
}

/// `summary` (a [`Summary`], or any value serializing as an object) as JSON
/// with `realtime_factor`, `stage_ms_per_cpi` and every entry of `extra`
/// added at the top level.
pub fn summary_with_speed<T: Serialize>(
    summary: &T,
    speed: &Speed,
    extra: &[(&str, serde_json::Value)],
) -> Result<serde_json::Value> {
    let mut v = serde_json::to_value(summary)?;
    let obj = v
        .as_object_mut()
        .ok_or_else(|| anyhow::anyhow!("summary does not serialize as an object"))?;
    obj.insert(
        "realtime_factor".into(),
        serde_json::to_value(speed.realtime_factor())?,
    );
    obj.insert(
        "stage_ms_per_cpi".into(),
        serde_json::to_value(&speed.stage_ms_per_cpi)?,
    );
    for (k, x) in extra {
        obj.insert((*k).to_string(), x.clone());
    }
    Ok(v)
}

/// Write `summary.json` into `dir` with the speed block.
pub fn write_summary(dir: &Path, summary: &Summary, speed: &Speed) -> Result<()> {
    let v = summary_with_speed(summary, speed, &[])?;
    isac_record::write_json(&dir.join("summary.json"), &v)?;
    Ok(())
}

/// The speed of an in-process run from its chain stats.
pub fn chain_speed(stats: &crate::runner::ChainStats, wall_s: f64) -> Speed {
    let mut s = Speed {
        cpis: stats.cpis,
        sensor_s: stats.sensor_s,
        wall_s,
        ..Speed::default()
    };
    s.stage("channel", stats.stages.channel_s);
    s.stage("phy", stats.stages.phy_s);
    s.stage("tracker", stats.stages.tracker_s);
    s.stage("sinks", stats.stages.sinks_s);
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn speed_block_lands_in_the_summary() {
        let mut sp = Speed {
            cpis: 10,
            sensor_s: 6.4,
            wall_s: 0.1,
            ..Speed::default()
        };
        sp.stage("phy", 0.05);
        let v = summary_with_speed(
            &serde_json::json!({ "coverage": 0.5 }),
            &sp,
            &[("interrupted", serde_json::json!(true))],
        )
        .unwrap();
        assert!((v["realtime_factor"].as_f64().unwrap() - 64.0).abs() < 1e-9);
        assert!((v["stage_ms_per_cpi"]["phy"].as_f64().unwrap() - 5.0).abs() < 1e-9);
        assert_eq!(v["interrupted"], true);
        assert_eq!(v["coverage"], 0.5);
        assert!(sp.line().contains("64.0x real time"), "{}", sp.line());
    }
}
