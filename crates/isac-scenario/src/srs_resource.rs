//! Each UE's SRS resource and the rules that keep several UEs' SRS apart at
//! the gNB (TS 38.211 sec. 6.4.1.4; TS 38.331 `SRS-Resource`).
//!
//! All UEs of a scene share the `[waveform]`'s bandwidth, comb size and
//! sequence group; each has its own comb offset `k_TC`, cyclic shift
//! `n_cs`, symbol, periodicity and slot offset. Two resources **meet** when
//! some slot carries both on the same symbol: slot offsets `o_a`, `o_b` of
//! periodicities `P_a`, `P_b` meet iff `o_a = o_b (mod gcd(P_a, P_b))`.
//! Resources that meet are separated
//!
//! * by the comb: different `k_TC` occupy disjoint tones (exactly orthogonal);
//! * by the cyclic shift, on one comb: `n_cs` multiplies tone `n` by
//!   `exp(j 2 pi n_cs n / n_cs_max)`, a delay of `n_cs / (n_cs_max K df)`.
//!   The gNB separates the shifts in the delay domain, so each UE's echoes
//!   must stay inside its window: the excess path of every echo in the scene
//!   must be shorter than `c d / (n_cs_max K df)`, with `d` the circular
//!   distance between the two shifts. Past it one UE's echoes alias into
//!   the other's delay profile.
//!
//! Two resources that meet with the same comb offset and cyclic shift
//! collide: the validator refuses them and names both UEs.

use isac_types::Vec3;
use serde::Serialize;

/// Speed of light, m/s.
const C_MPS: f64 = 299_792_458.0;

/// Default SRS symbol: the last of the slot (TS 38.331 `startPosition` 0).
pub const DEFAULT_SYMBOL: usize = 13;

/// OFDM symbols per slot (normal cyclic prefix).
pub const SYMBOLS_PER_SLOT: usize = 14;

/// One UE's SRS resource, every field resolved.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct SrsResource {
    /// Comb offset `k_TC`.
    pub comb_offset: usize,
    /// Cyclic shift `n_SRS^cs`.
    pub cyclic_shift: usize,
    /// OFDM symbol in the slot (0 .. 13).
    pub symbol: usize,
    /// Periodicity, slots.
    pub periodicity_slots: u32,
    /// Slot offset within the period.
    pub slot_offset: u32,
}

/// The cell-wide facts the separation rules need.
#[derive(Debug, Clone, Copy)]
pub struct SharedSrs {
    /// Transmission comb `K` (2, 4 or 8).
    pub comb: usize,
    /// Subcarrier spacing, Hz.
    pub scs_hz: f64,
}

impl SharedSrs {
    /// Cyclic shifts of one comb, `n_cs_max` (8, 12 or 6 for comb 2, 4, 8).
    pub fn cyclic_shifts(&self) -> usize {
        match self.comb {
            4 => 12,
            8 => 6,
            _ => 8,
        }
    }

    /// Path length one cyclic-shift step separates, m: `c / (n_cs_max K df)`.
    pub fn shift_window_m(&self) -> f64 {
        C_MPS / (self.cyclic_shifts() as f64 * self.comb as f64 * self.scs_hz)
    }
}

fn gcd(a: u32, b: u32) -> u32 {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

impl SrsResource {
    /// Some slot carries both resources on the same symbol.
    pub fn meets(&self, other: &SrsResource) -> bool {
        let g = gcd(self.periodicity_slots, other.periodicity_slots).max(1);
        self.symbol == other.symbol && self.slot_offset % g == other.slot_offset % g
    }

    /// Circular distance between the two cyclic shifts, in shift steps.
    pub fn shift_distance(&self, other: &SrsResource, shared: &SharedSrs) -> usize {
        let n = shared.cyclic_shifts();
        let d = (self.cyclic_shift + n - other.cyclic_shift % n) % n;
        d.min(n - d)
    }
}

/// Why two UEs' resources cannot share the cell.
#[derive(Debug, Clone, PartialEq)]
pub enum Clash {
    /// Same symbol, meeting slots, same comb offset and cyclic shift.
    Collide {
        /// The slots in which they meet repeat every this many slots.
        every_slots: u32,
    },
    /// Separated by cyclic shift only, and the scene's echoes outrun the window.
    ShiftWindow {
        /// Path length the two shifts' distance separates, m.
        window_m: f64,
        /// Longest excess path of an echo in the scene for either UE, m.
        excess_m: f64,
    },
}

/// The clash between resources `a` and `b` of UEs at `ue_a_m` and `ue_b_m`,
/// if any; `corners_m` bounds the volume targets fly in (the excess path
/// `|p - g| + |p - u| - |g - u|` is convex in `p`, so its maximum over a box
/// is at a corner).
pub fn clash(
    (a, ue_a_m): (&SrsResource, Vec3),
    (b, ue_b_m): (&SrsResource, Vec3),
    gnb_m: Vec3,
    corners_m: &[Vec3],
    shared: &SharedSrs,
) -> Option<Clash> {
    if !a.meets(b) || a.comb_offset != b.comb_offset {
        return None;
    }
    let d = a.shift_distance(b, shared);
    if d == 0 {
        return Some(Clash::Collide {
            every_slots: lcm(a.periodicity_slots, b.periodicity_slots),
        });
    }
    let excess = |u: Vec3| {
        corners_m
            .iter()
            .map(|&p| (p - gnb_m).norm() + (p - u).norm() - (gnb_m - u).norm())
            .fold(0.0, f64::max)
    };
    let excess_m = excess(ue_a_m).max(excess(ue_b_m));
    let window_m = d as f64 * shared.shift_window_m();
    (excess_m >= window_m).then_some(Clash::ShiftWindow { window_m, excess_m })
}

fn lcm(a: u32, b: u32) -> u32 {
    let g = gcd(a, b).max(1);
    a / g * b
}

#[cfg(test)]
mod tests {
    use super::*;

    fn res(comb_offset: usize, cs: usize, sym: usize, p: u32, o: u32) -> SrsResource {
        SrsResource {
            comb_offset,
            cyclic_shift: cs,
            symbol: sym,
            periodicity_slots: p,
            slot_offset: o,
        }
    }

    const SHARED: SharedSrs = SharedSrs {
        comb: 2,
        scs_hz: 30e3,
    };

    #[test]
    fn slot_offsets_meet_modulo_the_gcd_of_the_periodicities() {
        // 20 and 8 slots: gcd 4. Offsets 1 and 5 meet (slot 21 carries both);
        // offsets 1 and 6 never do (6 mod 4 = 2, 1 mod 4 = 1).
        assert!(res(0, 0, 13, 20, 1).meets(&res(0, 0, 13, 8, 5)));
        assert!(!res(0, 0, 13, 20, 1).meets(&res(0, 0, 13, 8, 6)));
        // Same slots, other symbol: they never share a symbol.
        assert!(!res(0, 0, 13, 20, 0).meets(&res(0, 0, 12, 20, 0)));
    }

    #[test]
    fn the_cyclic_shift_window_is_c_over_ncs_comb_scs() {
        // Comb 2 at 30 kHz: 8 shifts, 1 / (8 * 2 * 30 kHz) = 2.0833 us = 624.6 m.
        assert!((SHARED.shift_window_m() - 299_792_458.0 / 480e3).abs() < 1e-9);
        assert!((SHARED.shift_window_m() - 624.57).abs() < 0.01);
        // Circular distance: shifts 1 and 7 of 8 are 2 apart.
        assert_eq!(
            res(0, 1, 13, 20, 0).shift_distance(&res(0, 7, 13, 20, 0), &SHARED),
            2
        );
    }

    #[test]
    fn equal_resources_collide_and_other_combs_never_do() {
        let g = Vec3::new(0.0, 0.0, 10.0);
        let (u1, u2) = (Vec3::new(100.0, 0.0, 1.5), Vec3::new(0.0, 100.0, 1.5));
        let corners = [Vec3::new(50.0, 50.0, 50.0)];
        let a = res(0, 0, 13, 20, 0);
        assert_eq!(
            clash((&a, u1), (&a, u2), g, &corners, &SHARED),
            Some(Clash::Collide { every_slots: 20 })
        );
        let b = res(1, 0, 13, 20, 0);
        assert_eq!(clash((&a, u1), (&b, u2), g, &corners, &SHARED), None);
    }

    #[test]
    fn a_shift_window_shorter_than_the_scenes_echoes_is_a_clash() {
        let g = Vec3::new(0.0, 0.0, 0.0);
        let (u1, u2) = (Vec3::new(100.0, 0.0, 0.0), Vec3::new(-100.0, 0.0, 0.0));
        // A corner at (0, 400, 0): excess = 400 + sqrt(100^2 + 400^2) - 100 = 712.31 m.
        let far = [Vec3::new(0.0, 400.0, 0.0)];
        let a = res(0, 0, 13, 20, 0);
        let b = res(0, 1, 13, 20, 0);
        match clash((&a, u1), (&b, u2), g, &far, &SHARED) {
            Some(Clash::ShiftWindow { window_m, excess_m }) => {
                assert!((excess_m - (400.0 + 412.3106 - 100.0)).abs() < 1e-3);
                assert!((window_m - 624.57).abs() < 0.01);
            }
            other => panic!("expected a shift-window clash, got {other:?}"),
        }
        // Two steps apart the window is 1249 m: no clash.
        let c = res(0, 2, 13, 20, 0);
        assert_eq!(clash((&a, u1), (&c, u2), g, &far, &SHARED), None);
    }
}
