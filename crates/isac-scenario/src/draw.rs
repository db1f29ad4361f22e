//! Random manoeuvring trajectories (`isac scenarios draw`): one target drawn
//! into a base scenario, deterministic by seed, validated before it is
//! returned.
//!
//! Kinds (all level, 30-60 m AGL, inside the scene with a 10 m margin):
//!
//! * `turns`: five legs of 25-50 m at 3-6 m/s, heading changes of 30-120
//!   deg flown as coordinated turns at 10-30 deg/s;
//! * `stop-and-go`: four legs of 20-40 m at 2-5 m/s with 2-8 s hovers
//!   between them and a 1-3 m/s^2 acceleration limit;
//! * `hover`: an approach leg, a 20-40 s hover and a departure leg;
//! * `fast`: three legs of 50-90 m at 10-20 m/s with 10-20 m radius turns.

use crate::overrides::Overrides;
use crate::validate::Scenario;
use crate::ScenarioError;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::str::FromStr;
use toml::{Table, Value};

/// What the drawn target does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DrawKind {
    /// Legs joined by coordinated turns.
    Turns,
    /// Legs with hovers between them.
    StopAndGo,
    /// Approach, long hover, departure.
    Hover,
    /// Fast legs (range rate folded at the default period).
    Fast,
}

impl DrawKind {
    /// The kind as written on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            DrawKind::Turns => "turns",
            DrawKind::StopAndGo => "stop-and-go",
            DrawKind::Hover => "hover",
            DrawKind::Fast => "fast",
        }
    }
}

impl FromStr for DrawKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "turns" => Ok(DrawKind::Turns),
            "stop-and-go" => Ok(DrawKind::StopAndGo),
            "hover" => Ok(DrawKind::Hover),
            "fast" => Ok(DrawKind::Fast),
            o => Err(format!(
                "unknown kind `{o}`: one of turns, stop-and-go, hover, fast"
            )),
        }
    }
}

/// Name of the drawn target.
pub const DRAWN_TARGET: &str = "UAV-D";

/// Plans tried before giving up on a scene too small for the kind.
const ATTEMPTS: usize = 200;

fn round1(x: f64) -> f64 {
    (x * 10.0).round() / 10.0
}

struct Box2 {
    x: (f64, f64),
    y: (f64, f64),
}

/// A random walk of `legs` level legs inside `b`.
fn walk(
    rng: &mut ChaCha8Rng,
    b: &Box2,
    z: f64,
    legs: usize,
    len: (f64, f64),
    turn_deg: (f64, f64),
) -> Option<Vec<[f64; 3]>> {
    let mut p = (rng.gen_range(b.x.0..b.x.1), rng.gen_range(b.y.0..b.y.1));
    let mut heading: f64 = rng.gen_range(0.0..360.0);
    let mut pts = vec![[round1(p.0), round1(p.1), z]];
    for k in 0..legs {
        let mut placed = false;
        for _ in 0..50 {
            let turn = if k == 0 {
                0.0
            } else {
                let t = rng.gen_range(turn_deg.0..=turn_deg.1);
                if rng.gen_bool(0.5) {
                    t
                } else {
                    -t
                }
            };
            let h = if k == 0 {
                rng.gen_range(0.0..360.0)
            } else {
                heading + turn
            };
            let l = rng.gen_range(len.0..len.1);
            let q = (
                p.0 + l * h.to_radians().cos(),
                p.1 + l * h.to_radians().sin(),
            );
            if q.0 > b.x.0 && q.0 < b.x.1 && q.1 > b.y.0 && q.1 < b.y.1 {
                p = q;
                heading = h;
                pts.push([round1(p.0), round1(p.1), z]);
                placed = true;
                break;
            }
        }
        if !placed {
            return None;
        }
    }
    Some(pts)
}

fn point(p: [f64; 3]) -> Value {
    Value::Array(p.iter().map(|&x| Value::Float(x)).collect())
}

fn leg(to: [f64; 3], speed: f64) -> Table {
    let mut t = Table::new();
    t.insert("to_m".into(), point(to));
    t.insert("speed_mps".into(), Value::Float(round1(speed)));
    t
}

fn hold(s: f64) -> Table {
    let mut t = Table::new();
    t.insert("hold_s".into(), Value::Float(round1(s)));
    t
}

/// One target of `kind` as a TOML table.
fn plan(rng: &mut ChaCha8Rng, kind: DrawKind, b: &Box2, z_max: f64) -> Option<Table> {
    let z = round1(rng.gen_range(30.0..60.0f64).min(z_max - 1.0).max(1.0));
    let mut segs: Vec<Table> = Vec::new();
    let mut accel = None;
    let pts = match kind {
        DrawKind::Turns => {
            let pts = walk(rng, b, z, 5, (25.0, 50.0), (30.0, 120.0))?;
            for (k, p) in pts[1..].iter().enumerate() {
                let mut s = leg(*p, rng.gen_range(3.0..6.0));
                if k + 2 < pts.len() {
                    let rate = round1(rng.gen_range(10.0..30.0));
                    s.insert("turn_rate_dps".into(), Value::Float(rate));
                }
                segs.push(s);
            }
            pts
        }
        DrawKind::StopAndGo => {
            let pts = walk(rng, b, z, 4, (20.0, 40.0), (0.0, 90.0))?;
            for (k, p) in pts[1..].iter().enumerate() {
                segs.push(leg(*p, rng.gen_range(2.0..5.0)));
                if k + 2 < pts.len() {
                    segs.push(hold(rng.gen_range(2.0..8.0)));
                }
            }
            accel = Some(round1(rng.gen_range(1.0..3.0)));
            pts
        }
        DrawKind::Hover => {
            let pts = walk(rng, b, z, 2, (25.0, 45.0), (30.0, 150.0))?;
            segs.push(leg(pts[1], rng.gen_range(2.0..4.0)));
            segs.push(hold(rng.gen_range(20.0..40.0)));
            segs.push(leg(pts[2], rng.gen_range(2.0..4.0)));
            accel = Some(round1(rng.gen_range(1.0..2.0)));
            pts
        }
        DrawKind::Fast => {
            let pts = walk(rng, b, z, 3, (50.0, 90.0), (30.0, 90.0))?;
            for (k, p) in pts[1..].iter().enumerate() {
                let mut s = leg(*p, rng.gen_range(10.0..20.0));
                if k + 2 < pts.len() {
                    let r = round1(rng.gen_range(10.0..20.0));
                    s.insert("turn_radius_m".into(), Value::Float(r));
                }
                segs.push(s);
            }
            pts
        }
    };
    let mut t = Table::new();
    t.insert("name".into(), Value::String(DRAWN_TARGET.into()));
    t.insert(
        "rcs_dbsm".into(),
        Value::Float(round1(rng.gen_range(-16.0..-8.0))),
    );
    t.insert("start_m".into(), point(pts[0]));
    if let Some(a) = accel {
        t.insert("accel_mps2".into(), Value::Float(a));
    }
    t.insert(
        "segments".into(),
        Value::Array(segs.into_iter().map(Value::Table).collect()),
    );
    Some(t)
}

/// Draw one target of `kind` into the scenario `base` (TOML text, named
/// `base_name` in errors and in the header), replacing its targets; the
/// result is a validated scenario file.
pub fn draw(
    base: &str,
    base_name: &str,
    kind: DrawKind,
    seed: u64,
) -> Result<String, ScenarioError> {
    let s = Scenario::from_toml_str(base, base_name, &Overrides::default())?;
    let mut table: Table = toml::from_str(base).map_err(|e| ScenarioError::Syntax {
        file: base_name.to_string(),
        message: e.message().trim().replace('\n', " "),
    })?;
    let m = 10.0;
    let b = Box2 {
        x: (s.scene.x_min_m + m, s.scene.x_max_m - m),
        y: (s.scene.y_min_m + m, s.scene.y_max_m - m),
    };
    let kind_name = kind.as_str();
    let name = format!("drawn-{kind_name}-{seed}");
    table.insert("name".into(), Value::String(name.clone()));
    table.insert(
        "description".into(),
        Value::String(format!(
            "One drawn {kind_name} target (seed {seed}) in the scene of {}",
            s.name
        )),
    );
    if let Some(Value::Table(scene)) = table.get_mut("scene") {
        scene.remove("duration_s");
    }
    if let Some(Value::Table(ch)) = table.get_mut("channel") {
        if let Some(Value::Table(re)) = ch.get_mut("realism") {
            if re.contains_key("sphere_radius_m") {
                let mut r = Table::new();
                r.insert(DRAWN_TARGET.into(), Value::Float(2.0));
                re.insert("sphere_radius_m".into(), Value::Table(r));
            }
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut last_err = None;
    for _ in 0..ATTEMPTS {
        let Some(t) = plan(&mut rng, kind, &b, s.scene.z_max_m) else {
            continue;
        };
        table.insert("targets".into(), Value::Array(vec![Value::Table(t)]));
        let text = toml::to_string(&table).map_err(|e| ScenarioError::Field {
            file: base_name.to_string(),
            field: "targets".into(),
            message: e.to_string(),
        })?;
        match Scenario::from_toml_str(&text, &name, &Overrides::default()) {
            Ok(_) => return Ok(text),
            Err(e) => last_err = Some(e),
        }
    }
    Err(last_err.unwrap_or_else(|| ScenarioError::Field {
        file: base_name.to_string(),
        field: "scene".into(),
        message: format!("no {kind_name} trajectory fits inside the scene after {ATTEMPTS} tries"),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = include_str!("../../../scenarios/paper-3uav.toml");

    #[test]
    fn every_kind_draws_a_valid_deterministic_scene() {
        for kind in ["turns", "stop-and-go", "hover", "fast"] {
            let k: DrawKind = kind.parse().unwrap();
            let a = draw(BASE, "paper-3uav", k, 7).unwrap();
            assert_eq!(a, draw(BASE, "paper-3uav", k, 7).unwrap(), "{kind}");
            assert_ne!(a, draw(BASE, "paper-3uav", k, 8).unwrap(), "{kind}");
            let s = Scenario::from_toml_str(&a, "drawn.toml", &Default::default()).unwrap();
            assert_eq!(s.targets.len(), 1);
            assert_eq!(s.targets[0].name, DRAWN_TARGET);
        }
        assert!("loop"
            .parse::<DrawKind>()
            .unwrap_err()
            .contains("stop-and-go"));
    }

    #[test]
    fn the_kinds_do_what_they_say() {
        let speeds = |kind: DrawKind| {
            let text = draw(BASE, "paper-3uav", kind, 3).unwrap();
            let s = Scenario::from_toml_str(&text, "drawn.toml", &Default::default()).unwrap();
            let tr = &s.targets[0].trajectory;
            (0..s.cpi_count)
                .filter_map(|k| tr.state_at(s.cpi_time_s(k)))
                .map(|(_, v)| v.norm())
                .collect::<Vec<f64>>()
        };
        assert!(speeds(DrawKind::Fast).iter().all(|v| *v >= 10.0 - 1e-9));
        let hover = speeds(DrawKind::Hover);
        assert!(
            hover.iter().filter(|v| **v == 0.0).count() >= 20,
            "{hover:?}"
        );
        assert!(speeds(DrawKind::StopAndGo).contains(&0.0));
        assert!(speeds(DrawKind::Turns).iter().all(|v| *v > 0.0));
    }
}
