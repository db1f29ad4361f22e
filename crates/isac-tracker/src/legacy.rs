//! The flat `[tracker]` keys of earlier versions, still read and named as
//! deprecated: each maps to a key of a kind-tagged group
//! ([`crate::groups`]). The scenario reader rewrites a table that uses
//! them (`isac_scenario::tracker_preset`) and hands the notes back.

use serde::Serialize;

/// One old key and where it lives now.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LegacyKey {
    /// The old flat key, relative to `[tracker]`.
    pub old: &'static str,
    /// The group it moved into (`association`, `confirmer`, `noise`).
    pub group: &'static str,
    /// Its key inside the group (`kind` for the old kind selectors).
    pub key: &'static str,
    /// The group kind the key belongs to (`None`: the kind selector itself).
    pub kind: Option<&'static str>,
    /// Old value -> new value of a kind selector whose names changed
    /// (empty: the value carries over).
    pub values: &'static [(&'static str, &'static str)],
}

const fn param(
    old: &'static str,
    group: &'static str,
    key: &'static str,
    kind: &'static str,
) -> LegacyKey {
    LegacyKey {
        old,
        group,
        key,
        kind: Some(kind),
        values: &[],
    }
}

/// Every old flat key.
pub const LEGACY_KEYS: &[LegacyKey] = &[
    LegacyKey {
        old: "association",
        group: "association",
        key: "kind",
        kind: None,
        values: &[],
    },
    param("jpda_max_events", "association", "max_events", "jpda"),
    param("jpda_fallback", "association", "fallback", "jpda"),
    param("mht_scans", "association", "scans", "mht"),
    param("mht_max_branches", "association", "max_branches", "mht"),
    param(
        "mht_max_search_nodes",
        "association",
        "max_search_nodes",
        "mht",
    ),
    LegacyKey {
        old: "birth_model",
        group: "confirmer",
        key: "kind",
        kind: None,
        values: &[("inhibition", "m_of_n"), ("existence", "existence")],
    },
    param("confirm_m", "confirmer", "m", "m_of_n"),
    param("confirm_n", "confirmer", "n", "m_of_n"),
    param(
        "survival_probability",
        "confirmer",
        "survival_probability",
        "existence",
    ),
    param(
        "birth_existence",
        "confirmer",
        "birth_existence",
        "existence",
    ),
    param(
        "birth_min_existence",
        "confirmer",
        "birth_min_existence",
        "existence",
    ),
    param(
        "confirm_existence",
        "confirmer",
        "confirm_existence",
        "existence",
    ),
    param(
        "delete_existence",
        "confirmer",
        "delete_existence",
        "existence",
    ),
    LegacyKey {
        old: "noise_model",
        group: "noise",
        key: "kind",
        kind: None,
        values: &[],
    },
    param("sensor_crb_scale", "noise", "crb_scale", "sensor"),
    param("sensor_floor_scale", "noise", "floor_scale", "sensor"),
];

/// The groups the old keys moved into.
pub const GROUPS: &[&str] = &["association", "confirmer", "noise"];

impl LegacyKey {
    /// The old key as written in a scenario: `tracker.<old>`.
    pub fn old_path(&self) -> String {
        format!("tracker.{}", self.old)
    }

    /// Its new spelling: `tracker.<group>.<key>`.
    pub fn new_path(&self) -> String {
        format!("tracker.{}.{}", self.group, self.key)
    }

    /// The old key named `name` (relative to `[tracker]`), if it is one. A
    /// table at `association` is the new spelling, so the caller decides by
    /// the value's type for that key.
    pub fn find(name: &str) -> Option<&'static LegacyKey> {
        LEGACY_KEYS.iter().find(|k| k.old == name)
    }
}

/// One use of a deprecated key, for the caller to show.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Deprecation {
    /// The key as written, e.g. `tracker.jpda_fallback`.
    pub old: String,
    /// Its new spelling, e.g. `tracker.association.fallback`.
    pub new: String,
    /// Set when the value had no effect and was dropped (the group's kind
    /// has no such key), saying why.
    pub ignored: Option<String>,
}

impl Deprecation {
    /// Log the note (`tracing::warn`).
    pub fn warn(&self) {
        match &self.ignored {
            None => {
                tracing::warn!(old = %self.old, new = %self.new, "deprecated tracker key; write {} instead", self.new)
            }
            Some(why) => {
                tracing::warn!(old = %self.old, new = %self.new, "deprecated tracker key ignored: {why}")
            }
        }
    }
}

impl std::fmt::Display for Deprecation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "`{}` is deprecated, write `{}`", self.old, self.new)?;
        if let Some(why) = &self.ignored {
            write!(f, " (ignored: {why})")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_old_key_maps_once_into_a_group() {
        let mut seen = std::collections::HashSet::new();
        for k in LEGACY_KEYS {
            assert!(seen.insert(k.old), "{} twice", k.old);
            assert!(GROUPS.contains(&k.group), "{}", k.group);
            assert_eq!(k.kind.is_none(), k.key == "kind", "{}", k.old);
        }
        let f = LegacyKey::find("jpda_fallback").unwrap();
        assert_eq!(
            (f.old_path(), f.new_path()),
            (
                "tracker.jpda_fallback".to_string(),
                "tracker.association.fallback".to_string()
            )
        );
        assert!(LegacyKey::find("gate").is_none());
    }
}
