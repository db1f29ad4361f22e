use super::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The PHY's "no zero end-points" Hann window, `sin^2(pi (n+1)/(N+1))`.
fn hann(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| {
            (std::f64::consts::PI * (i as f64 + 1.0) / (n as f64 + 1.0))
                .sin()
                .powi(2)
        })
        .collect()
}

fn setup(rect: bool) -> CrlbSetup {
    let (k, n) = (101, 64);
    CrlbSetup {
        tones: k,
        tone_spacing_hz: 1e6,
        occasions: n,
        srs_period_s: 1e-3,
        wavelength_m: 0.1,
        rows: 2,
        columns: 4,
        spacing_wavelengths: 0.5,
        range_window: if rect { vec![1.0; k] } else { hann(k) },
        doppler_window: if rect { vec![1.0; n] } else { hann(n) },
        range_fft_size: 1024,
        doppler_fft_size: 128,
    }
}

#[test]
fn bounds_match_hand_computed_numbers() {
    // Rect windows, 20 dB per port, 8 ports: rho = 800 over 101 tones:
    // var(omega) = 6 / (800 * 10200) = 7.353e-7, sigma 8.575e-4 rad;
    // c / (2 pi 1 MHz) = 47.713 m per rad -> 0.040915 m.
    let b = crlb(&setup(true), 20.0, 0.0, 0.0);
    assert!((b.range_m - 0.040914).abs() < 2e-6, "{}", b.range_m);
    // 64 occasions: var = 6 / (800 * 4095) = 1.8315e-6, sigma 1.3533e-3 rad;
    // lambda / (2 pi T) = 15.915 m/s per rad -> 0.021539 m/s.
    assert!(
        (b.range_rate_mps - 0.021539).abs() < 2e-6,
        "{}",
        b.range_rate_mps
    );
    // Azimuth: var(2 pi s u) = 6 / (100 * 2 * 4 * 15) = 5e-4, so
    // sigma_u = 0.022361 / pi = 0.0071176 -> 0.40781 deg at broadside.
    assert!((b.azimuth_deg - 0.40781).abs() < 1e-4, "{}", b.azimuth_deg);
    // Elevation: 6 / (100 * 4 * 2 * 3) = 2.5e-3 -> 0.05 / pi rad = 0.91189 deg.
    assert!(
        (b.elevation_deg - 0.91189).abs() < 1e-4,
        "{}",
        b.elevation_deg
    );
    // Off boresight the cone angle's bound grows by 1 / cos: 30 deg -> 0.47090.
    let off = crlb(&setup(true), 20.0, 30.0, 0.0);
    assert!((off.azimuth_deg - 0.47090).abs() < 1e-4);
    // 10 dB more S/N: every sigma shrinks by sqrt(10).
    let hi = crlb(&setup(true), 30.0, 0.0, 0.0);
    assert!((b.range_m / hi.range_m - 10f64.sqrt()).abs() < 1e-9);
    // Hann x Hann: the cell S/N is rho_d L_r L_d, so the bound at one cell
    // S/N is lower by sqrt(L_r L_d), L = 2 (N + 1) / (3 N) for this window.
    let (lr, ld) = (2.0 * 102.0 / 303.0, 2.0 * 65.0 / 192.0);
    assert!((window_snr_loss(&hann(101)) - lr).abs() < 1e-12);
    assert!((window_snr_loss(&hann(64)) - ld).abs() < 1e-12);
    let h = crlb(&setup(false), 20.0, 0.0, 0.0);
    assert!((h.range_m / b.range_m - (lr * ld).sqrt()).abs() < 1e-9);
    // One row: elevation unobservable.
    let mut one = setup(true);
    one.rows = 1;
    assert!(crlb(&one, 20.0, 0.0, 0.0).elevation_deg.is_infinite());
    assert!((interferometer_factor(4) - 20.0 / 18.0).abs() < 1e-12);
    assert_eq!(interferometer_factor(2), 1.0);
}

/// Unit complex Gaussian noise of variance `var` (both parts `var / 2`).
fn noise(rng: &mut ChaCha8Rng, var: f64) -> (f64, f64) {
    let u1: f64 = rng.gen::<f64>().max(1e-300);
    let u2: f64 = rng.gen();
    let r = (-var * u1.ln()).sqrt();
    let a = std::f64::consts::TAU * u2;
    (r * a.cos(), r * a.sin())
}

/// `sum w x e^{-j omega n}` and its first two derivatives in omega.
fn dtft(x: &[(f64, f64)], w: &[f64], omega: f64) -> [(f64, f64); 3] {
    let mut out = [(0.0, 0.0); 3];
    for (n, (&(re, im), &wn)) in x.iter().zip(w).enumerate() {
        let (c, s) = ((omega * n as f64).cos(), -(omega * n as f64).sin());
        let (pr, pi) = (wn * (re * c - im * s), wn * (re * s + im * c));
        let nf = n as f64;
        // d/domega multiplies by -j n.
        out[0].0 += pr;
        out[0].1 += pi;
        out[1].0 += nf * pi;
        out[1].1 -= nf * pr;
        out[2].0 -= nf * nf * pr;
        out[2].1 -= nf * nf * pi;
    }
    out
}

fn tone(rng: &mut ChaCha8Rng, n: usize, omega: f64, eta: f64) -> Vec<(f64, f64)> {
    let phase = std::f64::consts::TAU * rng.gen::<f64>();
    (0..n)
        .map(|k| {
            let p = omega * k as f64 + phase;
            let (a, b) = noise(rng, 1.0 / eta);
            (p.cos() + a, p.sin() + b)
        })
        .collect()
}

fn variance(v: &[f64]) -> f64 {
    let m = v.iter().sum::<f64>() / v.len() as f64;
    v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (v.len() - 1) as f64
}

#[test]
fn the_ml_estimator_meets_the_bound_at_high_snr() {
    // 64 samples, 30 dB coherent S/N: the periodogram's maximum (Newton
    // from the true frequency) has the single-tone bound's variance.
    let (n, rho) = (64usize, 1000.0);
    let mut rng = ChaCha8Rng::seed_from_u64(28);
    let rect = vec![1.0; n];
    let mut err = Vec::new();
    for _ in 0..3000 {
        let omega = 0.7 + 0.05 * rng.gen::<f64>();
        let x = tone(&mut rng, n, omega, rho / n as f64);
        let mut est = omega;
        for _ in 0..6 {
            let [x0, x1, x2] = dtft(&x, &rect, est);
            let d1 = 2.0 * (x0.0 * x1.0 + x0.1 * x1.1);
            let d2 = 2.0 * (x0.0 * x2.0 + x0.1 * x2.1 + x1.0 * x1.0 + x1.1 * x1.1);
            est -= d1 / d2;
        }
        err.push(est - omega);
    }
    let ratio = variance(&err) / tone_frequency_crlb(rho, n);
    assert!(
        (0.9..1.12).contains(&ratio),
        "ML variance / bound = {ratio}"
    );
}

#[test]
fn the_log_parabolic_estimator_matches_its_linearised_variance() {
    // Hann, 64 samples in a 128-point transform (the Doppler axis), a
    // uniform offset from the bins: the measured variance over the bound is
    // the factor `log_parabolic_factor` predicts, and well above 1.
    let (n, m, rho) = (64usize, 128usize, 3000.0);
    let w = hann(n);
    let h = std::f64::consts::TAU / m as f64;
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut err = Vec::new();
    for i in 0..3000 {
        let offset = (i % 16) as f64 / 16.0 + 1.0 / 32.0 - 0.5;
        let omega = (20.0 + offset) * h;
        let x = tone(&mut rng, n, omega, rho / n as f64);
        let p = |k: f64| {
            let (a, b) = dtft(&x, &w, k * h)[0];
            (a * a + b * b) as f32
        };
        let d = isac_dsp_free_log_parabolic(p(19.0), p(20.0), p(21.0));
        err.push((20.0 + d) * h - omega);
    }
    let measured = variance(&err) / tone_frequency_crlb(rho, n);
    let predicted = log_parabolic_factor(&w, m, 1.0);
    assert!(
        (measured / predicted - 1.0).abs() < 0.1,
        "measured {measured}, predicted {predicted}"
    );
    assert!(predicted > 2.0 && predicted < 4.0, "{predicted}");
    // Rect samples, fine grid: the parabola on the periodogram approaches
    // its maximum, the ML estimator (factor 1).
    let fine = log_parabolic_factor(&vec![1.0; n], 64 * n, 1.0);
    assert!((fine - 1.0).abs() < 0.05, "{fine}");
}

/// `isac_dsp::interp::log_parabolic_offset`, restated (this crate does not
/// depend on the kernels): the vertex of the parabola through `ln p`.
fn isac_dsp_free_log_parabolic(l: f32, c: f32, r: f32) -> f64 {
    let (l, c, r) = ((l as f64).ln(), (c as f64).ln(), (r as f64).ln());
    (0.5 * (l - r) / (l - 2.0 * c + r)).clamp(-0.5, 0.5)
}

#[test]
fn the_interferometer_reaches_its_factor_on_a_2x4_array() {
    // Snapshot S/N 30 dB per port; the lag-1 interferometer's variance over
    // the bound at that S/N is 20/18 in u (four columns) and 1 in w (two rows).
    let (rows, cols, rho) = (2usize, 4usize, 1000.0);
    let k = std::f64::consts::PI; // 2 pi s, s = 1/2
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let (mut eu, mut ew) = (Vec::new(), Vec::new());
    for _ in 0..4000 {
        let (u, w) = (0.3 * rng.gen::<f64>() - 0.15, 0.2 * rng.gen::<f64>());
        let phase = std::f64::consts::TAU * rng.gen::<f64>();
        let a: Vec<Vec<(f64, f64)>> = (0..rows)
            .map(|r| {
                (0..cols)
                    .map(|c| {
                        let p = k * (c as f64 * u + r as f64 * w) + phase;
                        let (x, y) = noise(&mut rng, 1.0 / rho);
                        (p.cos() + x, p.sin() + y)
                    })
                    .collect()
            })
            .collect();
        let lag = |pairs: &mut dyn Iterator<Item = ((f64, f64), (f64, f64))>| {
            let (re, im) = pairs.fold((0.0, 0.0), |(re, im), (p, q)| {
                // p conj(q)
                (re + p.0 * q.0 + p.1 * q.1, im + p.1 * q.0 - p.0 * q.1)
            });
            im.atan2(re) / k
        };
        let mut h = (0..rows).flat_map(|r| (0..cols - 1).map(move |c| (r, c)));
        let mut hz = std::iter::from_fn(|| h.next().map(|(r, c)| (a[r][c + 1], a[r][c])));
        eu.push(lag(&mut hz) - u);
        let mut v = (0..rows - 1).flat_map(|r| (0..cols).map(move |c| (r, c)));
        let mut vz = std::iter::from_fn(|| v.next().map(|(r, c)| (a[r + 1][c], a[r][c])));
        ew.push(lag(&mut vz) - w);
    }
    let ports = (rows * cols) as f64;
    let bu = tone_frequency_crlb(ports * rho, cols) / (k * k);
    let bw = tone_frequency_crlb(ports * rho, rows) / (k * k);
    let (fu, fw) = (variance(&eu) / bu, variance(&ew) / bw);
    assert!(
        (fu / interferometer_factor(cols) - 1.0).abs() < 0.08,
        "{fu}"
    );
    assert!(
        (fw / interferometer_factor(rows) - 1.0).abs() < 0.08,
        "{fw}"
    );
}
