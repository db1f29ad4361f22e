//! Building trajectories from a target's segments: straight legs at their own
//! speeds, coordinated turns between legs, hovers, and an acceleration limit.
//! The result is the plain `isac_types::Trajectory` the channel emulator and
//! the truth share (re-exported here).
//!
//! Rules (see `docs/scenario.md`):
//!
//! * A turn at the end of leg `k` is a circular arc tangent to legs `k` and
//!   `k + 1` (it cuts the corner), flown at leg `k`'s speed; with a turn rate
//!   `omega` the radius is `v_k / omega`, so the heading rate is `v / r`.
//! * Without `accel_mps2` speed changes are instantaneous (the old form). With
//!   it, a leg starts by ramping from the speed it is entered at to its own
//!   speed, and a leg followed by a hold ends by ramping down to rest at its
//!   end point; the target enters the scene at its first leg's speed.
//! * A hold keeps the target at rest (velocity 0) at the current point.

use isac_types::{PathPiece, SpeedPiece, Vec3};

pub use isac_types::Trajectory;

/// How a leg turns into the next one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Turn {
    /// Arc radius, m.
    RadiusM(f64),
    /// Heading rate, deg/s.
    RateDps(f64),
}

/// One validated segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Segment {
    /// Fly straight to `to_m` at `speed_mps`, turning into the next leg.
    Fly {
        /// End point, ENU m.
        to_m: Vec3,
        /// Speed, m/s (> 0).
        speed_mps: f64,
        /// Turn into the next leg, if any.
        turn: Option<Turn>,
    },
    /// Hover for `duration_s` (> 0).
    Hold {
        /// Duration, s.
        duration_s: f64,
    },
}

/// A field (relative to the target, e.g. `segments[2].hold_s`) and what is
/// wrong with it.
pub type PlanError = (String, String);

struct Leg {
    from: Vec3,
    dir: Vec3,
    len: f64,
    speed: f64,
    /// Tangent lengths taken by the turns at the start and at the end.
    t_in: f64,
    t_out: f64,
    /// Outgoing arc: (centre, radius, radial, arc length).
    arc: Option<(Vec3, f64, Vec3, f64)>,
}

/// Build the trajectory of `segments` flown from `start_m` at `start_time_s`.
pub fn build(
    start_m: Vec3,
    segments: &[Segment],
    accel_mps2: Option<f64>,
    start_time_s: f64,
) -> Result<Trajectory, PlanError> {
    let seg = |k: usize, f: &str| format!("segments[{k}].{f}");
    if segments.is_empty() {
        return Err(("segments".into(), "needs at least one segment".into()));
    }
    // Geometry of every leg, indexed by segment.
    let mut legs: Vec<Option<Leg>> = Vec::with_capacity(segments.len());
    let mut here = start_m;
    for (k, s) in segments.iter().enumerate() {
        match *s {
            Segment::Fly {
                to_m, speed_mps, ..
            } => {
                let len = (to_m - here).norm();
                if len < 1e-6 {
                    return Err((seg(k, "to_m"), "repeats the point the leg starts at".into()));
                }
                legs.push(Some(Leg {
                    from: here,
                    dir: (to_m - here) * (1.0 / len),
                    len,
                    speed: speed_mps,
                    t_in: 0.0,
                    t_out: 0.0,
                    arc: None,
                }));
                here = to_m;
            }
            Segment::Hold { .. } => legs.push(None),
        }
    }
    // Turns.
    for k in 0..segments.len() {
        let Segment::Fly {
            to_m,
            turn: Some(turn),
            ..
        } = segments[k]
        else {
            continue;
        };
        let field = match turn {
            Turn::RadiusM(_) => seg(k, "turn_radius_m"),
            Turn::RateDps(_) => seg(k, "turn_rate_dps"),
        };
        let (Some(a), Some(Some(b))) = (legs[k].as_ref(), legs.get(k + 1)) else {
            return Err((field, "a turn needs a flight leg right after it".into()));
        };
        let r = match turn {
            Turn::RadiusM(r) => r,
            Turn::RateDps(w) => a.speed / w.to_radians(),
        };
        let theta = a.dir.dot(b.dir).clamp(-1.0, 1.0).acos();
        if theta < 1e-9 {
            continue;
        }
        if theta > std::f64::consts::PI - 1e-3 {
            return Err((field, "cannot turn back along the leg it came from".into()));
        }
        let t = r * (theta / 2.0).tan();
        let room_a = a.len - a.t_in;
        if t > room_a + 1e-9 || t > b.len + 1e-9 {
            return Err((
                field,
                format!(
                    "a {:.0} deg turn of radius {r:.2} m needs {t:.2} m of each leg; \
                     they have {room_a:.2} m and {:.2} m",
                    theta.to_degrees(),
                    b.len
                ),
            ));
        }
        let bis = b.dir - a.dir;
        let bis = bis * (1.0 / bis.norm());
        let centre = to_m + bis * (r / (theta / 2.0).cos());
        let p1 = to_m - a.dir * t;
        let radial = (p1 - centre) * (1.0 / (p1 - centre).norm());
        if let Some(Some(a)) = legs.get_mut(k) {
            a.t_out = t;
            a.arc = Some((centre, r, radial, r * theta));
        }
        if let Some(Some(b)) = legs.get_mut(k + 1) {
            b.t_in = t;
        }
    }
    // Path and speed profile.
    let mut pieces = Vec::new();
    let mut profile = Vec::new();
    let (mut t, mut s) = (start_time_s, 0.0);
    let mut v = legs.iter().flatten().next().map_or(0.0, |l| l.speed);
    let mut push = |t: &mut f64, s: &mut f64, v0: f64, a: f64, dur: f64| {
        if dur > 0.0 {
            profile.push(SpeedPiece {
                t0_s: *t,
                s0_m: *s,
                v0_mps: v0,
                a_mps2: a,
                duration_s: dur,
            });
            *t += dur;
            *s += v0 * dur + 0.5 * a * dur * dur;
        }
    };
    for (k, (sg, leg)) in segments.iter().zip(&legs).enumerate() {
        let Some(l) = leg else {
            if let Segment::Hold { duration_s } = *sg {
                push(&mut t, &mut s, 0.0, 0.0, duration_s);
            }
            v = 0.0;
            continue;
        };
        let straight = l.len - l.t_in - l.t_out;
        if straight > 1e-9 {
            pieces.push((
                PathPiece::Line {
                    start_m: l.from + l.dir * l.t_in,
                    dir: l.dir,
                },
                straight,
            ));
        }
        let arc_len = l.arc.map_or(0.0, |a| a.3);
        if let Some((centre_m, radius_m, radial, len)) = l.arc {
            pieces.push((
                PathPiece::Arc {
                    centre_m,
                    radius_m,
                    radial,
                    tangent: l.dir,
                },
                len,
            ));
        }
        let stops = matches!(segments.get(k + 1), Some(Segment::Hold { .. }));
        let leg_end = s + straight + arc_len;
        match accel_mps2 {
            None => push(&mut t, &mut s, l.speed, 0.0, (straight + arc_len) / l.speed),
            Some(a) => {
                let d_in = (l.speed * l.speed - v * v).abs() / (2.0 * a);
                let d_out = if stops {
                    l.speed * l.speed / (2.0 * a)
                } else {
                    0.0
                };
                if d_in + d_out > straight + 1e-9 {
                    return Err((
                        seg(k, "to_m"),
                        format!(
                            "the leg's {straight:.2} m of straight flight is too short to go from \
                             {v:.2} to {:.2} m/s{} at accel_mps2 = {a} (needs {:.2} m)",
                            l.speed,
                            if stops { " and stop" } else { "" },
                            d_in + d_out
                        ),
                    ));
                }
                let sign = if l.speed >= v { 1.0 } else { -1.0 };
                push(&mut t, &mut s, v, sign * a, (l.speed - v).abs() / a);
                let cruise = straight + arc_len - d_in - d_out;
                push(&mut t, &mut s, l.speed, 0.0, cruise / l.speed);
                if stops {
                    push(&mut t, &mut s, l.speed, -a, l.speed / a);
                }
            }
        }
        // Pin the arc length to the leg's end against rounding.
        s = leg_end;
        v = l.speed;
    }
    Ok(Trajectory::from_parts(
        start_m,
        pieces,
        profile,
        start_time_s,
    ))
}

#[cfg(test)]
#[path = "trajectory_tests.rs"]
mod tests;
