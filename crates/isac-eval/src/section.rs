//! `EvalSettings`: the `[eval]` section of a scenario (or `--set eval.*`):
//! how a run or a replay of it publishes and scores. The scoring constants
//! are an [`EvalConfig`]; beside them sit the replay's timeline, its wall
//! clock's TTL and polls, and the truth-fed oracle.
//!
//! Every key is set through [`EvalSettings::set`], whether it comes from a
//! scenario file or an override, so both are refused with the same message
//! naming `eval.<key>`.

use crate::config::EvalConfig;
use crate::error::EvalError;
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// Which clock publication and scoring follow.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Timeline {
    /// The sensor's own CPI cadence: every record scored at its CPI time.
    #[default]
    Sensor,
    /// A wall clock (recorded or dilated) with a TTL track store and polls.
    Wall,
}

/// Which detections each target's own tracker is fed (a replay on the sensor
/// timeline only; `off` runs the scenario's tracker on every detection).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Oracle {
    /// No oracle: the run's tracker on every detection.
    #[default]
    Off,
    /// The detection the one-to-one availability assignment gives the target.
    Own,
    /// The target's nearest gating detection, even when another target shares it.
    Nearest,
}

impl std::fmt::Display for Oracle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Oracle::Off => "off",
            Oracle::Own => "own",
            Oracle::Nearest => "nearest",
        })
    }
}

/// The evaluation settings in force: the `[eval]` section after overrides.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalSettings {
    /// Sensor or wall timeline (`eval.timeline`).
    pub timeline: Timeline,
    /// Wall timeline only: sensor time x this factor instead of the recorded
    /// `wall_s` (`eval.dilation`).
    pub dilation: Option<f64>,
    /// Track-store TTL on the wall clock, s (`eval.ttl_s`).
    pub ttl_s: f64,
    /// Metric poll period on the wall clock, s (`eval.poll_s`).
    pub poll_s: f64,
    /// Scoring constants (`eval.scoring_gate_m`, `eval.gospa.c_m`, ...).
    pub eval: EvalConfig,
    /// Sensor timeline only: one tracker per target fed by the truth (`eval.oracle`).
    #[serde(default)]
    pub oracle: Oracle,
}

impl Default for EvalSettings {
    /// The paper's scoring on the sensor timeline, TTL 5 s, polls every 1 s, no oracle.
    fn default() -> Self {
        EvalSettings {
            timeline: Timeline::Sensor,
            dilation: None,
            ttl_s: 5.0,
            poll_s: 1.0,
            eval: EvalConfig::default(),
            oracle: Oracle::Off,
        }
    }
}

fn setting(key: &str, message: impl Into<String>) -> EvalError {
    EvalError::Config {
        field: format!("eval.{key}"),
        message: message.into(),
    }
}

fn positive(key: &str, v: &Value) -> Result<f64, EvalError> {
    let x = v
        .as_f64()
        .ok_or_else(|| setting(key, format!("expected a number, got {v}")))?;
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(setting(
            key,
            format!("must be positive and finite, got {x}"),
        ))
    }
}

fn choice<T: serde::de::DeserializeOwned>(
    key: &str,
    v: &Value,
    expected: &str,
) -> Result<T, EvalError> {
    serde_json::from_value(v.clone()).map_err(|_| {
        let got = v
            .as_str()
            .map(str::to_string)
            .unwrap_or_else(|| v.to_string());
        setting(key, format!("expected {expected}, got `{got}`"))
    })
}

impl EvalSettings {
    /// Set one key (dotted, without the `eval.` prefix: `timeline`,
    /// `gospa.c_m`, ...). Scoring fields go through [`EvalConfig`]'s own
    /// deserializer, so unknown fields and wrong types are refused, named.
    /// Cross-field checks are [`EvalSettings::check`]'s.
    pub fn set(&mut self, key: &str, value: &Value) -> Result<(), EvalError> {
        match key {
            "timeline" => self.timeline = choice(key, value, "`sensor` or `wall`")?,
            "dilation" => self.dilation = Some(positive(key, value)?),
            "ttl_s" => self.ttl_s = positive(key, value)?,
            "poll_s" => self.poll_s = positive(key, value)?,
            "oracle" => self.oracle = choice(key, value, "`off`, `own` or `nearest`")?,
            _ => self.eval = set_config_field(&self.eval, key, value)?,
        }
        Ok(())
    }

    /// Settings from a section's table (nested tables such as `gospa` walked
    /// to their leaves), each leaf set in key order through [`EvalSettings::set`].
    pub fn from_section(section: &serde_json::Map<String, Value>) -> Result<Self, EvalError> {
        let mut out = EvalSettings::default();
        let mut leaves = Vec::new();
        flatten("", section, &mut leaves);
        for (k, v) in &leaves {
            out.set(k, v)?;
        }
        out.check()?;
        Ok(out)
    }

    /// Check the settings together; errors name the field.
    pub fn check(&self) -> Result<(), EvalError> {
        for (field, v) in [("ttl_s", self.ttl_s), ("poll_s", self.poll_s)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(setting(
                    field,
                    format!("must be positive and finite, got {v}"),
                ));
            }
        }
        if self.oracle != Oracle::Off && self.timeline == Timeline::Wall {
            return Err(setting(
                "oracle",
                "the oracle replays the sensor timeline only (drop the wall timeline)",
            ));
        }
        if let Some(x) = self.dilation {
            if self.timeline == Timeline::Sensor {
                return Err(setting(
                    "dilation",
                    "a dilation applies to the wall timeline only (set the wall timeline)",
                ));
            }
            if !(x.is_finite() && x > 0.0) {
                return Err(setting(
                    "dilation",
                    format!("must be positive and finite, got {x}"),
                ));
            }
        }
        self.eval.validate().map_err(|e| match e {
            EvalError::Config { field, message } => setting(&field, message),
            other => other,
        })
    }
}

/// Leaves of a nested table as `(dotted key, value)`, in key order. A table
/// is walked only where the default settings hold a table (`gospa`), so a
/// table given for a plain field reaches [`EvalSettings::set`] and is refused.
fn flatten(prefix: &str, t: &serde_json::Map<String, Value>, out: &mut Vec<(String, Value)>) {
    for (k, v) in t {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            Value::Object(inner) if key == "gospa" => flatten(&key, inner, out),
            _ => out.push((key, v.clone())),
        }
    }
}

/// Set one dotted field of an `EvalConfig` through its JSON form.
fn set_config_field(cfg: &EvalConfig, key: &str, value: &Value) -> Result<EvalConfig, EvalError> {
    let err = |m: String| setting(key, m);
    let mut root = serde_json::to_value(cfg).map_err(|e| err(e.to_string()))?;
    let mut cur = &mut root;
    for p in key.split('.') {
        let obj = cur
            .as_object_mut()
            .ok_or_else(|| err(format!("`{p}` goes below a value that is not a table")))?;
        if !obj.contains_key(p) {
            return Err(err(format!(
                "unknown key `{p}`; eval keys are timeline, dilation, ttl_s, poll_s, oracle and \
                 the EvalConfig fields (docs/metrics.md)"
            )));
        }
        cur = obj.entry(p.to_string()).or_insert(Value::Null);
    }
    *cur = value.clone();
    serde_json::from_value(root).map_err(|e| err(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn set_all(pairs: &[(&str, Value)]) -> Result<EvalSettings, EvalError> {
        let mut st = EvalSettings::default();
        for (k, v) in pairs {
            st.set(k, v)?;
        }
        st.check()?;
        Ok(st)
    }

    #[test]
    fn keys_set_their_fields_and_bad_ones_are_named() {
        let st = set_all(&[
            ("timeline", json!("wall")),
            ("dilation", json!(17)),
            ("scoring_gate_m", json!(10)),
            ("gospa.c_m", json!(30.0)),
            ("distance", json!("3d")),
        ])
        .unwrap();
        assert_eq!(st.timeline, Timeline::Wall);
        assert_eq!(st.dilation, Some(17.0));
        assert_eq!(st.eval.scoring_gate_m, 10.0);
        assert_eq!(st.eval.gospa.c_m, 30.0);
        assert_eq!(st.eval.distance, crate::DistanceMode::ThreeD);
        let e = |pairs: &[(&str, Value)]| set_all(pairs).unwrap_err().to_string();
        assert!(e(&[("radius", json!(1))]).contains("eval.radius"));
        let d = e(&[("dilation", json!(17))]);
        assert!(d.contains("eval.dilation") && d.contains("wall"), "{d}");
        assert!(e(&[("scoring_gate_m", json!(-1))]).contains("eval.scoring_gate_m"));
        assert_eq!(
            set_all(&[("oracle", json!("nearest"))]).unwrap().oracle,
            Oracle::Nearest
        );
        let o = e(&[("oracle", json!("truth"))]);
        assert!(o.contains("eval.oracle") && o.contains("`truth`"), "{o}");
        let w = e(&[("timeline", json!("wall")), ("oracle", json!("own"))]);
        assert!(w.contains("eval.oracle") && w.contains("sensor"), "{w}");
    }

    #[test]
    fn a_section_walks_nested_tables_and_names_the_leaf() {
        let t = json!({"gospa": {"c_m": 25.0}, "oracle": "own", "ttl_s": 3});
        let st = EvalSettings::from_section(t.as_object().unwrap()).unwrap();
        assert_eq!(
            (st.eval.gospa.c_m, st.oracle, st.ttl_s),
            (25.0, Oracle::Own, 3.0)
        );
        let bad = json!({"gospa": {"radius": 1.0}});
        let e = EvalSettings::from_section(bad.as_object().unwrap()).unwrap_err();
        assert!(e.to_string().contains("eval.gospa.radius"), "{e}");
        let bad = json!({"gospa": {"p": 0.5}});
        let e = EvalSettings::from_section(bad.as_object().unwrap()).unwrap_err();
        assert!(e.to_string().contains("eval.gospa.p"), "{e}");
        assert_eq!(
            EvalSettings::from_section(&serde_json::Map::new()).unwrap(),
            EvalSettings::default()
        );
    }
}
