//! The design screens' Cramer-Rao bounds (`isac_eval::detector::crlb`):
//! each target's bound of range, range rate and cone angles at the cell S/N
//! the link budget expects for it (`expected_cell_snr_median_db`, the median
//! over its reportable CPIs), at its median cone angles, and what the PHY's
//! own estimators reach there (the bound times `phy_factors`).

use crate::design_look::{median, Look};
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
        let az = median(
            &ls.iter()
                .flatten()
                .map(|l| l.azimuth_deg)
                .collect::<Vec<_>>(),
        );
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper waveform (624 tones at 60 kHz, 64 occasions at 10 ms,
    /// 3.31968 GHz, Hann x Hann, 2 x 4 UPA) at 20 dB cell S/N and boresight,
    /// by hand: `L_r = 2 x 625 / (3 x 624)`, `L_d = 2 x 65 / 192`,
    /// `rho = 8 x 100 / (L_r L_d)`; `sigma_R = c / (2 pi 60 kHz)
    /// sqrt(6 / (rho (624^2 - 1)))` = 0.074209 m, `sigma_v = lambda /
    /// (2 pi 10 ms) sqrt(6 / (rho 4095))` = 0.0013079 m/s, azimuth
    /// `sqrt(6 / (rho 15)) / pi` = 0.27421 deg, elevation
    /// `sqrt(6 / (rho 3)) / pi` = 0.61315 deg.
    #[test]
    fn paper_waveform_bounds_by_hand() {
        let path = format!(
            "{}/../../scenarios/paper-3uav.toml",
            env!("CARGO_MANIFEST_DIR")
        );
        let s = Scenario::load(&path, &crate::Overrides::default()).unwrap();
        let setup = crlb_setup(&s);
        assert_eq!((setup.tones, setup.occasions), (624, 64));
        let b = crlb(&setup, 20.0, 0.0, 0.0);
        assert!((b.range_m - 0.074209).abs() < 1e-6, "{}", b.range_m);
        assert!(
            (b.range_rate_mps - 0.0013079).abs() < 1e-7,
            "{}",
            b.range_rate_mps
        );
        assert!((b.azimuth_deg - 0.27421).abs() < 1e-5, "{}", b.azimuth_deg);
        assert!(
            (b.elevation_deg - 0.61315).abs() < 1e-5,
            "{}",
            b.elevation_deg
        );
        // The interferometer on the windowed cell: 20/18 / (L_r L_d).
        let (lr, ld) = (2.0 * 625.0 / (3.0 * 624.0), 2.0 * 65.0 / 192.0);
        let f = phy_factors(&setup);
        // (the PHY's windows are f32 coefficients: 1e-6 relative)
        assert!((f[2] / (20.0 / 18.0 / (lr * ld)) - 1.0).abs() < 1e-6);
        assert!((f[3] * lr * ld - 1.0).abs() < 1e-6);
        // Every target of the scene gets a bound at its expected S/N.
        let screen = screen(&s, &crate::design_look::looks(&s));
        assert!(screen.unavailable.is_none());
        assert_eq!(
            screen.targets.len() + screen.without_snr.len(),
            s.targets.len()
        );
        for t in &screen.targets {
            let want = crlb(&setup, t.snr_db, t.azimuth_deg, t.elevation_deg);
            assert_eq!(t.crlb, want);
            assert!((t.phy.range_m / want.range_m - f[0].sqrt()).abs() < 1e-12);
        }
    }
}
