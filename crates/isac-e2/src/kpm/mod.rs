//! E2SM-KPM v03.00 (O-RAN.WG3.E2SM-KPM-R003-v03.00), the standard
//! monitoring service model, beside SM-SENS: the node offers it so a stock
//! KPM monitor xApp can read the sensing node's KPIs. APER with the
//! primitives of [`crate::per`] and [`prim`].
//!
//! Two wire dialects ([`Dialect`]): the standard module, and FlexRIC's
//! (`e2sm_kpm_v03.00_modified.asn1`), which moves five groups of extension
//! additions into the extension roots (action definition formats 4 and 5,
//! indication message format 3, the test-condition types after `rSRQ`,
//! `valueReal`, `distMeasBinRangeInfo` and the bin-range fields of two
//! condition items). The two encode those values differently; a FlexRIC
//! xApp only decodes its own. The node answers a subscription in the
//! dialect its action definition was written in.
//!
//! * [`RanFunctionDescription`]: the node's KPM RAN function (E2 Setup).
//! * [`EventTrigger`]: format 1, a reporting period in ms.
//! * [`action::ActionDefinition`]: formats 1 and 4 (report styles 1 and 4).
//! * [`IndicationHeader`]: format 1.
//! * [`message::IndicationMessage`]: formats 1 and 3.
//! * [`serve`]: admitting a subscription and measuring a CPI's report.

pub mod action;
pub mod message;
pub mod prim;
#[cfg(feature = "testkit")]
pub mod pyval;
pub mod serve;

use crate::per::{DResult, PerReader, PerWriter};
use prim::{count_r, count_w, int_r, int_w};

/// The E2SM-KPM v03.00 OID (the E2SM-KPM module's arc).
pub const KPM_OID: &str = "1.3.6.1.4.1.53148.1.3.2.2";
/// The RAN function short name E2SM-KPM specifies.
pub const KPM_SHORT_NAME: &str = "ORAN-E2SM-KPM";
/// The RAN function description.
pub const KPM_DESCRIPTION: &str = "KPM Monitor: ISAC sensing KPIs";
/// The RAN function id the node gives KPM (FlexRIC's KPM monitor asks for 2).
pub const KPM_RAN_FUNCTION_ID: u16 = 2;
/// RAN function revision.
pub const KPM_REVISION: u16 = 3;
/// `maxnoofMeasurementInfo` (also `maxnoofMeasurementRecord`, `maxnoofUEMeasReport`).
pub const MAX_MEAS_INFO: u64 = 65535;
/// `maxnoofLabelInfo` (also `maxnoofMeasurementValue`).
pub const MAX_LABEL_INFO: u64 = 2147483647;
const U32MAX: u64 = u32::MAX as u64;

/// Which ASN.1 module the encoding follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dialect {
    /// E2SM-KPM v03.00 as O-RAN publishes it.
    Standard,
    /// FlexRIC's modified module (extension additions moved into the roots).
    FlexRic,
}

impl Dialect {
    /// Both, the standard first (the order a decoder tries them in).
    pub const ALL: [Dialect; 2] = [Dialect::Standard, Dialect::FlexRic];
    /// A short name for logs and dumps.
    pub fn name(self) -> &'static str {
        match self {
            Dialect::Standard => "standard",
            Dialect::FlexRic => "flexric",
        }
    }
}

pub(crate) fn ext_end(r: &mut PerReader, ext: bool, what: &str) -> DResult<()> {
    if ext && r.skip_extensions(what)? > 0 {
        return Err(r.unsupported(what, "extension additions"));
    }
    Ok(())
}

pub(crate) fn done<T>(r: &PerReader, v: T, what: &str) -> DResult<T> {
    if r.remaining_bits() >= 8 {
        return Err(r.invalid(what, "trailing octets after the value"));
    }
    Ok(v)
}

/// A `MeasurementType`: a name (3GPP style) or a numeric id.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum MeasType {
    /// measName, `PrintableString (SIZE(1..150, ...))`.
    Name(String),
    /// measID, `1..=65536`.
    Id(u32),
}

impl MeasType {
    pub(crate) fn encode(&self, w: &mut PerWriter) {
        w.bit(false);
        match self {
            MeasType::Name(n) => {
                w.bits(0, 1);
                w.printable_ext(n, 1, 150);
            }
            MeasType::Id(i) => {
                w.bits(1, 1);
                w.bit(false);
                w.constrained(*i as u64, 1, 65536);
            }
        }
    }
    pub(crate) fn decode(r: &mut PerReader) -> DResult<MeasType> {
        if r.bit("MeasurementType")? {
            return Err(r.unsupported("MeasurementType", "extension alternative"));
        }
        if r.bits(1, "MeasurementType")? == 0 {
            Ok(MeasType::Name(r.printable_ext(1, 150, "measName")?))
        } else {
            if r.bit("measID")? {
                return Err(r.unsupported("measID", "extension value"));
            }
            Ok(MeasType::Id(r.constrained(1, 65536, "measID")? as u32))
        }
    }
}

/// The fields of `MeasurementLabel` in order (21 root optionals).
const LABEL_FIELDS: [&str; 21] = [
    "noLabel",
    "plmnID",
    "sliceID",
    "fiveQI",
    "qFI",
    "qCI",
    "qCImax",
    "qCImin",
    "aRPmax",
    "aRPmin",
    "bitrateRange",
    "layerMU-MIMO",
    "sUM",
    "distBinX",
    "distBinY",
    "distBinZ",
    "preLabelOverride",
    "startEndInd",
    "min",
    "max",
    "avg",
];

/// A `MeasurementInfoItem`: the measurement and its labels. Only `noLabel`
/// labels are carried (the node's KPIs have no slices, QoS flows or bins);
/// a label with any other field is refused by name.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MeasInfo {
    /// The measurement.
    pub meas: MeasType,
    /// Number of `noLabel` labels (at least 1).
    pub no_labels: usize,
}

impl MeasInfo {
    /// One measurement by name with one `noLabel` label.
    pub fn named(name: &str) -> MeasInfo {
        MeasInfo {
            meas: MeasType::Name(name.into()),
            no_labels: 1,
        }
    }
    pub(crate) fn encode(&self, w: &mut PerWriter) {
        w.bit(false);
        self.meas.encode(w);
        count_w(w, self.no_labels, 1, MAX_LABEL_INFO);
        for _ in 0..self.no_labels {
            w.bit(false); // LabelInfoItem
            w.bit(false); // MeasurementLabel
            w.bit(true); // noLabel present
            w.bits(0, 20);
            w.bit(false); // ENUMERATED {true, ...}
        }
    }
    pub(crate) fn decode(r: &mut PerReader) -> DResult<MeasInfo> {
        let ext = r.bit("MeasurementInfoItem")?;
        let meas = MeasType::decode(r)?;
        let n = count_r(r, 1, MAX_LABEL_INFO, "labelInfoList")?;
        for _ in 0..n {
            let item_ext = r.bit("LabelInfoItem")?;
            let label_ext = r.bit("MeasurementLabel")?;
            let mut present = [false; 21];
            for p in present.iter_mut() {
                *p = r.bit("MeasurementLabel")?;
            }
            if let Some(i) = (1..21).find(|&i| present[i]) {
                return Err(
                    r.unsupported(LABEL_FIELDS[i], "a measurement label other than noLabel")
                );
            }
            if !present[0] {
                return Err(r.unsupported("MeasurementLabel", "a label with no field"));
            }
            if r.bit("noLabel")? {
                return Err(r.unsupported("noLabel", "extension value"));
            }
            ext_end(r, label_ext, "MeasurementLabel")?;
            ext_end(r, item_ext, "LabelInfoItem")?;
        }
        ext_end(r, ext, "MeasurementInfoItem")?;
        Ok(MeasInfo { meas, no_labels: n })
    }
}

pub(crate) fn meas_list_w(w: &mut PerWriter, l: &[MeasInfo]) {
    count_w(w, l.len(), 1, MAX_MEAS_INFO);
    for m in l {
        m.encode(w);
    }
}

pub(crate) fn meas_list_r(r: &mut PerReader) -> DResult<Vec<MeasInfo>> {
    let n = count_r(r, 1, MAX_MEAS_INFO, "measInfoList")?;
    (0..n).map(|_| MeasInfo::decode(r)).collect()
}

/// A report style of the RAN function description.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReportStyle {
    /// ric-ReportStyle-Type.
    pub style: i64,
    /// ric-ReportStyle-Name.
    pub name: String,
    /// ric-ActionFormat-Type.
    pub action_format: i64,
    /// measInfo-Action-List: the measurement names offered.
    pub measurements: Vec<String>,
    /// ric-IndicationHeaderFormat-Type.
    pub header_format: i64,
    /// ric-IndicationMessageFormat-Type.
    pub message_format: i64,
}

/// E2SM-KPM-RANfunction-Description.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RanFunctionDescription {
    /// ranFunction-ShortName.
    pub short_name: String,
    /// ranFunction-E2SM-OID.
    pub oid: String,
    /// ranFunction-Description.
    pub description: String,
    /// Event-trigger styles: (type, name, format type).
    pub event_trigger_styles: Vec<(i64, String, i64)>,
    /// Report styles.
    pub report_styles: Vec<ReportStyle>,
}

impl RanFunctionDescription {
    /// The node's: event-trigger style 1 (periodic, format 1), report
    /// styles 1 (node-level, action format 1, message format 1) and 4
    /// (UEs matching a condition, action format 4, message format 3), each
    /// offering every KPI of [`serve::KPIS`].
    pub fn node() -> RanFunctionDescription {
        let measurements: Vec<String> = serve::KPIS.iter().map(|k| k.name.to_string()).collect();
        let style = |style, name: &str, action_format, message_format| ReportStyle {
            style,
            name: name.into(),
            action_format,
            measurements: measurements.clone(),
            header_format: 1,
            message_format,
        };
        RanFunctionDescription {
            short_name: KPM_SHORT_NAME.into(),
            oid: KPM_OID.into(),
            description: KPM_DESCRIPTION.into(),
            event_trigger_styles: vec![(1, "Periodic Report".into(), 1)],
            report_styles: vec![
                style(1, "E2 Node Measurement", 1, 1),
                style(4, "Common Condition-based, UE-level Measurement", 4, 3),
            ],
        }
    }

    /// APER encoding (the same in both dialects).
    pub fn encode(&self) -> Vec<u8> {
        let mut w = PerWriter::new();
        w.bit(false);
        w.bit(!self.event_trigger_styles.is_empty());
        w.bit(!self.report_styles.is_empty());
        w.bit(false); // RANfunction-Name
        w.bit(false); // ranFunction-Instance absent
        w.printable_ext(&self.short_name, 1, 150);
        w.printable_ext(&self.oid, 1, 1000);
        w.printable_ext(&self.description, 1, 150);
        if !self.event_trigger_styles.is_empty() {
            w.constrained(self.event_trigger_styles.len() as u64, 1, 63);
            for (t, name, f) in &self.event_trigger_styles {
                w.bit(false);
                int_w(&mut w, *t);
                w.printable_ext(name, 1, 150);
                int_w(&mut w, *f);
            }
        }
        if !self.report_styles.is_empty() {
            w.constrained(self.report_styles.len() as u64, 1, 63);
            for s in &self.report_styles {
                w.bit(false);
                int_w(&mut w, s.style);
                w.printable_ext(&s.name, 1, 150);
                int_w(&mut w, s.action_format);
                count_w(&mut w, s.measurements.len(), 1, MAX_MEAS_INFO);
                for m in &s.measurements {
                    w.bit(false);
                    w.bit(false); // measID absent
                    w.printable_ext(m, 1, 150);
                }
                int_w(&mut w, s.header_format);
                int_w(&mut w, s.message_format);
            }
        }
        w.finish()
    }

    /// Decode untrusted bytes.
    pub fn decode(b: &[u8]) -> DResult<RanFunctionDescription> {
        let mut r = PerReader::new(b);
        let r = &mut r;
        let what = "E2SM-KPM-RANfunction-Description";
        let ext = r.bit(what)?;
        let has_events = r.bit(what)?;
        let has_reports = r.bit(what)?;
        let name_ext = r.bit("RANfunction-Name")?;
        let has_instance = r.bit("RANfunction-Name")?;
        let short_name = r.printable_ext(1, 150, "ranFunction-ShortName")?;
        let oid = r.printable_ext(1, 1000, "ranFunction-E2SM-OID")?;
        let description = r.printable_ext(1, 150, "ranFunction-Description")?;
        if has_instance {
            int_r(r, "ranFunction-Instance")?;
        }
        ext_end(r, name_ext, "RANfunction-Name")?;
        let mut event_trigger_styles = Vec::new();
        if has_events {
            let n = r.constrained(1, 63, "ric-EventTriggerStyle-List")?;
            for _ in 0..n {
                let e = r.bit("RIC-EventTriggerStyle-Item")?;
                let t = int_r(r, "ric-EventTriggerStyle-Type")?;
                let name = r.printable_ext(1, 150, "ric-EventTriggerStyle-Name")?;
                let f = int_r(r, "ric-EventTriggerFormat-Type")?;
                ext_end(r, e, "RIC-EventTriggerStyle-Item")?;
                event_trigger_styles.push((t, name, f));
            }
        }
        let mut report_styles = Vec::new();
        if has_reports {
            let n = r.constrained(1, 63, "ric-ReportStyle-List")?;
            for _ in 0..n {
                let e = r.bit("RIC-ReportStyle-Item")?;
                let style = int_r(r, "ric-ReportStyle-Type")?;
                let name = r.printable_ext(1, 150, "ric-ReportStyle-Name")?;
                let action_format = int_r(r, "ric-ActionFormat-Type")?;
                let m = count_r(r, 1, MAX_MEAS_INFO, "measInfo-Action-List")?;
                let mut measurements = Vec::with_capacity(m);
                for _ in 0..m {
                    let ie = r.bit("MeasurementInfo-Action-Item")?;
                    let has_id = r.bit("MeasurementInfo-Action-Item")?;
                    measurements.push(r.printable_ext(1, 150, "measName")?);
                    if has_id {
                        r.bit("measID")?;
                        r.constrained(1, 65536, "measID")?;
                    }
                    ext_end(r, ie, "MeasurementInfo-Action-Item")?;
                }
                let header_format = int_r(r, "ric-IndicationHeaderFormat-Type")?;
                let message_format = int_r(r, "ric-IndicationMessageFormat-Type")?;
                ext_end(r, e, "RIC-ReportStyle-Item")?;
                report_styles.push(ReportStyle {
                    style,
                    name,
                    action_format,
                    measurements,
                    header_format,
                    message_format,
                });
            }
        }
        ext_end(r, ext, what)?;
        let v = RanFunctionDescription {
            short_name,
            oid,
            description,
            event_trigger_styles,
            report_styles,
        };
        done(r, v, what)
    }
}

/// E2SM-KPM-EventTriggerDefinition format 1: report every `period_ms`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EventTrigger {
    /// reportingPeriod, ms (1..=2^32-1).
    pub period_ms: u32,
}

impl EventTrigger {
    /// APER encoding (the same in both dialects).
    pub fn encode(&self) -> Vec<u8> {
        let mut w = PerWriter::new();
        w.bit(false);
        w.bit(false); // formats CHOICE, one root alternative
        w.bit(false);
        w.constrained(self.period_ms.max(1) as u64, 1, U32MAX);
        w.finish()
    }
    /// Decode untrusted bytes.
    pub fn decode(b: &[u8]) -> DResult<EventTrigger> {
        let mut r = PerReader::new(b);
        let r = &mut r;
        let what = "E2SM-KPM-EventTriggerDefinition";
        let ext = r.bit(what)?;
        if r.bit("eventDefinition-formats")? {
            return Err(r.unsupported("eventDefinition-formats", "extension alternative"));
        }
        let f_ext = r.bit("E2SM-KPM-EventTriggerDefinition-Format1")?;
        let period_ms = r.constrained(1, U32MAX, "reportingPeriod")? as u32;
        ext_end(r, f_ext, "E2SM-KPM-EventTriggerDefinition-Format1")?;
        ext_end(r, ext, what)?;
        done(r, EventTrigger { period_ms }, what)
    }
}

/// E2SM-KPM-IndicationHeader format 1.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct IndicationHeader {
    /// colletStartTime, the TimeStamp's 8 octets read as a 64-bit integer:
    /// big-endian in the standard dialect, in FlexRIC's word order in its
    /// dialect (see [`collect_start_octets`]). The node writes microseconds
    /// since the Unix epoch there, which is what FlexRIC's monitor takes it
    /// for (it prints `now_us - collectStartTime`).
    pub collect_start: u64,
    /// senderName (0..=400 printable characters), when sent.
    pub sender_name: Option<String>,
    /// senderType (0..=8), when sent.
    pub sender_type: Option<String>,
    /// vendorName (0..=32), when sent.
    pub vendor_name: Option<String>,
}

/// The 8 octets of colletStartTime for `v` in `dialect`. The standard
/// dialect is big-endian. FlexRIC's encoder (`enc_ric_ind_hdr_frm_1.c`)
/// and decoder (`dec_ric_ind_hdr_frm_1.c`) pass the value through their own
/// `htonll` / `ntohll`, which byte-swap each 32-bit half in place without
/// swapping the halves, and `memcpy` the result as a little-endian integer:
/// on the wire that is the low 32 bits big-endian, then the high 32 bits
/// big-endian. A big-endian timestamp read that way comes out with its
/// halves exchanged (FlexRIC's monitor printed latencies of -8.4e18 µs).
pub fn collect_start_octets(v: u64, dialect: Dialect) -> [u8; 8] {
    match dialect {
        Dialect::Standard => v.to_be_bytes(),
        Dialect::FlexRic => {
            let mut b = [0u8; 8];
            b[..4].copy_from_slice(&(v as u32).to_be_bytes());
            b[4..].copy_from_slice(&((v >> 32) as u32).to_be_bytes());
            b
        }
    }
}

/// The value of colletStartTime's 8 octets in `dialect` (the inverse of
/// [`collect_start_octets`]).
pub fn collect_start_value(b: [u8; 8], dialect: Dialect) -> u64 {
    match dialect {
        Dialect::Standard => u64::from_be_bytes(b),
        Dialect::FlexRic => {
            let lo = u32::from_be_bytes([b[0], b[1], b[2], b[3]]) as u64;
            let hi = u32::from_be_bytes([b[4], b[5], b[6], b[7]]) as u64;
            hi << 32 | lo
        }
    }
}

impl IndicationHeader {
    /// APER encoding in the standard dialect (see [`Self::encode_in`]).
    pub fn encode(&self) -> Vec<u8> {
        self.encode_in(Dialect::Standard)
    }

    /// APER encoding; the dialects differ only in colletStartTime's octet
    /// order. `fileFormatversion` is never sent.
    pub fn encode_in(&self, dialect: Dialect) -> Vec<u8> {
        let mut w = PerWriter::new();
        w.bit(false);
        w.bit(false); // formats CHOICE, one root alternative
        w.bit(false);
        w.bit(false); // fileFormatversion
        w.bit(self.sender_name.is_some());
        w.bit(self.sender_type.is_some());
        w.bit(self.vendor_name.is_some());
        w.sized_octets(&collect_start_octets(self.collect_start, dialect), 8, 8);
        for (s, ub) in [
            (&self.sender_name, 400),
            (&self.sender_type, 8),
            (&self.vendor_name, 32),
        ] {
            if let Some(s) = s {
                w.printable_ext(s, 0, ub);
            }
        }
        w.finish()
    }
    /// Decode untrusted bytes in the standard dialect.
    pub fn decode(b: &[u8]) -> DResult<IndicationHeader> {
        Self::decode_in(b, Dialect::Standard)
    }

    /// Decode untrusted bytes, reading colletStartTime as `dialect` orders it.
    pub fn decode_in(b: &[u8], dialect: Dialect) -> DResult<IndicationHeader> {
        let mut r = PerReader::new(b);
        let r = &mut r;
        let what = "E2SM-KPM-IndicationHeader";
        let ext = r.bit(what)?;
        if r.bit("indicationHeader-formats")? {
            return Err(r.unsupported("indicationHeader-formats", "extension alternative"));
        }
        let f_ext = r.bit("E2SM-KPM-IndicationHeader-Format1")?;
        let mut present = [false; 4];
        for p in present.iter_mut() {
            *p = r.bit("E2SM-KPM-IndicationHeader-Format1")?;
        }
        let ts = r.octets(8, "colletStartTime")?;
        let mut a = [0u8; 8];
        a.copy_from_slice(ts);
        let mut strings: [Option<String>; 4] = Default::default();
        for (i, (name, ub)) in [
            ("fileFormatversion", 15),
            ("senderName", 400),
            ("senderType", 8),
            ("vendorName", 32),
        ]
        .into_iter()
        .enumerate()
        {
            if present[i] {
                if r.bit(name)? {
                    return Err(r.unsupported(name, "extension size"));
                }
                let n = r.constrained(0, ub, name)? as usize;
                let s = r.octets(n, name)?;
                if !s.iter().all(|&c| crate::per::is_printable(c)) {
                    return Err(r.invalid(name, "not a PrintableString"));
                }
                strings[i] = Some(String::from_utf8_lossy(s).into_owned());
            }
        }
        ext_end(r, f_ext, "E2SM-KPM-IndicationHeader-Format1")?;
        ext_end(r, ext, what)?;
        let [_, sender_name, sender_type, vendor_name] = strings;
        let v = IndicationHeader {
            collect_start: collect_start_value(a, dialect),
            sender_name,
            sender_type,
            vendor_name,
        };
        done(r, v, what)
    }
}

/// A `UEID`: only the gNB alternative (`gNB-UEID` with an AMF UE NGAP id
/// and a GUAMI) is carried; any other is refused by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GnbUeId {
    /// amf-UE-NGAP-ID (0..2^40).
    pub amf_ue_ngap_id: u64,
    /// GUAMI PLMN identity (3 octets, TBCD).
    pub plmn: [u8; 3],
    /// AMF region id (8 bits).
    pub amf_region: u8,
    /// AMF set id (10 bits).
    pub amf_set: u16,
    /// AMF pointer (6 bits).
    pub amf_pointer: u8,
}

const UEID_ALTERNATIVES: [&str; 7] = [
    "gNB-UEID",
    "gNB-DU-UEID",
    "gNB-CU-UP-UEID",
    "ng-eNB-UEID",
    "ng-eNB-DU-UEID",
    "en-gNB-UEID",
    "eNB-UEID",
];
const UEID_GNB_OPTIONALS: [&str; 5] = [
    "gNB-CU-UE-F1AP-ID-List",
    "gNB-CU-CP-UE-E1AP-ID-List",
    "ran-UEID",
    "m-NG-RAN-UE-XnAP-ID",
    "globalGNB-ID",
];

impl GnbUeId {
    pub(crate) fn encode(&self, w: &mut PerWriter) {
        w.bit(false);
        w.constrained(0, 0, 6); // gNB-UEID
        w.bit(false);
        w.bits(0, 5); // no optionals
        w.constrained(self.amf_ue_ngap_id, 0, (1 << 40) - 1);
        w.bit(false);
        w.sized_octets(&self.plmn, 3, 3);
        w.sized_bits(self.amf_region as u64, 8, 8, 8);
        w.sized_bits(self.amf_set as u64 & 0x3FF, 10, 10, 10);
        w.sized_bits(self.amf_pointer as u64 & 0x3F, 6, 6, 6);
    }
    pub(crate) fn decode(r: &mut PerReader) -> DResult<GnbUeId> {
        if r.bit("UEID")? {
            return Err(r.unsupported("UEID", "extension alternative"));
        }
        let alt = r.constrained(0, 6, "UEID")? as usize;
        if alt != 0 {
            return Err(r.unsupported(UEID_ALTERNATIVES[alt], "a UE id other than gNB-UEID"));
        }
        let ext = r.bit("UEID-GNB")?;
        for name in UEID_GNB_OPTIONALS {
            if r.bit("UEID-GNB")? {
                return Err(r.unsupported(name, "an optional UEID-GNB field"));
            }
        }
        let amf_ue_ngap_id = r.constrained(0, (1 << 40) - 1, "amf-UE-NGAP-ID")?;
        let g_ext = r.bit("GUAMI")?;
        let p = r.sized_octets(3, 3, "pLMNIdentity")?;
        let amf_region = r.sized_bits(8, 8, "aMFRegionID")?.0 as u8;
        let amf_set = r.sized_bits(10, 10, "aMFSetID")?.0 as u16;
        let amf_pointer = r.sized_bits(6, 6, "aMFPointer")?.0 as u8;
        ext_end(r, g_ext, "GUAMI")?;
        ext_end(r, ext, "UEID-GNB")?;
        Ok(GnbUeId {
            amf_ue_ngap_id,
            plmn: [p[0], p[1], p[2]],
            amf_region,
            amf_set,
            amf_pointer,
        })
    }
}
