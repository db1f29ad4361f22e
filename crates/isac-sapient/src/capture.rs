//! The fusion node's recording: the exact received bytes (`sapient.capture`)
//! and one decoded JSON line per frame (`sapient.jsonl`), both flushed after
//! every frame so a killed node loses at most the frame being written; and
//! [`check_capture`], which re-reads a capture and re-validates it.

use crate::frame::{self, HEADER_LEN};
use crate::proto::sapient_message::Content;
use crate::summary::{FusionSummary, ValidationError};
use crate::validate::{check_message, check_schema, content_name, NodeState};
use std::collections::HashMap;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// The two output files, each written and flushed per frame.
pub(crate) struct Recorder {
    capture: Option<Sink>,
    jsonl: Option<Sink>,
}

/// One output file (any writer: a test stands in a failing one).
pub(crate) struct Sink {
    name: String,
    out: std::io::BufWriter<Box<dyn Write + Send>>,
}

impl Sink {
    fn create(path: &Path) -> std::io::Result<Sink> {
        let f = std::fs::File::create(path)?;
        Ok(Sink {
            name: path.display().to_string(),
            out: std::io::BufWriter::new(Box::new(f)),
        })
    }

    /// Write `bytes` and flush; the error names the file.
    fn put(&mut self, bytes: &[u8]) -> Result<(), String> {
        self.out
            .write_all(bytes)
            .and_then(|_| self.out.flush())
            .map_err(|e| format!("{}: write failed: {e}", self.name))
    }
}

impl Recorder {
    /// Open (create or truncate) the configured files.
    pub(crate) fn open(
        capture: Option<&PathBuf>,
        jsonl: Option<&PathBuf>,
    ) -> std::io::Result<Self> {
        let open = |p: Option<&PathBuf>| p.map(|p| Sink::create(p)).transpose();
        Ok(Recorder {
            capture: open(capture)?,
            jsonl: open(jsonl)?,
        })
    }

    /// Record one frame; the write errors (each names its file).
    pub(crate) fn record(&mut self, raw: &[u8], line: &impl serde::Serialize) -> Vec<String> {
        let mut errs = Vec::new();
        if let Some(c) = &mut self.capture {
            if let Err(e) = c.put(raw) {
                errs.push(e);
            }
        }
        if let Some(j) = &mut self.jsonl {
            match serde_json::to_vec(line) {
                Ok(mut text) => {
                    text.push(b'\n');
                    if let Err(e) = j.put(&text) {
                        errs.push(e);
                    }
                }
                Err(e) => errs.push(format!("{}: line not written: {e}", j.name)),
            }
        }
        errs
    }
}

/// Re-read a capture file and re-validate every frame (order rules keyed by
/// node id, every valid registration taken as accepted). An empty file and
/// a frame cut short are validation errors naming the byte offset.
pub fn check_capture(path: &Path, max_frame: usize) -> std::io::Result<FusionSummary> {
    let mut f = std::io::BufReader::new(std::fs::File::open(path)?);
    let mut summary = FusionSummary::default();
    let mut states: HashMap<String, NodeState> = HashMap::new();
    let keep = usize::MAX;
    let mut idx = 0u64;
    let mut offset = 0u64;
    let bad = |summary: &mut FusionSummary, idx: u64, e: String| {
        summary.error(
            keep,
            ValidationError {
                frame: Some(idx),
                conn: 0,
                node_id: None,
                message_type: None,
                error: e,
            },
        )
    };
    loop {
        let mut hdr = [0u8; HEADER_LEN];
        let got = read_full(&mut f, &mut hdr)?;
        if got == 0 {
            if offset == 0 {
                bad(
                    &mut summary,
                    idx,
                    "capture: empty file (0 bytes, no frames)".into(),
                );
            }
            break;
        }
        if got < HEADER_LEN {
            bad(
                &mut summary,
                idx,
                format!(
                    "framing: truncated header at byte offset {offset}: {got} of {HEADER_LEN} bytes"
                ),
            );
            break;
        }
        let len = match frame::check_frame(&hdr, max_frame) {
            Err(e) => {
                bad(
                    &mut summary,
                    idx,
                    format!("framing at byte offset {offset}: {e}"),
                );
                break;
            }
            Ok(_) => u32::from_le_bytes(hdr) as usize,
        };
        let mut raw = hdr.to_vec();
        raw.resize(HEADER_LEN + len, 0);
        let body = read_full(&mut f, &mut raw[HEADER_LEN..])?;
        if body < len {
            bad(
                &mut summary,
                idx,
                format!(
                    "framing: truncated frame at byte offset {offset}: payload of {len} bytes, \
                     {body} present (the file ends at byte {})",
                    offset + (HEADER_LEN + body) as u64
                ),
            );
            break;
        }
        summary.frames += 1;
        summary.bytes += raw.len() as u64;
        match frame::decode_frame(&raw) {
            Err(e) => bad(
                &mut summary,
                idx,
                format!("payload at byte offset {offset}: {e}"),
            ),
            Ok(m) => {
                let mut errs = check_schema(&raw[HEADER_LEN..]);
                errs.extend(check_message(&m));
                let node = m.node_id.clone().unwrap_or_default();
                let st = states.entry(node.clone()).or_default();
                let ok = errs.is_empty();
                errs.extend(st.check_order(&m, ok, true));
                if let Some(Content::Registration(_)) = &m.content {
                    if errs.is_empty() {
                        summary.registrations_accepted += 1;
                        summary.node_ids.insert(node.clone());
                    } else {
                        summary.registrations_rejected += 1;
                    }
                }
                summary.count(&m);
                for e in errs {
                    summary.error(
                        keep,
                        ValidationError {
                            frame: Some(idx),
                            conn: 0,
                            node_id: m.node_id.clone(),
                            message_type: m.content.as_ref().map(|c| content_name(c).to_string()),
                            error: e,
                        },
                    );
                }
            }
        }
        offset += raw.len() as u64;
        idx += 1;
    }
    Ok(summary)
}

/// Read until `buf` is full or the file ends; the bytes read.
fn read_full(f: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut got = 0;
    while got < buf.len() {
        match f.read(&mut buf[got..]) {
            Ok(0) => break,
            Ok(n) => got += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(got)
}

#[cfg(test)]
impl Sink {
    /// A sink over any writer (tests: one that fails).
    pub(crate) fn over(name: &str, w: Box<dyn Write + Send>) -> Sink {
        Sink {
            name: name.into(),
            out: std::io::BufWriter::new(w),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Full;
    impl Write for Full {
        fn write(&mut self, _: &[u8]) -> std::io::Result<usize> {
            Err(std::io::Error::other("no space left on device"))
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Err(std::io::Error::other("no space left on device"))
        }
    }

    #[test]
    fn a_failing_writer_is_reported_per_frame_naming_the_file() {
        let mut r = Recorder {
            capture: Some(Sink::over("cap", Box::new(Full))),
            jsonl: Some(Sink::over("lines", Box::new(Vec::new()))),
        };
        let errs = r.record(&[1, 0, 0, 0, 0x18], &serde_json::json!({"frame": 0}));
        assert_eq!(errs.len(), 1, "{errs:?}");
        assert!(errs[0].starts_with("cap: write failed"), "{errs:?}");
        assert_eq!(
            r.record(&[1, 0, 0, 0, 0x18], &serde_json::json!({})).len(),
            1
        );
    }

    #[test]
    fn empty_and_cut_captures_fail_naming_the_offset() {
        let dir = tempfile::tempdir().unwrap();
        let empty = dir.path().join("empty");
        std::fs::write(&empty, b"").unwrap();
        let s = check_capture(&empty, 64).unwrap();
        assert_eq!(s.validation_error_count, 1);
        assert!(s.validation_errors[0].error.contains("empty"), "{s:?}");
        // One whole (tiny) frame, then a frame cut short at offset 5.
        let cut = dir.path().join("cut");
        std::fs::write(&cut, [1, 0, 0, 0, 0x18, 9, 0, 0, 0, 1, 2]).unwrap();
        let s = check_capture(&cut, 64).unwrap();
        assert_eq!(s.frames, 1);
        let last = s.validation_errors.last().unwrap();
        assert!(
            last.error.contains("truncated frame at byte offset 5")
                && last.error.contains("9 bytes, 2 present"),
            "{last:?}"
        );
        let hdr = dir.path().join("hdr");
        std::fs::write(&hdr, [1, 0, 0, 0, 0x18, 9, 0]).unwrap();
        let s = check_capture(&hdr, 64).unwrap();
        let last = s.validation_errors.last().unwrap();
        assert!(
            last.error
                .contains("truncated header at byte offset 5: 2 of 4"),
            "{last:?}"
        );
    }
}
