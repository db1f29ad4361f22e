//! Integrity of SM-SENS indications (docs/sm-sens.md, "Integrity").
//!
//! Each indication message carries `crc32`, an extension addition of
//! `DetectionsPart` and `EndOfStream`: the CRC-32 (the polynomial of
//! IEEE 802.3 / zlib, reflected, initial value and final XOR all ones) of
//! the `RICindicationHeader` octets as sent, followed by the APER encoding
//! of the same message value with `crc32` absent. A reader of the root
//! alone skips the addition; [`open_indication`] checks it, so a corrupted
//! header or message is refused instead of being delivered as a report.
//!
//! The receiver re-encodes the decoded message to check it: the encoding
//! is canonical (the pycrate cross-check holds our re-encodings
//! byte-identical), so any change to a decoded value changes the CRC input.

use crate::codec::RicIndication;
use crate::per::{DResult, DecodeError};
use crate::smsens::{IndicationHeader, IndicationMessage};

const fn crc_table() -> [u32; 256] {
    let mut t = [0u32; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = i as u32;
        let mut k = 0;
        while k < 8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
            k += 1;
        }
        t[i] = c;
        i += 1;
    }
    t
}

static CRC_TABLE: [u32; 256] = crc_table();

/// CRC-32 (IEEE 802.3 / zlib) of the concatenation of `chunks`.
pub fn crc32(chunks: &[&[u8]]) -> u32 {
    let mut c = 0xFFFF_FFFFu32;
    for chunk in chunks {
        for &b in *chunk {
            c = CRC_TABLE[((c ^ b as u32) & 0xFF) as usize] ^ (c >> 8);
        }
    }
    c ^ 0xFFFF_FFFF
}

/// An indication message with its optional `crc32` addition.
#[derive(Debug, Clone, PartialEq)]
pub struct SealedMessage {
    /// The message value.
    pub message: IndicationMessage,
    /// The `crc32` extension addition (absent from an older node).
    pub crc32: Option<u32>,
}

/// Why an indication's integrity check failed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum IntegrityError {
    /// The message has no `crc32` and the receiver requires one.
    #[error("SM-SENS indication message carries no crc32")]
    Missing,
    /// The carried CRC differs from the one computed here.
    #[error("SM-SENS crc32 {carried:#010x} differs from {computed:#010x} computed over header and message")]
    Mismatch {
        /// The `crc32` in the message.
        carried: u32,
        /// The CRC of the header octets and the message as decoded.
        computed: u32,
    },
}

/// Why the SM-SENS content of an indication was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IndicationError {
    /// Header or message does not decode.
    #[error(transparent)]
    Codec(#[from] DecodeError),
    /// Both decode but the integrity check fails.
    #[error(transparent)]
    Integrity(#[from] IntegrityError),
}

impl SealedMessage {
    /// `message` sealed with the CRC over `header` (the encoded
    /// `RICindicationHeader` it travels with) and the message.
    pub fn seal(header: &[u8], message: IndicationMessage) -> SealedMessage {
        let crc = crc32(&[header, &message.encode()]);
        SealedMessage {
            message,
            crc32: Some(crc),
        }
    }

    /// APER encoding (with the addition when `crc32` is set).
    pub fn encode(&self) -> Vec<u8> {
        self.message.encode_with(self.crc32)
    }

    /// Decode untrusted bytes (nothing checked yet: see [`Self::verify`]).
    pub fn decode(b: &[u8]) -> DResult<SealedMessage> {
        let (message, crc32) = IndicationMessage::decode_with(b)?;
        Ok(SealedMessage { message, crc32 })
    }

    /// Check the CRC against `header`, the header octets as received; a
    /// message without `crc32` passes unless `require`.
    pub fn verify(&self, header: &[u8], require: bool) -> Result<(), IntegrityError> {
        let Some(carried) = self.crc32 else {
            return if require {
                Err(IntegrityError::Missing)
            } else {
                Ok(())
            };
        };
        let computed = crc32(&[header, &self.message.encode()]);
        if computed == carried {
            Ok(())
        } else {
            Err(IntegrityError::Mismatch { carried, computed })
        }
    }
}

/// The APER encoding of `message` sealed for `header` (the encoded
/// `RICindicationHeader` it travels with): what a node sends.
pub fn seal(header: &[u8], message: &IndicationMessage) -> Vec<u8> {
    let crc = crc32(&[header, &message.encode()]);
    message.encode_with(Some(crc))
}

/// Decode the SM-SENS content of one RIC indication and check its
/// integrity (`require`: refuse a message without `crc32`).
pub fn open_indication(
    ind: &RicIndication,
    require: bool,
) -> Result<(IndicationHeader, IndicationMessage), IndicationError> {
    let header = IndicationHeader::decode(&ind.header)?;
    let sealed = SealedMessage::decode(&ind.message)?;
    sealed.verify(&ind.header, require)?;
    Ok((header, sealed.message))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32_matches_the_standard_check_value() {
        assert_eq!(crc32(&[b"123456789"]), 0xCBF4_3926);
        assert_eq!(crc32(&[b"1234", b"56789"]), 0xCBF4_3926);
        assert_eq!(crc32(&[]), 0);
    }

    #[test]
    fn a_sealed_message_verifies_and_a_changed_header_does_not() {
        let m = IndicationMessage::EndOfStream {
            next_sequence: 7,
            reports: 7,
            lost_cpis: 0,
        };
        let s = SealedMessage::seal(b"header", m.clone());
        let back = SealedMessage::decode(&s.encode()).unwrap();
        assert_eq!(back, s);
        assert_eq!(back.verify(b"header", true), Ok(()));
        assert!(matches!(
            back.verify(b"headex", true),
            Err(IntegrityError::Mismatch { .. })
        ));
        // The root alone, as an older node sends it.
        let old = SealedMessage::decode(&m.encode()).unwrap();
        assert_eq!(old.crc32, None);
        assert_eq!(old.verify(b"header", false), Ok(()));
        assert_eq!(old.verify(b"header", true), Err(IntegrityError::Missing));
        // An older decoder reads the sealed message and skips the addition.
        assert_eq!(IndicationMessage::decode(&s.encode()).unwrap(), m);
    }
}
