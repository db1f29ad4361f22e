//! `isac paths`: every propagation path of the scene at one instant, each
//! target echo marked where its Doppler lies outside the SRS period's
//! unambiguous `+-1 / (2 T)` and shown at the Doppler the FFT sees.

use anyhow::Result;
use isac_scenario::Scenario;
use std::fmt::Write;

/// `doppler_hz` folded into `[-half, half)`, or `None` when it is inside.
fn alias_hz(doppler_hz: f64, half_hz: f64) -> Option<f64> {
    let span = 2.0 * half_hz;
    let folded = doppler_hz - span * (doppler_hz / span + 0.5).floor();
    (folded != doppler_hz).then_some(folded)
}

pub fn paths(s: &Scenario, t_s: f64, json: bool) -> Result<()> {
    let r = isac_channel::paths_at(&s.channel_settings(), t_s)?;
    let half_hz = 1.0 / (2.0 * s.waveform.params.srs_period_s);
    let aliases: Vec<Option<f64>> = r
        .paths
        .iter()
        .map(|p| alias_hz(p.doppler_hz, half_hz))
        .collect();
    if json {
        let mut v = serde_json::to_value(&r)?;
        v["doppler_unambiguous_hz"] = half_hz.into();
        if let Some(rows) = v["paths"].as_array_mut() {
            for (row, a) in rows.iter_mut().zip(&aliases) {
                row["aliased"] = a.is_some().into();
                if let Some(f) = a {
                    row["doppler_aliased_hz"] = (*f).into();
                }
            }
        }
        println!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(());
    }
    let table = isac_channel::render_paths(&r);
    let lines: Vec<&str> = table.trim_end().lines().collect();
    // The table's last rows are the paths, in report order.
    let first_row = lines.len().saturating_sub(r.paths.len());
    let mut out = String::new();
    for (i, line) in lines.iter().enumerate() {
        let alias = i
            .checked_sub(first_row)
            .and_then(|k| aliases.get(k).copied().flatten());
        let _ = match alias {
            Some(f) => writeln!(out, "{line}  ALIASED to {f:.3} Hz"),
            None => writeln!(out, "{line}"),
        };
    }
    let n = aliases.iter().flatten().count();
    let _ = write!(
        out,
        "Doppler is unambiguous within +-{half_hz:.1} Hz (SRS period {} s): {n} path(s) aliased",
        s.waveform.params.srs_period_s
    );
    println!("{out}");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::alias_hz;

    #[test]
    fn a_doppler_past_half_the_srs_rate_is_folded() {
        assert_eq!(alias_hz(30.0, 50.0), None);
        assert_eq!(alias_hz(-49.9, 50.0), None);
        let f = alias_hz(67.6, 50.0).unwrap();
        assert!((f + 32.4).abs() < 1e-9, "{f}");
        let f = alias_hz(-120.0, 50.0).unwrap();
        assert!((f + 20.0).abs() < 1e-9, "{f}");
    }
}
