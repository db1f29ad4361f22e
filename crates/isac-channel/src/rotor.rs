//! Rotor blades as radar returns: the rotating-blade line model.
//!
//! A target's rotors sit in a horizontal plane through its body centre, their
//! hubs `hub_radius_m` from it at azimuths `pi / 4 + 2 pi r / count`. Rotor `r`
//! spins at `Omega = 2 pi rpm / 60` in the sense `(-1)^r` (neighbours
//! counter-rotate, as on a quadcopter), blade `k` of it at angle
//!
//! ```text
//! theta_rk(t) = (-1)^r Omega t + theta0_r + 2 pi k / blades,   theta0_r = r * 2.39996 rad
//! ```
//!
//! (the golden angle: a fixed, reproducible, non-aligned start). Blade
//! `(r, k)` is a straight line from its hub `h` along `b = (cos theta, sin theta, 0)`
//! of length `L_b`. With `e_t`, `e_r` the unit vectors from the transmitter
//! (UE) and the receiver (gNB) to the hub, the path through the blade point at
//! `s in [0, L_b]` is `|h - tx| + |h - rx| + s beta` to first order in
//! `L_b / R`, `beta = b . (e_t + e_r)`, and the blade's return, integrated
//! uniformly along it, is
//!
//! ```text
//! g * sinc(pi L_b beta / lambda) * exp(-j 2 pi (f_c + f_k) (|h - tx| + |h - rx| + L_b beta / 2) / c)
//! ```
//!
//! with `sinc(x) = sin(x) / x` (evaluated at the carrier: the SRS spans 1 % of
//! it) and `g = lambda sqrt(sigma_b) / ((4 pi)^1.5 R_t R_r)` the bistatic radar
//! equation with the blade's peak (broadside) RCS `sigma_b`. So each blade is
//! one [`crate::Ray`] of kind `rotor` at its mid-point path length: the blade
//! "flashes" (`sinc = 1`) whenever it is broadside to the bistatic bisector
//! (`beta = 0`), and in between its mid-point's bistatic Doppler sweeps
//! `+- Omega L_b |e_t + e_r|_horizontal / (2 lambda)`. Positions are evaluated at
//! every SRS occasion, so the returns alias exactly as the SRS period makes
//! them. Only the direct UE -> blade -> gNB route is modelled (no
//! ground-bounce rotor paths).

use isac_types::consts::db_to_lin;
use isac_types::Vec3;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The rotors of one target (`[targets.rotors]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rotors {
    /// Rotors, >= 1.
    pub count: usize,
    /// Blades per rotor, >= 1.
    pub blades: usize,
    /// Rotation speed, revolutions per minute.
    pub rpm: f64,
    /// Blade length, hub to tip, m.
    pub blade_length_m: f64,
    /// Peak (broadside) RCS of one blade, dBsm.
    pub blade_rcs_dbsm: f64,
    /// Distance from the body centre to each hub, m.
    pub hub_radius_m: f64,
}

/// Golden angle, rad: rotor `r` starts at `r` times it.
pub const GOLDEN_ANGLE_RAD: f64 = 2.399_963_229_728_653;

impl Rotors {
    /// The documented small quadcopter (docs/channel.md, "Rotors"): four
    /// two-blade 9.4-inch rotors at 5400 rpm on a 350 mm diagonal frame,
    /// -20 dBsm per blade at broadside.
    pub const QUADCOPTER: Rotors = Rotors {
        count: 4,
        blades: 2,
        rpm: 5400.0,
        blade_length_m: 0.12,
        blade_rcs_dbsm: -20.0,
        hub_radius_m: 0.175,
    };

    /// The named default `name` (`quadcopter`), if there is one.
    pub fn preset(name: &str) -> Option<Rotors> {
        match name {
            "quadcopter" => Some(Rotors::QUADCOPTER),
            _ => None,
        }
    }

    /// Angular rate, rad/s.
    pub fn omega_rad_s(&self) -> f64 {
        2.0 * PI * self.rpm / 60.0
    }

    /// Tip speed, m/s.
    pub fn tip_speed_mps(&self) -> f64 {
        self.omega_rad_s() * self.blade_length_m
    }

    /// Hub of rotor `r` of a body at `centre`.
    pub fn hub(&self, centre: Vec3, r: usize) -> Vec3 {
        let a = PI / 4.0 + 2.0 * PI * r as f64 / self.count as f64;
        centre + Vec3::new(a.cos(), a.sin(), 0.0) * self.hub_radius_m
    }

    /// Angle of blade `k` of rotor `r` at `t_s`, rad.
    pub fn blade_angle_rad(&self, r: usize, k: usize, t_s: f64) -> f64 {
        let sense = if r.is_multiple_of(2) { 1.0 } else { -1.0 };
        // Reduce the revolutions before multiplying by 2 pi, so a long run
        // keeps its phase accuracy.
        let turns = (self.rpm / 60.0 * t_s).fract();
        sense * 2.0 * PI * turns
            + r as f64 * GOLDEN_ANGLE_RAD
            + 2.0 * PI * k as f64 / self.blades as f64
    }

    /// The return of blade `(r, k)` of a body at `centre` moving at `v`,
    /// seen from `tx` to `rx`, at `t_s`: see [`blade_return`].
    #[allow(clippy::too_many_arguments)]
    pub fn blade(
        &self,
        centre: Vec3,
        v: Vec3,
        r: usize,
        k: usize,
        t_s: f64,
        tx: Vec3,
        rx: Vec3,
        wavelength_m: f64,
    ) -> Option<BladeReturn> {
        let theta = self.blade_angle_rad(r, k, t_s);
        let sense = if r.is_multiple_of(2) { 1.0 } else { -1.0 };
        blade_return(
            self.hub(centre, r),
            theta,
            sense * self.omega_rad_s(),
            v,
            self.blade_length_m,
            db_to_lin(self.blade_rcs_dbsm),
            tx,
            rx,
            wavelength_m,
        )
    }
}

/// One blade's return (the module's line model).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BladeReturn {
    /// Real amplitude without the propagation phase: `g sinc(pi L_b beta / lambda)`.
    pub amplitude: f64,
    /// Path length through the blade's mid-point (to first order), m.
    pub length_m: f64,
    /// Rate of that length, m/s (body velocity plus the mid-point's rotation).
    pub length_rate_mps: f64,
    /// The blade's mid-point (where the arrival direction points).
    pub midpoint_m: Vec3,
}

/// `sin(x) / x`.
pub fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-8 {
        1.0
    } else {
        x.sin() / x
    }
}

/// The line-model return of one blade from hub `hub` at angle `theta` (rate
/// `omega`, rad/s, signed), its body moving at `v`; `None` when the hub
/// coincides with an end.
#[allow(clippy::too_many_arguments)]
pub fn blade_return(
    hub: Vec3,
    theta: f64,
    omega: f64,
    v: Vec3,
    length_m: f64,
    rcs_m2: f64,
    tx: Vec3,
    rx: Vec3,
    wavelength_m: f64,
) -> Option<BladeReturn> {
    let (dt, dr) = (hub - tx, hub - rx);
    let (rt, rr) = (dt.norm(), dr.norm());
    if rt <= 0.0 || rr <= 0.0 {
        return None;
    }
    let bisector = dt * (1.0 / rt) + dr * (1.0 / rr);
    let b = Vec3::new(theta.cos(), theta.sin(), 0.0);
    let beta = b.dot(bisector);
    let g = wavelength_m * rcs_m2.sqrt() / ((4.0 * PI).powf(1.5) * rt * rr);
    let db = Vec3::new(-theta.sin(), theta.cos(), 0.0) * omega;
    Some(BladeReturn {
        amplitude: g * sinc(PI * length_m * beta / wavelength_m),
        length_m: rt + rr + 0.5 * length_m * beta,
        length_rate_mps: (v + db * (0.5 * length_m)).dot(bisector),
        midpoint_m: hub + b * (0.5 * length_m),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_complex::Complex64;

    /// The sinc line model is the uniform line integral of point scatterers
    /// along the blade (at the carrier, first order in `L_b / R`).
    #[test]
    fn the_line_model_is_the_integral_of_the_blade_points() {
        let (tx, rx) = (Vec3::new(55.0, 0.0, 1.5), Vec3::new(-75.0, 0.0, 10.0));
        let hub = Vec3::new(10.0, 5.0, 40.0);
        let lam = 0.0903;
        for theta in [0.0, 0.4, 1.3, 2.0, 3.9] {
            let r = blade_return(hub, theta, 500.0, Vec3::ZERO, 0.12, 1.0, tx, rx, lam).unwrap();
            let b = Vec3::new(theta.cos(), theta.sin(), 0.0);
            let n = 4000;
            let mut sum = Complex64::new(0.0, 0.0);
            for i in 0..n {
                let p = hub + b * (0.12 * (i as f64 + 0.5) / n as f64);
                let l = (p - tx).norm() + (p - rx).norm();
                sum += Complex64::from_polar(1.0, -2.0 * PI * l / lam);
            }
            sum /= n as f64;
            let g = lam / ((4.0 * PI).powf(1.5) * (hub - tx).norm() * (hub - rx).norm());
            let model = Complex64::from_polar(r.amplitude / g, -2.0 * PI * r.length_m / lam);
            // The neglected second-order term, s^2 / (2 R), is 1e-2 rad of phase here.
            assert!(
                (sum - model).norm() < 1.5e-2,
                "theta {theta}: {sum} vs {model}"
            );
        }
    }

    #[test]
    fn blades_turn_at_the_rpm_and_counter_rotate() {
        let q = Rotors::QUADCOPTER;
        let rev = 60.0 / q.rpm;
        for r in 0..4 {
            let a0 = q.blade_angle_rad(r, 0, 0.0);
            let a1 = q.blade_angle_rad(r, 0, rev);
            assert!(((a1 - a0) / (2.0 * PI)).fract().abs() < 1e-9);
            let step = q.blade_angle_rad(r, 0, rev / 8.0) - a0;
            let want = if r % 2 == 0 { PI / 4.0 } else { -PI / 4.0 };
            assert!((step - want).abs() < 1e-9, "rotor {r}: {step}");
            let k1 = q.blade_angle_rad(r, 1, 0.0) - a0;
            assert!((k1 - PI).abs() < 1e-12);
        }
        assert!((q.tip_speed_mps() - 67.86).abs() < 0.01);
    }
}
