//! The kind-tagged groups of `[tracker]`: each picks one implementation of
//! a role and holds only that implementation's settings, written as a TOML
//! table whose `kind` names the part, e.g.
//! `association = { kind = "jpda", max_events = 50000, fallback = "lbp" }`.
//! A key a group's kind does not have is refused; a key it leaves out takes
//! the value below (the shared base of both presets).

use crate::kinds::{AssociationKind, BirthModel, JpdaFallback, NoiseModel, MAX_MHT_SCANS};
use isac_types::FieldError;
use serde::{Deserialize, Serialize};

/// `tracker.association`: the data associator and its settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum AssociationConfig {
    /// Probabilistic data association per track (the paper's).
    Pda(NoSettings),
    /// Joint PDA over clusters of tracks sharing detections.
    Jpda(JpdaSettings),
    /// Global nearest neighbour (Hungarian).
    Gnn(NoSettings),
    /// Track-oriented multiple hypothesis tracking with N-scan pruning.
    Mht(MhtSettings),
}

/// A part with no settings of its own (only `kind` may be written).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoSettings {}

/// `association = { kind = "jpda", ... }`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct JpdaSettings {
    /// Work budget per cluster, in edges of the exact hypothesis net
    /// (bounded before it is built; an enumeration of `E` joint events has
    /// at least `E` edges); past it the cluster uses `fallback` (counted as
    /// inexact), >= 1.
    pub max_events: usize,
    /// What a cluster over `max_events` uses (`pda` or `lbp`).
    pub fallback: JpdaFallback,
}

impl Default for JpdaSettings {
    fn default() -> Self {
        JpdaSettings {
            max_events: 50_000,
            fallback: JpdaFallback::Pda,
        }
    }
}

/// `association = { kind = "mht", ... }`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MhtSettings {
    /// N of N-scan pruning, the scans an assignment stays open (1 = decided
    /// at once, GNN's assignment), in 1..=[`crate::config::MAX_MHT_SCANS`].
    pub scans: usize,
    /// Branches (track hypotheses) kept per track after each scan's
    /// expansion, >= 1; counted in `mht_branch_limited` when it binds.
    pub max_branches: usize,
    /// Children visited per cluster by the search for the best global
    /// hypothesis, >= 1; counted in `mht_search_limited` when it binds.
    pub max_search_nodes: usize,
}

impl Default for MhtSettings {
    fn default() -> Self {
        MhtSettings {
            scans: 3,
            max_branches: 12,
            max_search_nodes: 100_000,
        }
    }
}

impl AssociationConfig {
    /// The part's kind.
    pub fn kind(&self) -> AssociationKind {
        match self {
            AssociationConfig::Pda(_) => AssociationKind::Pda,
            AssociationConfig::Jpda(_) => AssociationKind::Jpda,
            AssociationConfig::Gnn(_) => AssociationKind::Gnn,
            AssociationConfig::Mht(_) => AssociationKind::Mht,
        }
    }

    /// `kind` with its default settings.
    pub fn of_kind(kind: AssociationKind) -> Self {
        match kind {
            AssociationKind::Pda => AssociationConfig::Pda(NoSettings {}),
            AssociationKind::Jpda => AssociationConfig::Jpda(JpdaSettings::default()),
            AssociationKind::Gnn => AssociationConfig::Gnn(NoSettings {}),
            AssociationKind::Mht => AssociationConfig::Mht(MhtSettings::default()),
        }
    }
}

impl PartialEq<AssociationKind> for AssociationConfig {
    fn eq(&self, other: &AssociationKind) -> bool {
        self.kind() == *other
    }
}

/// `tracker.confirmer`: how a tentative track is confirmed, with the
/// settings of the track-existence model when that is the confirmer (the
/// existence also weights births and decides deletion).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ConfirmerConfig {
    /// The paper's: M hits in the last N CPIs; births inhibited near live
    /// tracks, deletion on misses.
    MOfN(MOfNSettings),
    /// JIPDA-style existence probability per track.
    Existence(ExistenceSettings),
}

/// `confirmer = { kind = "m_of_n", m, n }`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MOfNSettings {
    /// Hits required ...
    pub m: usize,
    /// ... in the last `n` CPIs.
    pub n: usize,
}

impl Default for MOfNSettings {
    fn default() -> Self {
        MOfNSettings { m: 4, n: 5 }
    }
}

/// Upper bound of `confirmer.delete_after_expected_misses` (a longer run
/// of expected misses is the coast-bridging horizon's business).
pub const MAX_EXPECTED_MISSES: usize = 100;

/// `confirmer = { kind = "existence", ... }`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExistenceSettings {
    /// Probability a target survives one CPI.
    pub survival_probability: f64,
    /// Prior existence of a birth from a detection no track explains.
    pub birth_existence: f64,
    /// No birth whose weighted existence would fall below this.
    pub birth_min_existence: f64,
    /// A tentative track is confirmed when its existence reaches this.
    pub confirm_existence: f64,
    /// A track is deleted when its existence falls below this.
    pub delete_existence: f64,
    /// A confirmed track whose existence falls below this is withheld from
    /// publication (not reported, not exported) while it coasts, and comes
    /// back under its identifier when a hit raises it again; 0 = every
    /// confirmed track is published until deleted.
    pub publish_existence: f64,
    /// The detection probability a miss is weighed with in the existence
    /// update: `off` = the notch- and resolution-aware `P_D P_G P_out P_res`
    /// of the hypothesis weights; `curve` = the track's own expected
    /// `P_D(snr) P_G P_out P_res` from the detector's Pd(S/N) curve at the
    /// track's echo-strength estimate, and 0 while the track is blind (its
    /// predicted range rate in the notch, or more likely merged than not),
    /// so only misses the detector should not have had lower existence
    /// ([`crate::hypothesis::expected_pd`]). The association's weights are
    /// unchanged.
    pub expected_pd: ExpectedPd,
    /// `expected_pd = "learned"`: weight of each visible CPI's outcome (hit
    /// 1, miss 0, times the track's probability of being visible) in the
    /// track's running detection-rate estimate, in (0, 1].
    pub expected_pd_weight: f64,
    /// Delete a confirmed track after this many consecutive misses each
    /// with an expected detection probability of at least 1/2 (needs
    /// `expected_pd = "curve"`; the coast-bridging horizon does not hold
    /// it); 0 = off.
    pub delete_after_expected_misses: usize,
}

/// `confirmer.expected_pd`: which detection probability a miss lowers
/// existence with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ExpectedPd {
    /// The hypothesis weights' `P_D P_G P_out P_res` (the constant `pd` key).
    #[default]
    Off,
    /// The detector's Pd(S/N) curve at the track's echo strength, 0 while blind.
    Curve,
    /// The track's own running detection rate over the CPIs it was visible
    /// in (started at the curve's value at its birth S/N), 0 while blind.
    Learned,
}

impl Default for ExistenceSettings {
    fn default() -> Self {
        ExistenceSettings {
            survival_probability: 0.99,
            birth_existence: 0.1,
            birth_min_existence: 0.01,
            confirm_existence: 0.9,
            delete_existence: 0.05,
            publish_existence: 0.0,
            expected_pd: ExpectedPd::Off,
            expected_pd_weight: 0.1,
            delete_after_expected_misses: 0,
        }
    }
}

impl ConfirmerConfig {
    /// The birth model the confirmer implies.
    pub fn birth_model(&self) -> BirthModel {
        match self {
            ConfirmerConfig::MOfN(_) => BirthModel::Inhibition,
            ConfirmerConfig::Existence(_) => BirthModel::Existence,
        }
    }

    /// The existence model's settings (`None` = M-of-N).
    pub fn existence(&self) -> Option<&ExistenceSettings> {
        match self {
            ConfirmerConfig::Existence(e) => Some(e),
            ConfirmerConfig::MOfN(_) => None,
        }
    }
}

/// `tracker.noise`: where each detection's measurement covariance comes from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum NoiseConfig {
    /// One constant `R` from `sigma_*` (the paper's).
    Constant(NoSettings),
    /// Per detection from the report (see [`crate::noise`]).
    Sensor(SensorSettings),
}

/// `noise = { kind = "sensor", ... }`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorSettings {
    /// Multiplier of the Cramer-Rao-type term (1 = the bound of an
    /// unwindowed transform; >1 for the Hann windows' wider main lobe and
    /// any interpolation loss).
    pub crb_scale: f64,
    /// Multiplier of the detector's characterized residual sigmas used as
    /// the floor (1 = as reported).
    pub floor_scale: f64,
}

impl Default for SensorSettings {
    fn default() -> Self {
        SensorSettings {
            crb_scale: 1.0,
            floor_scale: 1.0,
        }
    }
}

impl NoiseConfig {
    /// The model's kind.
    pub fn kind(&self) -> NoiseModel {
        match self {
            NoiseConfig::Constant(_) => NoiseModel::Constant,
            NoiseConfig::Sensor(_) => NoiseModel::Sensor,
        }
    }
}

impl AssociationConfig {
    /// Check the kind's settings; the key is `association.<name>`.
    pub fn validate(&self) -> Result<(), FieldError> {
        match self {
            AssociationConfig::Pda(_) | AssociationConfig::Gnn(_) => Ok(()),
            AssociationConfig::Jpda(j) => {
                FieldError::nonzero("association.max_events", j.max_events)?;
                Ok(())
            }
            AssociationConfig::Mht(m) => {
                FieldError::nonzero("association.max_branches", m.max_branches)?;
                FieldError::nonzero("association.max_search_nodes", m.max_search_nodes)?;
                if !(1..=MAX_MHT_SCANS).contains(&m.scans) {
                    return Err(FieldError::new(
                        "association.scans",
                        format!("must be in 1..={MAX_MHT_SCANS}, got {}", m.scans),
                    ));
                }
                Ok(())
            }
        }
    }
}

impl ConfirmerConfig {
    /// Check the kind's settings; the key is `confirmer.<name>`.
    pub fn validate(&self) -> Result<(), FieldError> {
        match self {
            ConfirmerConfig::MOfN(c) => {
                FieldError::nonzero("confirmer.n", c.n)?;
                FieldError::nonzero("confirmer.m", c.m)?;
                if c.m > c.n {
                    return Err(FieldError::new(
                        "confirmer.m",
                        format!("must not exceed confirmer.n ({}), got {}", c.n, c.m),
                    ));
                }
                Ok(())
            }
            ConfirmerConfig::Existence(e) => e.validate(),
        }
    }
}

impl ExistenceSettings {
    fn validate(&self) -> Result<(), FieldError> {
        for (f, v) in [
            ("confirmer.survival_probability", self.survival_probability),
            ("confirmer.birth_existence", self.birth_existence),
            ("confirmer.confirm_existence", self.confirm_existence),
        ] {
            if !(v > 0.0 && v <= 1.0) {
                return Err(FieldError::new(f, format!("must be in (0, 1], got {v}")));
            }
        }
        for (f, v) in [
            ("confirmer.birth_min_existence", self.birth_min_existence),
            ("confirmer.delete_existence", self.delete_existence),
            ("confirmer.publish_existence", self.publish_existence),
        ] {
            if !(0.0..1.0).contains(&v) {
                return Err(FieldError::new(f, format!("must be in [0, 1), got {v}")));
            }
        }
        if self.birth_existence <= self.delete_existence {
            return Err(FieldError::new(
                "confirmer.birth_existence",
                format!(
                    "must exceed confirmer.delete_existence ({}) or every birth dies at once, got {}",
                    self.delete_existence, self.birth_existence
                ),
            ));
        }
        if self.publish_existence > self.confirm_existence {
            return Err(FieldError::new(
                "confirmer.publish_existence",
                format!(
                    "must not exceed confirmer.confirm_existence ({}) or a track is withheld the CPI it is confirmed, got {}",
                    self.confirm_existence, self.publish_existence
                ),
            ));
        }
        let w = self.expected_pd_weight;
        if !(w > 0.0 && w <= 1.0) {
            return Err(FieldError::new(
                "confirmer.expected_pd_weight",
                format!("must be in (0, 1], got {w}"),
            ));
        }
        if self.delete_after_expected_misses > 0 && self.expected_pd == ExpectedPd::Off {
            return Err(FieldError::new(
                "confirmer.delete_after_expected_misses",
                format!(
                    "needs confirmer.expected_pd = \"curve\" or \"learned\" (it counts misses a detection was expected at), got {} with \"off\"",
                    self.delete_after_expected_misses
                ),
            ));
        }
        if self.delete_after_expected_misses > MAX_EXPECTED_MISSES {
            return Err(FieldError::new(
                "confirmer.delete_after_expected_misses",
                format!(
                    "must be at most {MAX_EXPECTED_MISSES}, got {}",
                    self.delete_after_expected_misses
                ),
            ));
        }
        if self.delete_existence >= self.confirm_existence {
            return Err(FieldError::new(
                "confirmer.delete_existence",
                format!(
                    "must be below confirmer.confirm_existence ({}), got {}",
                    self.confirm_existence, self.delete_existence
                ),
            ));
        }
        Ok(())
    }
}

impl NoiseConfig {
    /// Check the kind's settings; the key is `noise.<name>`.
    pub fn validate(&self) -> Result<(), FieldError> {
        if let NoiseConfig::Sensor(s) = self {
            FieldError::positive("noise.crb_scale", s.crb_scale)?;
            FieldError::positive("noise.floor_scale", s.floor_scale)?;
        }
        Ok(())
    }
}
