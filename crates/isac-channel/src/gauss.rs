//! Fast standard-normal `f32` samples: a 128-layer ziggurat on 32-bit words.
//!
//! Marsaglia & Tsang's ziggurat (J. Stat. Softw. 5(8), 2000), with the layer
//! index taken from the low 7 bits of each word and the signed abscissa from
//! the upper 25 (so no bit is used twice). Words come in bulk from the caller's
//! stream (e.g. [`crate::stream::LaneRng`]), which halves the generator
//! traffic of a 64-bit-per-sample method. The output is a deterministic
//! function of the stream. The channel's noise no longer comes from here: the
//! table look-ups and rejections kept it from running eight lanes wide, and
//! [`crate::boxmuller`] does (this exact sampler stays for callers that want
//! unbounded tails).

use rand::RngCore;

const LAYERS: usize = 128;
const R: f64 = 3.442_619_855_899;
const V: f64 = 9.912_563_035_262_17e-3;
const M1: f64 = 16_777_216.0; // 2^24: |abscissa word| < 2^24

/// Ziggurat tables.
pub struct Ziggurat {
    kn: [u32; LAYERS],
    wn: [f32; LAYERS],
    fnv: [f32; LAYERS],
    buf: Vec<u32>,
    /// Indices of this fill's words that failed the rectangle test (AVX2 path).
    slow_at: Vec<u32>,
}

impl Default for Ziggurat {
    fn default() -> Self {
        Self::new()
    }
}

impl Ziggurat {
    /// Build the tables.
    pub fn new() -> Self {
        let mut kn = [0u32; LAYERS];
        let mut wn = [0f32; LAYERS];
        let mut fnv = [0f32; LAYERS];
        let mut dn = R;
        let mut tn = dn;
        let q = V / (-0.5 * dn * dn).exp();
        kn[0] = ((dn / q) * M1) as u32;
        kn[1] = 0;
        wn[0] = (q / M1) as f32;
        wn[LAYERS - 1] = (dn / M1) as f32;
        fnv[0] = 1.0;
        fnv[LAYERS - 1] = (-0.5 * dn * dn).exp() as f32;
        for i in (1..LAYERS - 1).rev() {
            dn = (-2.0 * (V / dn + (-0.5 * dn * dn).exp()).ln()).sqrt();
            kn[i + 1] = ((dn / tn) * M1) as u32;
            tn = dn;
            fnv[i] = (-0.5 * dn * dn).exp() as f32;
            wn[i] = (dn / M1) as f32;
        }
        Ziggurat {
            kn,
            wn,
            fnv,
            buf: Vec::new(),
            slow_at: Vec::new(),
        }
    }

    #[inline]
    fn uniform(rng: &mut impl RngCore) -> f64 {
        // (0, 1]: never 0, so its logarithm is finite.
        ((rng.next_u32() >> 8) as f64 + 1.0) / 16_777_216.0
    }

    #[cold]
    fn slow(&self, mut w: u32, rng: &mut impl RngCore) -> f32 {
        loop {
            let iz = (w & 127) as usize;
            let hz = (w as i32) >> 7;
            if hz.unsigned_abs() < self.kn[iz] {
                return hz as f32 * self.wn[iz];
            }
            let x = hz as f64 * self.wn[iz] as f64;
            if iz == 0 {
                // Tail beyond R (Marsaglia's method).
                loop {
                    let xt = -Self::uniform(rng).ln() / R;
                    let y = -Self::uniform(rng).ln();
                    if y + y >= xt * xt {
                        return if hz > 0 {
                            (R + xt) as f32
                        } else {
                            -(R + xt) as f32
                        };
                    }
                }
            }
            let f0 = self.fnv[iz] as f64;
            let f1 = self.fnv[iz - 1] as f64;
            if f0 + Self::uniform(rng) * (f1 - f0) < (-0.5 * x * x).exp() {
                return x as f32;
            }
            w = rng.next_u32();
        }
    }

    /// Fill `out` with independent standard-normal samples drawn from `rng`.
    pub fn fill(&mut self, rng: &mut impl RngCore, out: &mut [f32]) {
        self.buf.resize(out.len(), 0);
        rand::Rng::fill(rng, &mut self.buf[..]);
        self.samples_of_words(rng, out);
    }

    /// [`Ziggurat::fill`] from the noise stream's words taken in bulk (the
    /// same samples as `fill` with `rng` as a plain [`RngCore`]).
    pub fn fill_lanes(&mut self, rng: &mut crate::stream::LaneRng, out: &mut [f32]) {
        self.buf.resize(out.len(), 0);
        rng.fill_words(&mut self.buf);
        self.samples_of_words(rng, out);
    }

    /// The samples of the words in `self.buf`, the rejections drawing from `rng`.
    fn samples_of_words(&mut self, rng: &mut impl RngCore, out: &mut [f32]) {
        #[cfg(target_arch = "x86_64")]
        if isac_dsp::simd::has_avx2() {
            self.slow_at.clear();
            // SAFETY: the CPU has AVX2 (checked just above).
            unsafe { avx2::fast_layers(&self.kn, &self.wn, &self.buf, out, &mut self.slow_at) };
            // The rejections in index order, as the scalar loop meets them:
            // the same draws from `rng` in the same order, so the same bits.
            for &i in &self.slow_at {
                let i = i as usize;
                out[i] = self.slow(self.buf[i], rng);
            }
            return;
        }
        self.fill_baseline(rng, out);
    }

    /// [`Ziggurat::fill`]'s scalar loop over words already in `self.buf`.
    fn fill_baseline(&self, rng: &mut impl RngCore, out: &mut [f32]) {
        for (o, &w) in out.iter_mut().zip(&self.buf) {
            let iz = (w & 127) as usize;
            let hz = (w as i32) >> 7;
            *o = if hz.unsigned_abs() < self.kn[iz] {
                hz as f32 * self.wn[iz]
            } else {
                self.slow(w, rng)
            };
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::LAYERS;
    use std::arch::x86_64::*;

    /// The ziggurat's rectangle test eight words at a time: `out[i]` gets
    /// `hz * wn[iz]` where `|hz| < kn[iz]`, and `i` goes to `slow_at` where not
    /// (its `out[i]` is then to be overwritten). `kn` and `|hz|` are below
    /// 2^25, so a signed compare is the scalar path's unsigned one.
    ///
    /// # Safety
    /// The CPU must have AVX2.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn fast_layers(
        kn: &[u32; LAYERS],
        wn: &[f32; LAYERS],
        words: &[u32],
        out: &mut [f32],
        slow_at: &mut Vec<u32>,
    ) {
        let n = words.len().min(out.len());
        let lanes = n / 8 * 8;
        let mask = _mm256_set1_epi32(LAYERS as i32 - 1);
        for j in (0..lanes).step_by(8) {
            // SAFETY: `j + 8 <= n` for both slices; unaligned loads and stores;
            // table indices are `w & 127`, inside the 128-entry tables.
            let bad = unsafe {
                let w = _mm256_loadu_si256(words.as_ptr().add(j) as *const __m256i);
                let iz = _mm256_and_si256(w, mask);
                let hz = _mm256_srai_epi32::<7>(w);
                // Table look-ups by scalar loads: the AVX2 gathers were slower here.
                let mut ix = [0u32; 8];
                _mm256_storeu_si256(ix.as_mut_ptr() as *mut __m256i, iz);
                let kk: [u32; 8] = ix.map(|i| kn[i as usize]);
                let ww: [f32; 8] = ix.map(|i| wn[i as usize]);
                let k = _mm256_loadu_si256(kk.as_ptr() as *const __m256i);
                let wv = _mm256_loadu_ps(ww.as_ptr());
                let ok = _mm256_cmpgt_epi32(k, _mm256_abs_epi32(hz));
                let x = _mm256_mul_ps(_mm256_cvtepi32_ps(hz), wv);
                _mm256_storeu_ps(out.as_mut_ptr().add(j), x);
                !_mm256_movemask_ps(_mm256_castsi256_ps(ok)) & 0xff
            };
            let mut bad = bad as u32;
            while bad != 0 {
                slow_at.push((j + bad.trailing_zeros() as usize) as u32);
                bad &= bad - 1;
            }
        }
        for i in lanes..n {
            let w = words[i];
            let iz = (w & 127) as usize;
            let hz = (w as i32) >> 7;
            if hz.unsigned_abs() < kn[iz] {
                out[i] = hz as f32 * wn[iz];
            } else {
                slow_at.push(i as u32);
            }
        }
    }
}

/// Kolmogorov-Smirnov distance of `x` (sorted here) from N(0, 1), for the
/// tests of both normal samplers.
#[cfg(test)]
pub(crate) fn ks_distance(x: &mut [f32]) -> f64 {
    x.sort_by(|a, b| a.total_cmp(b));
    let n = x.len() as f64;
    x.iter()
        .enumerate()
        .map(|(i, &v)| {
            let f = isac_types::special::normal_cdf(v as f64);
            (f - i as f64 / n).abs().max((i as f64 + 1.0) / n - f)
        })
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn the_avx2_fill_is_the_scalar_fill_bit_for_bit() {
        let mut z = Ziggurat::new();
        for (seed, len) in [(1u64, 1249usize), (2, 8), (3, 7), (4, 100_000)] {
            let (mut a, mut b) = (
                ChaCha8Rng::seed_from_u64(seed),
                ChaCha8Rng::seed_from_u64(seed),
            );
            let mut x = vec![0f32; len];
            z.fill(&mut a, &mut x);
            let mut y = vec![0f32; len];
            z.buf.resize(len, 0);
            rand::Rng::fill(&mut b, &mut z.buf[..]);
            z.fill_baseline(&mut b, &mut y);
            let bits = |v: &[f32]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&x), bits(&y), "seed {seed}");
            // The rejections drew the same words afterwards.
            assert_eq!(a.next_u64(), b.next_u64());
        }
    }

    #[test]
    fn moments_and_tails_of_a_standard_normal() {
        let mut z = Ziggurat::new();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut x = vec![0f32; 1 << 21];
        z.fill(&mut rng, &mut x);
        let n = x.len() as f64;
        let mean = x.iter().map(|&v| v as f64).sum::<f64>() / n;
        let var = x.iter().map(|&v| (v as f64 - mean).powi(2)).sum::<f64>() / n;
        let kurt = x.iter().map(|&v| (v as f64 - mean).powi(4)).sum::<f64>() / n / (var * var);
        assert!(mean.abs() < 3e-3, "mean {mean}");
        assert!((var - 1.0).abs() < 3e-3, "var {var}");
        assert!((kurt - 3.0).abs() < 0.02, "kurtosis {kurt}");
        // P(|x| > 1) = 0.317311, P(|x| > 3) = 0.0026998, P(|x| > R) = 5.76e-4.
        let frac = |t: f32| x.iter().filter(|v| v.abs() > t).count() as f64 / n;
        assert!((frac(1.0) - 0.317_311).abs() < 1.5e-3);
        assert!((frac(3.0) - 0.002_699_8).abs() < 1.5e-4);
        assert!((frac(R as f32) - 5.76e-4).abs() < 6e-5);
        assert!(x.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn the_noise_streams_give_standard_normals() {
        // One CPI's worth of one port (64 occasions x 1248 words), fixed seed.
        let mut z = Ziggurat::new();
        let mut x = Vec::new();
        let mut occasion = vec![0f32; 1248];
        let mut rng = crate::noise::port_stream(1, 0, 0);
        for _ in 0..64 {
            z.fill_lanes(&mut rng, &mut occasion);
            x.extend_from_slice(&occasion);
        }
        let n = x.len() as f64;
        let mean = x.iter().map(|&v| v as f64).sum::<f64>() / n;
        let var = x.iter().map(|&v| (v as f64 - mean).powi(2)).sum::<f64>() / n;
        // sd of the mean 1/sqrt(n) = 3.5e-3, of the variance sqrt(2/n) = 5e-3: 4 sd.
        assert!(mean.abs() < 1.4e-2, "mean {mean}");
        assert!((var - 1.0).abs() < 2e-2, "var {var}");
        // KS at the 1 % level: 1.628 / sqrt(n).
        let d = ks_distance(&mut x);
        assert!(d < 1.628 / n.sqrt(), "KS distance {d} over {n} samples");
    }

    #[test]
    fn the_noise_of_ports_and_cpis_is_uncorrelated() {
        let mut z = Ziggurat::new();
        let draw = |seed: u64, cpi: u64, port: usize, z: &mut Ziggurat| {
            let mut v = vec![0f32; 1 << 16];
            z.fill_lanes(&mut crate::noise::port_stream(seed, cpi, port), &mut v);
            v
        };
        let base = draw(3, 10, 2, &mut z);
        let n = base.len() as f64;
        for (seed, cpi, port) in [(3, 10, 3), (3, 11, 2), (4, 10, 2), (3, 0, 0), (3, 10, 7)] {
            let other = draw(seed, cpi, port, &mut z);
            let r = base
                .iter()
                .zip(&other)
                .map(|(&a, &b)| a as f64 * b as f64)
                .sum::<f64>()
                / n;
            // sd of the correlation 1/sqrt(n) = 3.9e-3: 5 sd.
            assert!(r.abs() < 2e-2, "({seed}, {cpi}, {port}): correlation {r}");
        }
        // Lag-1 correlation within a stream (neighbouring lanes) and lag 8 (same lane).
        for lag in [1usize, 8] {
            let r = base
                .iter()
                .zip(&base[lag..])
                .map(|(&a, &b)| a as f64 * b as f64)
                .sum::<f64>()
                / n;
            assert!(r.abs() < 2e-2, "lag {lag}: correlation {r}");
        }
        // And the same key gives the same noise.
        assert_eq!(base, draw(3, 10, 2, &mut z));
    }
}
