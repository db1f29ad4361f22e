//! Propagation paths of the built-in geometric model at any instant.
//!
//! Every path is a [`Ray`]: a complex amplitude **without** the propagation
//! phase, a total length (its delay is `length / c`), the rate of change of that
//! length (its Doppler is `-rate / lambda`) and the arrival direction cosines at
//! the gNB array. The propagation phase `exp(-j 2 pi (f_c + f_k) length / c)` is
//! applied by the synthesis at each occasion, so a ray's complex gain at the
//! carrier (what a ray tracer reports) is `amplitude * exp(-j 2 pi length / lambda)`.
//!
//! | kind | route | amplitude |
//! |---|---|---|
//! | `los` | UE -> gNB | `lambda / (4 pi d)` (Friis, isotropic) |
//! | `ground` | UE -> ground -> gNB | `Gamma(psi) lambda / (4 pi d')`, `d'` from the UE image |
//! | `target` | UE -> target -> gNB | `lambda sqrt(sigma) / ((4 pi)^1.5 R_U R_G)` (bistatic radar equation) |
//! | `ground-target` | UE -> ground -> target -> gNB | as `target` with `R_U` from the UE image, times `Gamma` at that leg's grazing angle |
//! | `target-ground` | UE -> target -> ground -> gNB | as `target` with `R_G` from the gNB image, times `Gamma` at that leg's grazing angle |
//! | `scatterer` | UE -> static point -> gNB | as `target`, static |
//! | `rotor` | UE -> rotor blade -> gNB | the blade line model of [`crate::rotor`] |
//!
//! The amplitude squared is the received / transmitted power ratio, so the
//! bistatic radar equation `P_r = P_t G_t G_r lambda^2 sigma / ((4 pi)^3 R_t^2 R_r^2)`
//! holds with `G = 1`.

use crate::error::ChannelError;
use crate::ground::{grazing_angle_rad, image, Ground, Polarization};
use crate::rotor::Rotors;
use crate::settings::ChannelSettings;
use isac_types::consts::{db_to_lin, SPEED_OF_LIGHT_MPS};
use isac_types::{BistaticGeometry, Trajectory, Vec3};
use num_complex::Complex64;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// What a path is (the JSON `kind`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PathKind {
    /// UE -> gNB.
    Los,
    /// UE -> ground -> gNB.
    Ground,
    /// UE -> target -> gNB.
    Target,
    /// UE -> ground -> target -> gNB.
    GroundTarget,
    /// UE -> target -> ground -> gNB.
    TargetGround,
    /// UE -> static scatterer -> gNB.
    Scatterer,
    /// UE -> rotor blade of a target -> gNB ([`crate::rotor`]).
    Rotor,
}

impl PathKind {
    /// The JSON spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            PathKind::Los => "los",
            PathKind::Ground => "ground",
            PathKind::Target => "target",
            PathKind::GroundTarget => "ground-target",
            PathKind::TargetGround => "target-ground",
            PathKind::Scatterer => "scatterer",
            PathKind::Rotor => "rotor",
        }
    }

    /// True for the paths that move with a target.
    pub fn is_target(self) -> bool {
        matches!(
            self,
            PathKind::Target | PathKind::GroundTarget | PathKind::TargetGround | PathKind::Rotor
        )
    }
}

/// One propagation path, in the form the synthesis consumes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    /// Kind.
    pub kind: PathKind,
    /// Index of the target in `ChannelSettings::targets` (target kinds only).
    pub target: Option<usize>,
    /// Complex amplitude without the propagation phase (`|.|^2` = power ratio).
    pub amplitude: Complex64,
    /// Total path length, m.
    pub length_m: f64,
    /// Time derivative of the path length, m/s.
    pub length_rate_mps: f64,
    /// Arrival direction cosine along the array's column axis (`sin az`).
    pub cos_col: f64,
    /// Arrival direction cosine along the array's row axis (`sin el`).
    pub cos_row: f64,
}

impl Ray {
    /// Delay `length / c`, s.
    pub fn delay_s(&self) -> f64 {
        self.length_m / SPEED_OF_LIGHT_MPS
    }

    /// Doppler `-rate / lambda`, Hz.
    pub fn doppler_hz(&self, wavelength_m: f64) -> f64 {
        // `+ 0.0` turns the -0 of a static path into +0 for printing.
        -self.length_rate_mps / wavelength_m + 0.0
    }

    /// Complex gain at the carrier: `amplitude * exp(-j 2 pi length / lambda)`.
    pub fn gain_at_carrier(&self, wavelength_m: f64) -> Complex64 {
        self.amplitude
            * Complex64::from_polar(1.0, -2.0 * PI * (self.length_m / wavelength_m).fract())
    }
}

/// Which path kinds are on (`[channel]` switches).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PathSwitches {
    /// `channel.los`.
    pub los: bool,
    /// `channel.ground_reflection`.
    pub ground: bool,
    /// `channel.target_paths`.
    pub target: bool,
    /// `channel.ground_target_paths`.
    pub ground_target: bool,
    /// `channel.target_ground_paths`.
    pub target_ground: bool,
    /// Scatterers (on whenever any are configured).
    pub scatterer: bool,
}

impl PathSwitches {
    /// From the `[channel]` switches of `s`.
    pub fn from_settings(s: &ChannelSettings) -> Self {
        let c = &s.channel;
        PathSwitches {
            los: c.los,
            ground: c.ground_reflection,
            target: c.target_paths,
            ground_target: c.ground_target_paths,
            target_ground: c.target_ground_paths,
            scatterer: true,
        }
    }

    /// Is `kind` on?
    pub fn allows(&self, kind: PathKind) -> bool {
        match kind {
            PathKind::Los => self.los,
            PathKind::Ground => self.ground,
            PathKind::Target => self.target,
            PathKind::GroundTarget => self.ground_target,
            PathKind::TargetGround => self.target_ground,
            PathKind::Scatterer => self.scatterer,
            // Rotor blades ride on the direct target path's switch.
            PathKind::Rotor => self.target,
        }
    }
}

struct PointTarget {
    rcs_m2: f64,
    rotors: Option<Rotors>,
    trajectory: Option<Trajectory>,
    position_m: Vec3,
}

/// The built-in geometric propagation model of one scene.
pub struct GeometricModel {
    geometry: BistaticGeometry,
    wavelength_m: f64,
    ground: Ground,
    switches: PathSwitches,
    targets: Vec<PointTarget>,
    scatterers: Vec<PointTarget>,
}

/// Parse `channel.polarization`.
pub fn polarization_of(s: &ChannelSettings) -> Result<Polarization, ChannelError> {
    match s.channel.polarization.as_str() {
        "vertical" => Ok(Polarization::Vertical),
        "horizontal" => Ok(Polarization::Horizontal),
        other => Err(ChannelError::config(
            "channel.polarization",
            format!("must be `vertical` or `horizontal`, got `{other}`"),
        )),
    }
}

impl GeometricModel {
    /// The model of the scene of `s`.
    pub fn new(s: &ChannelSettings) -> Result<Self, ChannelError> {
        let ground = Ground::new(
            s.channel.ground_relative_permittivity,
            s.channel.ground_conductivity_s_per_m,
            s.waveform.carrier_hz,
            polarization_of(s)?,
        );
        let mut scatterers = Vec::new();
        for (i, sc) in s.channel.scatterers.iter().enumerate() {
            let p = Vec3::from_array(sc.position_m);
            if !p.is_finite() || p.z < 0.0 {
                return Err(ChannelError::config(
                    format!("channel.scatterers[{i}].position_m"),
                    "must be finite and not below the ground (z >= 0)",
                ));
            }
            scatterers.push(PointTarget {
                rcs_m2: db_to_lin(sc.rcs_dbsm),
                rotors: None,
                trajectory: None,
                position_m: p,
            });
        }
        Ok(GeometricModel {
            geometry: s.geometry,
            wavelength_m: s.waveform.wavelength_m,
            ground,
            switches: PathSwitches::from_settings(s),
            targets: s
                .targets
                .iter()
                .map(|t| PointTarget {
                    rcs_m2: db_to_lin(t.rcs_dbsm),
                    rotors: t.rotors,
                    trajectory: Some(t.trajectory.clone()),
                    position_m: Vec3::ZERO,
                })
                .collect(),
            scatterers,
        })
    }

    /// Override the path switches (e.g. the benchmark turns every path on).
    pub fn set_switches(&mut self, switches: PathSwitches) {
        self.switches = switches;
    }

    /// The path switches in force.
    pub fn switches(&self) -> PathSwitches {
        self.switches
    }

    /// The ground model in force.
    pub fn ground(&self) -> &Ground {
        &self.ground
    }

    fn dir(&self, d: Vec3) -> (f64, f64) {
        let u = d.unit();
        (
            u.dot(self.geometry.array.column_axis),
            u.dot(self.geometry.array.row_axis),
        )
    }

    /// Append the paths that do not move (LOS, ground, scatterers).
    pub fn static_rays(&self, out: &mut Vec<Ray>) {
        let g = self.geometry.gnb_m;
        let u = self.geometry.ue_m;
        let lam = self.wavelength_m;
        if self.switches.los {
            let d = (u - g).norm();
            let (cc, cr) = self.dir(u - g);
            out.push(Ray {
                kind: PathKind::Los,
                target: None,
                amplitude: Complex64::new(lam / (4.0 * PI * d), 0.0),
                length_m: d,
                length_rate_mps: 0.0,
                cos_col: cc,
                cos_row: cr,
            });
        }
        if self.switches.ground {
            let ui = image(u);
            let d = (g - ui).norm();
            let gamma = self.ground.reflection(grazing_angle_rad(u, g));
            let (cc, cr) = self.dir(ui - g);
            out.push(Ray {
                kind: PathKind::Ground,
                target: None,
                amplitude: gamma * (lam / (4.0 * PI * d)),
                length_m: d,
                length_rate_mps: 0.0,
                cos_col: cc,
                cos_row: cr,
            });
        }
        if self.switches.scatterer {
            for s in &self.scatterers {
                self.bistatic(
                    s.position_m,
                    Vec3::ZERO,
                    s.rcs_m2,
                    None,
                    PathKind::Scatterer,
                    out,
                );
            }
        }
    }

    /// Append the paths of every target live at `t_s`.
    pub fn target_rays(&self, t_s: f64, out: &mut Vec<Ray>) {
        for (i, tgt) in self.targets.iter().enumerate() {
            let Some((p, v)) = tgt.trajectory.as_ref().and_then(|tr| tr.state_at(t_s)) else {
                continue;
            };
            if self.switches.target {
                self.bistatic(p, v, tgt.rcs_m2, Some(i), PathKind::Target, out);
            }
            if self.switches.ground_target {
                self.bistatic(p, v, tgt.rcs_m2, Some(i), PathKind::GroundTarget, out);
            }
            if self.switches.target_ground {
                self.bistatic(p, v, tgt.rcs_m2, Some(i), PathKind::TargetGround, out);
            }
            if let (true, Some(rotors)) = (self.switches.target, &tgt.rotors) {
                self.rotor_rays(rotors, p, v, t_s, i, out);
            }
        }
    }

    /// Append one `rotor` ray per blade of `rotors` on a body at `p`, velocity `v`.
    fn rotor_rays(
        &self,
        rotors: &Rotors,
        p: Vec3,
        v: Vec3,
        t_s: f64,
        i: usize,
        out: &mut Vec<Ray>,
    ) {
        let (g, u) = (self.geometry.gnb_m, self.geometry.ue_m);
        for r in 0..rotors.count {
            for k in 0..rotors.blades {
                let Some(b) = rotors.blade(p, v, r, k, t_s, u, g, self.wavelength_m) else {
                    continue;
                };
                let (cc, cr) = self.dir(b.midpoint_m - g);
                out.push(Ray {
                    kind: PathKind::Rotor,
                    target: Some(i),
                    amplitude: Complex64::new(b.amplitude, 0.0),
                    length_m: b.length_m,
                    length_rate_mps: b.length_rate_mps,
                    cos_col: cc,
                    cos_row: cr,
                });
            }
        }
    }

    /// Append every path at `t_s` (static first, then targets in scenario order).
    pub fn rays_at(&self, t_s: f64, out: &mut Vec<Ray>) {
        self.static_rays(out);
        self.target_rays(t_s, out);
    }

    fn bistatic(
        &self,
        p: Vec3,
        v: Vec3,
        rcs_m2: f64,
        target: Option<usize>,
        kind: PathKind,
        out: &mut Vec<Ray>,
    ) {
        let g = self.geometry.gnb_m;
        let u = self.geometry.ue_m;
        let lam = self.wavelength_m;
        // Tx-side and Rx-side legs (ground bounces via images) and the reflection factor.
        let (tx_from, rx_to, gamma, arrival) = match kind {
            PathKind::GroundTarget => (
                image(u),
                g,
                self.ground.reflection(grazing_angle_rad(u, p)),
                p - g,
            ),
            PathKind::TargetGround => (
                u,
                image(g),
                self.ground.reflection(grazing_angle_rad(p, g)),
                image(p) - g,
            ),
            _ => (u, g, Complex64::new(1.0, 0.0), p - g),
        };
        let dt = p - tx_from;
        let dr = p - rx_to;
        let rt = dt.norm();
        let rr = dr.norm();
        if rt <= 0.0 || rr <= 0.0 {
            return;
        }
        let amp = lam * rcs_m2.sqrt() / ((4.0 * PI).powf(1.5) * rt * rr);
        let (cc, cr) = self.dir(arrival);
        out.push(Ray {
            kind,
            target,
            amplitude: gamma * amp,
            length_m: rt + rr,
            length_rate_mps: v.dot(dt.unit() + dr.unit()),
            cos_col: cc,
            cos_row: cr,
        });
    }
}
