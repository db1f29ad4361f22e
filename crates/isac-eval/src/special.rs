//! Special functions for the statistics: log-gamma, the regularized incomplete
//! beta and gamma functions, and the Student-t and chi-square distributions
//! built on them. Continued fractions are evaluated with the modified Lentz
//! method; accuracy is about 1e-12 relative over the ranges the campaign uses.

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
pub fn inc_gamma_lower(a: f64, x: f64) -> f64 {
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

/// Chi-square CDF with `k > 0` degrees of freedom.
pub fn chi2_cdf(x: f64, k: f64) -> f64 {
    inc_gamma_lower(k / 2.0, x / 2.0)
}

/// Chi-square quantile: the `x` with `chi2_cdf(x, k) = q`, `0 < q < 1`, by bisection.
pub fn chi2_quantile(q: f64, k: f64) -> f64 {
    let mut lo = 0.0;
    let mut hi = k + 10.0 * (2.0 * k).sqrt() + 10.0;
    while chi2_cdf(hi, k) < q {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if chi2_cdf(mid, k) < q {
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

#[cfg(test)]
mod tests {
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
            close(chi2_cdf(x, 2.0), 1.0 - (-x / 2.0f64).exp(), 1e-12);
        }
        // Tables: chi2_{0.95}(1) = 3.841459, chi2_{0.975}(6) = 14.449375.
        close(chi2_cdf(3.841_459, 1.0), 0.95, 1e-6);
        close(chi2_quantile(0.975, 6.0), 14.449_375, 1e-5);
        close(chi2_quantile(0.025, 6.0), 1.237_344, 1e-5);
        // Large dof (NEES over thousands of records): Wilson-Hilferty is good to ~1e-4 here.
        let k = 6000.0f64;
        let z = 1.959_964;
        let wh = k * (1.0 - 2.0 / (9.0 * k) + z * (2.0 / (9.0 * k)).sqrt()).powi(3);
        close(chi2_quantile(0.975, k), wh, 0.05);
    }
}
