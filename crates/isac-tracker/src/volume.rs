//! The surveillance volume (`[tracker.volume]`): where a track may be. A
//! track whose prediction leaves it (past the declared box, below the
//! ground plane, or outside the detector's excess-range gate) is deleted
//! (the deleter's exit rule), so no published track is ever outside it.

use isac_types::FieldError;
use serde::{Deserialize, Serialize};

/// The declared box, ENU metres (the scenario's `[scene.volume]`, or its
/// scene extent).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VolumeBox {
    /// West edge, m.
    pub x_min_m: f64,
    /// East edge, m.
    pub x_max_m: f64,
    /// South edge, m.
    pub y_min_m: f64,
    /// North edge, m.
    pub y_max_m: f64,
    /// Ceiling, m.
    pub z_max_m: f64,
}

/// Why a prediction is outside the volume.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exit {
    /// Past an edge or the ceiling of the declared box.
    Box,
    /// Below the ground plane.
    Ground,
    /// Outside the detector's excess-range gate.
    RangeGate,
}

/// Surveillance-volume settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VolumeSettings {
    /// Delete a track whose prediction leaves the volume (false: tracks
    /// coast wherever their prediction goes, as before the volume existed).
    pub delete_on_exit: bool,
    /// The declared box (`None` = no box; the scenario sets it).
    pub bounds: Option<VolumeBox>,
    /// How far past the box's edges and ceiling, and past the range gate,
    /// a prediction may reach, m.
    pub margin_m: f64,
    /// How far below the ground plane `z = 0` a prediction may reach, m
    /// (beyond two sigmas of its altitude: only a prediction surely below
    /// ground is deleted, whatever its altitude observability).
    pub ground_margin_m: f64,
    /// Also hold predictions to the detector's excess-range gate (taken
    /// from each report).
    pub range_gate: bool,
}

impl Default for VolumeSettings {
    fn default() -> Self {
        VolumeSettings {
            delete_on_exit: true,
            bounds: None,
            margin_m: 2.0,
            ground_margin_m: 2.0,
            range_gate: true,
        }
    }
}

impl VolumeSettings {
    /// Where position `p_m` (ENU, one-sigma `sigma_m` per axis) with excess
    /// range `excess_range_m` is surely outside the volume, if it is: past a
    /// face by the margin plus two sigmas of that axis, so a target turning
    /// back at the scene's edge keeps its track while its estimate wanders
    /// a few metres out. `gate_m` is the detector's range gate (`None` =
    /// unknown, not held).
    pub fn exit(
        &self,
        p_m: [f64; 3],
        sigma_m: [f64; 3],
        excess_range_m: f64,
        gate_m: Option<[f64; 2]>,
    ) -> Option<Exit> {
        let slack = |axis: usize| 2.0 * sigma_m[axis].max(0.0);
        if p_m[2] + slack(2) < -self.ground_margin_m {
            return Some(Exit::Ground);
        }
        if let Some(b) = &self.bounds {
            let m = |axis: usize| self.margin_m + slack(axis);
            let outside = p_m[0] < b.x_min_m - m(0)
                || p_m[0] > b.x_max_m + m(0)
                || p_m[1] < b.y_min_m - m(1)
                || p_m[1] > b.y_max_m + m(1)
                || p_m[2] > b.z_max_m + m(2);
            if outside {
                return Some(Exit::Box);
            }
        }
        match gate_m {
            Some([lo, hi])
                if self.range_gate
                    && (excess_range_m < lo - self.margin_m
                        || excess_range_m > hi + self.margin_m) =>
            {
                Some(Exit::RangeGate)
            }
            _ => None,
        }
    }

    /// Check the fields; the error names the key relative to `[tracker]`.
    pub fn validate(&self) -> Result<(), FieldError> {
        FieldError::non_negative("volume.margin_m", self.margin_m)?;
        FieldError::non_negative("volume.ground_margin_m", self.ground_margin_m)?;
        if let Some(b) = &self.bounds {
            for (k, v) in [
                ("volume.bounds.x_min_m", b.x_min_m),
                ("volume.bounds.x_max_m", b.x_max_m),
                ("volume.bounds.y_min_m", b.y_min_m),
                ("volume.bounds.y_max_m", b.y_max_m),
            ] {
                FieldError::finite(k, v)?;
            }
            FieldError::positive("volume.bounds.z_max_m", b.z_max_m)?;
            for (k, lo, hi) in [
                ("volume.bounds.x_max_m", b.x_min_m, b.x_max_m),
                ("volume.bounds.y_max_m", b.y_min_m, b.y_max_m),
            ] {
                if hi <= lo {
                    return Err(FieldError::new(
                        k,
                        format!("must exceed the minimum {lo}, got {hi}"),
                    ));
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn volume() -> VolumeSettings {
        VolumeSettings {
            bounds: Some(VolumeBox {
                x_min_m: -100.0,
                x_max_m: 100.0,
                y_min_m: -60.0,
                y_max_m: 60.0,
                z_max_m: 120.0,
            }),
            ..VolumeSettings::default()
        }
    }

    #[test]
    fn exits_name_the_boundary_crossed_past_the_margin() {
        let v = volume();
        let gate = Some([2.0, 250.0]);
        assert_eq!(v.exit([0.0, 61.9, 50.0], [0.0, 0.0, 0.0], 40.0, gate), None);
        assert_eq!(
            v.exit([0.0, 62.1, 50.0], [0.0, 0.0, 0.0], 40.0, gate),
            Some(Exit::Box)
        );
        assert_eq!(
            v.exit([-102.5, 0.0, 50.0], [0.0, 0.0, 0.0], 40.0, gate),
            Some(Exit::Box)
        );
        assert_eq!(
            v.exit([0.0, 0.0, 122.5], [0.0, 0.0, 0.0], 40.0, gate),
            Some(Exit::Box)
        );
        assert_eq!(v.exit([0.0, 0.0, -1.9], [0.0, 0.0, 0.0], 40.0, gate), None);
        assert_eq!(
            v.exit([0.0, 0.0, -2.1], [0.0, 0.0, 0.0], 40.0, gate),
            Some(Exit::Ground)
        );
        // A position 5 m past the y face with a 2 m across sigma is within
        // margin + 2 sigma (6 m): kept; 6.5 m past it is not.
        assert_eq!(v.exit([0.0, 65.0, 50.0], [2.0, 2.0, 0.0], 40.0, gate), None);
        assert_eq!(
            v.exit([0.0, 66.5, 50.0], [2.0, 2.0, 0.0], 40.0, gate),
            Some(Exit::Box)
        );
        // An altitude this uncertain may be above ground: kept.
        assert_eq!(v.exit([0.0, 0.0, -8.0], [0.0, 0.0, 3.5], 40.0, gate), None);
        assert_eq!(
            v.exit([0.0, 0.0, -9.1], [0.0, 0.0, 3.5], 40.0, gate),
            Some(Exit::Ground)
        );
        assert_eq!(
            v.exit([0.0, 0.0, 50.0], [0.0, 0.0, 0.0], 252.5, gate),
            Some(Exit::RangeGate)
        );
        assert_eq!(v.exit([0.0, 0.0, 50.0], [0.0, 0.0, 0.0], 252.5, None), None);
        let no_gate = VolumeSettings {
            range_gate: false,
            ..v
        };
        assert_eq!(no_gate.exit([0.0, 0.0, 50.0], [0.0; 3], 252.5, gate), None);
        // Without a box only the ground and the gate hold.
        let open = VolumeSettings { bounds: None, ..v };
        assert_eq!(open.exit([500.0, 0.0, 50.0], [0.0; 3], 40.0, gate), None);
    }

    #[test]
    fn validation_names_the_bad_field() {
        let mut v = volume();
        assert!(v.validate().is_ok());
        v.bounds.as_mut().unwrap().y_max_m = -70.0;
        assert_eq!(v.validate().unwrap_err().key, "volume.bounds.y_max_m");
        let v = VolumeSettings {
            margin_m: -1.0,
            ..volume()
        };
        assert_eq!(v.validate().unwrap_err().key, "volume.margin_m");
    }
}
