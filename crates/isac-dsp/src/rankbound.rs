//! A sliding lower bound on the `j`-th smallest value of a window, from a
//! histogram of coarse float buckets (the OS-CFAR prefilter's row bound).
//!
//! Each value is mapped to an order-preserving 32-bit key (the IEEE-754 total
//! order: sign flipped for positives, all bits flipped for negatives) and
//! bucketed by its top [`KEY_BITS`] bits: a bucket spans at most a factor of
//! `1 + 2^-4` of magnitude. A histogram of the window's buckets slides by one
//! decrement and one increment per step, and a cursor tracks the bucket that
//! holds the `j`-th smallest value. The bound is that bucket's smallest float:
//! never above the `j`-th smallest value, and at most one bucket below it.
//!
//! Why not the exact value: the CFAR only needs a value that is provably not
//! above the order statistic (a looser bound only sends a few more cells to the
//! exact count), and the histogram step is a handful of integer operations
//! where keeping an 85-value window sorted costs a search and a memmove.

/// Key bits kept per bucket: sign, 8 exponent bits and 4 mantissa bits.
pub const KEY_BITS: u32 = 13;
const SHIFT: u32 = 32 - KEY_BITS;
const BUCKETS: usize = 1 << KEY_BITS;

/// Order-preserving key of `x` (IEEE-754 total order; NaNs sort outside).
#[inline(always)]
fn key(x: f32) -> u32 {
    let b = x.to_bits();
    if b >> 31 == 0 {
        b | 0x8000_0000
    } else {
        !b
    }
}

#[inline(always)]
fn bucket(x: f32) -> usize {
    (key(x) >> SHIFT) as usize
}

/// The smallest float of bucket `b`; minus infinity for the bucket of minus
/// infinity and for the buckets holding only NaNs.
#[inline(always)]
fn bucket_floor(b: usize) -> f32 {
    let k = (b as u32) << SHIFT;
    let f = if k >> 31 == 1 {
        f32::from_bits(k & 0x7fff_ffff)
    } else {
        f32::from_bits(!k)
    };
    if f.is_nan() {
        f32::NEG_INFINITY
    } else {
        f
    }
}

/// Move the cursor `cur` (with `below`, the count of values in buckets under
/// it) to the bucket holding the `j`-th smallest: `below <= j < below + h[cur]`.
#[inline(always)]
fn settle(h: &[u32], j: usize, cur: &mut usize, below: &mut usize) {
    while *below > j {
        *cur -= 1;
        *below -= h[*cur] as usize;
    }
    while *below + h[*cur] as usize <= j {
        *below += h[*cur] as usize;
        *cur += 1;
    }
}

/// Working memory of [`SlidingRankBound::run`]: the bucket histogram, left
/// all zero between calls.
pub struct SlidingRankBound {
    hist: Vec<u32>,
}

impl Default for SlidingRankBound {
    fn default() -> Self {
        Self::new()
    }
}

impl SlidingRankBound {
    /// An empty histogram (`2^KEY_BITS` counters).
    pub fn new() -> Self {
        SlidingRankBound {
            hist: vec![0; BUCKETS],
        }
    }

    /// For the `out.len()` centres `c = c0, c0 + 1, ..`, write to `out` a lower
    /// bound on the `j`-th smallest (0-based) of `row[c - hr ..= c + hr]`:
    /// at most that value, and within one bucket of it.
    ///
    /// # Panics
    /// If `j > 2 hr`, or a window leaves `row`.
    pub fn run(&mut self, row: &[f32], c0: usize, hr: usize, j: usize, out: &mut [f32]) {
        assert!(
            j <= 2 * hr,
            "SlidingRankBound: rank {j} outside a window of {}",
            2 * hr + 1
        );
        if out.is_empty() {
            return;
        }
        let first = &row[c0 - hr..=c0 + hr];
        assert!(
            c0 + out.len() - 1 + hr < row.len(),
            "SlidingRankBound: window leaves the row"
        );
        let h = &mut self.hist;
        let mut cur = usize::MAX;
        for &x in first {
            let b = bucket(x);
            h[b] += 1;
            cur = cur.min(b);
        }
        let mut below = 0usize;
        settle(h, j, &mut cur, &mut below);
        out[0] = bucket_floor(cur);
        for (i, o) in out.iter_mut().enumerate().skip(1) {
            let c = c0 + i;
            let old = bucket(row[c - 1 - hr]);
            let new = bucket(row[c + hr]);
            h[old] -= 1;
            h[new] += 1;
            below = below + usize::from(new < cur) - usize::from(old < cur);
            settle(h, j, &mut cur, &mut below);
            *o = bucket_floor(cur);
        }
        // Leave the histogram empty for the next row.
        let last = c0 + out.len() - 1;
        for &x in &row[last - hr..=last + hr] {
            h[bucket(x)] = 0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Exp1};

    #[test]
    fn key_order_is_the_float_order() {
        let xs = [
            f32::NEG_INFINITY,
            -3.5e20,
            -1.0,
            -1e-40,
            -0.0,
            0.0,
            1e-42,
            1e-30,
            0.5,
            1.0,
            1.0625,
            7.0e30,
            f32::INFINITY,
        ];
        for w in xs.windows(2) {
            assert!(key(w[0]) < key(w[1]), "{} {}", w[0], w[1]);
            assert!(bucket(w[0]) <= bucket(w[1]));
        }
        for &x in &xs {
            let f = bucket_floor(bucket(x));
            assert!(f <= x, "floor {f} of {x}");
            assert_eq!(bucket(f), bucket(x), "{x}");
        }
        // A bucket spans a factor of 1 + 2^-4: 1.0 and 1.0625 are neighbours.
        assert_eq!(bucket(1.0625) - bucket(1.0), 1);
        assert_eq!(bucket_floor(bucket(1.06)), 1.0);
    }

    /// Exponential powers with ties, zeros and a few negative values; every
    /// window checked against sorting it.
    #[test]
    fn bound_is_at_most_the_order_statistic_and_within_a_bucket() {
        let mut rng = ChaCha8Rng::seed_from_u64(21);
        let row: Vec<f32> = (0..700)
            .map(|i| {
                let x: f64 = Exp1.sample(&mut rng);
                match i % 9 {
                    0 => (x * 2.0).floor() as f32,
                    4 => -(x as f32),
                    7 => (x * 1e4) as f32,
                    _ => x as f32,
                }
            })
            .collect();
        let mut rb = SlidingRankBound::new();
        for (hr, j) in [(42, 54), (42, 0), (42, 84), (3, 2), (0, 0)] {
            let c0 = hr;
            let n = row.len() - 2 * hr;
            let mut out = vec![0.0; n];
            rb.run(&row, c0, hr, j, &mut out);
            for (i, &lb) in out.iter().enumerate() {
                let mut w = row[c0 + i - hr..=c0 + i + hr].to_vec();
                w.sort_by(f32::total_cmp);
                let v = w[j];
                assert!(lb <= v, "hr {hr} j {j} centre {i}: bound {lb} above {v}");
                assert_eq!(bucket(lb), bucket(v), "hr {hr} j {j} centre {i}");
            }
            assert!(rb.hist.iter().all(|&h| h == 0), "histogram left dirty");
        }
    }
}
