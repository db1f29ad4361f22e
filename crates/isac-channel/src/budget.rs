//! `isac link-budget`: noise floor, direct path, per-target echo and expected cell SNR.

use crate::error::ChannelError;
use crate::noise::{noise_power_w, w_to_dbm};
use crate::paths::{GeometricModel, PathKind, Ray};
use crate::settings::{BudgetDetector, ChannelSettings};
use isac_dsp::window::Window;
use serde::Serialize;
use std::fmt::Write as _;

/// One target's line of the budget.
#[derive(Debug, Clone, Serialize)]
pub struct TargetBudget {
    /// Target name.
    pub name: String,
    /// Declared RCS, dBsm.
    pub rcs_dbsm: f64,
    /// Time of closest approach (minimum total bistatic range), s.
    pub closest_approach_t_s: f64,
    /// Excess bistatic range there, m.
    pub closest_excess_range_m: f64,
    /// Received `target` echo power there, over the whole SRS (all tones), dBm.
    pub echo_power_dbm: f64,
    /// Echo SNR on one tone (per port), dB.
    pub per_tone_snr_db: f64,
    /// Expected range-Doppler cell SNR of one port after the coherent gain of
    /// one CPI (tones x occasions) less the range and Doppler window losses
    /// (`window_loss_db`), dB, as the PHY's S/N estimate reads it at the peak.
    /// A power sum over ports keeps this ratio (signal and noise means both
    /// scale by the ports).
    pub expected_cell_snr_db: f64,
    /// Same with coherent combining across ports (+ `array_gain_db`), dB.
    pub expected_cell_snr_coherent_ports_db: f64,
    /// Median of `expected_cell_snr_db` over the CPIs (mid-CPI geometry) in
    /// which the target is live and outside the zero-Doppler notch, i.e. the
    /// CPIs whose detections the PHY can report: compare with the median
    /// reported S/N of a run. `None` when no CPI qualifies.
    pub expected_cell_snr_median_db: Option<f64>,
}

/// The link budget of a scenario.
#[derive(Debug, Clone, Serialize)]
pub struct LinkBudget {
    /// Scenario name.
    pub scenario: String,
    /// UE transmit power, dBm.
    pub tx_power_dbm: f64,
    /// Transmit power per SRS tone, dBm.
    pub tx_power_per_tone_dbm: f64,
    /// Receiver noise figure, dB.
    pub noise_figure_db: f64,
    /// Occupied carrier bandwidth, Hz.
    pub occupied_bandwidth_hz: f64,
    /// `kTBF` over the occupied bandwidth, dBm.
    pub noise_floor_dbm: f64,
    /// `kTBF` over one subcarrier (`scs`), dBm.
    pub noise_floor_per_tone_dbm: f64,
    /// Received LOS power (Friis, isotropic), all tones, dBm.
    pub direct_path_dbm: f64,
    /// Direct-path SNR on one tone, dB.
    pub direct_path_per_tone_snr_db: f64,
    /// Received ground-reflection power, all tones, dBm.
    pub ground_path_dbm: f64,
    /// Number of SRS tones.
    pub tones: usize,
    /// Occasions per CPI.
    pub occasions: usize,
    /// Receive ports.
    pub ports: usize,
    /// Coherent gain of one CPI, `10 log10(tones * occasions)`, dB.
    pub processing_gain_db: f64,
    /// Coherent gain across ports, `10 log10(ports)`, dB.
    pub array_gain_db: f64,
    /// SNR loss of the detector's range and Doppler windows,
    /// `10 log10((sum w)^2 / (N sum w^2))` summed over both, dB (Hann x Hann
    /// over 624 tones and 64 occasions: -3.50 dB). Not in `processing_gain_db`.
    pub window_loss_db: f64,
    /// Per target (targets never live during the scene are listed in `absent_targets`).
    pub targets: Vec<TargetBudget>,
    /// Targets with no sample inside the scene's timeline.
    pub absent_targets: Vec<String>,
}

/// Compute the link budget of a scene with the built-in propagation model
/// (the path file, if any, is not consulted: the budget is the closed form),
/// for a detector with the windows and notch of `det`.
pub fn link_budget(s: &ChannelSettings, det: &BudgetDetector) -> Result<LinkBudget, ChannelError> {
    let w = &s.waveform;
    let nf = s.array.noise_figure_db;
    let p_tx = s.tx_power_dbm;
    let tones = w.srs_tones;
    let realism = s.realism();
    // Per-tone power under the scenario's power convention (full carrier: 1272 tones).
    let per_tone_tx = p_tx
        - 10.0
            * (tones as f64
                * crate::realism::noise_variance_factor(&realism, w.carrier_prbs, tones))
            .log10();
    let n_occ = w_to_dbm(noise_power_w(w.occupied_bandwidth_hz, nf));
    let n_tone = w_to_dbm(noise_power_w(w.scs_hz, nf));
    let mut rays: Vec<Ray> = Vec::new();
    // Static paths regardless of the LOS / ground switches: a budget always shows them.
    let mut all = s.clone();
    all.channel.los = true;
    all.channel.ground_reflection = true;
    all.channel.target_paths = true;
    let full = GeometricModel::new(&all)?;
    full.static_rays(&mut rays);
    let pow_db = |k: PathKind, rays: &[Ray]| {
        rays.iter()
            .find(|r| r.kind == k)
            .map(|r| 10.0 * r.amplitude.norm_sqr().log10())
            .unwrap_or(f64::NEG_INFINITY)
    };
    let los_db = pow_db(PathKind::Los, &rays);
    let ground_db = pow_db(PathKind::Ground, &rays);
    let processing_gain_db = 10.0 * ((tones * w.occasions_per_cpi) as f64).log10();
    let array_gain_db = 10.0 * (s.array.ports() as f64).log10();
    let window_loss_db = window_loss_db(det.range_window, tones)
        + window_loss_db(det.doppler_window, w.occasions_per_cpi);
    let g = s.geometry;
    let mut targets = Vec::new();
    let mut absent_targets = Vec::new();
    for (i, t) in s.targets.iter().enumerate() {
        // Scan the sensor timeline at the SRS period for the minimum total range.
        let steps = (s.duration_s / w.srs_period_s).floor() as u64;
        let mut best: Option<(f64, f64)> = None;
        for j in 0..=steps {
            let ts = j as f64 * w.srs_period_s;
            if let Some((p, _)) = t.trajectory.state_at(ts) {
                let r = g.total_range_m(p);
                match best {
                    Some((_, b)) if b <= r => {}
                    _ => best = Some((ts, r)),
                }
            }
        }
        let Some((ts, r)) = best else {
            absent_targets.push(t.name.clone());
            continue;
        };
        rays.clear();
        full.target_rays(ts, &mut rays);
        let echo = rays
            .iter()
            .find(|x| x.kind == PathKind::Target && x.target == Some(i))
            .map(|x| 10.0 * x.amplitude.norm_sqr().log10())
            .unwrap_or(f64::NEG_INFINITY);
        // Expected cell S/N over the observable CPIs, at mid-CPI.
        let mut observable = Vec::new();
        for cpi in 0..s.cpi_count {
            let n_mid = w.occasions_per_cpi / 2;
            let tm = s.occasion_time_s(cpi, n_mid);
            let mut rr = Vec::new();
            full.target_rays(tm, &mut rr);
            if let Some(x) = rr
                .iter()
                .find(|x| x.kind == PathKind::Target && x.target == Some(i))
            {
                if x.length_rate_mps.abs() >= det.notch_halfwidth_mps {
                    observable.push(
                        per_tone_tx + 10.0 * x.amplitude.norm_sqr().log10() - n_tone
                            + processing_gain_db
                            + window_loss_db,
                    );
                }
            }
        }
        observable.sort_by(f64::total_cmp);
        let expected_cell_snr_median_db = (!observable.is_empty()).then(|| {
            let k = observable.len();
            if k % 2 == 1 {
                observable[k / 2]
            } else {
                0.5 * (observable[k / 2 - 1] + observable[k / 2])
            }
        });
        let echo_dbm = p_tx + echo;
        let per_tone_snr_db = per_tone_tx + echo - n_tone;
        targets.push(TargetBudget {
            name: t.name.clone(),
            rcs_dbsm: t.rcs_dbsm,
            closest_approach_t_s: ts,
            closest_excess_range_m: r - g.baseline_m(),
            echo_power_dbm: echo_dbm,
            per_tone_snr_db,
            expected_cell_snr_db: per_tone_snr_db + processing_gain_db + window_loss_db,
            expected_cell_snr_coherent_ports_db: per_tone_snr_db
                + processing_gain_db
                + window_loss_db
                + array_gain_db,
            expected_cell_snr_median_db,
        });
    }
    Ok(LinkBudget {
        scenario: s.name.clone(),
        tx_power_dbm: p_tx,
        tx_power_per_tone_dbm: per_tone_tx,
        noise_figure_db: nf,
        occupied_bandwidth_hz: w.occupied_bandwidth_hz,
        noise_floor_dbm: n_occ,
        noise_floor_per_tone_dbm: n_tone,
        direct_path_dbm: p_tx + los_db,
        direct_path_per_tone_snr_db: per_tone_tx + los_db - n_tone,
        ground_path_dbm: p_tx + ground_db,
        tones,
        occasions: w.occasions_per_cpi,
        ports: s.array.ports(),
        processing_gain_db,
        array_gain_db,
        window_loss_db,
        targets,
        absent_targets,
    })
}

/// SNR loss of an `n`-point window, `10 log10((sum w)^2 / (n sum w^2))`, dB,
/// with the detector's window formulas (`isac_dsp::window`: the symmetric form
/// without zero end points, `w[i] = f((i + 1) / (n + 1))`).
pub fn window_loss_db(kind: Window, n: usize) -> f64 {
    use std::f64::consts::PI;
    use Window as K;
    let (mut s1, mut s2) = (0.0, 0.0);
    for i in 0..n {
        let x = (i + 1) as f64 / (n + 1) as f64;
        let w = match kind {
            K::Rect => 1.0,
            K::Hann => 0.5 - 0.5 * (2.0 * PI * x).cos(),
            K::BlackmanHarris => {
                0.35875 - 0.48829 * (2.0 * PI * x).cos() + 0.14128 * (4.0 * PI * x).cos()
                    - 0.01168 * (6.0 * PI * x).cos()
            }
        };
        s1 += w;
        s2 += w * w;
    }
    if n == 0 || s2 == 0.0 {
        return 0.0;
    }
    10.0 * (s1 * s1 / (n as f64 * s2)).log10()
}

/// Human-readable table of a [`LinkBudget`].
pub fn render_link_budget(b: &LinkBudget) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "link budget: {}", b.scenario);
    let _ = writeln!(
        s,
        "  UE tx power            {:8.2} dBm ({:.2} dBm per tone, {} tones)",
        b.tx_power_dbm, b.tx_power_per_tone_dbm, b.tones
    );
    let _ = writeln!(
        s,
        "  noise floor            {:8.2} dBm over {:.2} MHz at NF {:.1} dB",
        b.noise_floor_dbm,
        b.occupied_bandwidth_hz / 1e6,
        b.noise_figure_db
    );
    let _ = writeln!(
        s,
        "  noise per tone         {:8.2} dBm",
        b.noise_floor_per_tone_dbm
    );
    let _ = writeln!(
        s,
        "  direct path            {:8.2} dBm ({:.2} dB per-tone SNR)",
        b.direct_path_dbm, b.direct_path_per_tone_snr_db
    );
    let _ = writeln!(s, "  ground reflection      {:8.2} dBm", b.ground_path_dbm);
    let _ = writeln!(
        s,
        "  processing gain        {:8.2} dB ({} tones x {} occasions)",
        b.processing_gain_db, b.tones, b.occasions
    );
    let _ = writeln!(
        s,
        "  array gain             {:8.2} dB ({} ports, coherent)",
        b.array_gain_db, b.ports
    );
    let _ = writeln!(
        s,
        "  window loss            {:8.2} dB (range and Doppler windows)",
        b.window_loss_db
    );
    let _ = writeln!(
        s,
        "  {:<10} {:>7} {:>8} {:>8} {:>10} {:>9} {:>9} {:>10} {:>9}",
        "target",
        "rcs_dBsm",
        "t_ca_s",
        "dR_m",
        "echo_dBm",
        "tone_dB",
        "cell_dB",
        "coh_dB",
        "med_dB"
    );
    for t in &b.targets {
        let _ = writeln!(
            s,
            "  {:<10} {:>7.1} {:>8.2} {:>8.2} {:>10.2} {:>9.2} {:>9.2} {:>10.2} {:>9}",
            t.name,
            t.rcs_dbsm,
            t.closest_approach_t_s,
            t.closest_excess_range_m,
            t.echo_power_dbm,
            t.per_tone_snr_db,
            t.expected_cell_snr_db,
            t.expected_cell_snr_coherent_ports_db,
            t.expected_cell_snr_median_db
                .map_or_else(|| "n/a".to_string(), |m| format!("{m:.2}"))
        );
    }
    let _ = writeln!(
        s,
        "  t_ca_s: time of closest approach (least bistatic range), s; dR_m: excess range \
         there; echo_dBm: echo power over the whole SRS; tone_dB: S/N of one tone at one port; \
         cell_dB: expected range-Doppler cell S/N at the peak (the PHY's estimate; a power sum \
         over ports keeps it); coh_dB: the same with the ports combined coherently; med_dB: the \
         median expected cell S/N over the CPIs the target is live and outside the zero-Doppler \
         notch (n/a: none)."
    );
    for n in &b.absent_targets {
        let _ = writeln!(s, "  {n}: never inside the scene timeline");
    }
    s
}
