//! `[tracker.imm]`: the interacting-multiple-model settings, read when
//! `tracker.motion = "imm"` ([`crate::imm`], docs/tracker.md "Motion models
//! (IMM)"). Modes: constant velocity (`tracker.sigma_accel_mps2`) and two
//! coordinated turns at `+-turn_rate_deg_s`.

use isac_types::FieldError;
use serde::{Deserialize, Serialize};

/// Which motion model the tracker predicts with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MotionKind {
    /// Constant velocity, white acceleration `tracker.sigma_accel_mps2`.
    #[default]
    Cv,
    /// Interacting multiple models: constant velocity and the left and
    /// right coordinated turns of `[tracker.imm]`.
    Imm,
}

/// The IMM's modes and chain.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ImmSettings {
    /// Turn rate of the two coordinated-turn modes (left and right), deg/s.
    pub turn_rate_deg_s: f64,
    /// White-acceleration sigma of the turning modes, m/s^2 (the
    /// constant-velocity mode's is `tracker.sigma_accel_mps2`).
    pub turn_sigma_accel_mps2: f64,
    /// Mean time in the constant-velocity mode before a switch, s.
    pub cv_sojourn_s: f64,
    /// Mean time in a turning mode before a switch, s.
    pub turn_sojourn_s: f64,
    /// Probability of the constant-velocity mode at birth, in (0, 1] (the
    /// turns share the rest).
    pub birth_cv_probability: f64,
}

/// The defaults were chosen by paired replays of 10 seeds
/// (docs/tracker.md, "Motion models (IMM)"): a 30 s / 2 s chain left the
/// cruising paper-3uav-diagonal within its spread (GOSPA +0.48 m, p = 0.21)
/// where the first 10 s / 4 s cost it 1.6 m (p = 0.004), with the
/// manoeuvre scene's gain kept.
impl Default for ImmSettings {
    fn default() -> Self {
        ImmSettings {
            turn_rate_deg_s: 20.0,
            turn_sigma_accel_mps2: 0.3,
            cv_sojourn_s: 30.0,
            turn_sojourn_s: 2.0,
            birth_cv_probability: 0.8,
        }
    }
}

impl ImmSettings {
    /// Check every field; the error names it dotted from `[tracker]`
    /// (`imm.turn_rate_deg_s`).
    pub fn validate(&self) -> Result<(), FieldError> {
        for (f, v) in [
            ("imm.turn_rate_deg_s", self.turn_rate_deg_s),
            ("imm.turn_sigma_accel_mps2", self.turn_sigma_accel_mps2),
            ("imm.cv_sojourn_s", self.cv_sojourn_s),
            ("imm.turn_sojourn_s", self.turn_sojourn_s),
            ("imm.birth_cv_probability", self.birth_cv_probability),
        ] {
            FieldError::positive(f, v)?;
        }
        if self.birth_cv_probability > 1.0 {
            return Err(FieldError::new(
                "imm.birth_cv_probability",
                format!("must be in (0, 1], got {}", self.birth_cv_probability),
            ));
        }
        if self.turn_rate_deg_s >= 180.0 {
            return Err(FieldError::new(
                "imm.turn_rate_deg_s",
                format!("must be below 180 deg/s, got {}", self.turn_rate_deg_s),
            ));
        }
        Ok(())
    }

    /// Mode probabilities of a newborn track: `[cv, left, right]`.
    pub fn birth_probabilities(&self) -> Vec<f64> {
        let p = self.birth_cv_probability;
        vec![p, (1.0 - p) / 2.0, (1.0 - p) / 2.0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_the_field() {
        let ok = ImmSettings::default();
        assert!(ok.validate().is_ok());
        let bad = ImmSettings {
            turn_rate_deg_s: 0.0,
            ..ok
        };
        assert_eq!(bad.validate().unwrap_err().key, "imm.turn_rate_deg_s");
        let bad = ImmSettings {
            birth_cv_probability: 1.5,
            ..ok
        };
        assert_eq!(bad.validate().unwrap_err().key, "imm.birth_cv_probability");
        let bad = ImmSettings {
            turn_sojourn_s: f64::NAN,
            ..ok
        };
        assert_eq!(bad.validate().unwrap_err().key, "imm.turn_sojourn_s");
        let p = ok.birth_probabilities();
        assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-15);
    }
}
