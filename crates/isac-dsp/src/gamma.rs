//! The OS-CFAR false-alarm probability for a non-coherent sum of `L` ports,
//! and the multiplier that meets a nominal `P_FA`.
//!
//! In noise, each port's cell is complex Gaussian, so its power is exponential
//! and the port sum `Y` of `L` ports is `Gamma(shape = L, scale = s)` (a
//! chi-square with `2L` degrees of freedom, scaled). OS-CFAR compares the cell
//! under test with `alpha X_(k)`, the `k`-th smallest of `N` independent
//! training cells of the same law. The scale cancels, and
//!
//! ```text
//! P_FA(alpha) = P(Y > alpha X_(k)) = integral_0^inf Q(L, alpha x) f_(k)(x) dx
//! f_(k)(x)   = N! / ((k-1)! (N-k)!) P(L, x)^(k-1) Q(L, x)^(N-k) x^(L-1) e^(-x) / (L-1)!
//! Q(L, x)    = e^(-x) sum_{j<L} x^j / j!          (integer L),   P = 1 - Q
//! ```
//!
//! For `L = 1` this reduces to the textbook
//! `prod_{i<k} (N - i) / (N - i + alpha)`; for `L = 8` it has no short product
//! form, so [`OrderStatistic`] evaluates the integral by composite Simpson
//! quadrature on the window where `f_(k)` is above `e^-60` of its peak
//! (deterministic, relative error well below 1e-6), and
//! [`OrderStatistic::multiplier`] solves `P_FA(alpha) = target` by bracketed root finding on
//! `ln alpha` (`P_FA` is strictly decreasing in `alpha`).

/// Regularized upper incomplete gamma `Q(L, x) = P(Gamma(L, 1) > x)` for integer `L >= 1`.
pub fn gamma_q(shape: u32, x: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    let mut term = 1.0;
    let mut sum = 1.0;
    for j in 1..shape {
        term *= x / j as f64;
        sum += term;
    }
    // e^{-x} sum, in logs for large x.
    (sum.ln() - x).exp()
}

/// Regularized lower incomplete gamma `P(L, x) = 1 - Q(L, x)`, accurate for small `x` too.
pub fn gamma_p(shape: u32, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x < shape as f64 + 1.0 {
        // e^{-x} sum_{j >= L} x^j / j!
        let mut ln_term = shape as f64 * x.ln() - ln_factorial(shape as u64);
        let mut sum = 0.0;
        let mut j = shape as f64;
        loop {
            let t = (ln_term - x).exp();
            sum += t;
            if t < 1e-17 * sum {
                break;
            }
            j += 1.0;
            ln_term += x.ln() - j.ln();
        }
        sum.min(1.0)
    } else {
        1.0 - gamma_q(shape, x)
    }
}

/// `ln n!` by direct summation (exact to f64 rounding for the sizes used here).
pub fn ln_factorial(n: u64) -> f64 {
    (2..=n).map(|i| (i as f64).ln()).sum()
}

/// The law of the `k`-th smallest of `N` iid `Gamma(L, 1)` cells, as
/// quadrature nodes ready to integrate against.
#[derive(Debug, Clone)]
pub struct OrderStatistic {
    n: usize,
    k: usize,
    shape: u32,
    x: Vec<f64>,
    /// Simpson weight times density.
    wf: Vec<f64>,
}

impl OrderStatistic {
    /// Quadrature of the `k`-th smallest (1-based) of `n` cells, each a sum of `shape` exponentials.
    ///
    /// # Panics
    /// If `k == 0`, `k > n` or `shape == 0`.
    pub fn new(n: usize, k: usize, shape: u32) -> Self {
        assert!(
            k >= 1 && k <= n,
            "OrderStatistic: k = {k} must be in 1..={n}"
        );
        assert!(shape >= 1, "OrderStatistic: shape must be >= 1");
        let ln_c =
            ln_factorial(n as u64) - ln_factorial(k as u64 - 1) - ln_factorial((n - k) as u64);
        let ln_fl = ln_factorial(shape as u64 - 1);
        let ln_density = |x: f64| -> f64 {
            let p = gamma_p(shape, x);
            let q = gamma_q(shape, x);
            if p <= 0.0 || q <= 0.0 {
                return f64::NEG_INFINITY;
            }
            ln_c + (k - 1) as f64 * p.ln() + (n - k) as f64 * q.ln() + (shape - 1) as f64 * x.ln()
                - x
                - ln_fl
        };
        // Coarse scan for the support window.
        let x_max = 60.0 + 12.0 * shape as f64;
        let coarse = 20_000;
        let h0 = x_max / coarse as f64;
        let vals: Vec<f64> = (1..=coarse).map(|i| ln_density(i as f64 * h0)).collect();
        let peak = vals.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let first = vals.iter().position(|&v| v > peak - 60.0).unwrap_or(0);
        let last = vals
            .iter()
            .rposition(|&v| v > peak - 60.0)
            .unwrap_or(coarse - 1);
        let lo = (first as f64) * h0; // one coarse step below the first live point
        let hi = (last as f64 + 2.0) * h0;
        let m = 40_000; // even number of Simpson intervals
        let h = (hi - lo) / m as f64;
        let mut x = Vec::with_capacity(m + 1);
        let mut wf = Vec::with_capacity(m + 1);
        for i in 0..=m {
            let xi = lo + i as f64 * h;
            let w = if i == 0 || i == m {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            let d = if xi > 0.0 { ln_density(xi).exp() } else { 0.0 };
            x.push(xi);
            wf.push(w * h / 3.0 * d);
        }
        OrderStatistic { n, k, shape, x, wf }
    }

    /// Number of training cells `N`.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Order `k` (1-based).
    pub fn k(&self) -> usize {
        self.k
    }

    /// Ports in the non-coherent sum `L`.
    pub fn shape(&self) -> u32 {
        self.shape
    }

    /// Total probability mass of the quadrature (1 up to quadrature error).
    pub fn mass(&self) -> f64 {
        self.wf.iter().sum()
    }

    /// `E[X_(k)]` for unit-scale cells (each cell's mean is `L`).
    pub fn mean(&self) -> f64 {
        self.x.iter().zip(&self.wf).map(|(x, w)| x * w).sum()
    }

    /// `P(Y > alpha X_(k))`.
    pub fn pfa(&self, alpha: f64) -> f64 {
        self.pfa_with(alpha, |t| gamma_q(self.shape, t))
    }

    /// `P(Y > alpha X_(k))` for a cell under test `Y` of another law,
    /// independent of the training cells, with `tail(t) = P(Y > t)` in the
    /// training cells' unit (each training cell is `Gamma(L, 1)`).
    pub fn pfa_with(&self, alpha: f64, tail: impl Fn(f64) -> f64) -> f64 {
        self.x
            .iter()
            .zip(&self.wf)
            .map(|(&x, &w)| w * tail(alpha * x))
            .sum()
    }

    /// The multiplier `alpha` with `pfa(alpha) = target`, `0 < target < 1`,
    /// to a relative precision of 1e-12 in `alpha`.
    ///
    /// # Panics
    /// If `target` is not strictly between 0 and 1.
    pub fn multiplier(&self, target: f64) -> f64 {
        self.multiplier_with(target, |t| gamma_q(self.shape, t))
    }

    /// As [`OrderStatistic::multiplier`] for a cell under test of tail
    /// `tail` ([`OrderStatistic::pfa_with`]); `tail` must be non-increasing.
    ///
    /// # Panics
    /// If `target` is not strictly between 0 and 1.
    pub fn multiplier_with(&self, target: f64, tail: impl Fn(f64) -> f64) -> f64 {
        assert!(
            target > 0.0 && target < 1.0,
            "OrderStatistic::multiplier: target {target}"
        );
        // f(ln alpha) = ln P_FA(alpha) - ln target: decreasing, smooth where
        // P_FA is representable (clamped below, so still monotone elsewhere).
        let ln_target = target.ln();
        let f = |x: f64| self.pfa_with(x.exp(), &tail).max(f64::MIN_POSITIVE).ln() - ln_target;
        let (mut lo, mut hi) = (-20.0f64, 20.0f64); // ln alpha
        let (mut f_lo, mut f_hi) = (f(lo), f(hi));
        if f_lo <= 0.0 {
            return lo.exp();
        }
        if f_hi >= 0.0 {
            return hi.exp();
        }
        // Each P_FA costs a pass over the quadrature: bisect only until the
        // bracket is one unit of ln alpha wide, then Illinois steps (regula
        // falsi that halves a stale end), superlinear on this smooth root.
        let mut stale = 0i8;
        for _ in 0..200 {
            if hi - lo < 1e-12 {
                break;
            }
            let bisect = hi - lo > 1.0;
            let x = if bisect {
                0.5 * (lo + hi)
            } else {
                let x = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
                // Guard against a step that rounding puts on or outside an end.
                if x > lo && x < hi {
                    x
                } else {
                    0.5 * (lo + hi)
                }
            };
            let fx = f(x);
            if fx == 0.0 {
                return x.exp();
            }
            if fx > 0.0 {
                lo = x;
                f_lo = fx;
                if stale == 1 && !bisect {
                    f_hi *= 0.5;
                }
                stale = 1;
            } else {
                hi = x;
                f_hi = fx;
                if stale == -1 && !bisect {
                    f_lo *= 0.5;
                }
                stale = -1;
            }
        }
        (0.5 * (lo + hi)).exp()
    }
}

/// The OS-CFAR constants of `n` training cells, order `k`, `shape` ports and
/// nominal `pfa`: `(multiplier, mean)` of [`OrderStatistic::new`]`(n, k, shape)`,
/// that is its [`OrderStatistic::multiplier`]`(pfa)` and [`OrderStatistic::mean`].
///
/// The quadrature and root finding cost tens of milliseconds, more than a
/// short run's whole PHY, and every PHY stage of a process (campaign seeds,
/// sensing threads) asks the same question. So the answers are kept: the
/// detector's default window (the one every shipped scenario uses) is
/// precomputed below, bit for bit what the quadrature gives (tested), and
/// any other key is computed once per process and remembered.
pub fn os_cfar_constants(n: usize, k: usize, shape: u32, pfa: f64) -> (f64, f64) {
    use std::collections::HashMap;
    use std::sync::{Mutex, OnceLock};
    let key: CfarKey = (n, k, shape, pfa.to_bits());
    if let Some(&(_, a, m)) = PRECOMPUTED.iter().find(|(k2, _, _)| *k2 == key) {
        return (f64::from_bits(a), f64::from_bits(m));
    }
    static MEMO: OnceLock<Mutex<HashMap<CfarKey, (f64, f64)>>> = OnceLock::new();
    let memo = MEMO.get_or_init(|| Mutex::new(HashMap::new()));
    if let Some(&v) = memo.lock().unwrap_or_else(|e| e.into_inner()).get(&key) {
        return v;
    }
    // Computed outside the lock: two threads asking at once both compute
    // the same deterministic value.
    let os = OrderStatistic::new(n, k, shape);
    let v = (os.multiplier(pfa), os.mean());
    memo.lock()
        .unwrap_or_else(|e| e.into_inner())
        .insert(key, v);
    v
}

/// `P(max_b E_b > t)` for `beams` independent unit exponentials,
/// `1 - (1 - e^-t)^beams`: the tail of the best of `beams` orthogonal beams
/// in spatially white noise (each beam's power is `Exp(1)` in per-port units).
pub fn max_exponential_tail(beams: f64, t: f64) -> f64 {
    if t <= 0.0 {
        return 1.0;
    }
    -(beams * (-(-t).exp()).ln_1p()).exp_m1()
}

/// The angle-domain OS-CFAR multiplier `beta`: a cell crosses when its best
/// beam's power (per-port units, [`crate::beams`]) exceeds `beta X_(k)`,
/// `X_(k)` the `k`-th smallest of `n` training cells of the `shape`-port
/// power sum. `beta` solves `P(max_b B_b > beta X_(k)) = pfa` with the
/// beams taken as `beams` independent exponentials
/// ([`max_exponential_tail`]; the union over correlated, oversampled beams
/// is below it, so the caller states the effective count it uses).
/// Remembered per process like [`os_cfar_constants`].
pub fn beam_cfar_multiplier(n: usize, k: usize, shape: u32, beams: f64, pfa: f64) -> f64 {
    use std::collections::HashMap;
    use std::sync::{Mutex, OnceLock};
    type Key = (usize, usize, u32, u64, u64);
    let key: Key = (n, k, shape, beams.to_bits(), pfa.to_bits());
    static MEMO: OnceLock<Mutex<HashMap<Key, f64>>> = OnceLock::new();
    let memo = MEMO.get_or_init(|| Mutex::new(HashMap::new()));
    if let Some(&v) = memo.lock().unwrap_or_else(|e| e.into_inner()).get(&key) {
        return v;
    }
    let os = OrderStatistic::new(n, k, shape);
    let v = os.multiplier_with(pfa, |t| max_exponential_tail(beams, t));
    memo.lock()
        .unwrap_or_else(|e| e.into_inner())
        .insert(key, v);
    v
}

/// `(n, k, shape, pfa bits)`: what [`os_cfar_constants`] answers for.
type CfarKey = (usize, usize, u32, u64);

/// `((n, k, shape, pfa bits), multiplier bits, mean bits)` of the default
/// window: 1976 training cells, `k = round(0.75 N)`, 8 ports, `P_FA = 1e-4`.
const PRECOMPUTED: &[(CfarKey, u64, u64)] = &[(
    (1976, 1482, 8, 0x3f1a_36e2_eb1c_432d),
    0x4002_fd39_ec92_77a8,
    0x4023_5d26_98d8_0716,
)];

#[cfg(test)]
mod tests {
    #[test]
    fn precomputed_cfar_constants_are_the_quadratures() {
        let mut keys: Vec<CfarKey> = PRECOMPUTED.iter().map(|e| e.0).collect();
        keys.push((1976, 1482, 8, 1e-4f64.to_bits()));
        for (n, k, l, pfa) in keys {
            let os = OrderStatistic::new(n, k, l);
            let (a, m) = (os.multiplier(f64::from_bits(pfa)), os.mean());
            println!(
                "(({n}, {k}, {l}, {pfa:#x}), {:#x}, {:#x}),",
                a.to_bits(),
                m.to_bits()
            );
            let got = os_cfar_constants(n, k, l, f64::from_bits(pfa));
            assert_eq!(
                (got.0.to_bits(), got.1.to_bits()),
                (a.to_bits(), m.to_bits())
            );
        }
        assert!(!PRECOMPUTED.is_empty());
    }

    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Exp1};

    #[test]
    fn incomplete_gamma_closed_forms() {
        // L = 1: Q = e^-x. L = 2: Q = e^-x (1 + x).
        assert!((gamma_q(1, 2.0) - (-2.0f64).exp()).abs() < 1e-15);
        assert!((gamma_q(2, 3.0) - (-3.0f64).exp() * 4.0).abs() < 1e-15);
        for &x in &[1e-6, 0.1, 3.0, 8.0, 30.0] {
            assert!(
                (gamma_p(8, x) + gamma_q(8, x) - 1.0).abs() < 1e-12,
                "x = {x}"
            );
        }
        // Small-x series: P(8, x) ~ x^8 / 8!.
        let x = 1e-3f64;
        assert!((gamma_p(8, x) / (x.powi(8) / 40320.0) - 1.0).abs() < 1e-3);
    }

    #[test]
    fn single_port_matches_textbook_product() {
        let (n, k) = (24, 18);
        let os = OrderStatistic::new(n, k, 1);
        assert!((os.mass() - 1.0).abs() < 1e-9);
        for &alpha in &[0.5, 2.0, 7.5] {
            let want: f64 = (0..k)
                .map(|i| (n - i) as f64 / ((n - i) as f64 + alpha))
                .product();
            assert!((os.pfa(alpha) / want - 1.0).abs() < 1e-7, "alpha {alpha}");
        }
        let mean_want: f64 = (0..k).map(|i| 1.0 / (n - i) as f64).sum();
        assert!((os.mean() / mean_want - 1.0).abs() < 1e-8);
        // Multiplier round-trips.
        let a = os.multiplier(1e-4);
        assert!((os.pfa(a) / 1e-4 - 1.0).abs() < 1e-8);
    }

    #[test]
    fn eight_port_multiplier_matches_monte_carlo() {
        let (n, k, l) = (24usize, 18usize, 8u32);
        let os = OrderStatistic::new(n, k, l);
        assert!((os.mass() - 1.0).abs() < 1e-9);
        let target = 0.02;
        let alpha = os.multiplier(target);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut gamma = || {
            (0..l)
                .map(|_| -> f64 { Exp1.sample(&mut rng) })
                .sum::<f64>()
        };
        let trials = 100_000;
        let mut hits = 0usize;
        let mut train = vec![0.0f64; n];
        for _ in 0..trials {
            for t in train.iter_mut() {
                *t = gamma();
            }
            let y = gamma();
            train.sort_by(f64::total_cmp);
            if y > alpha * train[k - 1] {
                hits += 1;
            }
        }
        let p = hits as f64 / trials as f64;
        // 4 sigma of a binomial at 2 %: 4 * sqrt(0.02 * 0.98 / 1e5) = 0.0018.
        assert!((p - target).abs() < 0.0018, "simulated {p} vs {target}");
    }

    /// The bisection the solver replaced: the answer to 1e-12 in ln alpha.
    fn multiplier_by_bisection(os: &OrderStatistic, target: f64) -> f64 {
        let (mut lo, mut hi) = (-20.0f64, 20.0f64);
        while hi - lo >= 1e-12 {
            let mid = 0.5 * (lo + hi);
            if os.pfa(mid.exp()) > target {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        (0.5 * (lo + hi)).exp()
    }

    #[test]
    fn multiplier_equals_plain_bisection() {
        for (n, k, shape, target) in [
            (1976usize, 1482usize, 8u32, 1e-4),
            (1976, 1482, 8, 1e-6),
            (40, 30, 1, 1e-3),
            (24, 6, 2, 0.3),
            (100, 99, 4, 1e-8),
        ] {
            let os = OrderStatistic::new(n, k, shape);
            let (got, want) = (os.multiplier(target), multiplier_by_bisection(&os, target));
            assert!(
                ((got - want) / want).abs() < 1e-11,
                "N {n} k {k} L {shape} target {target}: {got} vs {want}"
            );
            let rel = (os.pfa(got) - target).abs() / target;
            assert!(rel < 1e-9, "P_FA at the multiplier off by {rel}");
        }
    }

    #[test]
    fn paper_window_multiplier_is_sane() {
        // 2-D window 85 x 27 minus guard 29 x 11: N = 1976, k = 1482, L = 8.
        let os = OrderStatistic::new(1976, 1482, 8);
        assert!((os.mass() - 1.0).abs() < 1e-9);
        let a = os.multiplier(1e-4);
        // Large-N limit: alpha -> Q^-1(8, 1e-4) / P^-1(8, 0.75); the finite-N
        // multiplier is slightly larger.
        let q_tail = bisect(|x| gamma_q(8, x) - 1e-4);
        let q75 = bisect(|x| gamma_p(8, x) - 0.75);
        let limit = q_tail / q75;
        assert!(a > limit && a < limit * 1.05, "alpha {a}, limit {limit}");
    }

    fn bisect(f: impl Fn(f64) -> f64) -> f64 {
        let (mut lo, mut hi) = (1e-9, 200.0);
        for _ in 0..200 {
            let m = 0.5 * (lo + hi);
            if (f(m) > 0.0) == (f(hi) > 0.0) {
                hi = m;
            } else {
                lo = m;
            }
        }
        0.5 * (lo + hi)
    }
}
