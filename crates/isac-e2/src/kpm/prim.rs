//! The APER pieces E2SM-KPM needs beyond [`crate::per`]: unconstrained
//! INTEGERs, the general length determinant of lists whose upper bound is
//! 64K or more, and REAL (X.691 clause 15: the X.690 binary encoding,
//! base 2, as DER writes it).

use crate::per::{DResult, PerReader, PerWriter};

/// A general (unconstrained) length determinant, octet-aligned: one octet
/// below 128, two below 16384. Longer lists are never written here.
///
/// # Panics
/// At 16384 or more (an encoder bug: no KPM list we build is that long).
pub fn len_w(w: &mut PerWriter, n: usize) {
    assert!(n < 16384, "KPM: a list of {n} needs a fragmented length");
    w.align();
    if n < 128 {
        w.bits(n as u64, 8);
    } else {
        w.bits(0x8000 | n as u64, 16);
    }
}

/// Read a general length determinant; fragmented lengths are refused by name.
pub fn len_r(r: &mut PerReader, what: &str) -> DResult<usize> {
    r.align();
    let b0 = r.bits(8, what)?;
    if b0 & 0x80 == 0 {
        Ok(b0 as usize)
    } else if b0 & 0xC0 == 0x80 {
        Ok((((b0 & 0x3F) << 8) | r.bits(8, what)?) as usize)
    } else {
        Err(r.unsupported(what, "fragmented length (16K items or more)"))
    }
}

/// A list count with `SIZE(lb..=ub)`: constrained below 64K, the general
/// form at or above (X.691 11.9.4.2).
pub fn count_w(w: &mut PerWriter, n: usize, lb: usize, ub: u64) {
    if ub < 65536 {
        w.constrained(n as u64, lb as u64, ub);
    } else {
        len_w(w, n);
    }
}

/// Read a list count with `SIZE(lb..=ub)`, bounded by the input left
/// (every item takes at least one bit).
pub fn count_r(r: &mut PerReader, lb: usize, ub: u64, what: &str) -> DResult<usize> {
    let n = if ub < 65536 {
        r.constrained(lb as u64, ub, what)? as usize
    } else {
        len_r(r, what)?
    };
    if n < lb || n as u64 > ub {
        return Err(r.invalid(what, format!("{n} items outside {lb}..={ub}")));
    }
    if n > r.remaining_bits() + 7 {
        return Err(r.invalid(what, format!("{n} items claimed, fewer bits left")));
    }
    Ok(n)
}

/// An unconstrained INTEGER: length, then the shortest two's complement.
pub fn int_w(w: &mut PerWriter, v: i64) {
    let b = v.to_be_bytes();
    let mut i = 0;
    while i < 7 && ((b[i] == 0 && b[i + 1] & 0x80 == 0) || (b[i] == 0xFF && b[i + 1] & 0x80 != 0)) {
        i += 1;
    }
    w.unconstrained_octets(&b[i..]);
}

/// Read an unconstrained INTEGER that fits an `i64`.
pub fn int_r(r: &mut PerReader, what: &str) -> DResult<i64> {
    let b = r.unconstrained_octets(what)?;
    if b.is_empty() || b.len() > 8 {
        return Err(r.unsupported(what, format!("an INTEGER of {} octets", b.len())));
    }
    let mut v: i64 = if b[0] & 0x80 != 0 { -1 } else { 0 };
    for &x in b.iter() {
        v = (v << 8) | x as i64;
    }
    Ok(v)
}

/// The X.690 contents of a REAL (binary, base 2, odd mantissa, DER's form;
/// zero is empty; the special values one octet).
pub fn real_contents(v: f64) -> Vec<u8> {
    if v == 0.0 {
        return if v.is_sign_negative() {
            vec![0x43]
        } else {
            Vec::new()
        };
    }
    if v.is_nan() {
        return vec![0x42];
    }
    if v.is_infinite() {
        return vec![if v > 0.0 { 0x40 } else { 0x41 }];
    }
    let bits = v.to_bits();
    let neg = bits >> 63 == 1;
    let raw_exp = ((bits >> 52) & 0x7FF) as i64;
    let frac = bits & ((1u64 << 52) - 1);
    let (mut m, mut e) = if raw_exp == 0 {
        (frac, -1074)
    } else {
        (frac | (1u64 << 52), raw_exp - 1075)
    };
    let tz = m.trailing_zeros();
    m >>= tz;
    e += tz as i64;
    let eb = (e as i16).to_be_bytes();
    let exp: &[u8] = if (-128..=127).contains(&e) {
        &eb[1..]
    } else {
        &eb[..]
    };
    let mut out = vec![0x80 | if neg { 0x40 } else { 0 } | (exp.len() as u8 - 1)];
    out.extend_from_slice(exp);
    let mb = m.to_be_bytes();
    let first = mb.iter().position(|&x| x != 0).unwrap_or(7);
    out.extend_from_slice(&mb[first..]);
    out
}

/// A REAL: its X.690 contents with a general length.
pub fn real_w(w: &mut PerWriter, v: f64) {
    w.unconstrained_octets(&real_contents(v));
}

/// Read a REAL in any binary base (2, 8, 16, with a scale factor);
/// decimal encodings are refused by name.
pub fn real_r(r: &mut PerReader, what: &str) -> DResult<f64> {
    let b = r.unconstrained_octets(what)?;
    let Some(&first) = b.first() else {
        return Ok(0.0);
    };
    if b.len() == 1 {
        match first {
            0x40 => return Ok(f64::INFINITY),
            0x41 => return Ok(f64::NEG_INFINITY),
            0x42 => return Ok(f64::NAN),
            0x43 => return Ok(-0.0),
            _ => {}
        }
    }
    if first & 0x80 == 0 {
        return Err(r.unsupported(what, "a decimal or special REAL encoding"));
    }
    let neg = first & 0x40 != 0;
    let base_log2 = match (first >> 4) & 3 {
        0 => 1,
        1 => 3,
        2 => 4,
        _ => return Err(r.invalid(what, "reserved REAL base")),
    };
    let scale = ((first >> 2) & 3) as i32;
    let (elen, start) = match first & 3 {
        3 => (
            *b.get(1).ok_or_else(|| r.invalid(what, "truncated REAL"))? as usize,
            2,
        ),
        n => (n as usize + 1, 1),
    };
    let exp_bytes = b
        .get(start..start + elen)
        .ok_or_else(|| r.invalid(what, "truncated REAL"))?;
    if exp_bytes.is_empty() || exp_bytes.len() > 4 {
        return Err(r.unsupported(what, "a REAL exponent of more than 4 octets"));
    }
    let mut e: i64 = if exp_bytes[0] & 0x80 != 0 { -1 } else { 0 };
    for &x in exp_bytes {
        e = (e << 8) | x as i64;
    }
    let mant = &b[start + elen..];
    if mant.len() > 8 {
        return Err(r.unsupported(what, "a REAL mantissa of more than 8 octets"));
    }
    let m = mant.iter().fold(0u64, |a, &x| (a << 8) | x as u64);
    let v = (m as f64) * 2f64.powi(scale) * 2f64.powf((e * base_log2) as f64);
    Ok(if neg { -v } else { v })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn real_contents_hand_computed() {
        // 1.0 = 1 * 2^0: 0x80, exponent 0x00, mantissa 0x01.
        assert_eq!(real_contents(1.0), vec![0x80, 0x00, 0x01]);
        // -0.75 = -3 * 2^-2: sign bit, exponent 0xFE, mantissa 0x03.
        assert_eq!(real_contents(-0.75), vec![0xC0, 0xFE, 0x03]);
        // 1e-300 needs a two-octet exponent.
        assert_eq!(real_contents(1e-300)[0], 0x81);
        assert!(real_contents(0.0).is_empty());
    }

    #[test]
    fn reals_and_integers_round_trip() {
        for v in [
            1.0,
            -0.75,
            1e-300,
            6.02e23,
            f64::MIN_POSITIVE / 4.0,
            f64::MAX,
            0.0,
            -0.0,
            f64::INFINITY,
        ] {
            let mut w = PerWriter::new();
            real_w(&mut w, v);
            let b = w.finish();
            let got = real_r(&mut PerReader::new(&b), "v").unwrap();
            assert_eq!(got.to_bits(), v.to_bits(), "{v}");
        }
        for v in [0i64, 1, -1, 127, 128, -128, -129, 65535, i64::MAX, i64::MIN] {
            let mut w = PerWriter::new();
            int_w(&mut w, v);
            let b = w.finish();
            assert_eq!(int_r(&mut PerReader::new(&b), "v").unwrap(), v);
        }
        let mut w = PerWriter::new();
        int_w(&mut w, 128);
        assert_eq!(w.finish(), vec![2, 0x00, 0x80]);
    }
}
