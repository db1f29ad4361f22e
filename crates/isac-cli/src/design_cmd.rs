//! `isac design`: tables for the closed-form screens and the Monte Carlo.

use anyhow::{bail, Result};
use indicatif::{ProgressBar, ProgressStyle};
use isac_scenario::design::design as screens;
use isac_scenario::design_crlb::CrlbScreen;
use isac_scenario::design_mc::{monte_carlo as mc, Envelope};
use isac_scenario::design_pairs::PairsScreen;
use isac_scenario::design_waveform::WaveformScreen;
use isac_scenario::Scenario;

fn pct(f: f64) -> String {
    format!("{:.1} %", 100.0 * f)
}

/// `lo < r < hi` of the ground ranges that satisfy both bounds, or `none`
/// when they leave no range (or a bound is undefined).
fn range_window(lo_m: f64, hi_m: f64) -> String {
    if lo_m.is_finite() && hi_m.is_finite() && lo_m < hi_m {
        format!("{lo_m:.0} < r < {hi_m:.0}")
    } else if lo_m.is_finite() && hi_m.is_finite() {
        format!("none ({lo_m:.0} > {hi_m:.0})")
    } else {
        "n/a".to_string()
    }
}

pub fn design(s: &Scenario, az_limit_deg: f64, json: bool) -> Result<()> {
    if !(az_limit_deg > 0.0 && az_limit_deg < 90.0) {
        bail!("--azimuth-limit-deg must be between 0 and 90, got {az_limit_deg}");
    }
    let r = screens(s, az_limit_deg);
    if json {
        println!("{}", serde_json::to_string_pretty(&r)?);
        return Ok(());
    }
    println!(
        "scenario {}  ({} CPIs, {} with >= 2 live targets)",
        r.scenario, r.cpis, r.multi_target_cpis
    );
    println!(
        "range resolution c/B {:.2} m (bin {:.3} m)   Doppler resolution {:.4} m/s (bin {:.4} m/s)   notch +-{:.2} m/s   NMS radius {:.1} m",
        r.range_resolution_m, r.range_bin_m, r.doppler_resolution_mps, r.doppler_bin_mps, r.notch_halfwidth_mps, r.nms_radius_m
    );
    println!(
        "all pairs resolvable: {}   elevation the only discriminant: {}   all pairs resolvable or array-separable: {}",
        pct(r.resolvable_fraction),
        pct(r.elevation_only_fraction),
        pct(r.resolvable_with_array_fraction)
    );
    print_waveform(&r.waveform);
    if r.targets.is_empty() {
        println!("no targets: only the scene cells apply");
        return Ok(());
    }
    println!();
    println!(
        "{:<8} {:>6} {:>6} {:>17} {:>13} {:>13} {:>15} {:>15} {:>7} {:>6} {:>5} {:>16}",
        "target",
        "alt m",
        "dBsm",
        "el med (min..max)",
        "dR m",
        "v m/s",
        "az cone deg",
        "bearing deg",
        "notch",
        "el/sd",
        "obs",
        "r bounds m"
    );
    for t in &r.targets {
        if t.live_cpis == 0 {
            println!(
                "{:<8} {:>6} {:>6.1} n/a (never live in the run: no look to screen)",
                t.name, "n/a", t.rcs_dbsm
            );
            continue;
        }
        println!(
            "{:<8} {:>6.1} {:>6.1} {:>5.1} ({:>4.1}..{:>4.1}) {:>5.1}..{:<6.1} {:>5.2}..{:<6.2} {:>6.1}..{:<7.1} {:>6.1}..{:<7.1} {:>7} {:>6.2} {:>5} {:>16}",
            t.name, t.altitude_m, t.rcs_dbsm, t.elevation_median_deg, t.elevation_min_deg, t.elevation_max_deg,
            t.excess_range_min_m, t.excess_range_max_m, t.range_rate_min_mps, t.range_rate_max_mps,
            t.azimuth_min_deg, t.azimuth_max_deg, t.ground_bearing_min_deg, t.ground_bearing_max_deg,
            pct(t.notch_fraction), t.elevation_to_error_ratio, if t.altitude_observable { "yes" } else { "no" },
            range_window(t.ground_range_min_for_azimuth_m, t.ground_range_max_for_elevation_m)
        );
    }
    println!();
    println!(
        "el/sd: median elevation over the elevation error sigma_el; obs: that median clears \
         the altitude gate (k sigma_el); r bounds m: the ground ranges r where both the azimuth \
         stays within +-{az_limit_deg} deg (r above the lower bound) and the elevation clears \
         k sigma_el at this height (r below the upper); none when no range does."
    );
    let warned: Vec<_> = r
        .waveform
        .targets
        .iter()
        .filter(|t| !t.warnings.is_empty())
        .collect();
    if !warned.is_empty() {
        println!();
        for t in warned {
            for w in &t.warnings {
                println!("warning: {}: {w}", t.name);
            }
        }
    }
    print_crlb(&r.crlb);
    if let Some(m) = &r.multistatic {
        print_multistatic(m);
    }
    if !r.pairs.is_empty() {
        println!();
        println!(
            "{:<15} {:>9} {:>9} {:>10} {:>10} {:>11} {:>10} {:>9} {:>10} {:>11}",
            "pair",
            "daz med",
            "del med",
            "neither",
            "NMS-merged",
            "resolvable",
            "el-decides",
            "beams med",
            "array-sep",
            "res|array"
        );
        for p in &r.pairs {
            if p.joint_cpis == 0 {
                println!(
                    "{:<15} n/a (never live together)",
                    format!("{}/{}", p.a, p.b)
                );
                continue;
            }
            println!(
                "{:<15} {:>9.1} {:>9.1} {:>10} {:>10} {:>11} {:>10} {:>9.2} {:>10} {:>11}",
                format!("{}/{}", p.a, p.b),
                p.azimuth_sep_median_deg,
                p.elevation_sep_median_deg,
                pct(p.neither_separated_fraction),
                pct(p.nms_merged_fraction),
                pct(p.resolvable_fraction),
                pct(p.elevation_decisive_fraction),
                p.array_separation_median_beamwidths,
                pct(p.array_separable_fraction),
                pct(p.resolvable_with_array_fraction)
            );
        }
        println!(
            "beams med: median separation at the array in Rayleigh widths ((du C s)^2 + (dw R s)^2, \
             direction cosines); array-sep: at least one width apart, which the array-resolving \
             detector (detector.resolve = angle | clean) separates beside the range-Doppler answer; \
             res|array: either."
        );
    }
    Ok(())
}

/// Each UE's bistatic pair, and what the set of pairs sees together.
fn print_multistatic(m: &PairsScreen) {
    println!();
    println!(
        "{:<5} {:>26} {:>10} {:>5} {:>3} {:>4} {:>7} {:>11}  notch per target",
        "UE", "position m", "baseline m", "comb", "cs", "sym", "period", "rate +- m/s"
    );
    for u in &m.ues {
        let p = u.ue_position_m;
        let r = &u.resource;
        let notch: Vec<String> = u
            .notch_fraction
            .iter()
            .map(|n| format!("{} {}", n.name, pct(n.fraction)))
            .collect();
        println!(
            "{:<5} {:>26} {:>10.1} {:>5} {:>3} {:>4} {:>7} {:>11.2}  {}",
            u.pair,
            format!("({:.1}, {:.1}, {:.1})", p[0], p[1], p[2]),
            u.baseline_m,
            r.comb_offset,
            r.cyclic_shift,
            r.symbol,
            format!("{}+{}", r.periodicity_slots, r.slot_offset),
            u.unambiguous_range_rate_mps,
            notch.join("  ")
        );
    }
    println!();
    println!(
        "{:<8} {:>6} {:>13} {:>13} {:>13}",
        "target", "live", "seen by >= 1", "seen by >= 2", "UEs seeing"
    );
    for t in &m.targets {
        println!(
            "{:<8} {:>6} {:>13} {:>13} {:>13.1}",
            t.name,
            t.live_cpis,
            pct(t.seen_fraction),
            pct(t.seen_twice_fraction),
            t.pairs_seeing_median
        );
    }
    if !m.target_pairs.is_empty() {
        println!();
        println!("{:<15} {:>14}  resolvable per UE", "targets", "by any UE");
        for tp in &m.target_pairs {
            let per: Vec<String> = tp.resolvable_per_pair.iter().map(|&f| pct(f)).collect();
            println!(
                "{:<15} {:>14}  {}",
                format!("{}/{}", tp.a, tp.b),
                pct(tp.resolvable_by_any_fraction),
                per.join("  ")
            );
        }
    }
    println!(
        "seen: outside that UE's zero-Doppler notch; resolvable: apart in range (c/B) or \
         Doppler (lambda/T_CPI) in that UE's pair. A run synthesizes every UE and fuses \
         their reports in one tracker."
    );
}

/// Each target's Cramer-Rao bound at its expected S/N, and what the PHY's
/// estimators reach there.
fn print_crlb(c: &CrlbScreen) {
    println!();
    if let Some(why) = &c.unavailable {
        println!("Cramer-Rao bounds: n/a ({why})");
        return;
    }
    let f = c.phy_factors;
    println!(
        "Cramer-Rao bound (one sigma) at each target's expected cell S/N and median cone angles; \
         PHY: its estimators' sigma there (variance {:.2} / {:.2} / {:.2} / {:.2} x the bound)",
        f[0], f[1], f[2], f[3]
    );
    println!(
        "{:<8} {:>6} {:>7} {:>6} {:>17} {:>19} {:>15} {:>15}",
        "target",
        "S/N dB",
        "az deg",
        "el deg",
        "range m (PHY)",
        "rate m/s (PHY)",
        "az deg (PHY)",
        "el deg (PHY)"
    );
    for t in &c.targets {
        let (b, p) = (&t.crlb, &t.phy);
        println!(
            "{:<8} {:>6.1} {:>7.1} {:>6.1} {:>7.3} ({:>7.3}) {:>8.4} ({:>8.4}) {:>6.2} ({:>6.2}) {:>6.2} ({:>6.2})",
            t.name, t.snr_db, t.azimuth_deg, t.elevation_deg, b.range_m, p.range_m, b.range_rate_mps,
            p.range_rate_mps, b.azimuth_deg, p.azimuth_deg, b.elevation_deg, p.elevation_deg
        );
    }
    for n in &c.without_snr {
        println!("{n:<8} n/a (never live outside the notch: no expected S/N)");
    }
}

/// The SRS period's intervals and every NR periodicity at this CPI's
/// occasions (the current one starred).
fn print_waveform(w: &WaveformScreen) {
    let period = match w.srs_period_slots {
        Some(k) => format!("{k} slots ({} ms)", w.srs_period_s * 1e3),
        None => format!("{} s (not an NR SRS periodicity)", w.srs_period_s),
    };
    println!(
        "SRS period {period}   CPI {} s   unambiguous range rate +-{:.2} m/s   range-rate resolution {:.4} m/s   walks a {:.2} m range cell per CPI above {:.2} m/s",
        w.cpi_s, w.unambiguous_range_rate_mps, w.range_rate_resolution_mps, w.range_cell_m, w.walk_free_range_rate_mps
    );
    if let Some(st) = &w.stagger {
        println!(
            "staggered pair: second resource {} slots ({} ms) later; coarse range rate unambiguous +-{:.2} m/s \
             resolves the fold of every rate inside it while the pair's phase error stays below {:.3} rad",
            st.offset_slots,
            st.offset_s * 1e3,
            st.coarse_half_interval_mps,
            st.phase_margin_rad
        );
    }
    println!();
    println!(
        "  {:>6} {:>9} {:>8} {:>12} {:>11} {:>13} {:>11} {:>8}",
        "slots",
        "period ms",
        "CPI s",
        "+-rate m/s",
        "res m/s",
        "walk-free m/s",
        "occasions/s",
        "folding"
    );
    for c in &w.choices {
        let mark = if Some(c.slots) == w.srs_period_slots {
            "*"
        } else {
            " "
        };
        println!(
            "{mark} {:>6} {:>9.1} {:>8.3} {:>12.2} {:>11.4} {:>13.2} {:>11.1} {:>8}",
            c.slots,
            c.period_s * 1e3,
            c.cpi_s,
            c.unambiguous_range_rate_mps,
            c.range_rate_resolution_mps,
            c.walk_free_range_rate_mps,
            c.occasions_per_s,
            c.targets_folding
        );
    }
    println!(
        "  (same occasions per CPI: a shorter period widens the interval but shortens the CPI, \
         coarsening the resolution; keeping the CPI needs more occasions, more uplink and compute)"
    );
}

pub fn monte_carlo(s: &Scenario, scenes: usize, draws: usize, seed: u64, json: bool) -> Result<()> {
    if scenes == 0 || draws == 0 {
        bail!("--monte-carlo and --draws must be at least 1");
    }
    let bar = ProgressBar::new((scenes * draws) as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} scenes ({eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let r = mc(s, &Envelope::default(), scenes, draws, seed, &|| bar.inc(1));
    bar.finish_and_clear();
    if json {
        println!("{}", serde_json::to_string_pretty(&r)?);
        return Ok(());
    }
    println!(
        "{} draws x {} scenes of {} level transits (15-120 m AGL, 1.5-3.5 m/s, uniform heading), seed {}",
        draws, scenes, r.targets_per_scene, seed
    );
    for d in &r.draws {
        println!(
            "draw {:>2}: {:>6} jointly reportable intervals, contested {}, elevation decides {}",
            d.draw,
            d.counts.reportable,
            pct(d.contested_fraction),
            pct(d.elevation_decisive_fraction)
        );
    }
    println!(
        "contested {} ({}..{}), elevation-decisive {} ({}..{})   [paper: about 30 %, 5-8 % (4.7-7.3)]",
        pct(r.contested_fraction_mean), pct(r.contested_fraction_range.0), pct(r.contested_fraction_range.1),
        pct(r.elevation_decisive_fraction_mean), pct(r.elevation_decisive_fraction_range.0),
        pct(r.elevation_decisive_fraction_range.1)
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::range_window;

    #[test]
    fn an_empty_range_window_says_none() {
        assert_eq!(range_window(59.0, 92.0), "59 < r < 92");
        assert_eq!(range_window(92.0, 59.0), "none (92 > 59)");
        assert_eq!(range_window(f64::NAN, 59.0), "n/a");
    }
}
