//! The noise words: eight interleaved xoshiro128++ generators.
//!
//! Each port's noise of a CPI needs about 80 k uniform 32-bit words; the
//! ChaCha8 stream that used to supply them cost more than the ziggurat that
//! turns them into normals. xoshiro128++ (Blackman & Vigna, "Scrambled linear
//! pseudorandom number generators", ACM TOMS 47(4), 2021) is four 32-bit
//! words of state, an add, a rotate and a few shifts and xors per output, and
//! it passes BigCrush. Eight of them run side by side, one per 32-bit lane of
//! an AVX2 register, and the stream is their interleaving: word `8 b + j` is
//! lane `j`'s `b`-th output. That order is the definition, so the baseline
//! build (and any CPU) gives the same words in the same order.
//!
//! The lanes are seeded by SplitMix64 from a 64-bit key (the hash of seed,
//! CPI and port of [`crate::noise`]), as the xoshiro authors recommend; the
//! streams of two keys are unrelated, and within one stream the 2^128 - 1
//! period of each lane is never approached (a run draws millions of words).

use rand::RngCore;

const LANES: usize = 8;

/// Eight interleaved xoshiro128++ generators (see the module docs).
#[derive(Clone, Debug)]
pub struct LaneRng {
    /// `s[i][j]`: state word `i` of lane `j`.
    s: [[u32; LANES]; 4],
    /// The block being handed out word by word, and the next word's index in it.
    buf: [u32; LANES],
    pos: usize,
}

fn splitmix64(x: &mut u64) -> u64 {
    *x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *x;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// One xoshiro128++ step of one lane: its output, and its state moved on.
#[inline(always)]
fn step(s0: &mut u32, s1: &mut u32, s2: &mut u32, s3: &mut u32) -> u32 {
    let out = s0.wrapping_add(*s3).rotate_left(7).wrapping_add(*s0);
    let t = *s1 << 9;
    *s2 ^= *s0;
    *s3 ^= *s1;
    *s1 ^= *s2;
    *s0 ^= *s3;
    *s2 ^= t;
    *s3 = s3.rotate_left(11);
    out
}

isac_dsp::multiversion! {
    /// Advance the eight lanes `out.len() / 8` times, writing block `b` of
    /// outputs to `out[8 b .. 8 b + 8]` (`out.len()` a multiple of 8).
    fn blocks / blocks_baseline(s: &mut [[u32; LANES]; 4], out: &mut [u32]) {
        let [mut s0, mut s1, mut s2, mut s3] = *s;
        for o in out.chunks_exact_mut(LANES) {
            for j in 0..LANES {
                o[j] = step(&mut s0[j], &mut s1[j], &mut s2[j], &mut s3[j]);
            }
        }
        *s = [s0, s1, s2, s3];
    }
}

/// Streams filled side by side by [`fill_words_each`]: four independent
/// dependency chains, where one stream's steps wait on each other.
const SIDE_BY_SIDE: usize = 4;

isac_dsp::multiversion! {
    /// [`blocks`] of four streams at once: stream `q` (state `s[q]`) writes
    /// `out[q * len..(q + 1) * len]` (`len` a multiple of the lanes), each
    /// with [`blocks`]' operations, so the same words. Two streams share
    /// each 16-lane state row (lanes 0-7 the first, 8-15 the second), so an
    /// AVX-512 register steps two streams at once.
    fn blocks4 / blocks4_baseline(s: &mut [[[u32; LANES]; 4]; SIDE_BY_SIDE], out: &mut [u32], len: usize) {
        const W: usize = 2 * LANES;
        let mut st = [[[0u32; W]; 4]; SIDE_BY_SIDE / 2];
        for (pair, sp) in st.iter_mut().enumerate() {
            for (w, row) in sp.iter_mut().enumerate() {
                row[..LANES].copy_from_slice(&s[2 * pair][w]);
                row[LANES..].copy_from_slice(&s[2 * pair + 1][w]);
            }
        }
        for b in 0..len / LANES {
            for (pair, [s0, s1, s2, s3]) in st.iter_mut().enumerate() {
                let mut o = [0u32; W];
                for j in 0..W {
                    o[j] = step(&mut s0[j], &mut s1[j], &mut s2[j], &mut s3[j]);
                }
                let (qa, qb) = (2 * pair, 2 * pair + 1);
                out[qa * len + b * LANES..qa * len + (b + 1) * LANES].copy_from_slice(&o[..LANES]);
                out[qb * len + b * LANES..qb * len + (b + 1) * LANES].copy_from_slice(&o[LANES..]);
            }
        }
        for (pair, sp) in st.iter().enumerate() {
            for (w, row) in sp.iter().enumerate() {
                s[2 * pair][w].copy_from_slice(&row[..LANES]);
                s[2 * pair + 1][w].copy_from_slice(&row[LANES..]);
            }
        }
    }
}

/// `rngs[q].fill_words(&mut out[q * len..(q + 1) * len])` for every stream
/// `q`: the same words, drawn four streams at a time where each stream is
/// at a block boundary and `len` is whole blocks (an occasion's ports).
///
/// # Panics
/// If `out` is not `rngs.len() * len` long.
pub fn fill_words_each(rngs: &mut [LaneRng], len: usize, out: &mut [u32]) {
    assert_eq!(
        out.len(),
        rngs.len() * len,
        "fill_words_each: output length"
    );
    if len == 0 {
        return;
    }
    let mut q = 0;
    if len.is_multiple_of(LANES) {
        while q + SIDE_BY_SIDE <= rngs.len()
            && rngs[q..q + SIDE_BY_SIDE].iter().all(|r| r.pos == LANES)
        {
            let group = &mut rngs[q..q + SIDE_BY_SIDE];
            let mut s = [group[0].s, group[1].s, group[2].s, group[3].s];
            blocks4(&mut s, &mut out[q * len..(q + SIDE_BY_SIDE) * len], len);
            for (r, s) in group.iter_mut().zip(s) {
                r.s = s;
            }
            q += SIDE_BY_SIDE;
        }
    }
    for (r, o) in rngs[q..]
        .iter_mut()
        .zip(out[q * len..].chunks_exact_mut(len))
    {
        r.fill_words(o);
    }
}

impl LaneRng {
    /// The stream of `key`.
    pub fn from_key(key: u64) -> LaneRng {
        let mut x = key;
        let mut s = [[0u32; LANES]; 4];
        for j in 0..LANES {
            let (a, b) = (splitmix64(&mut x), splitmix64(&mut x));
            s[0][j] = a as u32;
            s[1][j] = (a >> 32) as u32;
            s[2][j] = b as u32;
            s[3][j] = (b >> 32) as u32;
            if s.iter().all(|w| w[j] == 0) {
                // The one state xoshiro never leaves; SplitMix64 all but never gives it.
                s[0][j] = 1;
            }
        }
        LaneRng {
            s,
            buf: [0; LANES],
            pos: LANES,
        }
    }

    /// The next word of the stream.
    #[inline]
    pub fn next_word(&mut self) -> u32 {
        if self.pos == LANES {
            blocks(&mut self.s, &mut self.buf);
            self.pos = 0;
        }
        let w = self.buf[self.pos];
        self.pos += 1;
        w
    }

    /// The next `out.len()` words of the stream, in order.
    pub fn fill_words(&mut self, out: &mut [u32]) {
        let mut i = 0;
        while i < out.len() && self.pos < LANES {
            out[i] = self.next_word();
            i += 1;
        }
        let whole = (out.len() - i) / LANES * LANES;
        blocks(&mut self.s, &mut out[i..i + whole]);
        for o in &mut out[i + whole..] {
            *o = self.next_word();
        }
    }
}

impl RngCore for LaneRng {
    fn next_u32(&mut self) -> u32 {
        self.next_word()
    }

    fn next_u64(&mut self) -> u64 {
        let lo = self.next_word() as u64;
        lo | (self.next_word() as u64) << 32
    }

    fn fill_bytes(&mut self, dest: &mut [u8]) {
        for c in dest.chunks_mut(4) {
            let w = self.next_word().to_le_bytes();
            c.copy_from_slice(&w[..c.len()]);
        }
    }

    fn try_fill_bytes(&mut self, dest: &mut [u8]) -> Result<(), rand::Error> {
        self.fill_bytes(dest);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One xoshiro128++ generator, written out from the reference.
    fn reference(mut s: [u32; 4], n: usize) -> Vec<u32> {
        (0..n)
            .map(|_| {
                let r = s[0].wrapping_add(s[3]).rotate_left(7).wrapping_add(s[0]);
                let t = s[1] << 9;
                s[2] ^= s[0];
                s[3] ^= s[1];
                s[1] ^= s[2];
                s[0] ^= s[3];
                s[2] ^= t;
                s[3] = s[3].rotate_left(11);
                r
            })
            .collect()
    }

    #[test]
    fn lanes_are_interleaved_reference_generators() {
        let rng = LaneRng::from_key(0xdead_beef);
        let mut words = vec![0u32; 8 * 100];
        rng.clone().fill_words(&mut words);
        for j in 0..LANES {
            let want = reference([rng.s[0][j], rng.s[1][j], rng.s[2][j], rng.s[3][j]], 100);
            let got: Vec<u32> = words.iter().skip(j).step_by(LANES).copied().collect();
            assert_eq!(got, want, "lane {j}");
        }
        // The reference's published first output from state (1, 2, 3, 4).
        assert_eq!(reference([1, 2, 3, 4], 1)[0], 641);
    }

    #[test]
    fn bulk_and_word_by_word_give_the_same_stream() {
        let mut a = LaneRng::from_key(7);
        let mut b = a.clone();
        let mut x = vec![0u32; 1000];
        // Split at awkward places: a partial block, then bulk, then a tail.
        a.fill_words(&mut x[..3]);
        a.fill_words(&mut x[3..900]);
        a.fill_words(&mut x[900..]);
        let y: Vec<u32> = (0..1000).map(|_| b.next_word()).collect();
        assert_eq!(x, y);
        assert_eq!(a.next_u64(), b.next_u64());
    }

    #[test]
    fn streams_side_by_side_are_each_stream_alone() {
        // Seven streams (a group of four, then three alone), one already
        // part-way into a block (it takes the one-at-a-time path).
        for (len, offset) in [(1248usize, false), (1248, true), (13, false), (0, false)] {
            let mut alone: Vec<LaneRng> = (0..7).map(|k| LaneRng::from_key(40 + k)).collect();
            if offset {
                alone[5].next_word();
            }
            let mut each = alone.clone();
            let mut want = vec![0u32; 7 * len];
            for (r, o) in alone.iter_mut().zip(want.chunks_mut(len.max(1))) {
                r.fill_words(o);
            }
            let mut got = vec![0u32; 7 * len];
            fill_words_each(&mut each, len, &mut got);
            assert_eq!(got, want, "len {len}");
            // And the streams go on from the same states.
            for (a, b) in alone.iter_mut().zip(each.iter_mut()) {
                assert_eq!(a.next_word(), b.next_word(), "len {len}");
            }
        }
        let mut s = [[[1u32; LANES]; 4]; SIDE_BY_SIDE];
        s[1][2][3] = 7;
        s[3][0][5] = 9;
        let mut s2 = s;
        let (mut a, mut b) = (vec![0u32; 4 * 64], vec![0u32; 4 * 64]);
        blocks4(&mut s, &mut a, 64);
        blocks4_baseline(&mut s2, &mut b, 64);
        assert_eq!((a, s), (b, s2));
    }

    #[test]
    fn the_avx2_build_is_the_baseline_bit_for_bit() {
        let mut a = LaneRng::from_key(99);
        let mut b = a.clone();
        let (mut x, mut y) = (vec![0u32; 8 * 517], vec![0u32; 8 * 517]);
        blocks(&mut a.s, &mut x);
        blocks_baseline(&mut b.s, &mut y);
        assert_eq!(x, y);
        assert_eq!(a.s, b.s);
    }

    #[test]
    fn words_are_uniform_bits() {
        // Every bit position set about half the time, and byte values flat
        // (chi-square over 256 cells, 255 degrees of freedom: 99.9 % below 330).
        let mut r = LaneRng::from_key(1);
        let n = 1 << 20;
        let mut ones = [0u32; 32];
        let mut bytes = [0u64; 256];
        for _ in 0..n {
            let w = r.next_word();
            for (b, o) in ones.iter_mut().enumerate() {
                *o += (w >> b) & 1;
            }
            for k in 0..4 {
                bytes[((w >> (8 * k)) & 0xff) as usize] += 1;
            }
        }
        for (b, &o) in ones.iter().enumerate() {
            // sd of the fraction: 0.5 / sqrt(n) = 4.9e-4; 5 sd.
            let f = o as f64 / n as f64;
            assert!((f - 0.5).abs() < 2.5e-3, "bit {b}: {f}");
        }
        let expect = 4.0 * n as f64 / 256.0;
        let chi2: f64 = bytes
            .iter()
            .map(|&c| (c as f64 - expect).powi(2) / expect)
            .sum();
        assert!(chi2 < 330.0, "chi-square {chi2}");
    }
}
