//! `tracker.preset` and the deprecated flat keys. The named preset is the
//! base every other `[tracker]` key overrides. Applied to the TOML tree
//! after the `--set` overrides and before deserialization, so a preset's
//! values are checked like keys written in the file and the run manifest
//! records every resolved value.
//!
//! The kind-tagged groups (`association`, `confirmer`, `noise`) merge key
//! by key while their `kind` stays the preset's; a group whose `kind`
//! changes starts from that kind's own defaults. An old flat key
//! (`isac_tracker::LEGACY_KEYS`, e.g. `jpda_fallback`) is moved to its
//! group (`association.fallback`) and named in a [`Deprecation`]; one the
//! resolved kind has no use for is dropped with a note saying so.

use crate::error::ScenarioError;
use isac_tracker::{Deprecation, LegacyKey, TrackerConfig, TrackerPreset};
use toml::{Table, Value};

/// Replace `root.tracker` by the named preset's full table (the default
/// preset when none is named) with the keys given in `root.tracker` laid
/// over it, old flat keys moved into their groups. Returns one note per
/// deprecated key used (each also logged).
pub fn apply_preset(root: &mut Table, file: &str) -> Result<Vec<Deprecation>, ScenarioError> {
    let Some(Value::Table(given)) = root.get("tracker") else {
        return Ok(Vec::new());
    };
    let field_err = |field: &str, message: String| ScenarioError::Field {
        file: file.to_string(),
        field: field.into(),
        message,
    };
    let preset: TrackerPreset = match given.get("preset") {
        Some(name) => name
            .clone()
            .try_into()
            .map_err(|e: toml::de::Error| field_err("tracker.preset", e.message().to_string()))?,
        None => TrackerPreset::Default,
    };
    let base = Value::try_from(TrackerConfig::preset(preset))
        .map_err(|e| field_err("tracker.preset", format!("cannot tabulate the preset: {e}")))?;
    let Value::Table(mut merged) = base else {
        return Err(field_err(
            "tracker.preset",
            "the preset is not a table".into(),
        ));
    };
    // Sort the given keys: new group tables, old kind selectors, old
    // parameters, everything else.
    let mut groups: Table = Table::new();
    let mut old_kinds: Vec<(&'static LegacyKey, Value)> = Vec::new();
    let mut old_params: Vec<(&'static LegacyKey, Value)> = Vec::new();
    for (k, v) in given {
        let legacy = LegacyKey::find(k).filter(|_| !(k == "association" && v.is_table()));
        match legacy {
            Some(l) if l.kind.is_none() => old_kinds.push((l, v.clone())),
            Some(l) => old_params.push((l, v.clone())),
            None if isac_tracker::legacy::GROUPS.contains(&k.as_str()) => {
                groups.insert(k.clone(), v.clone());
            }
            None => {
                merged.insert(k.clone(), v.clone());
            }
        }
    }
    let mut notes = Vec::new();
    for group in isac_tracker::legacy::GROUPS {
        let user = match groups.get(*group) {
            Some(Value::Table(t)) => t.clone(),
            Some(_) => {
                return Err(field_err(
                    &format!("tracker.{group}"),
                    "must be a table with a `kind`, e.g. { kind = \"...\" }".into(),
                ))
            }
            None => Table::new(),
        };
        let old_kind = old_kinds.iter().find(|(l, _)| l.group == *group);
        if let (Some((l, _)), Some(_)) = (old_kind, user.get("kind")) {
            return Err(field_err(
                &l.old_path(),
                format!("deprecated; it conflicts with {} also given", l.new_path()),
            ));
        }
        let mut kind_value = user.get("kind").cloned();
        if let Some((l, v)) = old_kind {
            kind_value = Some(renamed_kind(l, v, file)?);
            notes.push(Deprecation {
                old: l.old_path(),
                new: l.new_path(),
                ignored: None,
            });
        }
        let Some(Value::Table(preset_group)) = merged.get(*group).cloned() else {
            return Err(field_err(
                &format!("tracker.{group}"),
                "the preset has no such group".into(),
            ));
        };
        let mut out = match &kind_value {
            Some(k) if Some(k) != preset_group.get("kind") => {
                Table::from_iter([("kind".to_string(), k.clone())])
            }
            _ => preset_group.clone(),
        };
        for (k, v) in &user {
            out.insert(k.clone(), v.clone());
        }
        if let Some(k) = kind_value {
            out.insert("kind".into(), k);
        }
        let final_kind = out.get("kind").and_then(Value::as_str).map(str::to_string);
        for (l, v) in old_params.iter().filter(|(l, _)| l.group == *group) {
            if user.contains_key(l.key) {
                return Err(field_err(
                    &l.old_path(),
                    format!("deprecated; it conflicts with {} also given", l.new_path()),
                ));
            }
            let ignored = (final_kind.as_deref() != l.kind).then(|| {
                format!(
                    "tracker.{group}.kind is {}, which has no `{}`",
                    final_kind.as_deref().unwrap_or("unset"),
                    l.key
                )
            });
            if ignored.is_none() {
                out.insert(l.key.into(), v.clone());
            }
            notes.push(Deprecation {
                old: l.old_path(),
                new: l.new_path(),
                ignored,
            });
        }
        merged.insert(group.to_string(), Value::Table(out));
    }
    for n in &notes {
        n.warn();
    }
    root.insert("tracker".into(), Value::Table(merged));
    Ok(notes)
}

/// An old kind selector's value in the new spelling (`birth_model =
/// "inhibition"` is `confirmer.kind = "m_of_n"`).
fn renamed_kind(l: &LegacyKey, v: &Value, file: &str) -> Result<Value, ScenarioError> {
    if l.values.is_empty() {
        return Ok(v.clone());
    }
    let allowed: Vec<&str> = l.values.iter().map(|(o, _)| *o).collect();
    let name = v.as_str().unwrap_or_default();
    match l.values.iter().find(|(o, _)| *o == name) {
        Some((_, new)) => Ok(Value::String((*new).to_string())),
        None => Err(ScenarioError::Field {
            file: file.to_string(),
            field: l.old_path(),
            message: format!("unknown value {v}, expected one of {}", allowed.join(", ")),
        }),
    }
}

/// An error on a key that was written in its old spelling names the old
/// key, with the new one in the message.
pub fn name_as_written(e: ScenarioError, notes: &[Deprecation]) -> ScenarioError {
    match e {
        ScenarioError::Field {
            file,
            field,
            message,
        } => match notes.iter().find(|n| n.new == field) {
            Some(n) => ScenarioError::Field {
                file,
                field: n.old.clone(),
                message: format!("{message} ({} is deprecated: {})", n.old, n.new),
            },
            None => ScenarioError::Field {
                file,
                field,
                message,
            },
        },
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use isac_tracker::{
        AssociationConfig, AssociationKind, ConfirmerConfig, JpdaFallback, JpdaSettings,
        MOfNSettings, NoiseConfig,
    };

    fn tracker_notes(text: &str) -> Result<(TrackerConfig, Vec<Deprecation>), String> {
        let mut t: Table = text.parse().unwrap();
        let notes = apply_preset(&mut t, "x.toml").map_err(|e| e.to_string())?;
        let cfg = t
            .get("tracker")
            .cloned()
            .unwrap_or(Value::Table(Table::new()))
            .try_into()
            .map_err(|e: toml::de::Error| e.to_string())?;
        Ok((cfg, notes))
    }

    fn tracker(text: &str) -> Result<TrackerConfig, String> {
        tracker_notes(text).map(|(c, _)| c)
    }

    #[test]
    fn paper_preset_then_keys_override_it() {
        assert_eq!(
            tracker("[tracker]\npreset = \"paper\"\n").unwrap(),
            TrackerConfig::paper()
        );
        let p =
            tracker("[tracker]\npreset = \"paper\"\nassociation = { kind = \"jpda\" }\n").unwrap();
        assert_eq!(p.association.kind(), AssociationKind::Jpda);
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

    /// Old flat keys and their new spelling give the same configuration,
    /// each old key named once.
    #[test]
    fn old_and_new_keys_give_the_same_config() {
        let pairs = [
            (
                "preset = \"paper\"\nassociation = \"jpda\"\njpda_max_events = 7\njpda_fallback = \"lbp\"",
                "preset = \"paper\"\nassociation = { kind = \"jpda\", max_events = 7, fallback = \"lbp\" }",
            ),
            // The MHT keeps one state per branch: the default's IMM is refused.
            (
                "motion = \"cv\"\nassociation = \"mht\"\nmht_scans = 2\nmht_max_branches = 4\nmht_max_search_nodes = 99",
                "motion = \"cv\"\nassociation = { kind = \"mht\", scans = 2, max_branches = 4, max_search_nodes = 99 }",
            ),
            (
                "birth_model = \"inhibition\"\nconfirm_m = 2\nconfirm_n = 3",
                "confirmer = { kind = \"m_of_n\", m = 2, n = 3 }",
            ),
            (
                "survival_probability = 0.95\nbirth_existence = 0.2\nbirth_min_existence = 0.02\nconfirm_existence = 0.8\ndelete_existence = 0.1",
                "confirmer = { survival_probability = 0.95, birth_existence = 0.2, birth_min_existence = 0.02, confirm_existence = 0.8, delete_existence = 0.1 }",
            ),
            (
                "preset = \"paper\"\nnoise_model = \"sensor\"\nsensor_crb_scale = 0.5\nsensor_floor_scale = 2.0",
                "preset = \"paper\"\nnoise = { kind = \"sensor\", crb_scale = 0.5, floor_scale = 2.0 }",
            ),
            ("jpda_fallback = \"pda\"", "association = { fallback = \"pda\" }"),
        ];
        for (old, new) in pairs {
            let (a, notes) = tracker_notes(&format!("[tracker]\n{old}\n")).unwrap();
            let (b, none) = tracker_notes(&format!("[tracker]\n{new}\n")).unwrap();
            assert_eq!(a, b, "{old}");
            assert!(none.is_empty(), "{new}: {none:?}");
            let written = old
                .lines()
                .filter(|l| !l.starts_with("preset") && !l.starts_with("motion"))
                .count();
            assert_eq!(notes.len(), written, "{old}: {notes:?}");
            assert!(notes.iter().all(|n| n.ignored.is_none()), "{notes:?}");
            assert!(a.validate().is_ok(), "{old}");
        }
        let (a, _) = tracker_notes("[tracker]\nassociation = \"jpda\"\n").unwrap();
        assert_eq!(
            a.association,
            AssociationConfig::Jpda(JpdaSettings {
                max_events: 50_000,
                fallback: JpdaFallback::Lbp,
            }),
            "same kind as the preset: its settings kept"
        );
        let (p, _) =
            tracker_notes("[tracker]\npreset = \"paper\"\nbirth_model = \"existence\"\n").unwrap();
        // A kind change starts from the kind's defaults (the default
        // preset's own existence settings differ from them).
        assert_eq!(
            p.confirmer,
            ConfirmerConfig::Existence(isac_tracker::ExistenceSettings::default())
        );
        let (d, _) = tracker_notes("[tracker]\nnoise_model = \"constant\"\n").unwrap();
        assert_eq!(d.noise, TrackerConfig::paper().noise);
        let (m, _) = tracker_notes("[tracker]\nbirth_model = \"inhibition\"\n").unwrap();
        assert_eq!(
            m.confirmer,
            ConfirmerConfig::MOfN(MOfNSettings { m: 4, n: 5 })
        );
        assert!(matches!(m.noise, NoiseConfig::Sensor(_)));
    }

    #[test]
    fn an_old_key_the_kind_has_no_use_for_is_dropped_with_a_note() {
        let (c, notes) =
            tracker_notes("[tracker]\npreset = \"paper\"\njpda_fallback = \"lbp\"\n").unwrap();
        assert_eq!(c, TrackerConfig::paper());
        assert_eq!(notes.len(), 1);
        assert_eq!(notes[0].old, "tracker.jpda_fallback");
        assert_eq!(notes[0].new, "tracker.association.fallback");
        let why = notes[0].ignored.as_deref().unwrap();
        assert!(why.contains("pda"), "{why}");
        assert!(notes[0]
            .to_string()
            .contains("tracker.association.fallback"));
    }

    #[test]
    fn bad_kinds_and_conflicts_name_the_field() {
        let e = tracker("[tracker]\nassociation = { kind = \"hungarian\" }\n").unwrap_err();
        assert!(
            e.contains("hungarian") && e.contains("jpda") && e.contains("mht"),
            "{e}"
        );
        let e = tracker("[tracker]\nconfirmer = { kind = \"often\" }\n").unwrap_err();
        assert!(e.contains("m_of_n") && e.contains("existence"), "{e}");
        let e = tracker("[tracker]\nbirth_model = \"often\"\n").unwrap_err();
        assert!(
            e.contains("tracker.birth_model") && e.contains("inhibition"),
            "{e}"
        );
        let e = tracker("[tracker]\nassociation = \"pda\"\nassociation_x = 1\n").unwrap_err();
        assert!(e.contains("association_x"), "{e}");
        let e = tracker(
            "[tracker]\njpda_fallback = \"pda\"\nassociation = { kind = \"jpda\", fallback = \"lbp\" }\n",
        )
        .unwrap_err();
        assert!(
            e.contains("tracker.jpda_fallback") && e.contains("tracker.association.fallback"),
            "{e}"
        );
        let e = tracker("[tracker]\nnoise_model = \"sensor\"\nnoise = { kind = \"constant\" }\n")
            .unwrap_err();
        assert!(e.contains("tracker.noise_model"), "{e}");
        let e =
            tracker("[tracker]\nassociation = { kind = \"pda\", max_events = 3 }\n").unwrap_err();
        assert!(e.contains("max_events"), "{e}");
    }
}
