//! Flat-ground reflection: image method and the Fresnel coefficient of a lossy half-space.
//!
//! The ground is the plane `z = 0` (ENU). A specular bounce between `a` and `b`
//! (both above ground) is the straight line from the image `a' = (a_x, a_y, -a_z)`
//! to `b`: its length is `|b - a'|` and its grazing angle `psi` (from the
//! surface) satisfies `sin psi = (a_z + b_z) / |b - a'|`.
//!
//! The ground is a homogeneous non-magnetic half-space with complex relative
//! permittivity `eta = eps_r - j sigma / (omega eps_0)` (time factor
//! `exp(+j omega t)`). The Fresnel coefficients at grazing angle `psi` are
//! (ITU-R P.1238 / P.2040 form, `s = sqrt(eta - cos^2 psi)`, principal root):
//!
//! * horizontal (TE, E parallel to the ground): `(sin psi - s) / (sin psi + s)`,
//! * vertical (TM, E in the plane of incidence): `(eta sin psi - s) / (eta sin psi + s)`.
//!
//! Both tend to -1 at grazing incidence. With isotropic scalar antennas the
//! emulator applies the coefficient of the configured polarization
//! (`channel.polarization`, default `vertical`: the gNB and UE antennas of the
//! paper's Sionna scene are V-polarized) directly to the image path's amplitude.
//!
//! Default ground (see `ChannelConfig`): ITU-R P.2040-3 Table 3 / ITU-R P.527
//! "very dry ground", `eps_r = 3`, `sigma = 0.00015 f_GHz^2.52` S/m (valid
//! 1-10 GHz), i.e. 0.0031 S/m at 3.32 GHz; the same material Sionna RT calls
//! `itu_very_dry_ground`.

use num_complex::Complex64;

/// Vacuum permittivity, F/m.
pub const EPSILON_0_F_PER_M: f64 = 8.854_187_812_8e-12;

/// Polarization of the reflected field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Polarization {
    /// E in the plane of incidence (TM).
    Vertical,
    /// E parallel to the ground (TE).
    Horizontal,
}

/// A lossy dielectric ground at one frequency.
#[derive(Debug, Clone, Copy)]
pub struct Ground {
    /// Complex relative permittivity `eps_r - j sigma / (omega eps_0)`.
    pub eta: Complex64,
    /// Polarization used for every reflection.
    pub polarization: Polarization,
}

impl Ground {
    /// Ground of relative permittivity `eps_r` and conductivity `sigma_s_per_m` at `freq_hz`.
    pub fn new(eps_r: f64, sigma_s_per_m: f64, freq_hz: f64, polarization: Polarization) -> Self {
        let omega = 2.0 * std::f64::consts::PI * freq_hz;
        Ground {
            eta: Complex64::new(eps_r, -sigma_s_per_m / (omega * EPSILON_0_F_PER_M)),
            polarization,
        }
    }

    /// Fresnel reflection coefficient at grazing angle `psi_rad` (from the surface).
    pub fn reflection(&self, psi_rad: f64) -> Complex64 {
        let (s, c) = psi_rad.sin_cos();
        let root = (self.eta - c * c).sqrt();
        match self.polarization {
            Polarization::Horizontal => (s - root) / (s + root),
            Polarization::Vertical => (self.eta * s - root) / (self.eta * s + root),
        }
    }
}

/// Mirror image of `p` in the ground plane `z = 0`.
pub fn image(p: isac_types::Vec3) -> isac_types::Vec3 {
    isac_types::Vec3::new(p.x, p.y, -p.z)
}

/// Grazing angle of the specular bounce between `a` and `b` (both above ground), rad.
pub fn grazing_angle_rad(a: isac_types::Vec3, b: isac_types::Vec3) -> f64 {
    let len = (b - image(a)).norm();
    ((a.z + b.z) / len).clamp(-1.0, 1.0).asin()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits() {
        let g = Ground::new(3.0, 0.0031, 3.31968e9, Polarization::Vertical);
        // Grazing incidence: -1 for both polarizations.
        assert!((g.reflection(0.0) + 1.0).norm() < 1e-12);
        let h = Ground {
            polarization: Polarization::Horizontal,
            ..g
        };
        assert!((h.reflection(0.0) + 1.0).norm() < 1e-12);
        // Normal incidence: V = (sqrt(eta) - 1)/(sqrt(eta) + 1), H = -V.
        let n = g.eta.sqrt();
        let want = (n - 1.0) / (n + 1.0);
        assert!((g.reflection(std::f64::consts::FRAC_PI_2) - want).norm() < 1e-12);
        assert!((h.reflection(std::f64::consts::FRAC_PI_2) + want).norm() < 1e-12);
        // Lossless dielectric: |Gamma_V| vanishes at the Brewster angle
        // tan(psi_B) = 1 / sqrt(eps_r) (grazing-angle form).
        let lossless = Ground::new(3.0, 0.0, 3e9, Polarization::Vertical);
        let psi_b = (1.0 / 3f64.sqrt()).atan();
        assert!(lossless.reflection(psi_b).norm() < 1e-12);
    }

    #[test]
    fn image_geometry() {
        let a = isac_types::Vec3::new(55.0, 0.0, 1.5);
        let b = isac_types::Vec3::new(-75.0, 0.0, 10.0);
        let psi = grazing_angle_rad(a, b);
        assert!((psi.tan() - 11.5 / 130.0).abs() < 1e-12);
        assert!((grazing_angle_rad(b, a) - psi).abs() < 1e-15);
    }
}
