//! Cramer-Rao bounds of one echo's range, range rate and angles, and the
//! variance the PHY's own estimators reach, at a given cell S/N.
//!
//! **Data model.** One echo in one CPI is a 4-D complex sinusoid in white
//! circular Gaussian noise over `K` tones (spacing `df`), `N` occasions
//! (period `T`) and a `rows x columns` array (spacing `s` wavelengths):
//! phase `-2 pi (f_k tau + v n T / lambda) + 2 pi s (c u + r w)`, with
//! `u = sin(azimuth)`, `w = sin(elevation)` the cone angles' direction
//! cosines along the column and row axes, and an unknown complex amplitude.
//! With indices centred the Fisher information of the four frequencies is
//! diagonal (every cross sum `sum (n - n_bar)(m - m_bar)` vanishes), so each
//! bound is the single tone's, `var(omega) >= 6 / (rho (N^2 - 1))`, with
//! `rho` the coherent S/N of all samples in the other dimensions (rad per
//! sample; Rife and Boorstyn's bound with `rho = eta N`).
//!
//! * range: `sigma_R = c / (2 pi df) sqrt(6 / (P rho_d (K^2 - 1)))`,
//! * range rate: `sigma_v = lambda / (2 pi T) sqrt(6 / (P rho_d (N^2 - 1)))`,
//! * azimuth: `sigma_u = sqrt(6 / (rho_d R C (C^2 - 1))) / (2 pi s)`,
//!   `sigma_az = sigma_u / cos(az)` (elevation: rows and columns swapped),
//!
//! where `P = R C` ports and `rho_d` is one port's coherent S/N over all
//! tones and occasions (a matched, untapered filter). The PHY's cell S/N
//! (`Detection::snr_db`, `expected_cell_snr_db` of the link budget) is
//! measured after the range and Doppler windows, `rho = rho_d L_r L_d` with
//! `L = (sum w)^2 / (n sum w^2)` (Hann: about 2/3 each), so the bound at a
//! cell S/N is evaluated at `rho_d = rho / (L_r L_d)`. This is the bound of
//! the data: no unbiased estimator does better, whatever its window. The
//! excess range subtracts the direct path's estimate, whose S/N is far
//! higher; its error is neglected.
//!
//! **The PHY's estimators** do not reach it, and [`phy_factors`] says by how
//! much (variance over bound, high-S/N linearisation):
//!
//! * range and range rate: a three-point parabola through the log of the
//!   port-summed, windowed, zero-padded map (`isac_dsp::interp`). Its
//!   variance is linear in the noise of the three cells; the factor is
//!   computed from the window, the transform size and the echo's offset from
//!   the bin grid (averaged over offsets), times `1 / L` of the other axis's
//!   window (it weights the samples unequally). About 3.4 for Hann x Hann on
//!   the paper's waveform.
//! * angles: the interferometer of `isac_dsp::angle`, the argument of the sum
//!   of lag-1 products over rows (columns for elevation). At high S/N it is
//!   the mean end-to-end phase difference, `var = 1 / (rho R (C - 1)^2)`,
//!   which is `C (C + 1) / (6 (C - 1))` times the bound at the snapshot's own
//!   S/N (1.11 for four columns, 1 for two rows); the snapshot is the
//!   windowed cell, so `1 / (L_r L_d)` more against the bound of the data.

/// The waveform and array a bound is computed for.
#[derive(Debug, Clone, PartialEq)]
pub struct CrlbSetup {
    /// SRS tones per occasion, `K`.
    pub tones: usize,
    /// Tone spacing, Hz.
    pub tone_spacing_hz: f64,
    /// Occasions per CPI, `N`.
    pub occasions: usize,
    /// SRS period, s.
    pub srs_period_s: f64,
    /// Carrier wavelength, m.
    pub wavelength_m: f64,
    /// Array rows (the elevation baseline).
    pub rows: usize,
    /// Array columns (the azimuth baseline).
    pub columns: usize,
    /// Element spacing, wavelengths.
    pub spacing_wavelengths: f64,
    /// Range window over tones (length `tones`).
    pub range_window: Vec<f64>,
    /// Doppler window over occasions (length `occasions`).
    pub doppler_window: Vec<f64>,
    /// Range transform size (zero-padded).
    pub range_fft_size: usize,
    /// Doppler transform size (zero-padded).
    pub doppler_fft_size: usize,
}

/// One-sigma bounds (standard deviations). An angle the array cannot
/// observe (one column, one row) is infinite.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Sigmas {
    /// Excess (bistatic) range, m.
    pub range_m: f64,
    /// Bistatic range rate, m/s.
    pub range_rate_mps: f64,
    /// Azimuth (cone angle), deg.
    pub azimuth_deg: f64,
    /// Elevation (cone angle), deg.
    pub elevation_deg: f64,
}

impl Sigmas {
    /// As an array in the calibration's order: range, rate, azimuth, elevation.
    pub fn to_array(self) -> [f64; 4] {
        [
            self.range_m,
            self.range_rate_mps,
            self.azimuth_deg,
            self.elevation_deg,
        ]
    }
}

/// `(sum w)^2 / (n sum w^2)`: the S/N a window keeps of a matched filter
/// (1 for rect, 2/3 for a long Hann). 0 for an empty or all-zero window.
pub fn window_snr_loss(w: &[f64]) -> f64 {
    let s: f64 = w.iter().sum();
    let s2: f64 = w.iter().map(|x| x * x).sum();
    if s2 > 0.0 {
        s * s / (w.len() as f64 * s2)
    } else {
        0.0
    }
}

/// The single-tone bound on the angular frequency, rad^2 per sample^2:
/// `6 / (rho (n^2 - 1))` with `rho` the coherent S/N of all `n` samples.
/// Infinite for `n < 2`.
pub fn tone_frequency_crlb(rho: f64, n: usize) -> f64 {
    if n < 2 {
        return f64::INFINITY;
    }
    let n = n as f64;
    6.0 / (rho * (n * n - 1.0))
}

/// The bounds of the data at cell S/N `snr_db` (the PHY's windowed,
/// port-mean cell S/N) for an echo at cone angles `azimuth_deg`,
/// `elevation_deg`.
pub fn crlb(s: &CrlbSetup, snr_db: f64, azimuth_deg: f64, elevation_deg: f64) -> Sigmas {
    let tau = std::f64::consts::TAU;
    let loss = window_snr_loss(&s.range_window) * window_snr_loss(&s.doppler_window);
    let rho_d = 10f64.powf(snr_db / 10.0) / loss;
    let (r, c) = (s.rows, s.columns);
    let ports = (r * c) as f64;
    let c_mps = isac_types::consts::SPEED_OF_LIGHT_MPS;
    let range_m =
        c_mps / (tau * s.tone_spacing_hz) * tone_frequency_crlb(ports * rho_d, s.tones).sqrt();
    let range_rate_mps = s.wavelength_m / (tau * s.srs_period_s)
        * tone_frequency_crlb(ports * rho_d, s.occasions).sqrt();
    let k = tau * s.spacing_wavelengths;
    // Each angle is a tone over the array: its coherent S/N is all ports'.
    let sigma_u = tone_frequency_crlb(ports * rho_d, c).sqrt() / k;
    let sigma_w = tone_frequency_crlb(ports * rho_d, r).sqrt() / k;
    Sigmas {
        range_m,
        range_rate_mps,
        azimuth_deg: (sigma_u / azimuth_deg.to_radians().cos()).to_degrees(),
        elevation_deg: (sigma_w / elevation_deg.to_radians().cos()).to_degrees(),
    }
}

/// Variance of the three-point log-parabolic peak offset (bins^2, per unit
/// per-sample S/N: divide by `eta`) for a tone at `offset_bins` from the
/// centre bin of a `fft_size`-point transform of `w`-windowed samples, by
/// linearising `0.5 (L- - L+) / (L- - 2 L0 + L+)`, `L = ln |X|^2`, in the
/// noise of the three cells (`d L = 2 Re(n / X)`, their covariance
/// `sum w^2 e^{-j (omega_i - omega_j) n}`).
pub fn log_parabolic_variance(w: &[f64], fft_size: usize, offset_bins: f64) -> f64 {
    let h = std::f64::consts::TAU / fft_size as f64;
    let n_bar = (w.len() as f64 - 1.0) / 2.0;
    let omega0 = offset_bins * h;
    // Noise-free cells X(omega_j) = sum w e^{j (omega0 - omega_j) n'}.
    let cell = |dw: f64| {
        w.iter().enumerate().fold((0.0, 0.0), |(re, im), (n, &wn)| {
            let p = dw * (n as f64 - n_bar);
            (re + wn * p.cos(), im + wn * p.sin())
        })
    };
    let x: Vec<(f64, f64)> = (-1..=1).map(|j| cell(omega0 - j as f64 * h)).collect();
    let l: Vec<f64> = x.iter().map(|(a, b)| (a * a + b * b).ln()).collect();
    let den = l[0] - 2.0 * l[1] + l[2];
    let num = 0.5 * (l[0] - l[2]);
    let g = [
        0.5 / den - num / (den * den),
        2.0 * num / (den * den),
        -0.5 / den - num / (den * den),
    ];
    // Cov(n_i, n_j) = sum w^2 e^{-j (i - j) h n'}.
    let cov = |d: f64| {
        w.iter().enumerate().fold((0.0, 0.0), |(re, im), (n, &wn)| {
            let p = -d * h * (n as f64 - n_bar);
            (re + wn * wn * p.cos(), im + wn * wn * p.sin())
        })
    };
    let mut var = 0.0;
    for i in 0..3 {
        for j in 0..3 {
            let c = cov(i as f64 - j as f64);
            // Re(c / (X_i conj X_j)).
            let (a, b) = x[i];
            let (p, q) = (x[j].0, -x[j].1);
            let (dr, di) = (a * p - b * q, a * q + b * p);
            let m = dr * dr + di * di;
            var += 2.0 * g[i] * g[j] * (c.0 * dr + c.1 * di) / m;
        }
    }
    var
}

/// The log-parabolic estimator's variance over the single-tone bound for
/// one axis (window `w`, `fft_size`-point transform), averaged over a
/// uniform offset from the bin grid, with `other_loss` the other axis's
/// [`window_snr_loss`].
pub fn log_parabolic_factor(w: &[f64], fft_size: usize, other_loss: f64) -> f64 {
    const OFFSETS: usize = 16;
    let mean = (0..OFFSETS)
        .map(|i| log_parabolic_variance(w, fft_size, (i as f64 + 0.5) / OFFSETS as f64 - 0.5))
        .sum::<f64>()
        / OFFSETS as f64;
    let bins_to_rad = std::f64::consts::TAU / fft_size as f64;
    let n = w.len();
    mean * bins_to_rad * bins_to_rad / tone_frequency_crlb(n as f64, n) / other_loss
}

/// The interferometer's variance over the bound at the snapshot's own S/N,
/// `n (n + 1) / (6 (n - 1))` for `n` elements along the baseline (infinite
/// below two).
pub fn interferometer_factor(n: usize) -> f64 {
    if n < 2 {
        return f64::INFINITY;
    }
    let n = n as f64;
    n * (n + 1.0) / (6.0 * (n - 1.0))
}

/// What the PHY's estimators reach, as variance over the bound of the data
/// ([`crlb`]), in the order range, range rate, azimuth, elevation.
pub fn phy_factors(s: &CrlbSetup) -> [f64; 4] {
    let (lr, ld) = (
        window_snr_loss(&s.range_window),
        window_snr_loss(&s.doppler_window),
    );
    [
        log_parabolic_factor(&s.range_window, s.range_fft_size, ld),
        log_parabolic_factor(&s.doppler_window, s.doppler_fft_size, lr),
        interferometer_factor(s.columns) / (lr * ld),
        interferometer_factor(s.rows) / (lr * ld),
    ]
}

#[cfg(test)]
#[path = "crlb_tests.rs"]
mod tests;
