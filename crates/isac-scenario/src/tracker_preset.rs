//! `tracker.preset`: the named preset is the base every other `[tracker]`
//! key overrides. Applied to the TOML tree after the `--set` overrides and
//! before deserialization, so a preset's values are checked like keys
//! written in the file and the run manifest records every resolved value.

use crate::error::ScenarioError;
use isac_tracker::{TrackerConfig, TrackerPreset};
use toml::{Table, Value};

/// Replace `root.tracker` by the named preset's full table with the keys
/// given in `root.tracker` laid over it. No `preset` key: the default
/// preset, which is `TrackerConfig::default()` (nothing to lay under).
pub fn apply_preset(root: &mut Table, file: &str) -> Result<(), ScenarioError> {
    let Some(Value::Table(given)) = root.get("tracker") else {
        return Ok(());
    };
    let Some(name) = given.get("preset") else {
        return Ok(());
    };
    let field_err = |message: String| ScenarioError::Field {
        file: file.to_string(),
        field: "tracker.preset".into(),
        message,
    };
    let preset: TrackerPreset = name
        .clone()
        .try_into()
        .map_err(|e: toml::de::Error| field_err(e.message().to_string()))?;
    let base = Value::try_from(TrackerConfig::preset(preset))
        .map_err(|e| field_err(format!("cannot tabulate the preset: {e}")))?;
    let Value::Table(mut merged) = base else {
        return Err(field_err("the preset is not a table".into()));
    };
    for (k, v) in given {
        merged.insert(k.clone(), v.clone());
    }
    root.insert("tracker".into(), Value::Table(merged));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use isac_tracker::AssociationKind;

    fn tracker(text: &str) -> Result<TrackerConfig, String> {
        let mut t: Table = text.parse().unwrap();
        apply_preset(&mut t, "x.toml").map_err(|e| e.to_string())?;
        t.get("tracker")
            .cloned()
            .unwrap_or(Value::Table(Table::new()))
            .try_into()
            .map_err(|e: toml::de::Error| e.to_string())
    }

    #[test]
    fn paper_preset_then_keys_override_it() {
        assert_eq!(
            tracker("[tracker]\npreset = \"paper\"\n").unwrap(),
            TrackerConfig::paper()
        );
        let p = tracker("[tracker]\npreset = \"paper\"\nassociation = \"jpda\"\n").unwrap();
        assert_eq!(p.association, AssociationKind::Jpda);
        assert_eq!(
            p.sigma_azimuth_deg,
            TrackerConfig::paper().sigma_azimuth_deg
        );
        assert_eq!(tracker("[tracker]\n").unwrap(), TrackerConfig::default());
        assert_eq!(
            tracker("[tracker]\npreset = \"default\"\n").unwrap(),
            TrackerConfig::default()
        );
        let e = tracker("[tracker]\npreset = \"best\"\n").unwrap_err();
        assert!(e.contains("tracker.preset"), "{e}");
    }
}
