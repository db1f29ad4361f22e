//! Standard-normal `f32` samples by the Box-Muller transform, eight lanes
//! at a time.
//!
//! Each block of 16 words gives 16 normals: word `j` (`j < 8`) gives the
//! radius `r = sqrt(-2 ln u)` with `u = (upper 24 bits + 1) / 2^24` in
//! `(0, 1]`, word `8 + j` the angle: its low 30 bits (24 of them used) a
//! uniform `psi` in `(0, pi/2)` and its top two bits the signs of
//! `r cos psi` and `r sin psi` (a uniform angle over the whole circle), which
//! become samples `j` and `8 + j` of the block. There are no tables and no
//! rejections, so the loop is straight-line code the compiler vectorizes
//! eight lanes wide; the logarithm and the sine / cosine are minimax
//! polynomials (relative error about 1e-7, Cephes' single-precision
//! coefficients) on mantissa and angle reductions done in integer bits.
//! Plain multiplies and adds (no FMA), so the AVX2 and baseline builds agree
//! bit for bit.
//!
//! The 24-bit uniform bounds `|x|` by `sqrt(2 ln 2^24) = 5.77`: the mass
//! beyond, 8e-9, is about one sample in 200 CPIs of the paper scene.

const BLOCK: usize = 16;
const HALF: usize = BLOCK / 2;

/// `ln x` for normal positive `x` (Cephes `logf`: mantissa in `[sqrt(1/2), sqrt 2)`).
#[inline(always)]
fn ln(x: f32) -> f32 {
    let bits = x.to_bits();
    // Exponent and mantissa in [1, 2); then fold to [sqrt(1/2), sqrt(2)).
    let mut e = ((bits >> 23) & 0xff) as i32 - 127;
    let mut m = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000);
    let big = m > std::f32::consts::SQRT_2;
    m = if big { m * 0.5 } else { m };
    e += big as i32;
    let f = m - 1.0;
    let z = f * f;
    let mut y = 7.037_683_6e-2;
    y = y * f - 1.151_461e-1;
    y = y * f + 1.167_699_9e-1;
    y = y * f - 1.242_014_1e-1;
    y = y * f + 1.424_932_3e-1;
    y = y * f - 1.666_805_8e-1;
    y = y * f + 2.000_071_5e-1;
    y = y * f - 2.499_999_4e-1;
    y = y * f + 3.333_333e-1;
    y = y * f * z;
    let ef = e as f32;
    y += -2.121_944_4e-4 * ef;
    y += -0.5 * z;
    (f + y) + 0.693_359_4 * ef
}

/// `(sin x, cos x)` for `|x| <= pi/4` (Cephes `sinf` / `cosf` polynomials).
#[inline(always)]
fn sin_cos(x: f32) -> (f32, f32) {
    let z = x * x;
    let s = ((-1.951_529_6e-4 * z + 8.332_161e-3) * z - 1.666_665_5e-1) * z * x + x;
    let c = ((2.443_315_7e-5 * z - 1.388_731_6e-3) * z + 4.166_664_6e-2) * z * z - 0.5 * z + 1.0;
    (s, c)
}

/// Two blocks' lanes side by side: lane `l` of a pair is lane `l % 8` of
/// block `l / 8`. Sixteen independent lanes let an AVX-512 build fill its
/// registers (a block alone is eight lanes); each lane's arithmetic is the
/// one-block arithmetic, so the samples are the same bits.
const PAIR: usize = 2 * HALF;

/// The normals of one lane: radius word `wr`, angle word `wa`, giving the
/// samples `(r cos psi, r sin psi)` with their signs, as the module docs say.
#[inline(always)]
fn lane(wr: u32, wa: u32) -> (f32, f32) {
    const FRAC_PI_4: f32 = std::f32::consts::FRAC_PI_4;
    const FRAC_1_SQRT_2: f32 = std::f32::consts::FRAC_1_SQRT_2;
    let u = ((wr >> 8) as f32 + 1.0) * (1.0 / 16_777_216.0);
    let r = (-2.0 * ln(u)).sqrt();
    // psi - pi/4 in (-pi/4, pi/4), from 24 of the low 30 bits.
    let t = (((wa & 0x3fff_ffff) >> 6) as f32 + 0.5) * (1.0 / 16_777_216.0);
    let (s, c) = sin_cos((t - 0.5) * (2.0 * FRAC_PI_4));
    // cos psi, sin psi from psi = x + pi/4.
    let cp = (c - s) * FRAC_1_SQRT_2;
    let sp = (s + c) * FRAC_1_SQRT_2;
    let sign0 = wa & 0x8000_0000;
    let sign1 = (wa << 1) & 0x8000_0000;
    (
        f32::from_bits((r * cp).to_bits() ^ sign0),
        f32::from_bits((r * sp).to_bits() ^ sign1),
    )
}

isac_dsp::multiversion! {
    /// Normals of `words` into `out` (both a whole number of 16-word blocks,
    /// `out.len() == words.len()`), as the module docs say: two blocks at a
    /// time as sixteen lanes ([`PAIR`]), then a last odd block alone.
    pub(crate) fn blocks / blocks_baseline(words: &[u32], out: &mut [f32]) {
        let pairs = words.len().min(out.len()) / (2 * BLOCK);
        let (wp, wt) = words.split_at(pairs * 2 * BLOCK);
        let (op, ot) = out.split_at_mut(pairs * 2 * BLOCK);
        for (w, o) in wp.chunks_exact(2 * BLOCK).zip(op.chunks_exact_mut(2 * BLOCK)) {
            let mut wr = [0u32; PAIR];
            let mut wa = [0u32; PAIR];
            wr[..HALF].copy_from_slice(&w[..HALF]);
            wa[..HALF].copy_from_slice(&w[HALF..BLOCK]);
            wr[HALF..].copy_from_slice(&w[BLOCK..BLOCK + HALF]);
            wa[HALF..].copy_from_slice(&w[BLOCK + HALF..]);
            let mut o0 = [0f32; PAIR];
            let mut o1 = [0f32; PAIR];
            for l in 0..PAIR {
                (o0[l], o1[l]) = lane(wr[l], wa[l]);
            }
            o[..HALF].copy_from_slice(&o0[..HALF]);
            o[HALF..BLOCK].copy_from_slice(&o1[..HALF]);
            o[BLOCK..BLOCK + HALF].copy_from_slice(&o0[HALF..]);
            o[BLOCK + HALF..].copy_from_slice(&o1[HALF..]);
        }
        for (w, o) in wt.chunks_exact(BLOCK).zip(ot.chunks_exact_mut(BLOCK)) {
            let (wr, wa) = w.split_at(HALF);
            let (o0, o1) = o.split_at_mut(HALF);
            for j in 0..HALF {
                (o0[j], o1[j]) = lane(wr[j], wa[j]);
            }
        }
    }
}

/// Words [`from_words`] takes for `n` normals: whole 16-word blocks.
pub fn words_for(n: usize) -> usize {
    n.div_ceil(BLOCK) * BLOCK
}

/// `out.len()` standard normals from the stream words `words`
/// (`words_for(out.len())` of them, drawn with
/// [`crate::stream::fill_words_each`] or [`crate::stream::LaneRng::fill_words`]):
/// whole 16-word blocks, the rest of the last block dropped.
///
/// # Panics
/// If `words` is shorter than that.
pub fn from_words(words: &[u32], out: &mut [f32]) {
    let whole = out.len() / BLOCK * BLOCK;
    assert!(
        words.len() >= words_for(out.len()),
        "boxmuller: too few words"
    );
    blocks(&words[..whole], &mut out[..whole]);
    if whole < out.len() {
        let mut tail = [0f32; BLOCK];
        blocks(&words[whole..whole + BLOCK], &mut tail);
        let n = out.len() - whole;
        out[whole..].copy_from_slice(&tail[..n]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gauss::ks_distance;
    use crate::noise::port_stream;

    fn normals(seed: u64, cpi: u64, port: usize, n: usize) -> Vec<f32> {
        let mut words = vec![0u32; words_for(n)];
        port_stream(seed, cpi, port).fill_words(&mut words);
        let mut out = vec![0f32; n];
        from_words(&words, &mut out);
        out
    }

    #[test]
    fn the_polynomials_match_the_library_functions() {
        let mut worst_ln: f64 = 0.0;
        for i in 1..=100_000u32 {
            let x = i as f32 / 100_000.0;
            let want = (x as f64).ln();
            let err = (ln(x) as f64 - want).abs() / want.abs().max(1e-3);
            worst_ln = worst_ln.max(err);
        }
        assert!(worst_ln < 1e-6, "ln: worst relative error {worst_ln:e}");
        let mut worst_sc: f64 = 0.0;
        for i in -1000..=1000 {
            let x = i as f32 / 1000.0 * std::f32::consts::FRAC_PI_4;
            let (s, c) = sin_cos(x);
            worst_sc = worst_sc
                .max((s as f64 - (x as f64).sin()).abs())
                .max((c as f64 - (x as f64).cos()).abs());
        }
        assert!(worst_sc < 2e-7, "sin / cos: worst error {worst_sc:e}");
    }

    #[test]
    fn each_sample_is_the_exact_transform_of_its_words() {
        let mut words = vec![0u32; 64];
        port_stream(5, 6, 7).fill_words(&mut words);
        let mut out = vec![0f32; 64];
        blocks(&words, &mut out);
        for b in 0..4 {
            for j in 0..HALF {
                let (wr, wa) = (words[b * BLOCK + j], words[b * BLOCK + HALF + j]);
                let u = ((wr >> 8) as f64 + 1.0) / 16_777_216.0;
                let r = (-2.0 * u.ln()).sqrt();
                let psi = (((wa & 0x3fff_ffff) >> 6) as f64 + 0.5) / 16_777_216.0
                    * std::f64::consts::FRAC_PI_2;
                let s0 = if wa >> 31 == 1 { -1.0 } else { 1.0 };
                let s1 = if (wa >> 30) & 1 == 1 { -1.0 } else { 1.0 };
                let (z0, z1) = (s0 * r * psi.cos(), s1 * r * psi.sin());
                let (g0, g1) = (out[b * BLOCK + j] as f64, out[b * BLOCK + HALF + j] as f64);
                assert!((g0 - z0).abs() < 2e-6 * (1.0 + z0.abs()), "{g0} vs {z0}");
                assert!((g1 - z1).abs() < 2e-6 * (1.0 + z1.abs()), "{g1} vs {z1}");
            }
        }
    }

    #[test]
    fn the_simd_builds_are_the_baseline_bit_for_bit() {
        // An odd number of blocks: pairs of blocks, then one alone.
        let mut words = vec![0u32; 16 * 1001];
        port_stream(1, 2, 3).fill_words(&mut words);
        // The extremes of the radius and angle words too.
        words[..4].copy_from_slice(&[0, u32::MAX, 0xff, 0x100]);
        words[8..12].copy_from_slice(&[0, u32::MAX, 0x3fff_ffff, 0xc000_0000]);
        let (mut a, mut b) = (vec![0f32; words.len()], vec![0f32; words.len()]);
        blocks(&words, &mut a);
        blocks_baseline(&words, &mut b);
        let bits = |v: &[f32]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a), bits(&b));
        assert!(a.iter().all(|v| v.is_finite()));
        // A block's samples do not depend on the block it is paired with.
        let mut c = vec![0f32; words.len()];
        for (w, o) in words.chunks_exact(16).zip(c.chunks_exact_mut(16)) {
            blocks(w, o);
        }
        assert_eq!(bits(&a), bits(&c));
    }

    #[test]
    fn a_tail_shorter_than_a_block_is_the_head_of_its_block() {
        let whole = normals(9, 1, 0, 32);
        let cut = normals(9, 1, 0, 21);
        assert_eq!(&whole[..21], &cut[..]);
    }

    #[test]
    fn moments_tails_and_ks_of_a_standard_normal() {
        // 16 CPIs' worth of one port's noise (64 occasions x 1248 samples each).
        let mut x = normals(1, 0, 0, 16 * 64 * 1248);
        let n = x.len() as f64;
        let mean = x.iter().map(|&v| v as f64).sum::<f64>() / n;
        let var = x.iter().map(|&v| (v as f64 - mean).powi(2)).sum::<f64>() / n;
        let kurt = x.iter().map(|&v| (v as f64 - mean).powi(4)).sum::<f64>() / n / (var * var);
        // sd: mean 1/sqrt(n) = 8.8e-4, variance sqrt(2/n) = 1.3e-3, kurtosis sqrt(24/n) = 4.3e-3.
        assert!(mean.abs() < 4e-3, "mean {mean}");
        assert!((var - 1.0).abs() < 6e-3, "var {var}");
        assert!((kurt - 3.0).abs() < 0.025, "kurtosis {kurt}");
        // P(|x| > 1) = 0.317311, P(|x| > 3) = 0.0026998, P(|x| > 4) = 6.334e-5.
        let frac = |t: f32| x.iter().filter(|v| v.abs() > t).count() as f64 / n;
        assert!((frac(1.0) - 0.317_311).abs() < 2.5e-3);
        assert!((frac(3.0) - 0.002_699_8).abs() < 2.5e-4);
        assert!((frac(4.0) - 6.334e-5).abs() < 4e-5);
        // KS at the 1 % level: 1.628 / sqrt(n).
        let d = ks_distance(&mut x);
        assert!(d < 1.628 / n.sqrt(), "KS distance {d} over {n} samples");
    }

    #[test]
    fn the_noise_of_ports_cpis_and_neighbours_is_uncorrelated() {
        let n = 1 << 17;
        let base = normals(3, 10, 2, n);
        let corr = |a: &[f32], b: &[f32]| {
            a.iter()
                .zip(b)
                .map(|(&x, &y)| x as f64 * y as f64)
                .sum::<f64>()
                / a.len() as f64
        };
        // sd of each correlation 1/sqrt(n) = 2.8e-3: 5 sd.
        for (seed, cpi, port) in [(3, 10, 3), (3, 11, 2), (4, 10, 2), (3, 0, 0), (3, 10, 7)] {
            let r = corr(&base, &normals(seed, cpi, port, n));
            assert!(r.abs() < 1.4e-2, "({seed}, {cpi}, {port}): correlation {r}");
        }
        // Within a stream: neighbours, a (re, im) pair's partner, the two
        // samples of one Box-Muller pair (8 apart), the same lane (16 apart).
        for lag in [1usize, 2, 8, 16] {
            let r = corr(&base[..n - lag], &base[lag..]);
            assert!(r.abs() < 1.4e-2, "lag {lag}: correlation {r}");
        }
        // The squares of a Box-Muller pair are independent too (r^2 shared
        // would show here: E[x^2 y^2] = 1).
        let sq: f64 = (0..n / 16)
            .flat_map(|b| (0..8).map(move |j| (b * 16 + j, b * 16 + 8 + j)))
            .map(|(i, k)| (base[i] as f64).powi(2) * (base[k] as f64).powi(2))
            .sum::<f64>()
            / (n / 2) as f64;
        assert!((sq - 1.0).abs() < 0.05, "E[x^2 y^2] of a pair: {sq}");
        assert_eq!(base, normals(3, 10, 2, n));
    }
}
