//! `e2.pcap`: every E2AP PDU sent or received, as Wireshark "exported PDU"
//! records (link type 252) tagged with the `e2ap` dissector name, so that
//! `tshark -r e2.pcap` dissects them as E2AP with no decode-as option, over
//! whichever transport they travelled (the length-prefixed TCP framing is
//! not E2AP's, and tshark would not recognise it on the wire).
//!
//! Each record carries the IPv4 source and destination of the PDU
//! (exported-PDU tags 20 / 21; IPv6 peers are written as 0.0.0.0), then
//! the PDU octets. [`read`] reads such a file back (`isac e2 dump`).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::{SystemTime, UNIX_EPOCH};

/// Link type of Wireshark's exported PDUs.
pub const LINKTYPE_WIRESHARK_UPPER_PDU: u32 = 252;
const TAG_END_OF_OPT: u16 = 0;
const TAG_DISSECTOR_NAME: u16 = 12;
const TAG_IPV4_SRC: u16 = 20;
const TAG_IPV4_DST: u16 = 21;

/// A pcap file of E2AP PDUs, shareable between tasks.
#[derive(Clone)]
pub struct PcapWriter {
    inner: Arc<Mutex<BufWriter<File>>>,
}

impl std::fmt::Debug for PcapWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("PcapWriter")
    }
}

fn v4(a: SocketAddr) -> Ipv4Addr {
    match a.ip() {
        IpAddr::V4(x) => x,
        IpAddr::V6(x) => x.to_ipv4_mapped().unwrap_or(Ipv4Addr::UNSPECIFIED),
    }
}

impl PcapWriter {
    /// Create (truncate) `path` and write the pcap file header.
    pub fn create(path: &Path) -> std::io::Result<PcapWriter> {
        let mut f = BufWriter::new(File::create(path)?);
        f.write_all(&0xa1b2_c3d4u32.to_le_bytes())?;
        f.write_all(&2u16.to_le_bytes())?;
        f.write_all(&4u16.to_le_bytes())?;
        f.write_all(&0i32.to_le_bytes())?;
        f.write_all(&0u32.to_le_bytes())?;
        f.write_all(&262_144u32.to_le_bytes())?;
        f.write_all(&LINKTYPE_WIRESHARK_UPPER_PDU.to_le_bytes())?;
        f.flush()?;
        Ok(PcapWriter {
            inner: Arc::new(Mutex::new(f)),
        })
    }

    /// Append one PDU travelling from `src` to `dst`. Errors are logged,
    /// never fatal to the link.
    pub fn record(&self, src: SocketAddr, dst: SocketAddr, pdu: &[u8]) {
        let mut rec = Vec::with_capacity(pdu.len() + 32);
        let name = b"e2ap";
        let padded = name.len().div_ceil(4) * 4;
        rec.extend_from_slice(&TAG_DISSECTOR_NAME.to_be_bytes());
        rec.extend_from_slice(&(padded as u16).to_be_bytes());
        rec.extend_from_slice(name);
        rec.resize(rec.len() + padded - name.len(), 0);
        for (tag, a) in [(TAG_IPV4_SRC, src), (TAG_IPV4_DST, dst)] {
            rec.extend_from_slice(&tag.to_be_bytes());
            rec.extend_from_slice(&4u16.to_be_bytes());
            rec.extend_from_slice(&v4(a).octets());
        }
        rec.extend_from_slice(&TAG_END_OF_OPT.to_be_bytes());
        rec.extend_from_slice(&0u16.to_be_bytes());
        rec.extend_from_slice(pdu);
        let now = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .unwrap_or_default();
        let mut hdr = Vec::with_capacity(16);
        hdr.extend_from_slice(&(now.as_secs() as u32).to_le_bytes());
        hdr.extend_from_slice(&now.subsec_micros().to_le_bytes());
        hdr.extend_from_slice(&(rec.len() as u32).to_le_bytes());
        hdr.extend_from_slice(&(rec.len() as u32).to_le_bytes());
        let Ok(mut f) = self.inner.lock() else { return };
        let res = f
            .write_all(&hdr)
            .and_then(|_| f.write_all(&rec))
            .and_then(|_| f.flush());
        if let Err(e) = res {
            tracing::warn!(error = %e, "e2.pcap: write failed");
        }
    }
}

/// One record of an `e2.pcap`: when, between which IPv4 peers, which PDU.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PcapRecord {
    /// Capture time, seconds and microseconds since the Unix epoch.
    pub time: (u32, u32),
    /// Source address (the exported-PDU tags carry no port).
    pub src: Ipv4Addr,
    /// Destination address.
    pub dst: Ipv4Addr,
    /// The E2AP PDU octets.
    pub pdu: Vec<u8>,
}

/// A malformed pcap file: what is wrong at which byte offset.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("pcap byte {offset}: {what}")]
pub struct PcapError {
    /// Byte offset in the file.
    pub offset: usize,
    /// What is wrong there.
    pub what: String,
}

fn le32(b: &[u8], at: usize) -> Result<u32, PcapError> {
    b.get(at..at + 4)
        .map(|x| u32::from_le_bytes([x[0], x[1], x[2], x[3]]))
        .ok_or_else(|| PcapError {
            offset: at,
            what: "file ends inside a header".into(),
        })
}

/// Parse an `e2.pcap` as [`PcapWriter`] writes it (little-endian pcap,
/// link type 252, exported-PDU tags then the PDU).
///
/// # Errors
/// A [`PcapError`] naming the byte offset of the first thing that is not
/// such a file: the magic, the link type, a record running past the end, a
/// tag list without its end tag, or a dissector other than `e2ap`.
pub fn parse(b: &[u8]) -> Result<Vec<PcapRecord>, PcapError> {
    let err = |offset, what: &str| PcapError {
        offset,
        what: what.to_string(),
    };
    if le32(b, 0)? != 0xa1b2_c3d4 {
        return Err(err(0, "not a little-endian microsecond pcap (magic)"));
    }
    if le32(b, 20)? != LINKTYPE_WIRESHARK_UPPER_PDU {
        return Err(err(20, "link type is not 252 (Wireshark exported PDU)"));
    }
    let mut out = Vec::new();
    let mut at = 24;
    while at < b.len() {
        let (sec, usec, len) = (le32(b, at)?, le32(b, at + 4)?, le32(b, at + 8)? as usize);
        let start = at + 16;
        let rec = b
            .get(start..start.saturating_add(len))
            .ok_or_else(|| err(at + 8, "record length runs past the end of the file"))?;
        let (mut src, mut dst, mut name_ok) = (Ipv4Addr::UNSPECIFIED, Ipv4Addr::UNSPECIFIED, false);
        let mut p = 0;
        loop {
            let Some(h) = rec.get(p..p + 4) else {
                return Err(err(start + p, "exported-PDU tags end without an end tag"));
            };
            let (tag, n) = (
                u16::from_be_bytes([h[0], h[1]]),
                u16::from_be_bytes([h[2], h[3]]) as usize,
            );
            p += 4;
            if tag == TAG_END_OF_OPT {
                break;
            }
            let v = rec
                .get(p..p + n)
                .ok_or_else(|| err(start + p, "an exported-PDU tag runs past its record"))?;
            match (tag, n) {
                (TAG_DISSECTOR_NAME, _) => {
                    if v.split(|c| *c == 0).next() != Some(b"e2ap".as_slice()) {
                        return Err(err(start + p, "dissector name is not e2ap"));
                    }
                    name_ok = true;
                }
                (TAG_IPV4_SRC, 4) => src = Ipv4Addr::new(v[0], v[1], v[2], v[3]),
                (TAG_IPV4_DST, 4) => dst = Ipv4Addr::new(v[0], v[1], v[2], v[3]),
                _ => {}
            }
            p += n.div_ceil(4) * 4;
        }
        if !name_ok {
            return Err(err(start, "record without the e2ap dissector name"));
        }
        out.push(PcapRecord {
            time: (sec, usec),
            src,
            dst,
            pdu: rec.get(p..).unwrap_or_default().to_vec(),
        });
        at = start + len;
    }
    Ok(out)
}

/// Read and [`parse`] `path`.
///
/// # Errors
/// The file's I/O error, or its [`PcapError`] as `InvalidData`.
pub fn read(path: &Path) -> std::io::Result<Vec<PcapRecord>> {
    let b = std::fs::read(path)?;
    parse(&b).map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))
}
