//! Wire framing: a 4-byte little-endian payload length, then one serialized
//! `SapientMessage`. The length counts the payload only.
//!
//! Reading is split as in mini-redis: [`check_frame`] answers "is a whole
//! frame here?" with `Ok(None)` (incomplete, read more) or an error (invalid,
//! close this connection) without allocating; only then is the payload
//! decoded. A zero length prefix is an error (the DSTL harness never
//! dispatches one and its stream stalls), and so is one above the configured
//! maximum, which is checked before any buffer grows towards it.

use crate::proto::SapientMessage;
use prost::Message;
use std::time::Duration;
use tokio::io::{AsyncRead, AsyncReadExt, AsyncWrite, AsyncWriteExt};
use tokio::time::Instant;

/// Default maximum payload size: 1 MiB (Apex's shipped `messageMaxSizeKb`).
pub const DEFAULT_MAX_FRAME: usize = 1 << 20;

/// Bytes of the length prefix.
pub const HEADER_LEN: usize = 4;

/// Why a stream cannot be read further.
#[derive(Debug, thiserror::Error)]
pub enum FrameError {
    /// A zero length prefix.
    #[error("zero-length frame")]
    ZeroLength,
    /// A length prefix above the maximum.
    #[error("frame of {len} bytes exceeds the {max}-byte maximum")]
    Oversize {
        /// The announced payload length.
        len: usize,
        /// The maximum in force.
        max: usize,
    },
    /// The peer closed the stream in the middle of a frame.
    #[error("connection closed mid-frame ({buffered} bytes buffered)")]
    Truncated {
        /// Bytes of the partial frame.
        buffered: usize,
    },
    /// The payload is not a `SapientMessage`.
    #[error("payload does not decode as a SapientMessage: {0}")]
    Decode(#[from] prost::DecodeError),
    /// Socket error.
    #[error("i/o: {0}")]
    Io(#[from] std::io::Error),
    /// Nothing arrived between frames for the idle timeout.
    #[error("idle timeout: nothing received for {idle_s} s")]
    Idle {
        /// The idle timeout in force, s.
        idle_s: f64,
    },
    /// A frame was started but not completed within the frame timeout (a
    /// slow or stalled sender).
    #[error("frame timeout: {buffered} bytes of a frame in {frame_s} s, not a whole frame")]
    Stalled {
        /// Bytes of the partial frame.
        buffered: usize,
        /// The frame timeout in force, s.
        frame_s: f64,
    },
}

/// Is a whole frame at the front of `buf`? `Ok(Some(n))` with `n` the total
/// frame length (header included), `Ok(None)` when more bytes are needed, an
/// error when the header is invalid.
pub fn check_frame(buf: &[u8], max_frame: usize) -> Result<Option<usize>, FrameError> {
    if buf.len() < HEADER_LEN {
        return Ok(None);
    }
    let len = u32::from_le_bytes([buf[0], buf[1], buf[2], buf[3]]) as usize;
    if len == 0 {
        return Err(FrameError::ZeroLength);
    }
    if len > max_frame {
        return Err(FrameError::Oversize {
            len,
            max: max_frame,
        });
    }
    if buf.len() < HEADER_LEN + len {
        return Ok(None);
    }
    Ok(Some(HEADER_LEN + len))
}

/// Encode a message as one frame (prefix + payload). Errors on an empty
/// encoding (never sent) or one above `max_frame`.
pub fn encode_frame(msg: &SapientMessage, max_frame: usize) -> Result<Vec<u8>, FrameError> {
    let len = msg.encoded_len();
    if len == 0 {
        return Err(FrameError::ZeroLength);
    }
    if len > max_frame || len > u32::MAX as usize {
        return Err(FrameError::Oversize {
            len,
            max: max_frame,
        });
    }
    let mut out = Vec::with_capacity(HEADER_LEN + len);
    out.extend_from_slice(&(len as u32).to_le_bytes());
    msg.encode(&mut out).expect("capacity reserved");
    Ok(out)
}

/// Decode the payload of a whole frame (`frame` includes the header).
pub fn decode_frame(frame: &[u8]) -> Result<SapientMessage, FrameError> {
    Ok(SapientMessage::decode(&frame[HEADER_LEN..])?)
}

/// Reads whole frames from a byte stream, buffering at most one frame.
#[derive(Debug)]
pub struct FrameReader<R> {
    inner: R,
    buf: Vec<u8>,
    max_frame: usize,
    /// When the first byte of the frame being buffered arrived.
    started: Option<Instant>,
}

impl<R: AsyncRead + Unpin> FrameReader<R> {
    /// Wrap a stream.
    pub fn new(inner: R, max_frame: usize) -> Self {
        FrameReader {
            inner,
            buf: Vec::with_capacity(8 * 1024),
            max_frame,
            started: None,
        }
    }

    /// Bytes of a partial frame buffered now.
    pub fn buffered(&self) -> usize {
        self.buf.len()
    }

    /// The next whole frame, like [`FrameReader::read_frame`], with two
    /// deadlines: `idle` while nothing of a frame has arrived, and `frame`
    /// from a frame's first byte to its last (so a sender trickling one
    /// byte at a time is cut off). Cancel-safe: a partial frame and its
    /// start time are kept across calls.
    pub async fn read_frame_timed(
        &mut self,
        idle: Duration,
        frame: Duration,
    ) -> Result<Option<Vec<u8>>, FrameError> {
        let idle_from = Instant::now();
        loop {
            if let Some(n) = check_frame(&self.buf, self.max_frame)? {
                return Ok(Some(self.take(n)));
            }
            let deadline = match self.started {
                Some(t0) => t0 + frame,
                None => idle_from + idle,
            };
            match tokio::time::timeout_at(deadline, self.read_some()).await {
                Ok(r) => {
                    if !r? {
                        return Ok(None);
                    }
                }
                Err(_) if self.buf.is_empty() => {
                    return Err(FrameError::Idle {
                        idle_s: idle.as_secs_f64(),
                    })
                }
                Err(_) => {
                    return Err(FrameError::Stalled {
                        buffered: self.buf.len(),
                        frame_s: frame.as_secs_f64(),
                    })
                }
            }
        }
    }

    fn take(&mut self, n: usize) -> Vec<u8> {
        let rest = self.buf.split_off(n);
        self.started = (!rest.is_empty()).then(Instant::now);
        std::mem::replace(&mut self.buf, rest)
    }

    /// One read of at most the rest of the current frame (or header), so the
    /// buffer never holds more than one frame; `false` on a clean end of
    /// stream between frames. Cancel-safe.
    async fn read_some(&mut self) -> Result<bool, FrameError> {
        let mut chunk = [0u8; 8 * 1024];
        let want = if self.buf.len() < HEADER_LEN {
            HEADER_LEN - self.buf.len()
        } else {
            let len =
                u32::from_le_bytes([self.buf[0], self.buf[1], self.buf[2], self.buf[3]]) as usize;
            HEADER_LEN + len - self.buf.len()
        };
        let want = want.min(chunk.len());
        let n = self.inner.read(&mut chunk[..want]).await?;
        if n == 0 {
            if self.buf.is_empty() {
                return Ok(false);
            }
            return Err(FrameError::Truncated {
                buffered: self.buf.len(),
            });
        }
        if self.buf.is_empty() {
            self.started = Some(Instant::now());
        }
        self.buf.extend_from_slice(&chunk[..n]);
        Ok(true)
    }

    /// The next whole frame (header included), `Ok(None)` on a clean end of
    /// stream between frames.
    pub async fn read_frame(&mut self) -> Result<Option<Vec<u8>>, FrameError> {
        loop {
            if let Some(n) = check_frame(&self.buf, self.max_frame)? {
                return Ok(Some(self.take(n)));
            }
            if !self.read_some().await? {
                return Ok(None);
            }
        }
    }

    /// The stream back.
    pub fn into_inner(self) -> R {
        self.inner
    }
}

/// Write one message as a frame and flush.
pub async fn write_message<W: AsyncWrite + Unpin>(
    w: &mut W,
    msg: &SapientMessage,
    max_frame: usize,
) -> Result<usize, FrameError> {
    let frame = encode_frame(msg, max_frame)?;
    w.write_all(&frame).await?;
    w.flush().await?;
    Ok(frame.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_frame_cases() {
        assert!(matches!(check_frame(&[], 16), Ok(None)));
        assert!(matches!(check_frame(&[3, 0, 0], 16), Ok(None)));
        assert!(matches!(check_frame(&[3, 0, 0, 0, 1, 2], 16), Ok(None)));
        assert!(matches!(
            check_frame(&[3, 0, 0, 0, 1, 2, 3, 9], 16),
            Ok(Some(7))
        ));
        assert!(matches!(
            check_frame(&[0, 0, 0, 0], 16),
            Err(FrameError::ZeroLength)
        ));
        assert!(matches!(
            check_frame(&[0xff, 0xff, 0xff, 0xff], 16),
            Err(FrameError::Oversize {
                len: 0xffff_ffff,
                max: 16
            })
        ));
    }

    #[tokio::test]
    async fn reader_splits_and_reports_truncation() {
        let mut bytes = vec![2, 0, 0, 0, 0x12, 0x00, 1, 0, 0, 0, 0x18];
        bytes.extend_from_slice(&[5, 0, 0, 0, 1]);
        let mut r = FrameReader::new(&bytes[..], 64);
        assert_eq!(
            r.read_frame().await.unwrap().unwrap(),
            vec![2, 0, 0, 0, 0x12, 0]
        );
        assert_eq!(
            r.read_frame().await.unwrap().unwrap(),
            vec![1, 0, 0, 0, 0x18]
        );
        assert!(matches!(
            r.read_frame().await,
            Err(FrameError::Truncated { buffered: 5 })
        ));
        let mut empty = FrameReader::new(&[][..], 64);
        assert!(empty.read_frame().await.unwrap().is_none());
    }
}
