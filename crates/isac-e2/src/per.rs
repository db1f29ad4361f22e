//! A small ALIGNED PER (X.691, APER) bit writer and reader: exactly the
//! primitives the E2AP subset and SM-SENS use, nothing more.
//!
//! # Why hand-written and not `rasn`
//!
//! The subset needs about a dozen primitive encodings (constrained whole
//! numbers, enumerations, choice indices, bounded and fragmented length
//! determinants, octet / bit / PrintableString / UTF8String, open types,
//! sequence preambles). Writing them here keeps three properties under our
//! own control that a general codec does not promise: (1) decoding never
//! allocates a claimed length before checking it against the input that is
//! left, (2) every error names the field and bit offset, (3) no panic path on
//! untrusted bytes. The typed IE layer (id -> type) has to be hand-written with
//! any codec, since generators leave open types as blobs; with the primitives
//! hand-written as well the whole decoder is one readable, fuzzed file pair,
//! and byte-identity with pycrate / asn1c is checked by the cross tests.
//!
//! Conventions: all multi-bit fields are most significant bit first; "aligned"
//! means padding with zero bits to the next octet boundary of the encoding.

use std::fmt;

/// Why a decode failed: what was being read and at which bit.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DecodeError {
    /// The field or structure being decoded.
    pub what: String,
    /// Bit offset inside the buffer being decoded (open types restart at 0).
    pub bit: usize,
    /// What is wrong.
    pub kind: DecodeErrorKind,
}

/// The kinds of decode failure.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DecodeErrorKind {
    /// The input ended before the field did.
    Truncated,
    /// A value outside its constraint, or an inconsistent encoding.
    Invalid(String),
    /// Well-formed ASN.1 this subset does not model (an extension value,
    /// another node type, an unknown mandatory IE).
    Unsupported(String),
}

impl fmt::Display for DecodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.kind {
            DecodeErrorKind::Truncated => write!(f, "{}: truncated at bit {}", self.what, self.bit),
            DecodeErrorKind::Invalid(m) => {
                write!(f, "{}: invalid at bit {}: {m}", self.what, self.bit)
            }
            DecodeErrorKind::Unsupported(m) => {
                write!(f, "{}: unsupported at bit {}: {m}", self.what, self.bit)
            }
        }
    }
}

impl std::error::Error for DecodeError {}

/// Result of a decode step.
pub type DResult<T> = Result<T, DecodeError>;

/// 16K: the fragment unit of PER length determinants.
const K16: usize = 16384;

/// Bits needed to encode `range` distinct values (range >= 1).
fn bits_for_range(range: u128) -> u32 {
    if range <= 1 {
        0
    } else {
        128 - (range - 1).leading_zeros()
    }
}

/// Octets needed to hold `v` (at least one).
fn octets_for(v: u128) -> usize {
    (((128 - v.leading_zeros()) as usize).div_ceil(8)).max(1)
}

/// An APER bit writer.
#[derive(Debug, Default, Clone)]
pub struct PerWriter {
    buf: Vec<u8>,
    bits: usize,
}

impl PerWriter {
    /// An empty writer.
    pub fn new() -> PerWriter {
        PerWriter::default()
    }

    /// Append one bit.
    pub fn bit(&mut self, b: bool) {
        if self.bits.is_multiple_of(8) {
            self.buf.push(0);
        }
        if b {
            let i = self.bits / 8;
            self.buf[i] |= 0x80 >> (self.bits % 8);
        }
        self.bits += 1;
    }

    /// Append the `n` low bits of `v`, most significant first.
    pub fn bits(&mut self, v: u64, n: u32) {
        for k in (0..n).rev() {
            self.bit((v >> k) & 1 == 1);
        }
    }

    /// Pad with zero bits to the next octet boundary.
    pub fn align(&mut self) {
        self.bits = self.buf.len() * 8;
    }

    /// Append whole octets at an octet boundary (aligns first).
    pub fn octets(&mut self, b: &[u8]) {
        self.align();
        self.buf.extend_from_slice(b);
        self.bits = self.buf.len() * 8;
    }

    /// A constrained whole number `lb <= v <= ub` (X.691 10.5, ALIGNED).
    ///
    /// # Panics
    /// If `v` is outside `lb..=ub` (an encoder bug, never input-driven).
    pub fn constrained(&mut self, v: u64, lb: u64, ub: u64) {
        assert!(lb <= v && v <= ub, "APER: {v} outside {lb}..={ub}");
        let range = (ub - lb) as u128 + 1;
        let off = (v - lb) as u128;
        if range == 1 {
        } else if range <= 255 {
            self.bits(off as u64, bits_for_range(range));
        } else if range == 256 {
            self.align();
            self.bits(off as u64, 8);
        } else if range <= 65536 {
            self.align();
            self.bits(off as u64, 16);
        } else {
            let max_len = octets_for(range - 1);
            let len = octets_for(off);
            self.bits((len - 1) as u64, bits_for_range(max_len as u128));
            self.align();
            let bytes = (off as u64).to_be_bytes();
            self.octets(&bytes[8 - len..]);
        }
    }

    /// A normally small non-negative whole number (choice / enumeration
    /// extension indices, extension bitmap lengths).
    pub fn normally_small(&mut self, n: u64) {
        if n < 64 {
            self.bit(false);
            self.bits(n, 6);
        } else {
            self.bit(true);
            self.align();
            let bytes = n.to_be_bytes();
            let len = octets_for(n as u128);
            self.unconstrained_len_small(len);
            self.octets(&bytes[8 - len..]);
        }
    }

    fn unconstrained_len_small(&mut self, n: usize) {
        self.align();
        if n < 128 {
            self.bits(n as u64, 8);
        } else {
            self.bits(0x8000 | n as u64, 16);
        }
    }

    /// An octet string with an unconstrained (semi-constrained) length:
    /// aligned length determinant, fragmented in 16K units when long
    /// (X.691 11.9.3.8). Open types use this too.
    pub fn unconstrained_octets(&mut self, data: &[u8]) {
        let mut rest = data;
        loop {
            if rest.len() >= K16 {
                let m = (rest.len() / K16).min(4);
                self.align();
                self.bits(0xC0 | m as u64, 8);
                self.octets(&rest[..m * K16]);
                rest = &rest[m * K16..];
                if rest.is_empty() {
                    // A fragmented length that ends on a fragment boundary
                    // is terminated by a zero length.
                    self.align();
                    self.bits(0, 8);
                    return;
                }
            } else {
                self.unconstrained_len_small(rest.len());
                if !rest.is_empty() {
                    self.octets(rest);
                }
                return;
            }
        }
    }

    /// An octet string with a size constraint `lb..=ub` (ub < 64K), not
    /// extensible. Fixed sizes of up to two octets are not aligned.
    ///
    /// # Panics
    /// If the length is outside the constraint.
    pub fn sized_octets(&mut self, data: &[u8], lb: usize, ub: usize) {
        assert!(lb <= data.len() && data.len() <= ub);
        if lb == ub {
            if lb <= 2 {
                for b in data {
                    self.bits(*b as u64, 8);
                }
            } else {
                self.octets(data);
            }
        } else {
            self.constrained(data.len() as u64, lb as u64, ub as u64);
            if !data.is_empty() {
                self.octets(data);
            }
        }
    }

    /// A PrintableString with `SIZE(lb..ub, ...)` (8-bit characters in
    /// APER; the root size range only, the extension bit written as 0).
    ///
    /// # Panics
    /// If the string is not printable or its length is outside the root.
    pub fn printable_ext(&mut self, s: &str, lb: usize, ub: usize) {
        assert!(s.bytes().all(is_printable), "not a PrintableString: {s:?}");
        assert!(lb <= s.len() && s.len() <= ub);
        self.bit(false);
        self.constrained(s.len() as u64, lb as u64, ub as u64);
        // ub * 8 > 16 bits for every use here: octet-aligned.
        self.octets(s.as_bytes());
    }

    /// A BIT STRING of `nbits` (the low bits of `v`) with `SIZE(lb..ub)`,
    /// not extensible.
    pub fn sized_bits(&mut self, v: u64, nbits: u32, lb: u32, ub: u32) {
        assert!(lb <= nbits && nbits <= ub);
        if lb != ub {
            self.constrained(nbits as u64, lb as u64, ub as u64);
        }
        if ub > 16 {
            self.align();
        }
        self.bits(v, nbits);
    }

    /// An open type: `f` encodes the value into its own buffer, which is
    /// added as a length-prefixed octet string.
    pub fn open<F: FnOnce(&mut PerWriter)>(&mut self, f: F) {
        let mut inner = PerWriter::new();
        f(&mut inner);
        let bytes = inner.finish();
        self.unconstrained_octets(&bytes);
    }

    /// The encoding as octets (an empty encoding becomes one zero octet,
    /// X.691 11.1).
    pub fn finish(self) -> Vec<u8> {
        if self.buf.is_empty() {
            vec![0]
        } else {
            self.buf
        }
    }
}

/// Whether `b` is in PrintableString's alphabet.
pub fn is_printable(b: u8) -> bool {
    b.is_ascii_alphanumeric() || b" '()+,-./:=?".contains(&b)
}

/// An APER bit reader over untrusted bytes. Every read is bounded by the
/// input that is left; nothing is allocated before its length is checked.
#[derive(Debug, Clone)]
pub struct PerReader<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> PerReader<'a> {
    /// A reader at the start of `data`.
    pub fn new(data: &'a [u8]) -> PerReader<'a> {
        PerReader { data, pos: 0 }
    }

    /// Current bit offset.
    pub fn position(&self) -> usize {
        self.pos
    }

    /// Bits left.
    pub fn remaining_bits(&self) -> usize {
        self.data.len() * 8 - self.pos
    }

    /// An error at the current position.
    pub fn err(&self, what: &str, kind: DecodeErrorKind) -> DecodeError {
        DecodeError {
            what: what.to_string(),
            bit: self.pos,
            kind,
        }
    }

    /// An "invalid" error at the current position.
    pub fn invalid(&self, what: &str, msg: impl Into<String>) -> DecodeError {
        self.err(what, DecodeErrorKind::Invalid(msg.into()))
    }

    /// An "unsupported" error at the current position.
    pub fn unsupported(&self, what: &str, msg: impl Into<String>) -> DecodeError {
        self.err(what, DecodeErrorKind::Unsupported(msg.into()))
    }

    /// One bit.
    pub fn bit(&mut self, what: &str) -> DResult<bool> {
        if self.pos >= self.data.len() * 8 {
            return Err(self.err(what, DecodeErrorKind::Truncated));
        }
        let b = self.data[self.pos / 8] & (0x80 >> (self.pos % 8)) != 0;
        self.pos += 1;
        Ok(b)
    }

    /// `n <= 64` bits as an unsigned number.
    pub fn bits(&mut self, n: u32, what: &str) -> DResult<u64> {
        if n as usize > self.remaining_bits() {
            return Err(self.err(what, DecodeErrorKind::Truncated));
        }
        let mut v = 0u64;
        for _ in 0..n {
            v = (v << 1) | self.bit(what)? as u64;
        }
        Ok(v)
    }

    /// Skip to the next octet boundary.
    pub fn align(&mut self) {
        self.pos = self.pos.div_ceil(8) * 8;
        if self.pos > self.data.len() * 8 {
            self.pos = self.data.len() * 8;
        }
    }

    /// `n` whole octets at the next octet boundary, borrowed.
    pub fn octets(&mut self, n: usize, what: &str) -> DResult<&'a [u8]> {
        self.align();
        let start = self.pos / 8;
        if n > self.data.len() - start {
            return Err(self.err(what, DecodeErrorKind::Truncated));
        }
        self.pos += n * 8;
        Ok(&self.data[start..start + n])
    }

    /// A constrained whole number `lb..=ub`.
    pub fn constrained(&mut self, lb: u64, ub: u64, what: &str) -> DResult<u64> {
        let range = (ub - lb) as u128 + 1;
        let off: u128 = if range == 1 {
            0
        } else if range <= 255 {
            self.bits(bits_for_range(range), what)? as u128
        } else if range == 256 {
            self.align();
            self.bits(8, what)? as u128
        } else if range <= 65536 {
            self.align();
            self.bits(16, what)? as u128
        } else {
            let max_len = octets_for(range - 1);
            let len = self.bits(bits_for_range(max_len as u128), what)? as usize + 1;
            if len > max_len {
                return Err(self.invalid(what, format!("{len}-octet integer, at most {max_len}")));
            }
            let b = self.octets(len, what)?;
            b.iter().fold(0u128, |a, x| (a << 8) | *x as u128)
        };
        if off >= range {
            return Err(self.invalid(what, format!("value offset {off} outside range of {range}")));
        }
        Ok(lb + off as u64)
    }

    /// A normally small non-negative whole number.
    pub fn normally_small(&mut self, what: &str) -> DResult<u64> {
        if !self.bit(what)? {
            return self.bits(6, what);
        }
        let len = self.small_len(what)?;
        if len == 0 || len > 8 {
            return Err(self.invalid(what, format!("{len}-octet normally small number")));
        }
        let b = self.octets(len, what)?;
        Ok(b.iter().fold(0u64, |a, x| (a << 8) | *x as u64))
    }

    fn small_len(&mut self, what: &str) -> DResult<usize> {
        self.align();
        let first = self.bits(8, what)?;
        if first & 0x80 == 0 {
            Ok(first as usize)
        } else if first & 0xC0 == 0x80 {
            let second = self.bits(8, what)?;
            Ok((((first & 0x3F) << 8) | second) as usize)
        } else {
            Err(self.unsupported(what, "fragmented length where a short one is expected"))
        }
    }

    /// An octet string with an unconstrained length (fragments joined).
    /// Returned borrowed when unfragmented.
    pub fn unconstrained_octets(&mut self, what: &str) -> DResult<std::borrow::Cow<'a, [u8]>> {
        self.align();
        let first = self.bits(8, what)?;
        if first & 0xC0 != 0xC0 {
            let len = if first & 0x80 == 0 {
                first as usize
            } else {
                let second = self.bits(8, what)?;
                (((first & 0x3F) << 8) | second) as usize
            };
            return Ok(std::borrow::Cow::Borrowed(self.octets(len, what)?));
        }
        let mut out: Vec<u8> = Vec::new();
        let mut first = first;
        loop {
            let m = (first & 0x3F) as usize;
            if !(1..=4).contains(&m) {
                return Err(self.invalid(what, format!("fragment multiplier {m}")));
            }
            // Bounded: octets() checks m * 16K against the input left.
            out.extend_from_slice(self.octets(m * K16, what)?);
            self.align();
            first = self.bits(8, what)?;
            if first & 0xC0 == 0xC0 {
                continue;
            }
            let len = if first & 0x80 == 0 {
                first as usize
            } else {
                let second = self.bits(8, what)?;
                (((first & 0x3F) << 8) | second) as usize
            };
            out.extend_from_slice(self.octets(len, what)?);
            return Ok(std::borrow::Cow::Owned(out));
        }
    }

    /// An octet string with `SIZE(lb..=ub)`, not extensible.
    pub fn sized_octets(&mut self, lb: usize, ub: usize, what: &str) -> DResult<Vec<u8>> {
        if lb == ub {
            if lb <= 2 {
                let mut v = Vec::with_capacity(lb);
                for _ in 0..lb {
                    v.push(self.bits(8, what)? as u8);
                }
                Ok(v)
            } else {
                Ok(self.octets(lb, what)?.to_vec())
            }
        } else {
            let n = self.constrained(lb as u64, ub as u64, what)? as usize;
            if n == 0 {
                return Ok(Vec::new());
            }
            Ok(self.octets(n, what)?.to_vec())
        }
    }

    /// A PrintableString with `SIZE(lb..ub, ...)` (root sizes only).
    pub fn printable_ext(&mut self, lb: usize, ub: usize, what: &str) -> DResult<String> {
        if self.bit(what)? {
            return Err(self.unsupported(what, "string size outside the root range"));
        }
        let n = self.constrained(lb as u64, ub as u64, what)? as usize;
        let b = self.octets(n, what)?;
        if let Some(bad) = b.iter().find(|c| !is_printable(**c)) {
            return Err(self.invalid(what, format!("byte {bad:#04x} is not PrintableString")));
        }
        Ok(b.iter().map(|c| *c as char).collect())
    }

    /// A BIT STRING with `SIZE(lb..=ub)` (ub <= 64), as (value, bits).
    pub fn sized_bits(&mut self, lb: u32, ub: u32, what: &str) -> DResult<(u64, u32)> {
        let n = if lb != ub {
            self.constrained(lb as u64, ub as u64, what)? as u32
        } else {
            lb
        };
        if ub > 16 {
            self.align();
        }
        Ok((self.bits(n, what)?, n))
    }

    /// An open type: the value's octets, for a nested reader.
    pub fn open(&mut self, what: &str) -> DResult<std::borrow::Cow<'a, [u8]>> {
        self.unconstrained_octets(what)
    }

    /// The extension additions of a SEQUENCE whose extension bit was set:
    /// the presence bitmap, then one open type per present addition. One
    /// entry per bit of the bitmap, with the addition's octets when present.
    pub fn extension_additions(
        &mut self,
        what: &str,
    ) -> DResult<Vec<Option<std::borrow::Cow<'a, [u8]>>>> {
        let n = self.normally_small(what)? as usize + 1;
        if n > self.remaining_bits() {
            return Err(self.err(what, DecodeErrorKind::Truncated));
        }
        let mut present = Vec::with_capacity(n);
        for _ in 0..n {
            present.push(self.bit(what)?);
        }
        present
            .into_iter()
            .map(|p| p.then(|| self.open(what)).transpose())
            .collect()
    }

    /// Skip the extension additions of a SEQUENCE whose extension bit was
    /// set ([`PerReader::extension_additions`]). Returns how many were skipped.
    pub fn skip_extensions(&mut self, what: &str) -> DResult<usize> {
        Ok(self
            .extension_additions(what)?
            .iter()
            .filter(|a| a.is_some())
            .count())
    }

    /// A SEQUENCE OF count with `SIZE(lb..=ub)`, checked against the input
    /// left (each element takes at least `min_bits`).
    pub fn count(&mut self, lb: usize, ub: usize, min_bits: usize, what: &str) -> DResult<usize> {
        let n = self.constrained(lb as u64, ub as u64, what)? as usize;
        if n.saturating_mul(min_bits.max(1)) > self.remaining_bits() + 7 {
            return Err(self.err(what, DecodeErrorKind::Truncated));
        }
        Ok(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constrained_whole_number_cases() {
        let mut w = PerWriter::new();
        w.constrained(5, 0, 7); // 3 bits
        w.constrained(200, 0, 255); // aligned octet
        w.constrained(4095, 0, 4095); // aligned 2 octets
        w.constrained(1 << 33, 0, (1 << 36) - 1); // length 3 bits + 5 octets
        let b = w.finish();
        assert_eq!(
            b,
            vec![0xA0, 200, 0x0F, 0xFF, 0x80, 0x02, 0x00, 0x00, 0x00, 0x00]
        );
        let mut r = PerReader::new(&b);
        assert_eq!(r.constrained(0, 7, "a").unwrap(), 5);
        assert_eq!(r.constrained(0, 255, "b").unwrap(), 200);
        assert_eq!(r.constrained(0, 4095, "c").unwrap(), 4095);
        assert_eq!(r.constrained(0, (1 << 36) - 1, "d").unwrap(), 1 << 33);
    }

    #[test]
    fn u64_full_range_round_trips() {
        for v in [0u64, 1, 255, 256, u32::MAX as u64, u64::MAX] {
            let mut w = PerWriter::new();
            w.constrained(v, 0, u64::MAX);
            let b = w.finish();
            assert_eq!(PerReader::new(&b).constrained(0, u64::MAX, "v").unwrap(), v);
        }
    }

    #[test]
    fn fragmented_octets_round_trip() {
        for n in [
            0usize, 1, 127, 128, 16383, 16384, 16385, 32768, 65536, 70000,
        ] {
            let data: Vec<u8> = (0..n).map(|i| (i * 7) as u8).collect();
            let mut w = PerWriter::new();
            w.bit(true);
            w.unconstrained_octets(&data);
            let b = w.finish();
            let mut r = PerReader::new(&b);
            assert!(r.bit("x").unwrap());
            assert_eq!(&*r.unconstrained_octets("d").unwrap(), &data[..], "n = {n}");
        }
    }

    #[test]
    fn claimed_lengths_are_bounded_by_input() {
        // 0x80 0xFF: 255-octet... 0xBF 0xFF: 16383 octets claimed, 0 present.
        let mut r = PerReader::new(&[0xBF, 0xFF]);
        assert_eq!(
            r.unconstrained_octets("x").unwrap_err().kind,
            DecodeErrorKind::Truncated
        );
        let mut r = PerReader::new(&[0xC4]);
        assert!(r.unconstrained_octets("x").is_err());
    }
}
