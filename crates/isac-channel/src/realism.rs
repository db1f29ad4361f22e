//! The paper-fidelity effects of `channel.profile = "paper"` (docs/channel.md,
//! "Paper profile"): per-CPI echo fluctuation (Swerling 0 / I / III), whole-CPI
//! echo dropouts, the SRS power convention, a slow random-walk timing wander of
//! the static paths, and the diffuse-sphere scattering centre.
//!
//! Every draw comes from a ChaCha8 stream keyed by `(seed, cpi)` in its own
//! domain, so it never disturbs the noise or the impairment streams, and the
//! ideal profile leaves the synthesis untouched (bit for bit).

use crate::error::ChannelError;
use crate::ground::image;
use crate::noise::realism_rng;
use crate::paths::{PathKind, Ray};
use crate::profile::{Fluctuation, PowerReference, ResolvedRealism};
use crate::settings::ChannelSettings;
use isac_types::{BistaticGeometry, Trajectory, Vec3};
use num_complex::Complex64;
use rand::Rng;
use rand_distr::StandardNormal;
use std::f64::consts::PI;

/// Target path classes that fluctuate independently (each sees the target
/// from its own aspect).
const CLASSES: usize = 3;

fn class_of(kind: PathKind) -> Option<usize> {
    match kind {
        PathKind::Target => Some(0),
        PathKind::GroundTarget => Some(1),
        PathKind::TargetGround => Some(2),
        _ => None,
    }
}

/// Noise-variance factor of the power convention: `N_tone / P_tone` grows by
/// `tones_for_power / srs_tones` when `P_tx` is the power of more tones than
/// the SRS occupies (`full-carrier`: 1272 / 624 = +3.09 dB).
pub fn noise_variance_factor(r: &ResolvedRealism, carrier_prbs: usize, srs_tones: usize) -> f64 {
    match r.power_reference {
        PowerReference::Comb => 1.0,
        PowerReference::FullCarrier => (carrier_prbs * 12) as f64 / srs_tones as f64,
    }
}

/// One complex gain draw of mean power 1.
fn fluctuation_gain(kind: Fluctuation, rng: &mut impl Rng) -> Complex64 {
    let cn = |rng: &mut dyn rand::RngCore| -> Complex64 {
        let a: f64 = rng.sample(StandardNormal);
        let b: f64 = rng.sample(StandardNormal);
        Complex64::new(a, b) * std::f64::consts::FRAC_1_SQRT_2
    };
    match kind {
        Fluctuation::Steady => Complex64::new(1.0, 0.0),
        Fluctuation::Swerling1 => cn(rng),
        Fluctuation::Swerling3 => {
            // Chi-square power with 4 degrees of freedom, mean 1; uniform phase.
            let p = (cn(rng).norm_sqr() + cn(rng).norm_sqr()) / 2.0;
            let ph: f64 = rng.gen_range(0.0..2.0 * PI);
            Complex64::from_polar(p.sqrt(), ph)
        }
    }
}

/// Specular point of a sphere of radius `r_m` centred at `c` for a path from
/// `tx` to `rx`: the surface point whose normal bisects the directions to the
/// two ends (the glint of a smooth sphere; the centre of the illuminated
/// region of a diffuse one).
pub fn specular_point(c: Vec3, r_m: f64, tx: Vec3, rx: Vec3) -> Vec3 {
    let n = ((tx - c).unit() + (rx - c).unit()).unit();
    if !n.is_finite() {
        return c;
    }
    c + n * r_m
}

/// Per-run realism state of one emulator.
pub struct Realism {
    cfg: ResolvedRealism,
    seed: u64,
    geometry: BistaticGeometry,
    /// Sphere radius per target index, m (0: point target).
    radius_m: Vec<f64>,
    trajectories: Vec<Trajectory>,
    /// Builtin model in force (sphere shift applies only to built-in rays).
    builtin: bool,
    /// This CPI's gain per target per class (0 when dropped).
    gains: Vec<[Complex64; CLASSES]>,
    dropped: Vec<bool>,
    /// This CPI's timing walk, s, per occasion.
    walk_s: Vec<f64>,
    /// Fluctuation or dropouts in force.
    echo_on: bool,
    /// SRS tones per port.
    tones: usize,
    /// Working memory of [`Realism::write_static`]: the occasion's tone ramp
    /// (real, imaginary).
    ramp: (Vec<f32>, Vec<f32>),
}

impl Realism {
    /// The realism of `settings`, keyed by `seed`.
    pub fn new(settings: &ChannelSettings, seed: u64, builtin: bool) -> Result<Self, ChannelError> {
        let ch = &settings.channel;
        let cfg = settings.realism();
        if !cfg.is_ideal() && ch.ofdm_time_domain {
            return Err(ChannelError::config(
                "channel.ofdm_time_domain",
                "the realism effects are synthesized in the frequency domain only; \
                 use channel.profile = \"ideal\" with the time-domain check",
            ));
        }
        let radius_m = settings
            .targets
            .iter()
            .map(|t| cfg.sphere_radius_m.get(&t.name).copied().unwrap_or(0.0))
            .collect();
        Ok(Realism {
            echo_on: cfg.fluctuation != Fluctuation::Steady || cfg.dropout_probability > 0.0,
            seed,
            geometry: settings.geometry,
            radius_m,
            trajectories: settings
                .targets
                .iter()
                .map(|t| t.trajectory.clone())
                .collect(),
            builtin,
            gains: vec![[Complex64::new(1.0, 0.0); CLASSES]; settings.targets.len()],
            dropped: vec![false; settings.targets.len()],
            walk_s: vec![0.0; settings.waveform.occasions_per_cpi],
            tones: settings.waveform.srs_tones,
            ramp: (
                vec![1.0; settings.waveform.srs_tones],
                vec![0.0; settings.waveform.srs_tones],
            ),
            cfg,
        })
    }

    /// The effects in force (for the manifest).
    pub fn resolved(&self) -> &ResolvedRealism {
        &self.cfg
    }

    /// True when every effect is off.
    pub fn is_ideal(&self) -> bool {
        self.cfg.is_ideal()
    }

    /// Draw this CPI's echo gains, dropouts and timing walk.
    pub fn begin_cpi(&mut self, cpi: u64) {
        if self.is_ideal() {
            return;
        }
        let mut rng = realism_rng(self.seed, cpi);
        for (g, d) in self.gains.iter_mut().zip(self.dropped.iter_mut()) {
            let dropped = self.cfg.dropout_probability > 0.0
                && rng.gen::<f64>() < self.cfg.dropout_probability;
            *d = dropped;
            for c in g.iter_mut() {
                let z = fluctuation_gain(self.cfg.fluctuation, &mut rng);
                *c = if dropped { Complex64::new(0.0, 0.0) } else { z };
            }
        }
        let step = self.cfg.timing_walk_step_s;
        let mut acc = 0.0;
        for w in self.walk_s.iter_mut() {
            if step > 0.0 {
                let z: f64 = rng.sample(StandardNormal);
                acc += step * z;
            }
            *w = acc;
        }
    }

    /// The ray as this CPI sees it: target rays scaled by their gain and moved
    /// to the sphere's specular point; `None` when dropped. Other rays unchanged.
    pub fn echo(&self, r: &Ray, t_s: f64) -> Option<Ray> {
        if let (PathKind::Rotor, Some(i)) = (r.kind, r.target) {
            // Blades flash deterministically (no per-CPI fluctuation) and
            // leave with their body in a whole-CPI dropout.
            return (!self.dropped.get(i).copied().unwrap_or(false)).then_some(*r);
        }
        let (Some(class), Some(i)) = (class_of(r.kind), r.target) else {
            return Some(*r);
        };
        let mut out = *r;
        if self.echo_on {
            let g = self.gains.get(i).map(|g| g[class])?;
            if g.norm_sqr() == 0.0 {
                return None;
            }
            out.amplitude *= g;
        }
        let radius = self.radius_m.get(i).copied().unwrap_or(0.0);
        if radius > 0.0 && self.builtin {
            self.move_to_surface(&mut out, i, radius, t_s);
        }
        Some(out)
    }

    /// The ray's deterministic part as synthesized: a target ray moved to
    /// its sphere's specular point (built-in geometry only); gains, dropouts
    /// and the timing walk, which are drawn per CPI, left out.
    pub fn geometric(&self, r: &Ray, t_s: f64) -> Ray {
        let mut out = *r;
        if let (Some(_), Some(i)) = (class_of(r.kind), r.target) {
            let radius = self.radius_m.get(i).copied().unwrap_or(0.0);
            if radius > 0.0 && self.builtin {
                self.move_to_surface(&mut out, i, radius, t_s);
            }
        }
        out
    }

    fn move_to_surface(&self, r: &mut Ray, i: usize, radius_m: f64, t_s: f64) {
        let Some((c, _)) = self.trajectories[i].state_at(t_s) else {
            return;
        };
        let (g, u) = (self.geometry.gnb_m, self.geometry.ue_m);
        // Legs through ground images, as in `paths::GeometricModel::bistatic`.
        let (tx, rx, arrive_image) = match r.kind {
            PathKind::GroundTarget => (image(u), g, false),
            PathKind::TargetGround => (u, image(g), true),
            _ => (u, g, false),
        };
        let p = specular_point(c, radius_m, tx, rx);
        r.length_m = (p - tx).norm() + (p - rx).norm();
        let arrival = if arrive_image { image(p) - g } else { p - g }.unit();
        r.cos_col = arrival.dot(self.geometry.array.column_axis);
        r.cos_row = arrival.dot(self.geometry.array.row_axis);
    }

    /// Write the static part of occasion `n` (`ports x tones`, port-major)
    /// into `acc_*`: a copy, times the timing wander's tone ramp
    /// `exp(-j 2 pi (f0 + k df) dt_n)` when on.
    pub fn write_static(
        &mut self,
        n: usize,
        tone_grid_hz: (f64, f64),
        stat: (&[f32], &[f32]),
        acc: (&mut [f32], &mut [f32]),
    ) {
        let (f0_hz, df_hz) = tone_grid_hz;
        let (sr, si) = stat;
        let (ar, ai) = acc;
        let dt = self.walk_s.get(n).copied().unwrap_or(0.0);
        if dt == 0.0 {
            ar.copy_from_slice(sr);
            ai.copy_from_slice(si);
            return;
        }
        let t = self.tones;
        // The ramp `exp(-j 2 pi (f0 + k df) dt)` once per occasion, by the tone
        // recurrence of the moving paths (a sin/cos per tone was 5 % of a
        // run), then one contiguous pass per port (a tone-major walk strided
        // by `tones` through every port was slow).
        let (rr, ri) = &mut self.ramp;
        rr.resize(t, 0.0);
        ri.resize(t, 0.0);
        let step = -2.0 * PI * df_hz * dt;
        crate::kernels::tone_phasors(-2.0 * PI * f0_hz * dt, step, rr, ri);
        crate::kernels::rotate_rows((rr, ri), sr, si, ar, ai);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn fluctuation_draws_have_unit_mean_power_and_the_right_spread() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for (kind, var_want) in [(Fluctuation::Swerling1, 1.0), (Fluctuation::Swerling3, 0.5)] {
            let n = 40_000;
            let p: Vec<f64> = (0..n)
                .map(|_| fluctuation_gain(kind, &mut rng).norm_sqr())
                .collect();
            let mean = p.iter().sum::<f64>() / n as f64;
            let var = p.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
            assert!((mean - 1.0).abs() < 0.03, "{kind:?} mean {mean}");
            // Exponential power: variance 1; chi-square 4 dof / 2: variance 1/2.
            assert!((var - var_want).abs() < 0.08, "{kind:?} var {var}");
        }
        let z = fluctuation_gain(Fluctuation::Steady, &mut rng);
        assert_eq!(z, Complex64::new(1.0, 0.0));
    }

    #[test]
    fn specular_point_shortens_the_path_by_the_bistatic_cosine() {
        let (tx, rx) = (Vec3::new(-100.0, 0.0, 0.0), Vec3::new(100.0, 0.0, 0.0));
        let c = Vec3::new(0.0, 100.0, 0.0);
        let r = 3.0;
        let p = specular_point(c, r, tx, rx);
        assert!(((p - c).norm() - r).abs() < 1e-12);
        let short = (c - tx).norm() + (c - rx).norm() - (p - tx).norm() - (p - rx).norm();
        // Bistatic angle 90 deg: first-order shortening 2 r cos(45 deg) = 4.24 m.
        assert!((short - 2.0 * r * (PI / 4.0).cos()).abs() < 0.05, "{short}");
    }
}
