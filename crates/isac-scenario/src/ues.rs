//! The scenario's UEs validated: each UE's place, power and SRS resource,
//! the rules that keep several UEs' SRS apart ([`crate::srs_resource`]),
//! and one single-pair scenario per UE for the design screens.
//!
//! UE 0 is pair 1 and its resource is the `[waveform]`'s: a resource field
//! it writes must equal the waveform's. Every other UE takes the waveform's
//! periodicity and NR's default symbol and slot offset unless it writes its
//! own; with several UEs the waveform's period must be an NR periodicity.

use crate::design_waveform::{nr_period_slots, slot_s, NR_SRS_PERIODS_SLOTS};
use crate::raw::{RawScenario, RawUe};
use crate::srs_resource::{clash, Clash, SharedSrs, SrsResource, DEFAULT_SYMBOL, SYMBOLS_PER_SLOT};
use crate::ue_list::{UeList, MAX_UES};
use crate::{Scenario, ScenarioError};
use isac_types::Vec3;
use serde::Serialize;

/// One UE of the scene with its resolved SRS resource.
#[derive(Debug, Clone, Serialize)]
pub struct PairUe {
    /// Position, ENU m.
    pub position_m: Vec3,
    /// Transmit power, dBm.
    pub tx_power_dbm: f64,
    /// Its SRS resource.
    pub resource: SrsResource,
}

fn err(file: &str, field: String, message: String) -> ScenarioError {
    ScenarioError::Field {
        file: file.to_string(),
        field,
        message,
    }
}

/// Validate every UE of `raw` (after the waveform's own checks) against
/// the gNB at `gnb_m`.
pub(crate) fn resolve(
    raw: &RawScenario,
    file: &str,
    gnb_m: Vec3,
) -> Result<Vec<PairUe>, ScenarioError> {
    let list = &raw.ue;
    let w = &raw.waveform;
    if list.is_empty() || list.len() > MAX_UES {
        return Err(err(
            file,
            "ue".into(),
            format!("declares {} UEs; a scene has 1 to {MAX_UES}", list.len()),
        ));
    }
    let wave_slots = nr_period_slots(w.srs_period_s, w.scs_hz);
    if list.len() > 1 && wave_slots.is_none() {
        return Err(err(
            file,
            "waveform.srs_period_s".into(),
            format!(
                "{} s is not an NR SRS periodicity at {} kHz (slots {:?}); several UEs \
                 need one to share the slots",
                w.srs_period_s,
                w.scs_hz / 1e3,
                NR_SRS_PERIODS_SLOTS
            ),
        ));
    }
    let shared = SharedSrs {
        comb: w.comb,
        scs_hz: w.scs_hz,
    };
    let mut out = Vec::with_capacity(list.len());
    for (k, u) in list.iter().enumerate() {
        out.push(one(list, k, u, raw, file, gnb_m, &shared, wave_slots)?);
    }
    let s = &raw.scene;
    let mut corners = Vec::with_capacity(8);
    for x in [s.x_min_m, s.x_max_m] {
        for y in [s.y_min_m, s.y_max_m] {
            for z in [0.0, s.z_max_m] {
                corners.push(Vec3::new(x, y, z));
            }
        }
    }
    for j in 1..out.len() {
        for i in 0..j {
            let (a, b) = (&out[i], &out[j]);
            let what = clash(
                (&a.resource, a.position_m),
                (&b.resource, b.position_m),
                gnb_m,
                &corners,
                &shared,
            );
            let (field, message) = match what {
                None => continue,
                Some(Clash::Collide { every_slots }) => (
                    list.field(j, "cyclic_shift"),
                    format!(
                        "{} and {} collide: both send on comb offset {}, cyclic shift {}, \
                         symbol {}, and their slots meet every {every_slots} slots; give one \
                         of them another comb_offset, cyclic_shift, symbol or slot_offset",
                        list.name(i),
                        list.name(j),
                        a.resource.comb_offset,
                        a.resource.cyclic_shift,
                        a.resource.symbol
                    ),
                ),
                Some(Clash::ShiftWindow { window_m, excess_m }) => (
                    list.field(j, "cyclic_shift"),
                    format!(
                        "{} and {} share comb offset {} and are separated by cyclic shift \
                         only ({} and {}), a window of {window_m:.0} m of path, but echoes in \
                         the scene reach {excess_m:.0} m of excess path: one UE's echoes \
                         would alias into the other's; use another comb_offset, or cyclic \
                         shifts further apart",
                        list.name(i),
                        list.name(j),
                        a.resource.comb_offset,
                        a.resource.cyclic_shift,
                        b.resource.cyclic_shift
                    ),
                ),
            };
            return Err(err(file, field, message));
        }
    }
    Ok(out)
}

#[allow(clippy::too_many_arguments)]
fn one(
    list: &UeList,
    k: usize,
    u: &RawUe,
    raw: &RawScenario,
    file: &str,
    gnb_m: Vec3,
    shared: &SharedSrs,
    wave_slots: Option<u32>,
) -> Result<PairUe, ScenarioError> {
    let f = |key: &str| list.field(k, key);
    for (i, v) in u.position_m.iter().enumerate() {
        if !v.is_finite() {
            return Err(err(
                file,
                format!("{}[{i}]", f("position_m")),
                format!("must be a finite number, got {v}"),
            ));
        }
    }
    if !u.tx_power_dbm.is_finite() {
        return Err(err(
            file,
            f("tx_power_dbm"),
            format!("must be a finite number, got {}", u.tx_power_dbm),
        ));
    }
    let position_m = Vec3::from_array(u.position_m);
    if (position_m - gnb_m).norm() < 1.0 {
        return Err(err(
            file,
            f("position_m"),
            "must be at least 1 m from the gNB".into(),
        ));
    }
    let w = &raw.waveform;
    // UE 0's resource is the waveform's: a field it writes must agree.
    if k == 0 {
        for (key, mine, wave) in [
            ("comb_offset", u.comb_offset, w.comb_offset),
            ("cyclic_shift", u.cyclic_shift, w.cyclic_shift),
        ] {
            if let Some(v) = mine.filter(|&v| v != wave) {
                return Err(err(
                    file,
                    f(key),
                    format!(
                        "is {v} but waveform.{key} is {wave}: the first UE's resource is \
                         the waveform's; write it there"
                    ),
                ));
            }
        }
        if let (Some(p), Some(wp)) = (u.periodicity_slots, wave_slots) {
            if p != wp {
                return Err(err(
                    file,
                    f("periodicity_slots"),
                    format!(
                        "is {p} but waveform.srs_period_s is {wp} slots: the first UE's \
                         resource is the waveform's; write it there"
                    ),
                ));
            }
        }
    }
    let comb_offset = u.comb_offset.unwrap_or(w.comb_offset);
    if comb_offset >= w.comb {
        return Err(err(
            file,
            f("comb_offset"),
            format!("is {comb_offset}, must be below the comb ({})", w.comb),
        ));
    }
    let cyclic_shift = u.cyclic_shift.unwrap_or(w.cyclic_shift);
    if cyclic_shift >= shared.cyclic_shifts() {
        return Err(err(
            file,
            f("cyclic_shift"),
            format!(
                "is {cyclic_shift}, must be below {} for comb {}",
                shared.cyclic_shifts(),
                w.comb
            ),
        ));
    }
    let symbol = u.symbol.unwrap_or(DEFAULT_SYMBOL);
    if symbol >= SYMBOLS_PER_SLOT {
        return Err(err(
            file,
            f("symbol"),
            format!("is {symbol}, must be below {SYMBOLS_PER_SLOT}"),
        ));
    }
    let periodicity_slots = match (u.periodicity_slots, wave_slots) {
        (Some(p), _) if !NR_SRS_PERIODS_SLOTS.contains(&p) => {
            return Err(err(
                file,
                f("periodicity_slots"),
                format!("{p} is not an NR SRS periodicity (TS 38.331: {NR_SRS_PERIODS_SLOTS:?})"),
            ))
        }
        (Some(p), _) => p,
        (None, Some(wp)) => wp,
        // A single UE on a non-NR period: one resource, nothing to share.
        (None, None) => (w.srs_period_s / slot_s(w.scs_hz)).round().max(1.0) as u32,
    };
    let slot_offset = u.slot_offset.unwrap_or(0);
    if slot_offset >= periodicity_slots {
        return Err(err(
            file,
            f("slot_offset"),
            format!("is {slot_offset}, must be below the periodicity ({periodicity_slots} slots)"),
        ));
    }
    Ok(PairUe {
        position_m,
        tx_power_dbm: u.tx_power_dbm,
        resource: SrsResource {
            comb_offset,
            cyclic_shift,
            symbol,
            periodicity_slots,
            slot_offset,
        },
    })
}

/// The single-pair scenario of UE `k` (1 ..): the scene with that UE alone,
/// its comb offset, cyclic shift and period as the waveform's.
pub(crate) fn pair_scenario(
    raw: &RawScenario,
    file: &str,
    k: usize,
    ue: &PairUe,
) -> Result<Scenario, ScenarioError> {
    let mut r = raw.clone();
    let Some(mine) = raw.ue.iter().nth(k) else {
        return Err(err(file, "ue".into(), format!("has no UE {k}")));
    };
    r.ue = UeList::one(RawUe {
        position_m: mine.position_m,
        tx_power_dbm: mine.tx_power_dbm,
        comb_offset: None,
        cyclic_shift: None,
        symbol: None,
        periodicity_slots: None,
        slot_offset: None,
    });
    r.waveform.comb_offset = ue.resource.comb_offset;
    r.waveform.cyclic_shift = ue.resource.cyclic_shift;
    r.waveform.srs_period_s = ue.resource.periodicity_slots as f64 * slot_s(r.waveform.scs_hz);
    Scenario::validate(r, file).map_err(|e| match e {
        ScenarioError::Field { field, message, .. } => err(
            file,
            raw.ue.field(k, "periodicity_slots"),
            format!("pair {} alone does not validate: {field}: {message}", k + 1),
        ),
        other => other,
    })
}
