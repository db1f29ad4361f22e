//! The workspace's one numeric toolbox: log-gamma, the regularized
//! incomplete beta and gamma functions, the Student-t, chi-square and normal
//! distributions built on them, and the median. Every stage that needs one of
//! these calls this module (the PHY's exact integer-shape OS-CFAR sums stay in
//! `isac-dsp`, where they are exact and documented). Continued fractions are
//! evaluated with the modified Lentz method; accuracy is about 1e-12 relative
//! over the ranges the chain uses.

const EPS: f64 = 1e-15;
const TINY: f64 = 1e-300;
const MAX_ITER: usize = 10_000;

/// `ln Gamma(x)` for `x > 0` (Lanczos approximation, g = 7, 9 terms).
pub fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const COEF: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Gamma(x) Gamma(1 - x) = pi / sin(pi x).
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).abs().ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = COEF[0];
    let t = x + G + 0.5;
    for (i, &c) in COEF.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Continued fraction of the incomplete beta function (Lentz).
fn beta_cf(a: f64, b: f64, x: f64) -> f64 {
    let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
    let clamp = |v: f64| if v.abs() < TINY { TINY } else { v };
    let mut c = 1.0;
    let mut d = 1.0 / clamp(1.0 - qab * x / qap);
    let mut h = d;
    for m in 1..=MAX_ITER {
        let m = m as f64;
        let m2 = 2.0 * m;
        let aa = m * (b - m) * x / ((qam + m2) * (a + m2));
        d = 1.0 / clamp(1.0 + aa * d);
        c = clamp(1.0 + aa / c);
        h *= d * c;
        let aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
        d = 1.0 / clamp(1.0 + aa * d);
        c = clamp(1.0 + aa / c);
        let del = d * c;
        h *= del;
        if (del - 1.0).abs() < EPS {
            break;
        }
    }
    h
}

/// Regularized incomplete beta `I_x(a, b)` for `a, b > 0`, `0 <= x <= 1`.
pub fn inc_beta(a: f64, b: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let ln_front = ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln();
    let front = ln_front.exp();
    // Use the fraction on the side where it converges fast.
    if x < (a + 1.0) / (a + b + 2.0) {
        front * beta_cf(a, b, x) / a
    } else {
        1.0 - front * beta_cf(b, a, 1.0 - x) / b
    }
}

/// Student-t CDF with `df > 0` degrees of freedom (non-integer allowed).
pub fn student_t_cdf(t: f64, df: f64) -> f64 {
    if t.is_infinite() {
        return if t > 0.0 { 1.0 } else { 0.0 };
    }
    let tail = 0.5 * inc_beta(df / 2.0, 0.5, df / (df + t * t));
    if t > 0.0 {
        1.0 - tail
    } else {
        tail
    }
}

/// Two-sided Student-t p-value `P(|T| >= |t|)`.
pub fn student_t_two_sided_p(t: f64, df: f64) -> f64 {
    if t.is_infinite() {
        return 0.0;
    }
    inc_beta(df / 2.0, 0.5, df / (df + t * t)).clamp(0.0, 1.0)
}

/// Regularized lower incomplete gamma `P(a, x)` for `a > 0`, `x >= 0`.
pub fn gamma_p(a: f64, x: f64) -> f64 {
    if x.is_infinite() {
        return 1.0;
    }
    if x <= 0.0 {
        return 0.0;
    }
    let ln_front = -x + a * x.ln() - ln_gamma(a);
    if x < a + 1.0 {
        // Series: sum x^n / (a (a+1) ... (a+n)).
        let mut term = 1.0 / a;
        let mut sum = term;
        let mut ap = a;
        for _ in 0..MAX_ITER {
            ap += 1.0;
            term *= x / ap;
            sum += term;
            if term.abs() < sum.abs() * EPS {
                break;
            }
        }
        (sum * ln_front.exp()).clamp(0.0, 1.0)
    } else {
        // Continued fraction for Q(a, x) (Lentz).
        let clamp = |v: f64| if v.abs() < TINY { TINY } else { v };
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / TINY;
        let mut d = 1.0 / clamp(b);
        let mut h = d;
        for i in 1..=MAX_ITER {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = 1.0 / clamp(an * d + b);
            c = clamp(b + an / c);
            let del = d * c;
            h *= del;
            if (del - 1.0).abs() < EPS {
                break;
            }
        }
        (1.0 - ln_front.exp() * h).clamp(0.0, 1.0)
    }
}

/// Chi-square CDF with `dof` degrees of freedom at `x`.
pub fn chi2_cdf(dof: usize, x: f64) -> f64 {
    gamma_p(dof as f64 / 2.0, x / 2.0)
}

/// Chi-square quantile: the `x` with `chi2_cdf(dof, x) = p`, by bisection on
/// the exact CDF (relative accuracy about 1e-12).
///
/// # Panics
/// When `dof == 0` or `p` is not inside `(0, 1)`.
pub fn chi2_quantile(dof: usize, p: f64) -> f64 {
    assert!(p > 0.0 && p < 1.0, "chi2_quantile needs 0 < p < 1, got {p}");
    let k = dof as f64;
    let mut lo = 0.0;
    let mut hi = k + 10.0 * (2.0 * k).sqrt() + 10.0;
    while chi2_cdf(dof, hi) < p {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if chi2_cdf(dof, mid) < p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-12 * hi.max(1.0) {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// Standard normal CDF from the exact chi-square(1) CDF:
/// `Phi(z) = (1 + sign(z) P(chi2_1 < z^2)) / 2`.
pub fn normal_cdf(z: f64) -> f64 {
    let half = 0.5 * chi2_cdf(1, z * z);
    if z >= 0.0 {
        0.5 + half
    } else {
        0.5 - half
    }
}

/// Standard normal quantile by bisection on [`normal_cdf`].
pub fn normal_quantile(p: f64) -> f64 {
    let (mut lo, mut hi) = (-40.0, 40.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if normal_cdf(mid) < p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Wilson-Hilferty approximation of the chi-square quantile:
/// `k (1 - 2/(9k) + z_p sqrt(2/(9k)))^3`. Good to a fraction of a percent
/// for `k >= 10`.
pub fn chi2_wilson_hilferty(dof: usize, p: f64) -> f64 {
    let k = dof as f64;
    let z = normal_quantile(p);
    let c = 2.0 / (9.0 * k);
    (k * (1.0 - c + z * c.sqrt()).powi(3)).max(0.0)
}

/// Two-sided 95 % band `[q(0.025), q(0.975)] / runs` for an average of
/// `runs` independent chi-square(`dof`) statistics (NEES / NIS averaged over
/// runs or time steps).
pub fn average_band_95(dof: usize, runs: usize) -> (f64, f64) {
    average_band(dof, runs, 0.05)
}

/// Two-sided band `[q(alpha / 2), q(1 - alpha / 2)] / runs` for an average of
/// `runs` independent chi-square(`dof`) statistics. With `alpha = 0.05 / K`
/// it is the simultaneous (Bonferroni) band over `K` steps: a consistent
/// filter leaves it at any of them with probability at most 0.05.
pub fn average_band(dof: usize, runs: usize, alpha: f64) -> (f64, f64) {
    let n = dof * runs;
    (
        chi2_quantile(n, 0.5 * alpha) / runs as f64,
        chi2_quantile(n, 1.0 - 0.5 * alpha) / runs as f64,
    )
}

/// Median of `v` in IEEE total order (the mean of the two middle values for
/// an even count); `None` for an empty slice.
pub fn median(v: &[f64]) -> Option<f64> {
    let mut s = v.to_vec();
    if s.is_empty() {
        return None;
    }
    s.sort_by(f64::total_cmp);
    let n = s.len();
    Some(if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    })
}

/// Power of a Hann-windowed transform `x` resolution cells from its peak,
/// relative to the peak: `(sinc(x) / (1 - x^2))^2` (the window's continuous
/// transform, within 0.5 % of a 624-point one inside the main lobe): 1/4 at
/// one cell, first null at two, first sidelobe -31.47 dB at 2.362 cells.
/// Used wherever an echo's main lobe is weighed against a neighbour's peak
/// (truth-side resolvability, the tracker's unresolved-target window).
pub fn hann_power_response(x: f64) -> f64 {
    let x = x.abs();
    if x < 1e-9 {
        return 1.0;
    }
    if (x - 1.0).abs() < 1e-9 {
        return 0.25;
    }
    let px = std::f64::consts::PI * x;
    let a = px.sin() / px / (1.0 - x * x);
    a * a
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hann_response_has_its_closed_form_values() {
        assert_eq!(hann_power_response(0.0), 1.0);
        assert_eq!(hann_power_response(1.0), 0.25);
        assert!(hann_power_response(2.0) < 1e-30, "first null at two cells");
        // First sidelobe peak at 2.362 cells, -31.47 dB.
        let db = 10.0 * hann_power_response(2.362).log10();
        assert!((db + 31.47).abs() < 0.02, "{db}");
        // Just off one cell the closed form meets its limit.
        assert!((hann_power_response(1.0 + 1e-6) - 0.25).abs() < 1e-6);
    }

    #[test]
    fn cdf_matches_closed_forms() {
        for &x in &[0.01, 0.5, 1.0, 3.0, 7.5, 20.0, 60.0] {
            // dof 2: 1 - exp(-x/2).
            assert!((chi2_cdf(2, x) - (1.0 - (-x / 2.0f64).exp())).abs() < 1e-13);
            // dof 4: 1 - exp(-x/2)(1 + x/2).
            let want4 = 1.0 - (-x / 2.0f64).exp() * (1.0 + x / 2.0);
            assert!((chi2_cdf(4, x) - want4).abs() < 1e-13, "x={x}");
            // dof 6: 1 - exp(-x/2)(1 + x/2 + x^2/8).
            let want6 = 1.0 - (-x / 2.0f64).exp() * (1.0 + x / 2.0 + x * x / 8.0);
            assert!((chi2_cdf(6, x) - want6).abs() < 1e-13, "x={x}");
        }
    }

    #[test]
    fn ln_gamma_at_half_integers() {
        // Gamma(5) = 24, Gamma(5/2) = 3 sqrt(pi) / 4.
        assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-13);
        let want = (0.75 * std::f64::consts::PI.sqrt()).ln();
        assert!((ln_gamma(2.5) - want).abs() < 1e-13);
        assert!(ln_gamma(1.0).abs() < 1e-14);
    }

    #[test]
    fn median_by_hand() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), Some(2.5));
        assert_eq!(median(&[f64::INFINITY, 5.0, 1.0]), Some(5.0));
        assert_eq!(median(&[]), None);
    }

    #[test]
    fn quantiles_match_tables() {
        // Standard table values (e.g. NIST/SEMATECH handbook, 1.3.6.7.4).
        let table = [
            (1, 0.95, 3.841),
            (2, 0.975, 7.378),
            (4, 0.025, 0.484),
            (4, 0.975, 11.143),
            (6, 0.025, 1.237),
            (6, 0.975, 14.449),
            (10, 0.975, 20.483),
            (100, 0.025, 74.222),
            (100, 0.975, 129.561),
        ];
        for (k, p, want) in table {
            let q = chi2_quantile(k, p);
            assert!((q - want).abs() < 1.5e-3, "k={k} p={p}: {q} vs {want}");
            assert!((chi2_cdf(k, q) - p).abs() < 1e-10);
        }
    }

    #[test]
    fn wilson_hilferty_close_to_exact_for_large_dof() {
        for &k in &[30usize, 100, 600, 2400] {
            for &p in &[0.025, 0.5, 0.975] {
                let exact = chi2_quantile(k, p);
                let wh = chi2_wilson_hilferty(k, p);
                assert!((wh - exact).abs() / exact < 2e-3, "k={k} p={p}");
            }
        }
        assert!((normal_quantile(0.975) - 1.959_963_985).abs() < 1e-8);
    }

    #[test]
    fn gate_probability_of_paper_gate() {
        // P(chi2_4 < 20) = 1 - e^-10 (1 + 10).
        let want = 1.0 - (-10f64).exp() * 11.0;
        assert!((chi2_cdf(4, 20.0) - want).abs() < 1e-14);
    }

    #[test]
    fn average_band_contains_mean() {
        let (lo, hi) = average_band_95(6, 100);
        assert!(lo < 6.0 && hi > 6.0);
        assert!(lo > 5.0 && hi < 7.0);
        // The transit's simultaneous band (6-D state, 400 runs, 64 CPIs):
        // scipy's chi2.ppf(0.025 / 64, 2400) / 400 = 5.4352 and
        // chi2.ppf(1 - 0.025 / 64, 2400) / 400 = 6.5991 (docs/tracker.md: [5.44, 6.60]).
        let (slo, shi) = average_band(6, 400, 0.05 / 64.0);
        assert!(
            (slo - 5.4352).abs() < 1e-3 && (shi - 6.5991).abs() < 1e-3,
            "{slo} {shi}"
        );
        assert_eq!(average_band(6, 100, 0.05), (lo, hi));
    }
}

#[cfg(test)]
mod eval_tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) {
        assert!((a - b).abs() <= tol, "{a} vs {b}");
    }

    #[test]
    fn ln_gamma_known_values() {
        close(ln_gamma(1.0), 0.0, 1e-13);
        close(ln_gamma(2.0), 0.0, 1e-13);
        close(ln_gamma(5.0), 24f64.ln(), 1e-12);
        close(ln_gamma(0.5), std::f64::consts::PI.sqrt().ln(), 1e-12);
        close(ln_gamma(10.5), 1_133_278.388_948_785_4_f64.ln(), 1e-11);
    }

    #[test]
    fn inc_beta_closed_forms() {
        for &x in &[0.01, 0.2, 0.5, 0.77, 0.99] {
            close(inc_beta(1.0, 1.0, x), x, 1e-13);
            close(inc_beta(3.0, 1.0, x), x.powi(3), 1e-13);
            close(inc_beta(1.0, 4.0, x), 1.0 - (1.0 - x).powi(4), 1e-13);
        }
        close(inc_beta(7.5, 7.5, 0.5), 0.5, 1e-13);
        // Symmetry I_x(a,b) = 1 - I_{1-x}(b,a).
        close(
            inc_beta(2.5, 4.0, 0.3),
            1.0 - inc_beta(4.0, 2.5, 0.7),
            1e-13,
        );
    }

    #[test]
    fn student_t_closed_forms_and_table() {
        let pi = std::f64::consts::PI;
        for &t in &[-3.0, -0.4, 0.0, 0.7, 5.0] {
            // df = 1 is Cauchy; df = 2 has the closed form t / (2 sqrt(2 + t^2)).
            close(student_t_cdf(t, 1.0), 0.5 + t.atan() / pi, 1e-12);
            close(
                student_t_cdf(t, 2.0),
                0.5 + t / (2.0 * (2.0 + t * t).sqrt()),
                1e-12,
            );
        }
        // Printed t tables: t_{0.975, 10} = 2.228139, t_{0.975, 4} = 2.776445.
        close(student_t_two_sided_p(2.228_139, 10.0), 0.05, 1e-6);
        close(student_t_two_sided_p(2.776_445, 4.0), 0.05, 1e-6);
        close(student_t_two_sided_p(0.0, 7.3), 1.0, 1e-13);
    }

    #[test]
    fn chi2_known_values() {
        for &x in &[0.1, 1.0, 4.0, 30.0] {
            close(chi2_cdf(2, x), 1.0 - (-x / 2.0f64).exp(), 1e-12);
        }
        // Tables: chi2_{0.95}(1) = 3.841459, chi2_{0.975}(6) = 14.449375.
        close(chi2_cdf(1, 3.841_459), 0.95, 1e-6);
        close(chi2_quantile(6, 0.975), 14.449_375, 1e-5);
        close(chi2_quantile(6, 0.025), 1.237_344, 1e-5);
        // Large dof (NEES over thousands of records): Wilson-Hilferty is good to ~1e-4 here.
        let k = 6000.0f64;
        let dof = 6000usize;
        let z = 1.959_964;
        let wh = k * (1.0 - 2.0 / (9.0 * k) + z * (2.0 / (9.0 * k)).sqrt()).powi(3);
        close(chi2_quantile(dof, 0.975), wh, 0.05);
    }
}
