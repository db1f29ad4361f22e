use super::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal, Uniform};

const ROWS: usize = 2;
const COLS: usize = 4;

fn fitter() -> ArrayFitter {
    ArrayFitter::new(ROWS, COLS, 0.5, 1e-3, 3e-3)
}

/// Sum of plane waves `(az_deg, el_deg, amplitude, phase)` plus complex noise of
/// per-port power `noise`.
fn snapshot(waves: &[(f64, f64, f64, f64)], noise: f64, rng: &mut ChaCha8Rng) -> Vec<Complex32> {
    let mut x = vec![Complex64::new(0.0, 0.0); ROWS * COLS];
    let mut a = x.clone();
    for &(az, el, amp, ph) in waves {
        let (u, v) = (az.to_radians().sin(), el.to_radians().sin());
        steering(ROWS, COLS, 0.5, u, v, &mut a);
        for (z, s) in x.iter_mut().zip(&a) {
            *z += Complex64::from_polar(amp, ph) * s;
        }
    }
    let n = Normal::new(0.0, (noise / 2.0).sqrt()).unwrap();
    x.iter()
        .map(|z| Complex32::new((z.re + n.sample(rng)) as f32, (z.im + n.sample(rng)) as f32))
        .collect()
}

fn test_at(noise: f64) -> OrderTest {
    OrderTest {
        noise_per_port: noise,
        // A source must stand 10 dB above the cell noise (ports * sigma^2).
        min_source_power: 10.0 * (ROWS * COLS) as f64 * noise,
    }
}

#[test]
fn steering_vectors_have_unit_ports_and_the_closed_form_beam_pattern() {
    let mut a = vec![Complex64::new(0.0, 0.0); 8];
    let mut b = a.clone();
    steering(ROWS, COLS, 0.5, 0.3, -0.2, &mut a);
    assert!(a.iter().all(|z| (z.norm() - 1.0).abs() < 1e-12));
    // Phase step pi u along a row, pi v along a column.
    let step_u = (a[1] / a[0]).arg();
    let step_v = (a[4] / a[0]).arg();
    assert!((step_u - PI * 0.3).abs() < 1e-12 && (step_v + PI * 0.2).abs() < 1e-12);
    // |a(u0)^H a(u0 + du)| = |sin(N pi s du) / sin(pi s du)| * R along the columns.
    for du in [0.05, 0.2, 0.5, 0.7] {
        steering(ROWS, COLS, 0.5, 0.3 + du, -0.2, &mut b);
        let got = dot(&a, &b).norm();
        let x = PI * 0.5 * du;
        let want = ROWS as f64 * ((COLS as f64 * x).sin() / x.sin()).abs();
        assert!((got - want).abs() < 1e-9, "du {du}: {got} vs {want}");
    }
    // The Rayleigh width 1 / (N s) = 0.5 in u is the first null.
    steering(ROWS, COLS, 0.5, 0.8, -0.2, &mut b);
    assert!(dot(&a, &b).norm() < 1e-9);
}

#[test]
fn the_projection_of_one_plane_wave_peaks_at_its_direction() {
    let f = fitter();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for &(az, el) in &[(0.0, 0.0), (20.0, 10.0), (-40.0, 25.0), (55.0, -15.0)] {
        let x = snapshot(&[(az, el, 1.0, 0.4)], 0.0, &mut rng);
        let fit = f.fit(&x, test_at(1e-6), 3);
        assert_eq!(
            fit.sources.len(),
            1,
            "noise-free single wave stays one source"
        );
        let s = fit.sources[0];
        assert!((s.u.asin().to_degrees() - az).abs() < 0.05, "{az}: {s:?}");
        assert!((s.v.asin().to_degrees() - el).abs() < 0.05, "{el}: {s:?}");
        assert!((s.amplitude - Complex64::from_polar(1.0, 0.4)).norm() < 1e-3);
        assert!(fit.residual < 1e-6 * fit.energy);
    }
}

#[test]
fn noise_quantile_is_the_gamma_tail_point() {
    let q = gamma_quantile_upper(7, 1e-3);
    assert!((gamma_q(7, q) - 1e-3).abs() < 1e-9);
    assert!(q > 7.0 && q < 25.0);
}

/// Fraction of trials with two sources found, each within `tol_deg` of its
/// truth in azimuth, for two equal waves `sep_deg` apart at `snr_db` each.
fn two_wave_rate(sep_deg: f64, snr_db: f64, trials: usize, tol_deg: f64) -> f64 {
    let f = fitter();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let phase = Uniform::new(0.0, 2.0 * PI);
    let noise = 1.0;
    let amp = 10f64.powf(snr_db / 20.0);
    let mut ok = 0;
    for t in 0..trials {
        let centre = -20.0 + 40.0 * (t as f64 / trials as f64);
        let (a1, a2) = (centre - sep_deg / 2.0, centre + sep_deg / 2.0);
        let x = snapshot(
            &[
                (a1, 8.0, amp, phase.sample(&mut rng)),
                (a2, 8.0, amp, phase.sample(&mut rng)),
            ],
            noise,
            &mut rng,
        );
        let fit = f.fit(&x, test_at(noise), 3);
        if fit.sources.len() != 2 {
            continue;
        }
        let mut az: Vec<f64> = fit
            .sources
            .iter()
            .map(|s| s.u.asin().to_degrees())
            .collect();
        az.sort_by(f64::total_cmp);
        if (az[0] - a1).abs() <= tol_deg && (az[1] - a2).abs() <= tol_deg {
            ok += 1;
        }
    }
    ok as f64 / trials as f64
}

#[test]
fn two_equal_waves_30_deg_apart_at_25_db_are_resolved() {
    let rate = two_wave_rate(30.0, 25.0, 300, 3.0);
    assert!(rate >= 0.9, "resolved in {rate}");
}

#[test]
fn two_equal_waves_15_deg_apart_at_35_db_are_resolved() {
    let rate = two_wave_rate(15.0, 35.0, 300, 3.0);
    assert!(rate >= 0.7, "resolved in {rate}");
}

#[test]
fn one_wave_in_noise_stays_one_source() {
    let f = fitter();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let (trials, mut split) = (500, 0);
    for t in 0..trials {
        let snr_db = 10.0 + 35.0 * (t as f64 / trials as f64);
        let amp = 10f64.powf(snr_db / 20.0);
        let x = snapshot(&[(12.0, -5.0, amp, 0.1 * t as f64)], 1.0, &mut rng);
        if f.fit(&x, test_at(1.0), 3).sources.len() > 1 {
            split += 1;
        }
    }
    assert!(split <= 5, "{split} of {trials} lone waves split");
}

#[test]
fn low_snr_falls_back_to_one_source() {
    let f = fitter();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut multi = 0;
    for t in 0..200 {
        // Two waves 30 deg apart at 3 dB each: below the 10 dB per-source floor.
        let amp = 10f64.powf(3.0 / 20.0);
        let x = snapshot(
            &[(-15.0, 0.0, amp, 0.3 * t as f64), (15.0, 0.0, amp, 1.1)],
            1.0,
            &mut rng,
        );
        if f.fit(&x, test_at(1.0), 3).sources.len() > 1 {
            multi += 1;
        }
    }
    // Measured: 5 of 200 (noise lifting one fitted amplitude over the floor).
    assert!(multi <= 10, "{multi} of 200 low-S/N cells split");
}

#[test]
fn three_separated_waves_are_found() {
    let f = fitter();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let x = snapshot(
        &[
            (-40.0, 0.0, 30.0, 0.0),
            (0.0, 20.0, 25.0, 1.0),
            (40.0, -10.0, 20.0, 2.0),
        ],
        1.0,
        &mut rng,
    );
    let fit = f.fit(&x, test_at(1.0), 3);
    assert_eq!(fit.sources.len(), 3);
    let mut az: Vec<f64> = fit
        .sources
        .iter()
        .map(|s| s.u.asin().to_degrees())
        .collect();
    az.sort_by(f64::total_cmp);
    for (got, want) in az.iter().zip([-40.0, 0.0, 40.0]) {
        assert!((got - want).abs() < 3.0, "{az:?}");
    }
}
