//! The physical ranges the model supports, and the size limits that bound
//! every allocation and setup cost a scenario can drive. A value outside
//! them is refused naming its field, the range and (for a likely unit
//! slip, such as a carrier in GHz) the value the user probably meant; so
//! no derived quantity of a validated scenario is infinite, NaN or zero
//! where a later stage divides by it.

use crate::raw::{RawScenario, RawWaveform};
use crate::ScenarioError;

/// NR frequency range 1 (TS 38.104 / 38.101-1), Hz.
pub const FR1_HZ: (f64, f64) = (410e6, 7_125e6);
/// NR frequency range 2 (FR2-1 and FR2-2, TS 38.104 / 38.101-2), Hz.
pub const FR2_HZ: (f64, f64) = (24_250e6, 71_000e6);
/// Start of FR2-2 (the 480 and 960 kHz numerologies, 2 GHz channels), Hz.
pub const FR2_2_START_HZ: f64 = 52_600e6;
/// Subcarrier spacings NR defines for data and SRS in FR1, Hz.
pub const FR1_SCS_HZ: [f64; 3] = [15e3, 30e3, 60e3];
/// Subcarrier spacings NR defines for data and SRS in FR2 (FR2-1: 60 and
/// 120 kHz, FR2-2: 120, 480 and 960 kHz), Hz.
pub const FR2_SCS_HZ: [f64; 4] = [60e3, 120e3, 480e3, 960e3];
/// Widest NR channel: FR1, FR2-1, FR2-2, Hz.
pub const MAX_CHANNEL_HZ: [f64; 3] = [100e6, 400e6, 2_000e6];
/// Longest SRS periodicity, slots (TS 38.211 `T_SRS`).
pub const MAX_SRS_PERIOD_SLOTS: f64 = 2560.0;
/// Most rows, and most columns, of the receive array.
pub const MAX_ARRAY_SIDE: usize = 16;
/// Most receive ports (`rows x columns`): the OS-CFAR setup and every
/// per-port buffer grow with it (64: a 64T64R massive-MIMO panel).
pub const MAX_PORTS: usize = 64;
/// Largest working set of one CPI (the slow-time cube and the
/// range-Doppler maps of every port, complex f32), bytes.
pub const MAX_CPI_WORKING_SET_BYTES: u128 = 2_000_000_000;
/// Largest coordinate of any position or scene edge, m (100 km).
pub const MAX_EXTENT_M: f64 = 1e5;
/// Highest scene ceiling, m.
pub const MAX_CEILING_M: f64 = 1e4;
/// Most targets of one scene.
pub const MAX_TARGETS: usize = 1000;
/// Most waypoints of one target.
pub const MAX_WAYPOINTS: usize = 10_000;
/// Most static scatterers of one scene.
pub const MAX_SCATTERERS: usize = 1000;
/// Most power-iteration steps per deflated direction.
pub const MAX_POWER_ITERATIONS: usize = 1000;
/// Latest start time of a target, s.
pub const MAX_START_TIME_S: f64 = 1e7;

/// `(field, value, min, max, unit)` for the closed ranges of plain fields.
type Closed<'a> = (&'a str, f64, f64, f64, &'a str);

fn err(file: &str, field: impl Into<String>, message: impl Into<String>) -> ScenarioError {
    ScenarioError::Field {
        file: file.to_string(),
        field: field.into(),
        message: message.into(),
    }
}

fn closed(file: &str, (field, v, lo, hi, unit): Closed) -> Result<(), ScenarioError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(err(
            file,
            field,
            format!(
                "{} {unit} is outside the supported range {} .. {} {unit}",
                num(v),
                num(lo),
                num(hi)
            ),
        ))
    }
}

/// A value as a user would write it: plain when moderate, else `1e-320`.
fn num(v: f64) -> String {
    if v == 0.0 || (v.abs() >= 1e-4 && v.abs() < 1e15) || !v.is_finite() {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// Human frequency: `3.31968 GHz`, `410 MHz`, `30 kHz`.
fn hz(v: f64) -> String {
    if v >= 1e9 {
        format!("{} GHz", v / 1e9)
    } else if v >= 1e6 {
        format!("{} MHz", v / 1e6)
    } else if v >= 1e3 {
        format!("{} kHz", v / 1e3)
    } else {
        format!("{v} Hz")
    }
}

fn in_fr(v: f64) -> bool {
    (v >= FR1_HZ.0 && v <= FR1_HZ.1) || (v >= FR2_HZ.0 && v <= FR2_HZ.1)
}

/// The carrier must lie in NR FR1 or FR2; a value that would be one in
/// GHz or MHz is named as the likely slip.
pub fn check_carrier(file: &str, carrier_hz: f64) -> Result<(), ScenarioError> {
    if carrier_hz.is_finite() && in_fr(carrier_hz) {
        return Ok(());
    }
    let hint = [(1e9, "GHz"), (1e6, "MHz")]
        .iter()
        .find(|(k, _)| carrier_hz.is_finite() && in_fr(carrier_hz * k))
        .map(|(k, u)| {
            format!(
                "; the value is in Hz: {carrier_hz} {u} is carrier_hz = {:e}",
                carrier_hz * k
            )
        })
        .unwrap_or_default();
    Err(err(
        file,
        "waveform.carrier_hz",
        format!(
            "{} Hz is outside NR FR1 ({} .. {}) and FR2 ({} .. {}) (TS 38.104){hint}",
            num(carrier_hz),
            hz(FR1_HZ.0),
            hz(FR1_HZ.1),
            hz(FR2_HZ.0),
            hz(FR2_HZ.1)
        ),
    ))
}

/// Subcarrier spacing, occupied bandwidth and SRS period against the NR
/// numerologies of the carrier's frequency range. Call after
/// [`check_carrier`].
pub fn check_numerology(file: &str, w: &RawWaveform) -> Result<(), ScenarioError> {
    let fr1 = w.carrier_hz <= FR1_HZ.1;
    let allowed: &[f64] = if fr1 { &FR1_SCS_HZ } else { &FR2_SCS_HZ };
    if !allowed.contains(&w.scs_hz) {
        let list: Vec<String> = allowed.iter().map(|v| format!("{v:e}")).collect();
        let hint = if allowed.contains(&(w.scs_hz * 1e3)) {
            format!(
                "; the value is in Hz: {} kHz is scs_hz = {:e}",
                w.scs_hz,
                w.scs_hz * 1e3
            )
        } else {
            String::new()
        };
        return Err(err(
            file,
            "waveform.scs_hz",
            format!(
                "{} Hz is not an NR subcarrier spacing of {} (one of {}){hint}",
                w.scs_hz,
                if fr1 { "FR1" } else { "FR2" },
                list.join(", ")
            ),
        ));
    }
    let max_bw = if fr1 {
        MAX_CHANNEL_HZ[0]
    } else if w.carrier_hz < FR2_2_START_HZ {
        MAX_CHANNEL_HZ[1]
    } else {
        MAX_CHANNEL_HZ[2]
    };
    let bw = w.carrier_prbs as f64 * 12.0 * w.scs_hz;
    if bw > max_bw {
        return Err(err(
            file,
            "waveform.carrier_prbs",
            format!(
                "{} PRBs of {} occupy {}, wider than the {} of any NR channel at {}",
                w.carrier_prbs,
                hz(w.scs_hz),
                hz(bw),
                hz(max_bw),
                hz(w.carrier_hz)
            ),
        ));
    }
    let slot_s = 1e-3 * 15e3 / w.scs_hz;
    let (lo, hi) = (slot_s, MAX_SRS_PERIOD_SLOTS * slot_s);
    if !(w.srs_period_s >= lo * (1.0 - 1e-9) && w.srs_period_s <= hi * (1.0 + 1e-9)) {
        return Err(err(
            file,
            "waveform.srs_period_s",
            format!(
                "{} s is outside the SRS periodicities of 1 .. {MAX_SRS_PERIOD_SLOTS} slots \
                 ({} .. {} s at {})",
                num(w.srs_period_s),
                num(lo),
                num(hi),
                hz(w.scs_hz)
            ),
        ));
    }
    Ok(())
}

/// The array's size: each side and the port count bounded, checked in a
/// width no product can wrap.
pub fn check_array(file: &str, rows: usize, columns: usize) -> Result<(), ScenarioError> {
    for (f, n) in [("gnb.rows", rows), ("gnb.columns", columns)] {
        if n > MAX_ARRAY_SIDE {
            return Err(err(
                file,
                f,
                format!("{n} is more than the {MAX_ARRAY_SIDE} the model supports"),
            ));
        }
    }
    let ports = rows as u128 * columns as u128;
    if ports > MAX_PORTS as u128 {
        return Err(err(
            file,
            "gnb.rows",
            format!(
                "{rows} x {columns} = {ports} receive ports, more than the {MAX_PORTS} the model \
                 supports (the OS-CFAR setup and every per-port buffer grow with them)"
            ),
        ));
    }
    Ok(())
}

/// The working set of one CPI: the slow-time cube (occasions x ports x
/// tones) and the per-port range-Doppler maps (Doppler x range points),
/// complex f32; the field named is the transform that dominates.
pub fn check_cpi_working_set(
    file: &str,
    w: &RawWaveform,
    ports: usize,
    tones: usize,
) -> Result<(), ScenarioError> {
    let cube = w.occasions_per_cpi as u128 * ports as u128 * tones as u128;
    let maps = w.doppler_fft_size as u128 * w.range_fft_size as u128 * ports as u128;
    let bytes = 8 * (cube + maps);
    if bytes <= MAX_CPI_WORKING_SET_BYTES {
        return Ok(());
    }
    let field = if maps >= cube {
        if w.doppler_fft_size >= w.range_fft_size {
            "waveform.doppler_fft_size"
        } else {
            "waveform.range_fft_size"
        }
    } else {
        "waveform.occasions_per_cpi"
    };
    Err(err(
        file,
        field,
        format!(
            "one CPI would hold {:.1} GB ({} occasions x {ports} ports x {tones} tones, and \
             {} x {} range-Doppler cells per port), more than the {} GB limit",
            bytes as f64 / 1e9,
            w.occasions_per_cpi,
            w.doppler_fft_size,
            w.range_fft_size,
            MAX_CPI_WORKING_SET_BYTES as f64 / 1e9
        ),
    ))
}

/// The plain physical fields of the scene, array, UE, targets and channel.
/// Finiteness and signs are checked by the validator first; this adds the
/// upper (and physical lower) bounds.
pub fn check_physical(file: &str, r: &RawScenario) -> Result<(), ScenarioError> {
    let s = &r.scene;
    let x = MAX_EXTENT_M;
    let mut plain: Vec<Closed> = vec![
        ("scene.x_min_m", s.x_min_m, -x, x, "m"),
        ("scene.x_max_m", s.x_max_m, -x, x, "m"),
        ("scene.y_min_m", s.y_min_m, -x, x, "m"),
        ("scene.y_max_m", s.y_max_m, -x, x, "m"),
        ("scene.z_max_m", s.z_max_m, 0.0, MAX_CEILING_M, "m"),
        (
            "gnb.spacing_wavelengths",
            r.gnb.spacing_wavelengths,
            0.0,
            10.0,
            "wavelengths",
        ),
        (
            "gnb.boresight_deg",
            r.gnb.boresight_deg,
            -360.0,
            360.0,
            "deg",
        ),
        (
            "gnb.noise_figure_db",
            r.gnb.noise_figure_db,
            0.0,
            30.0,
            "dB",
        ),
    ];
    let ue_names: Vec<(String, [String; 3])> = (0..r.ue.len())
        .map(|k| {
            let f = |a: &str| r.ue.field(k, &format!("position_m.{a}"));
            (r.ue.field(k, "tx_power_dbm"), [f("x"), f("y"), f("z")])
        })
        .collect();
    for ((power, axes), u) in ue_names.iter().zip(r.ue.iter()) {
        plain.push((power, u.tx_power_dbm, -40.0, 50.0, "dBm"));
        for (name, v) in axes.iter().zip(u.position_m) {
            plain.push((name, v, -x, x, "m"));
        }
    }
    let gp: Vec<String> = ["x", "y", "z"]
        .iter()
        .map(|a| format!("gnb.position_m.{a}"))
        .collect();
    for (name, v) in gp.iter().zip(r.gnb.position_m) {
        plain.push((name, v, -x, x, "m"));
    }
    let ch = &r.channel;
    let cfo_max = r.waveform.scs_hz;
    plain.extend([
        (
            "channel.ground_relative_permittivity",
            ch.ground_relative_permittivity,
            1.0,
            100.0,
            "",
        ),
        (
            "channel.ground_conductivity_s_per_m",
            ch.ground_conductivity_s_per_m,
            0.0,
            100.0,
            "S/m",
        ),
        (
            "channel.impairments.cfo_sigma_hz",
            ch.impairments.cfo_sigma_hz,
            0.0,
            cfo_max,
            "Hz",
        ),
        (
            "channel.impairments.timing_sigma_s",
            ch.impairments.timing_sigma_s,
            0.0,
            1e-4,
            "s",
        ),
    ]);
    // Stage keys their own validators leave unbounded: the CFAR multiplier
    // must stay finite, each power-iteration step is a pass over the CPI.
    plain.extend([
        (
            "detector.cfar_offset_db",
            r.detector.cfar_offset_db,
            -60.0,
            60.0,
            "dB",
        ),
        (
            "detector.power_iterations",
            r.detector.power_iterations as f64,
            1.0,
            MAX_POWER_ITERATIONS as f64,
            "steps",
        ),
        (
            "tracker.range_bias_m",
            r.tracker.range_bias_m,
            -1e3,
            1e3,
            "m",
        ),
    ]);
    for c in plain {
        closed(file, c)?;
    }
    if ch.scatterers.len() > MAX_SCATTERERS {
        return Err(err(
            file,
            "channel.scatterers",
            format!(
                "{} scatterers, more than the {MAX_SCATTERERS} the emulator supports",
                ch.scatterers.len()
            ),
        ));
    }
    for (i, sc) in ch.scatterers.iter().enumerate() {
        let f = format!("channel.scatterers[{i}].rcs_dbsm");
        closed(file, (&f, sc.rcs_dbsm, -80.0, 80.0, "dBsm"))?;
        for (a, v) in ["x", "y", "z"].iter().zip(sc.position_m) {
            let f = format!("channel.scatterers[{i}].position_m.{a}");
            closed(file, (&f, v, -x, x, "m"))?;
        }
    }
    if r.targets.len() > MAX_TARGETS {
        return Err(err(
            file,
            "targets",
            format!(
                "{} targets, more than the {MAX_TARGETS} the model supports",
                r.targets.len()
            ),
        ));
    }
    for (i, t) in r.targets.iter().enumerate() {
        let f = |n: &str| format!("targets[{i}].{n}");
        closed(file, (&f("rcs_dbsm"), t.rcs_dbsm, -80.0, 60.0, "dBsm"))?;
        if let Some(v) = t.speed_mps {
            closed(file, (&f("speed_mps"), v, 0.0, 1000.0, "m/s"))?;
        }
        let start = f("start_time_s");
        closed(file, (&start, t.start_time_s, 0.0, MAX_START_TIME_S, "s"))?;
        if let Some(a) = t.accel_mps2 {
            closed(file, (&f("accel_mps2"), a, 0.0, 1000.0, "m/s^2"))?;
        }
        let points = t.waypoints_m.as_ref().map_or(t.segments.len(), Vec::len);
        if points > MAX_WAYPOINTS {
            let field = if t.waypoints_m.is_some() {
                "waypoints_m"
            } else {
                "segments"
            };
            return Err(err(
                file,
                f(field),
                format!("{points} {field}, more than the {MAX_WAYPOINTS} of one target"),
            ));
        }
        for (k, sg) in t.segments.iter().enumerate() {
            let sf = |n: &str| format!("targets[{i}].segments[{k}].{n}");
            if let Some(v) = sg.speed_mps {
                closed(file, (&sf("speed_mps"), v, 0.0, 1000.0, "m/s"))?;
            }
            if let Some(h) = sg.hold_s {
                closed(file, (&sf("hold_s"), h, 0.0, MAX_START_TIME_S, "s"))?;
            }
            if let Some(w) = sg.turn_rate_dps {
                closed(file, (&sf("turn_rate_dps"), w, 0.0, 360.0, "deg/s"))?;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
#[path = "ranges_tests.rs"]
mod tests;
