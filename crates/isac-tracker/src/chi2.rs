//! Chi-square distribution: exact CDF (regularized lower incomplete gamma,
//! series and continued fraction), its inverse by bisection, and the
//! Wilson-Hilferty approximation. Used for the PDA gate probability `P_G` and
//! for the 95 % NEES / NIS consistency bands.

/// `ln Gamma(k / 2)` for a positive integer `k`, exactly by recursion from
/// `Gamma(1) = 1` or `Gamma(1/2) = sqrt(pi)`. Cost O(k).
fn ln_gamma_half(k: usize) -> f64 {
    assert!(k > 0, "ln_gamma_half needs k > 0");
    let (mut a, mut acc) = if k & 1 == 0 {
        (1.0, 0.0)
    } else {
        (0.5, 0.5 * std::f64::consts::PI.ln())
    };
    let target = k as f64 / 2.0;
    while a < target - 0.25 {
        acc += a.ln();
        a += 1.0;
    }
    acc
}

/// Regularized lower incomplete gamma `P(a, x)` with `a = k / 2`.
fn regularized_gamma_p(k: usize, x: f64) -> f64 {
    let a = k as f64 / 2.0;
    if x <= 0.0 {
        return 0.0;
    }
    if x.is_infinite() {
        return 1.0;
    }
    let ln_prefactor = a * x.ln() - x - ln_gamma_half(k);
    if x < a + 1.0 {
        // Series: P = x^a e^-x / Gamma(a+1) * sum x^n / ((a+1)...(a+n)).
        let mut term = 1.0 / a;
        let mut sum = term;
        let mut n = 1.0;
        while term.abs() > sum.abs() * 1e-16 && n < 100_000.0 {
            term *= x / (a + n);
            sum += term;
            n += 1.0;
        }
        (ln_prefactor.exp() * sum).clamp(0.0, 1.0)
    } else {
        // Continued fraction for Q = 1 - P (modified Lentz).
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        let mut i = 1.0;
        while i < 100_000.0 {
            let an = -i * (i - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < 1e-16 {
                break;
            }
            i += 1.0;
        }
        (1.0 - ln_prefactor.exp() * h).clamp(0.0, 1.0)
    }
}

/// Chi-square CDF with `dof` degrees of freedom at `x`.
///
/// # Panics
/// When `dof == 0`.
pub fn chi2_cdf(dof: usize, x: f64) -> f64 {
    regularized_gamma_p(dof, x / 2.0)
}

/// Chi-square quantile: the `x` with `chi2_cdf(dof, x) = p`, by bisection on
/// the exact CDF (relative accuracy about 1e-12).
///
/// # Panics
/// When `dof == 0` or `p` is not inside `(0, 1)`.
pub fn chi2_quantile(dof: usize, p: f64) -> f64 {
    assert!(p > 0.0 && p < 1.0, "chi2_quantile needs 0 < p < 1, got {p}");
    let mut hi = chi2_wilson_hilferty(dof, p).max(1.0) * 2.0 + 10.0;
    while chi2_cdf(dof, hi) < p {
        hi *= 2.0;
    }
    let mut lo = 0.0;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if chi2_cdf(dof, mid) < p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-13 * hi {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// Standard normal quantile by bisection on the normal CDF written through
/// the chi-square(1) CDF: `Phi(z) = 1/2 (1 + sign(z) P(1/2, z^2/2))`.
fn normal_quantile(p: f64) -> f64 {
    let cdf = |z: f64| {
        let half = 0.5 * chi2_cdf(1, z * z);
        if z >= 0.0 {
            0.5 + half
        } else {
            0.5 - half
        }
    };
    let (mut lo, mut hi) = (-40.0, 40.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if cdf(mid) < p {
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
    let n = dof * runs;
    (
        chi2_quantile(n, 0.025) / runs as f64,
        chi2_quantile(n, 0.975) / runs as f64,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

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
    fn ln_gamma_half_exact() {
        // Gamma(5) = 24, Gamma(5/2) = 3 sqrt(pi) / 4.
        assert!((ln_gamma_half(10) - 24f64.ln()).abs() < 1e-13);
        let want = (0.75 * std::f64::consts::PI.sqrt()).ln();
        assert!((ln_gamma_half(5) - want).abs() < 1e-13);
        assert!(ln_gamma_half(2).abs() < 1e-15);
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
    }
}
