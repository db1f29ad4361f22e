//! The design screens' Cramer-Rao bounds (`isac_eval::detector::crlb`):
//! each target's bound of range, range rate and cone angles at the cell S/N
//! the link budget expects for it (`expected_cell_snr_median_db`, the median
//! over its reportable CPIs), at its median cone angles, and what the PHY's
//! own estimators reach there (the bound times `phy_factors`).

use crate::design::{median, Look};
use crate::validate::Scenario;
use isac_eval::detector::crlb::{crlb, phy_factors, CrlbSetup, Sigmas};
use serde::Serialize;

/// The waveform, windows and array of a scenario, as the bounds need them.
pub fn crlb_setup(s: &Scenario) -> CrlbSetup {
    let w = &s.waveform;
    let det = s.budget_detector();
    let taper = |k: isac_dsp::window::Window, n: usize| -> Vec<f64> {
        k.coefficients(n).into_iter().map(f64::from).collect()
    };
    CrlbSetup {
        tones: w.srs_tones,
        tone_spacing_hz: w.tone_spacing_hz,
        occasions: w.occasions_per_cpi,
        srs_period_s: w.srs_period_s,
        wavelength_m: w.wavelength_m,
        rows: s.gnb.rows,
        columns: s.gnb.columns,
        spacing_wavelengths: s.gnb.spacing_wavelengths,
        range_window: taper(det.range_window, w.srs_tones),
        doppler_window: taper(det.doppler_window, w.occasions_per_cpi),
        range_fft_size: w.range_fft_size,
        doppler_fft_size: w.doppler_fft_size,
    }
}

/// One target's bounds.
#[derive(Debug, Clone, Serialize)]
pub struct TargetBound {
    /// Target name.
    pub name: String,
    /// Expected cell S/N (the link budget's median over reportable CPIs), dB.
    pub snr_db: f64,
    /// Median cone azimuth, deg.
    pub azimuth_deg: f64,
    /// Median cone elevation, deg.
    pub elevation_deg: f64,
    /// The Cramer-Rao bound there (one sigma).
    pub crlb: Sigmas,
    /// What the PHY's estimators reach there (one sigma, high-S/N).
    pub phy: Sigmas,
}

/// The bounds of a scene.
#[derive(Debug, Clone, Serialize)]
pub struct CrlbScreen {
    /// Variance of the PHY's estimators over the bound: range, range rate,
    /// azimuth, elevation.
    pub phy_factors: [f64; 4],
    /// Per target with a reportable CPI.
    pub targets: Vec<TargetBound>,
    /// Targets with no expected S/N (never live outside the notch), by name.
    pub without_snr: Vec<String>,
    /// Why no target has a bound, when the link budget could not be formed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub unavailable: Option<String>,
}

/// Each target's bound at its expected S/N; `looks` are the design's looks
/// (`looks[target][cpi]`).
pub fn screen(s: &Scenario, looks: &[Vec<Option<Look>>]) -> CrlbScreen {
    let setup = crlb_setup(s);
    let factors = phy_factors(&setup);
    let mut out = CrlbScreen {
        phy_factors: factors,
        targets: Vec::new(),
        without_snr: Vec::new(),
        unavailable: None,
    };
    let budget = match isac_channel::link_budget(&s.channel_settings(), &s.budget_detector()) {
        Ok(b) => b,
        Err(e) => {
            out.unavailable = Some(format!("link budget: {e}"));
            return out;
        }
    };
    for (t, ls) in s.targets.iter().zip(looks) {
        let snr = budget
            .targets
            .iter()
            .find(|b| b.name == t.name)
            .and_then(|b| b.expected_cell_snr_median_db);
        let Some(snr_db) = snr else {
            out.without_snr.push(t.name.clone());
            continue;
        };
        let az = median(&ls.iter().flatten().map(|l| l.azimuth_deg).collect::<Vec<_>>());
        let el = median(
            &ls.iter()
                .flatten()
                .map(|l| l.elevation_deg)
                .collect::<Vec<_>>(),
        );
        let b = crlb(&setup, snr_db, az, el);
        let f = |sigma: f64, k: usize| sigma * factors[k].sqrt();
        out.targets.push(TargetBound {
            name: t.name.clone(),
            snr_db,
            azimuth_deg: az,
            elevation_deg: el,
            crlb: b,
            phy: Sigmas {
                range_m: f(b.range_m, 0),
                range_rate_mps: f(b.range_rate_mps, 1),
                azimuth_deg: f(b.azimuth_deg, 2),
                elevation_deg: f(b.elevation_deg, 3),
            },
        });
    }
    out
}
