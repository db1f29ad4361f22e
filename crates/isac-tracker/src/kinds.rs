//! The tracker's named choices (associator, noise model, birth model, ...)
//! and their limits: plain values the grouped settings ([`crate::groups`]),
//! the flat configuration ([`crate::config`]) and the presets all name.

use serde::{Deserialize, Serialize};

/// Which data associator the tracker composes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AssociationKind {
    /// Probabilistic data association per track (the paper's).
    Pda,
    /// Joint PDA over clusters of tracks sharing detections.
    Jpda,
    /// Global nearest neighbour (Hungarian).
    Gnn,
    /// Track-oriented multiple hypothesis tracking with N-scan pruning
    /// (`mht_scans`, budgets `mht_max_branches`, `mht_max_search_nodes`).
    Mht,
}

/// Named starting point of every `[tracker]` key (`tracker.preset`); keys
/// given beside it override the preset's value (see [`crate::preset`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TrackerPreset {
    /// The best configuration measured on our chain (docs/tracker.md).
    #[default]
    Default,
    /// The paper's tracker exactly as its Table params configures it.
    Paper,
}

/// Where each detection's measurement covariance comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum NoiseModel {
    /// One constant `R` from `sigma_*` (the paper's).
    Constant,
    /// Per detection from the report: Cramer-Rao-type scaling of each
    /// resolution cell with the cell S/N, floored by the detector's
    /// characterized residual (see [`crate::noise`]).
    Sensor,
}

/// How tracks are born, confirmed and deleted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BirthModel {
    /// The paper's: birth from unused detections outside `k x gate` of a live
    /// track, M-of-N confirmation, deletion on misses.
    Inhibition,
    /// JIPDA-style existence probability per track: births weighted by how
    /// little the live tracks explain a detection, confirmation and deletion
    /// on the existence (see [`crate::existence`]).
    Existence,
}

/// What a JPDA cluster over the exact-event budget uses instead.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum JpdaFallback {
    /// Per-track PDA (no one-to-one constraint).
    Pda,
    /// Loopy belief propagation on the association graph (Williams and Lau),
    /// which keeps the one-to-one constraint (see `associate::lbp`).
    Lbp,
}

/// Which measurement updater the filter uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum UpdaterKind {
    /// Extended Kalman filter (`joseph`, `iterated_updates`, `second_order_update` apply).
    Ekf,
    /// Third-degree cubature Kalman filter ([`crate::cubature`]).
    Cubature,
}

/// Which direction the altitude variance floor (`altitude_variance_floor`)
/// raises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AltitudeFloorDirection {
    /// The paper's (sec. measmodel:elcorr): `P_zz` raised to one elevation
    /// look with the horizontal position held, by scaling row and column `z`.
    /// The bistatic range gradient has a large vertical part at high
    /// elevation, so this also widens the predicted range: a floored track
    /// gates detections well outside the range the reports pin.
    Vertical,
    /// One elevation look at the track's own total range and azimuth: the
    /// position variance along `dp/d(el)` (range and azimuth held) raised to
    /// `(sigma_el |dp/d(el)|)^2`; the variance of the measured range and
    /// azimuth is unchanged.
    Elevation,
    /// `elevation` for a report whose detections the array resolved (any
    /// carries `resolution`), `vertical` for the rest. Array-resolved
    /// detections of neighbouring targets lie a resolution cell apart, where
    /// the vertical floor's wider range gate takes them in; the vertical
    /// floor keeps one-detection-per-peak reports' position NEES near its
    /// target (docs/tracker.md, "Altitude variance floor").
    Auto,
}

impl AltitudeFloorDirection {
    /// Whether a report raises the floor along the elevation look:
    /// `array_resolved` says its detections were resolved by the array.
    pub fn along_elevation(self, array_resolved: bool) -> bool {
        match self {
            Self::Vertical => false,
            Self::Elevation => true,
            Self::Auto => array_resolved,
        }
    }
}

/// Filter dimension.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum TrackerMode {
    /// 3-D state, elevation in the measurement.
    #[serde(rename = "3d")]
    ThreeD,
    /// 2-D state with a fixed height prior, no elevation (the paper's control arm).
    #[serde(rename = "2d")]
    TwoD,
}

/// Longest MHT window: past it each scan multiplies branches without a
/// decision the budgets would not cut anyway.
pub const MAX_MHT_SCANS: usize = 10;

/// Gauss-Newton relinearizations per update beyond which the iterated EKF
/// only costs time (it converges in a few on the bistatic model).
pub const MAX_ITERATED_UPDATES: usize = 100;
