//! SM-SENS, our experimental sensing service model (ASN.1 in
//! `docs/sm-sens.md`), APER-encoded with the primitives of [`crate::per`].
//!
//! * RAN function definition: name, OID, description, one event-trigger
//!   style ("every CPI") and one report style ("per-CPI detections").
//! * Event trigger definition: `everyCpi`.
//! * Action definition: the report style and an optional cap on the
//!   detections per indication.
//! * Indication header: node id, CPI index, sequence, sensor and wall time,
//!   the bistatic and array geometry and the detector operating data, the
//!   hand-off time (for transport latency), the part index and count of a
//!   split report, and the node's first sequence (for loss accounting).
//! * Indication message: one part of a CPI's detections with the crosser and
//!   dropped counts, or the node's end-of-stream marker.
//!
//! Every `f64` travels as `Float64 ::= OCTET STRING (SIZE(8))`, its IEEE-754
//! binary64 bit pattern big-endian: fixed size, octet-aligned, lossless
//! (NaN payloads and the sign of zero included), 8 octets each. An
//! `INTEGER (0..2^64-1)` would carry the same bits but with a length prefix
//! that varies with the value; the octet string keeps every detection the
//! same size, which makes the split arithmetic exact.

use crate::codec::RicIndication;
use crate::per::{DResult, DecodeError, DecodeErrorKind, PerReader, PerWriter};
use isac_types::{
    ArrayFrame, ArrayGeometry, BistaticGeometry, CellResolution, Detection, DetectionReport,
    DetectorOperatingData, MeasurementSigmas, NmsMode, NmsWindow, UnfoldedRate, Vec3,
};

/// The SM-SENS OID: an ITU-T X.667 UUID arc (`2.25.<uuid>`), usable without
/// registration, so no one else's arc is claimed for an experiment.
pub const SM_SENS_OID: &str = "2.25.324070324850244979757781816842768680485";
/// The RAN function short name.
pub const SM_SENS_NAME: &str = "SM-SENS";
/// The RAN function description.
pub const SM_SENS_DESCRIPTION: &str = "Experimental ISAC sensing service model: per-CPI detections";
/// Event-trigger style 1: every CPI.
pub const EVENT_TRIGGER_STYLE_EVERY_CPI: u8 = 1;
/// Report style 1: per-CPI detections.
pub const REPORT_STYLE_PER_CPI: u8 = 1;
/// `maxnoofDetections`: detections per indication message.
pub const MAX_DETECTIONS_PER_PART: usize = 4096;
/// `maxnoofParts`: indications one report may be split across.
pub const MAX_PARTS: usize = 65535;
/// An E2AP PDU the node sends stays at or below this (FlexRIC's receive
/// buffer is 32 KiB), with margin for the framing of the transport.
pub const MAX_E2AP_PDU: usize = 32 * 1024 - 512;

const U64MAX: u64 = u64::MAX;
const U32MAX: u64 = u32::MAX as u64;

fn f64w(w: &mut PerWriter, v: f64) {
    w.sized_octets(&v.to_bits().to_be_bytes(), 8, 8);
}
fn f64r(r: &mut PerReader, what: &str) -> DResult<f64> {
    let b = r.octets(8, what)?;
    let mut a = [0u8; 8];
    a.copy_from_slice(b);
    Ok(f64::from_bits(u64::from_be_bytes(a)))
}
fn vec3w(w: &mut PerWriter, v: Vec3) {
    f64w(w, v.x);
    f64w(w, v.y);
    f64w(w, v.z);
}
fn vec3r(r: &mut PerReader, what: &str) -> DResult<Vec3> {
    Ok(Vec3::new(f64r(r, what)?, f64r(r, what)?, f64r(r, what)?))
}
fn ext_end(r: &mut PerReader, ext: bool, what: &str) -> DResult<()> {
    if ext {
        r.skip_extensions(what)?;
    }
    Ok(())
}
fn utf8w(w: &mut PerWriter, s: &str) {
    w.unconstrained_octets(s.as_bytes());
}
fn utf8r(r: &mut PerReader, what: &str) -> DResult<String> {
    let b = r.unconstrained_octets(what)?;
    String::from_utf8(b.into_owned()).map_err(|_| r.invalid(what, "not UTF-8"))
}
fn done<T>(r: &PerReader, v: T) -> DResult<T> {
    // The trailing bits of a service-model octet string are padding only.
    if r.remaining_bits() >= 8 {
        return Err(r.invalid("SM-SENS", "trailing octets after the value"));
    }
    Ok(v)
}

/// `NmsWindow` (docs/sm-sens.md), the detector's non-maximum suppression.
fn nms_w(w: &mut PerWriter, n: &NmsWindow) {
    w.bit(false);
    w.constrained(n.range_bins as u64, 0, U32MAX);
    w.constrained(n.doppler_bins as u64, 0, U32MAX);
    // NmsRule ::= ENUMERATED { localMax, greedy, lobe, ... }
    w.bit(false);
    let index = match n.rule {
        NmsMode::LocalMax => 0,
        NmsMode::Greedy => 1,
        NmsMode::Lobe => 2,
    };
    w.constrained(index, 0, 2);
    f64w(w, n.lobe_margin_db);
}

fn nms_r(r: &mut PerReader) -> DResult<NmsWindow> {
    let ext = r.bit("NmsWindow")?;
    let range_bins = r.constrained(0, U32MAX, "rangeBins")? as u32;
    let doppler_bins = r.constrained(0, U32MAX, "dopplerBins")? as u32;
    if r.bit("NmsRule")? {
        return Err(r.unsupported("NmsRule", "extension value"));
    }
    let rule = match r.constrained(0, 2, "NmsRule")? {
        0 => NmsMode::LocalMax,
        1 => NmsMode::Greedy,
        2 => NmsMode::Lobe,
        k => return Err(r.invalid("NmsRule", format!("index {k} of 0..=2"))),
    };
    let lobe_margin_db = f64r(r, "lobeMargin")?;
    ext_end(r, ext, "NmsWindow")?;
    Ok(NmsWindow {
        range_bins,
        doppler_bins,
        rule,
        lobe_margin_db,
    })
}

/// The extension additions of `DetectorOperatingData` after its extension
/// bit: the presence bitmap, then an open type per present addition. The
/// first is `nms`; later ones (a newer peer's) are skipped.
/// Largest `pairId` (`maxnoofPairs`).
pub const MAX_PAIRS: u64 = 64;

/// The extension additions of `BistaticGeometry`: the first is `pairId`;
/// later ones (a newer peer's) are skipped.
fn geometry_extensions(r: &mut PerReader) -> DResult<Option<u16>> {
    match r.extension_additions("BistaticGeometry")?.first() {
        Some(Some(bytes)) => {
            let mut inner = PerReader::new(bytes);
            let p = inner.constrained(1, MAX_PAIRS, "pairId")? as u16;
            Ok(Some(done(&inner, p)?))
        }
        _ => Ok(None),
    }
}

fn operating_extensions(r: &mut PerReader) -> DResult<(Option<NmsWindow>, Option<f64>)> {
    let additions = r.extension_additions("DetectorOperatingData")?;
    let nms = match additions.first() {
        Some(Some(bytes)) => {
            let mut inner = PerReader::new(bytes);
            let nms = nms_r(&mut inner)?;
            Some(done(&inner, nms)?)
        }
        _ => None,
    };
    let interval = match additions.get(1) {
        Some(Some(bytes)) => {
            let mut inner = PerReader::new(bytes);
            let i = f64r(&mut inner, "rangeRateInterval")?;
            Some(done(&inner, i)?)
        }
        _ => None,
    };
    Ok((nms, interval))
}

/// `CellResolution` (docs/sm-sens.md): how the array resolved a detection's cell.
fn resolution_w(w: &mut PerWriter, c: &CellResolution) {
    w.bit(false);
    w.constrained(c.sources as u64, 0, U32MAX);
    f64w(w, c.residual_db);
}

fn resolution_r(r: &mut PerReader) -> DResult<CellResolution> {
    let ext = r.bit("CellResolution")?;
    let sources = r.constrained(0, U32MAX, "sources")? as u32;
    let residual_db = f64r(r, "residual")?;
    ext_end(r, ext, "CellResolution")?;
    Ok(CellResolution {
        sources,
        residual_db,
    })
}

/// `UnfoldedRate` (docs/sm-sens.md): a range rate unfolded by a staggered
/// SRS pair.
fn unfolded_w(w: &mut PerWriter, u: &UnfoldedRate) {
    w.bit(false);
    f64w(w, u.range_rate_mps);
    // A fold is at most T / (2 d) < 1280 for any NR pair; the range bounds it.
    let fold = i64::from(u.fold).clamp(FOLD_MIN, FOLD_MAX);
    w.constrained((fold - FOLD_MIN) as u64, 0, (FOLD_MAX - FOLD_MIN) as u64);
    f64w(w, u.margin);
}

fn unfolded_r(r: &mut PerReader) -> DResult<UnfoldedRate> {
    let ext = r.bit("UnfoldedRate")?;
    let range_rate_mps = f64r(r, "rangeRate")?;
    let fold = (r.constrained(0, (FOLD_MAX - FOLD_MIN) as u64, "fold")? as i64 + FOLD_MIN) as i32;
    let margin = f64r(r, "margin")?;
    ext_end(r, ext, "UnfoldedRate")?;
    Ok(UnfoldedRate {
        range_rate_mps,
        fold,
        margin,
    })
}

/// `UnfoldedRate.fold`'s range, `INTEGER (-32768..32767)`.
const FOLD_MIN: i64 = -32768;
const FOLD_MAX: i64 = 32767;

/// A detection's extension additions as read.
type DetectionAdditions = (Option<CellResolution>, bool, Option<UnfoldedRate>);

/// The extension additions of `Detection` after its extension bit: the
/// first is `resolution`, the second `hover`, the third `unfolded`; later
/// ones (a newer peer's) are skipped.
fn detection_extensions(r: &mut PerReader, ext: bool) -> DResult<DetectionAdditions> {
    if !ext {
        return Ok((None, false, None));
    }
    let additions = r.extension_additions("Detection")?;
    let resolution = match additions.first() {
        Some(Some(bytes)) => {
            let mut inner = PerReader::new(bytes);
            let c = resolution_r(&mut inner)?;
            Some(done(&inner, c)?)
        }
        _ => None,
    };
    let hover = match additions.get(1) {
        Some(Some(bytes)) => {
            let mut inner = PerReader::new(bytes);
            let h = inner.bit("hover")?;
            done(&inner, h)?
        }
        _ => false,
    };
    let unfolded = match additions.get(2) {
        Some(Some(bytes)) => {
            let mut inner = PerReader::new(bytes);
            let u = unfolded_r(&mut inner)?;
            Some(done(&inner, u)?)
        }
        _ => None,
    };
    Ok((resolution, hover, unfolded))
}

/// The `crc32` extension addition of `DetectionsPart` / `EndOfStream`:
/// one addition in the bitmap, present, as an open type.
fn crc_w(w: &mut PerWriter, crc32: Option<u32>) {
    if let Some(c) = crc32 {
        w.normally_small(0);
        w.bit(true);
        w.open(|w| w.constrained(c as u64, 0, U32MAX));
    }
}

/// The extension additions after an extension bit: the first is `crc32`;
/// later ones (a newer peer's) are skipped.
fn crc_r(r: &mut PerReader, ext: bool, what: &str) -> DResult<Option<u32>> {
    if !ext {
        return Ok(None);
    }
    match r.extension_additions(what)?.first() {
        Some(Some(bytes)) => {
            let mut inner = PerReader::new(bytes);
            let c = inner.constrained(0, U32MAX, "crc32")? as u32;
            done(&inner, c).map(Some)
        }
        _ => Ok(None),
    }
}

/// E2SM-SENS-RANfunction-Definition.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RanFunctionDefinition {
    /// ranFunction-ShortName.
    pub short_name: String,
    /// ranFunction-E2SM-OID.
    pub oid: String,
    /// ranFunction-Description.
    pub description: String,
    /// Event-trigger styles offered: (type, name).
    pub event_trigger_styles: Vec<(u8, String)>,
    /// Report styles offered: (type, name).
    pub report_styles: Vec<(u8, String)>,
}

impl Default for RanFunctionDefinition {
    fn default() -> Self {
        RanFunctionDefinition {
            short_name: SM_SENS_NAME.into(),
            oid: SM_SENS_OID.into(),
            description: SM_SENS_DESCRIPTION.into(),
            event_trigger_styles: vec![(EVENT_TRIGGER_STYLE_EVERY_CPI, "every CPI".into())],
            report_styles: vec![(REPORT_STYLE_PER_CPI, "per-CPI detections".into())],
        }
    }
}

fn styles_w(w: &mut PerWriter, s: &[(u8, String)]) {
    w.constrained(s.len() as u64, 1, 63);
    for (t, name) in s {
        w.bit(false);
        w.constrained(*t as u64, 0, 255);
        w.printable_ext(name, 1, 150);
    }
}
fn styles_r(r: &mut PerReader, what: &str) -> DResult<Vec<(u8, String)>> {
    let n = r.count(1, 63, 16, what)?;
    let mut v = Vec::with_capacity(n);
    for _ in 0..n {
        let ext = r.bit(what)?;
        let t = r.constrained(0, 255, what)? as u8;
        let name = r.printable_ext(1, 150, what)?;
        ext_end(r, ext, what)?;
        v.push((t, name));
    }
    Ok(v)
}

impl RanFunctionDefinition {
    /// APER encoding.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = PerWriter::new();
        w.bit(false);
        w.bit(false); // RANfunction-Name extension bit
        w.printable_ext(&self.short_name, 1, 150);
        w.printable_ext(&self.oid, 1, 1000);
        w.printable_ext(&self.description, 1, 150);
        styles_w(&mut w, &self.event_trigger_styles);
        styles_w(&mut w, &self.report_styles);
        w.finish()
    }
    /// Decode untrusted bytes.
    pub fn decode(b: &[u8]) -> DResult<RanFunctionDefinition> {
        let mut r = PerReader::new(b);
        let r = &mut r;
        let what = "E2SM-SENS-RANfunction-Definition";
        let ext = r.bit(what)?;
        let next = r.bit("RANfunction-Name")?;
        let short_name = r.printable_ext(1, 150, "ranFunction-ShortName")?;
        let oid = r.printable_ext(1, 1000, "ranFunction-E2SM-OID")?;
        let description = r.printable_ext(1, 150, "ranFunction-Description")?;
        ext_end(r, next, "RANfunction-Name")?;
        let event_trigger_styles = styles_r(r, "ric-EventTriggerStyle-List")?;
        let report_styles = styles_r(r, "ric-ReportStyle-List")?;
        ext_end(r, ext, what)?;
        done(
            r,
            RanFunctionDefinition {
                short_name,
                oid,
                description,
                event_trigger_styles,
                report_styles,
            },
        )
    }
}

/// The E2nodeComponentConfiguration the node reports in E2 Setup for its
/// sensing component, as (request part, response part): the SM-SENS RAN
/// function definition it offers, and the action definition it applies to
/// a subscription that carries none (report style 1, no cap). Both are
/// SM-SENS encodings, so a reader of the capture can decode them; both are
/// non-empty, as FlexRIC's decoder requires.
pub fn component_configuration() -> (Vec<u8>, Vec<u8>) {
    (
        RanFunctionDefinition::default().encode(),
        ActionDefinition::default().encode(),
    )
}

/// The node's E2 Setup Request: one SM-SENS RAN function `ran_function_id`
/// and one NG component carrying `(request_part, response_part)` (the node
/// sends [`component_configuration`]).
pub fn setup_request(
    transaction_id: u8,
    node_id: crate::codec::GlobalE2NodeId,
    ran_function_id: u16,
    (request_part, response_part): (Vec<u8>, Vec<u8>),
) -> crate::codec::E2apPdu {
    use crate::codec::{
        ComponentConfigAddition, ComponentId, ComponentInterfaceType, E2SetupRequest, E2apPdu,
        RanFunction,
    };
    E2apPdu::E2SetupRequest(E2SetupRequest {
        transaction_id,
        node_id,
        ran_functions: vec![RanFunction {
            id: ran_function_id,
            definition: RanFunctionDefinition::default().encode(),
            revision: 1,
            oid: SM_SENS_OID.into(),
        }],
        components: vec![ComponentConfigAddition {
            interface_type: ComponentInterfaceType::Ng,
            component_id: ComponentId::Ng {
                amf_name: "isac-uav-amf".into(),
            },
            request_part,
            response_part,
        }],
    })
}

/// E2SM-SENS-EventTriggerDefinition: CHOICE { everyCpi NULL, ... }.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventTrigger {
    /// One indication (or one split set) per CPI.
    EveryCpi,
}

impl EventTrigger {
    /// APER encoding.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = PerWriter::new();
        w.bit(false);
        w.finish()
    }
    /// Decode untrusted bytes.
    pub fn decode(b: &[u8]) -> DResult<EventTrigger> {
        let mut r = PerReader::new(b);
        if r.bit("E2SM-SENS-EventTriggerDefinition")? {
            return Err(r.unsupported("E2SM-SENS-EventTriggerDefinition", "extension alternative"));
        }
        done(&r, EventTrigger::EveryCpi)
    }
}

/// E2SM-SENS-ActionDefinition.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ActionDefinition {
    /// ric-Style-Type: [`REPORT_STYLE_PER_CPI`].
    pub report_style: u8,
    /// maxDetectionsPerIndication (1..=4096, optional): a tighter cap on the
    /// detections per indication than the 32 KiB message limit.
    pub max_detections_per_indication: Option<u16>,
}

impl Default for ActionDefinition {
    fn default() -> Self {
        ActionDefinition {
            report_style: REPORT_STYLE_PER_CPI,
            max_detections_per_indication: None,
        }
    }
}

impl ActionDefinition {
    /// APER encoding.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = PerWriter::new();
        w.bit(false);
        w.bit(self.max_detections_per_indication.is_some());
        w.constrained(self.report_style as u64, 0, 255);
        if let Some(m) = self.max_detections_per_indication {
            w.constrained(m as u64, 1, MAX_DETECTIONS_PER_PART as u64);
        }
        w.finish()
    }
    /// Decode untrusted bytes.
    pub fn decode(b: &[u8]) -> DResult<ActionDefinition> {
        let mut r = PerReader::new(b);
        let r = &mut r;
        let what = "E2SM-SENS-ActionDefinition";
        let ext = r.bit(what)?;
        let has_max = r.bit(what)?;
        let report_style = r.constrained(0, 255, "ric-Style-Type")? as u8;
        let max = if has_max {
            Some(r.constrained(
                1,
                MAX_DETECTIONS_PER_PART as u64,
                "maxDetectionsPerIndication",
            )? as u16)
        } else {
            None
        };
        ext_end(r, ext, what)?;
        done(
            r,
            ActionDefinition {
                report_style,
                max_detections_per_indication: max,
            },
        )
    }
}

/// E2SM-SENS-IndicationHeader: the per-CPI context of a report part.
#[derive(Debug, Clone, PartialEq)]
pub struct IndicationHeader {
    /// DetectionReport.schema_version.
    pub schema_version: u32,
    /// DetectionReport.node_id.
    pub node_id: String,
    /// DetectionReport.sequence.
    pub sequence: u64,
    /// DetectionReport.cpi.
    pub cpi: u64,
    /// DetectionReport.t, sensor time, s.
    pub sensor_time_s: f64,
    /// DetectionReport.wall_s.
    pub wall_time_s: Option<f64>,
    /// When the report was handed to the node, ns since the Unix epoch.
    pub handoff_unix_ns: u64,
    /// The sequence of the first report this node instance took.
    pub first_sequence: u64,
    /// Index of this part, 0-based.
    pub part: u16,
    /// Number of parts of the report (1..=65535).
    pub parts: u16,
    /// DetectionReport.geometry.
    pub geometry: BistaticGeometry,
    /// DetectionReport.pair: the `pairId` extension addition of `BistaticGeometry`.
    pub pair: Option<u16>,
    /// DetectionReport.operating.
    pub operating: DetectorOperatingData,
}

impl IndicationHeader {
    /// APER encoding.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = PerWriter::new();
        let w = &mut w;
        w.bit(false);
        w.bit(self.wall_time_s.is_some());
        w.constrained(self.schema_version as u64, 0, U32MAX);
        utf8w(w, &self.node_id);
        w.constrained(self.sequence, 0, U64MAX);
        w.constrained(self.cpi, 0, U64MAX);
        f64w(w, self.sensor_time_s);
        if let Some(t) = self.wall_time_s {
            f64w(w, t);
        }
        w.constrained(self.handoff_unix_ns, 0, U64MAX);
        w.constrained(self.first_sequence, 0, U64MAX);
        w.constrained(self.part as u64, 0, 65534);
        w.constrained(self.parts as u64, 1, MAX_PARTS as u64);
        // BistaticGeometry (its extension addition: pairId)
        w.bit(self.pair.is_some());
        vec3w(w, self.geometry.gnb_m);
        vec3w(w, self.geometry.ue_m);
        vec3w(w, self.geometry.array.boresight);
        vec3w(w, self.geometry.array.column_axis);
        vec3w(w, self.geometry.array.row_axis);
        if let Some(p) = self.pair {
            w.normally_small(0);
            w.bit(true);
            w.open(|w| w.constrained(p as u64, 1, MAX_PAIRS));
        }
        // DetectorOperatingData (its extension additions: nms, rangeRateInterval)
        let o = &self.operating;
        let interval = o.range_rate_interval_mps;
        w.bit(o.nms.is_some() || interval.is_some());
        for v in [
            o.notch_halfwidth_mps,
            o.pfa_nominal,
            o.range_resolution_m,
            o.range_bin_m,
            o.range_rate_resolution_mps,
            o.range_rate_bin_mps,
            o.range_gate_m[0],
            o.range_gate_m[1],
            o.sigmas.range_m,
            o.sigmas.range_rate_mps,
            o.sigmas.azimuth_deg,
            o.sigmas.elevation_deg,
        ] {
            f64w(w, v);
        }
        w.constrained(o.array.rows as u64, 0, U32MAX);
        w.constrained(o.array.columns as u64, 0, U32MAX);
        f64w(w, o.array.spacing_m);
        f64w(w, o.array.wavelength_m);
        if o.nms.is_some() || interval.is_some() {
            // Both additions in the bitmap (X.691: one bit per addition the
            // encoder's type defines), each present one as an open type.
            w.normally_small(1);
            w.bit(o.nms.is_some());
            w.bit(interval.is_some());
            if let Some(n) = &o.nms {
                w.open(|w| nms_w(w, n));
            }
            if let Some(i) = interval {
                w.open(|w| f64w(w, i));
            }
        }
        std::mem::take(w).finish()
    }

    /// Decode untrusted bytes.
    pub fn decode(b: &[u8]) -> DResult<IndicationHeader> {
        let mut r = PerReader::new(b);
        let r = &mut r;
        let what = "E2SM-SENS-IndicationHeader";
        let ext = r.bit(what)?;
        let has_wall = r.bit(what)?;
        let schema_version = r.constrained(0, U32MAX, "schemaVersion")? as u32;
        let node_id = utf8r(r, "nodeId")?;
        let sequence = r.constrained(0, U64MAX, "sequence")?;
        let cpi = r.constrained(0, U64MAX, "cpiIndex")?;
        let sensor_time_s = f64r(r, "sensorTime")?;
        let wall_time_s = if has_wall {
            Some(f64r(r, "wallTime")?)
        } else {
            None
        };
        let handoff_unix_ns = r.constrained(0, U64MAX, "handoffTime")?;
        let first_sequence = r.constrained(0, U64MAX, "firstSequence")?;
        let part = r.constrained(0, 65534, "part")? as u16;
        let parts = r.constrained(1, MAX_PARTS as u64, "parts")? as u16;
        if part >= parts {
            return Err(r.invalid("part", format!("part {part} of {parts}")));
        }
        let gext = r.bit("BistaticGeometry")?;
        let gnb_m = vec3r(r, "gnb")?;
        let ue_m = vec3r(r, "ue")?;
        let boresight = vec3r(r, "boresight")?;
        let column_axis = vec3r(r, "columnAxis")?;
        let row_axis = vec3r(r, "rowAxis")?;
        let pair = if gext { geometry_extensions(r)? } else { None };
        let oext = r.bit("DetectorOperatingData")?;
        let mut f = [0.0f64; 12];
        for x in f.iter_mut() {
            *x = f64r(r, "DetectorOperatingData")?;
        }
        let rows = r.constrained(0, U32MAX, "rows")? as u32;
        let columns = r.constrained(0, U32MAX, "columns")? as u32;
        let spacing_m = f64r(r, "spacing")?;
        let wavelength_m = f64r(r, "wavelength")?;
        let (nms, range_rate_interval_mps) = if oext {
            operating_extensions(r)?
        } else {
            (None, None)
        };
        ext_end(r, ext, what)?;
        done(
            r,
            IndicationHeader {
                schema_version,
                node_id,
                sequence,
                cpi,
                sensor_time_s,
                wall_time_s,
                handoff_unix_ns,
                first_sequence,
                part,
                parts,
                geometry: BistaticGeometry {
                    gnb_m,
                    ue_m,
                    array: ArrayFrame {
                        boresight,
                        column_axis,
                        row_axis,
                    },
                },
                pair,
                operating: DetectorOperatingData {
                    notch_halfwidth_mps: f[0],
                    pfa_nominal: f[1],
                    range_resolution_m: f[2],
                    range_bin_m: f[3],
                    range_rate_resolution_mps: f[4],
                    range_rate_bin_mps: f[5],
                    range_gate_m: [f[6], f[7]],
                    sigmas: MeasurementSigmas {
                        range_m: f[8],
                        range_rate_mps: f[9],
                        azimuth_deg: f[10],
                        elevation_deg: f[11],
                    },
                    array: ArrayGeometry {
                        rows,
                        columns,
                        spacing_m,
                        wavelength_m,
                    },
                    nms,
                    range_rate_interval_mps,
                },
            },
        )
    }
}

/// E2SM-SENS-IndicationMessage.
#[derive(Debug, Clone, PartialEq)]
pub enum IndicationMessage {
    /// One part of a CPI's detections.
    Detections {
        /// DetectionReport.crossers (repeated in every part).
        crossers: u64,
        /// DetectionReport.dropped (repeated in every part).
        dropped: u64,
        /// This part's detections (0..=4096), in report order.
        detections: Vec<Detection>,
    },
    /// The node's stream has ended (its `finish`): totals for accounting.
    EndOfStream {
        /// The sequence after the node's last report (first_sequence when none).
        next_sequence: u64,
        /// Reports the node took.
        reports: u64,
        /// Of those, reports it could not send (no subscription).
        lost_cpis: u64,
    },
}

/// Encoded size of one detection: ext bit + 6 x 8 octets + 2 x (2-bit
/// length + up to 4 octets), rounded up.
const DETECTION_MAX_BYTES: usize = 1 + 48 + 2 * 5;
/// Encoded size of a detection's extension additions: bitmap and presence
/// bits (1 octet), `resolution`'s open-type length (1), ext bit + `sources`
/// (5) + `residual` (8), rounded up, and `hover`'s open type (length and
/// one octet, 2).
const RESOLUTION_MAX_BYTES: usize = 1 + 1 + 5 + 8 + 1 + 2 + UNFOLDED_MAX_BYTES;
/// Encoded size of a detection's `unfolded` addition: open-type length (1),
/// ext bit and `rangeRate` (9), `fold` (2, aligned; 1 for the alignment),
/// `margin` (8), rounded up.
const UNFOLDED_MAX_BYTES: usize = 1 + 9 + 3 + 8 + 1;

impl IndicationMessage {
    /// APER encoding, without the `crc32` extension addition (see
    /// [`crate::integrity::SealedMessage`] for the sealed form).
    pub fn encode(&self) -> Vec<u8> {
        self.encode_with(None)
    }

    /// APER encoding with the `crc32` extension addition when `crc32` is
    /// set (the same addition in either alternative).
    pub(crate) fn encode_with(&self, crc32: Option<u32>) -> Vec<u8> {
        let mut w = PerWriter::new();
        let w = &mut w;
        w.bit(false);
        match self {
            IndicationMessage::Detections {
                crossers,
                dropped,
                detections,
            } => {
                w.constrained(0, 0, 1);
                w.bit(crc32.is_some());
                w.constrained(*crossers, 0, U64MAX);
                w.constrained(*dropped, 0, U64MAX);
                w.constrained(detections.len() as u64, 0, MAX_DETECTIONS_PER_PART as u64);
                for d in detections {
                    let additions = d.resolution.is_some() || d.hover || d.unfolded.is_some();
                    w.bit(additions);
                    for v in [
                        d.excess_range_m,
                        d.range_rate_mps,
                        d.azimuth_deg,
                        d.elevation_deg,
                        d.snr_db,
                        d.power_db,
                    ] {
                        f64w(w, v);
                    }
                    w.constrained(d.range_bin as u64, 0, U32MAX);
                    w.constrained(d.doppler_bin as u64, 0, U32MAX);
                    if additions {
                        // The three additions in the bitmap (resolution,
                        // hover, unfolded), each present one as an open
                        // type; hover only when true (absent reads as false).
                        w.normally_small(2);
                        w.bit(d.resolution.is_some());
                        w.bit(d.hover);
                        w.bit(d.unfolded.is_some());
                        if let Some(c) = &d.resolution {
                            w.open(|w| resolution_w(w, c));
                        }
                        if d.hover {
                            w.open(|w| w.bit(true));
                        }
                        if let Some(u) = &d.unfolded {
                            w.open(|w| unfolded_w(w, u));
                        }
                    }
                }
                crc_w(w, crc32);
            }
            IndicationMessage::EndOfStream {
                next_sequence,
                reports,
                lost_cpis,
            } => {
                w.constrained(1, 0, 1);
                w.bit(crc32.is_some());
                w.constrained(*next_sequence, 0, U64MAX);
                w.constrained(*reports, 0, U64MAX);
                w.constrained(*lost_cpis, 0, U64MAX);
                crc_w(w, crc32);
            }
        }
        std::mem::take(w).finish()
    }

    /// Decode untrusted bytes (a `crc32` addition is read and not checked:
    /// see [`crate::integrity::SealedMessage::decode`]).
    pub fn decode(b: &[u8]) -> DResult<IndicationMessage> {
        Self::decode_with(b).map(|(m, _)| m)
    }

    /// Decode untrusted bytes and the `crc32` addition when present.
    pub(crate) fn decode_with(b: &[u8]) -> DResult<(IndicationMessage, Option<u32>)> {
        let mut r = PerReader::new(b);
        let r = &mut r;
        let what = "E2SM-SENS-IndicationMessage";
        if r.bit(what)? {
            return Err(r.unsupported(what, "extension alternative"));
        }
        let m = if r.constrained(0, 1, what)? == 0 {
            let ext = r.bit("DetectionsPart")?;
            let crossers = r.constrained(0, U64MAX, "crossers")?;
            let dropped = r.constrained(0, U64MAX, "dropped")?;
            // Each detection is at least 1 + 6 * 64 + 2 * 10 bits.
            let n = r.count(0, MAX_DETECTIONS_PER_PART, 400, "detections")?;
            let mut detections = Vec::with_capacity(n);
            for _ in 0..n {
                let dext = r.bit("Detection")?;
                let mut f = [0.0f64; 6];
                for x in f.iter_mut() {
                    *x = f64r(r, "Detection")?;
                }
                let range_bin = r.constrained(0, U32MAX, "rangeBin")? as u32;
                let doppler_bin = r.constrained(0, U32MAX, "dopplerBin")? as u32;
                let (resolution, hover, unfolded) = detection_extensions(r, dext)?;
                detections.push(Detection {
                    excess_range_m: f[0],
                    range_rate_mps: f[1],
                    azimuth_deg: f[2],
                    elevation_deg: f[3],
                    snr_db: f[4],
                    power_db: f[5],
                    range_bin,
                    doppler_bin,
                    resolution,
                    hover,
                    unfolded,
                });
            }
            let crc = crc_r(r, ext, "DetectionsPart")?;
            let m = IndicationMessage::Detections {
                crossers,
                dropped,
                detections,
            };
            (m, crc)
        } else {
            let ext = r.bit("EndOfStream")?;
            let next_sequence = r.constrained(0, U64MAX, "nextSequence")?;
            let reports = r.constrained(0, U64MAX, "reports")?;
            let lost_cpis = r.constrained(0, U64MAX, "lostCpis")?;
            let crc = crc_r(r, ext, "EndOfStream")?;
            let m = IndicationMessage::EndOfStream {
                next_sequence,
                reports,
                lost_cpis,
            };
            (m, crc)
        };
        done(r, m)
    }
}

/// How a node splits one report into SM-SENS (header, message) parts.
#[derive(Debug, Clone, Copy)]
pub struct SplitPolicy {
    /// Upper bound of one E2AP PDU, octets.
    pub max_pdu_bytes: usize,
    /// Optional cap on detections per part (from the action definition).
    pub max_detections: Option<usize>,
}

impl Default for SplitPolicy {
    fn default() -> Self {
        SplitPolicy {
            max_pdu_bytes: MAX_E2AP_PDU,
            max_detections: None,
        }
    }
}

/// Octets an E2AP RICindication adds around header and message (request
/// id, function id, action id, SN, type, IE headers and length prefixes),
/// bounded generously.
const INDICATION_OVERHEAD: usize = 96;

/// Split one report into the (header, message) pairs of its indications.
/// Never truncates: every detection is in exactly one part, in order.
///
/// # Errors
/// If the report needs more than 65535 parts (over 30 million detections).
pub fn split_report(
    report: &DetectionReport,
    handoff_unix_ns: u64,
    first_sequence: u64,
    policy: SplitPolicy,
) -> Result<Vec<(IndicationHeader, IndicationMessage)>, String> {
    let mut header = IndicationHeader {
        schema_version: report.schema_version,
        node_id: report.node_id.clone(),
        sequence: report.sequence,
        cpi: report.cpi,
        sensor_time_s: report.t,
        wall_time_s: report.wall_s,
        handoff_unix_ns,
        first_sequence,
        part: 0,
        parts: 1,
        geometry: report.geometry,
        pair: report.pair,
        operating: report.operating,
    };
    let header_len = header.encode().len() + 16; // part / parts may grow
    let budget = policy
        .max_pdu_bytes
        .saturating_sub(header_len + INDICATION_OVERHEAD + 40);
    let per_detection = if report
        .detections
        .iter()
        .any(|d| d.resolution.is_some() || d.hover || d.unfolded.is_some())
    {
        DETECTION_MAX_BYTES + RESOLUTION_MAX_BYTES
    } else {
        DETECTION_MAX_BYTES
    };
    let by_size = (budget / per_detection).max(1);
    let per_part = by_size
        .min(MAX_DETECTIONS_PER_PART)
        .min(policy.max_detections.unwrap_or(usize::MAX))
        .max(1);
    let n = report.detections.len();
    let parts = n.div_ceil(per_part).max(1);
    if parts > MAX_PARTS {
        return Err(format!(
            "report of {n} detections needs {parts} indications, at most {MAX_PARTS}"
        ));
    }
    header.parts = parts as u16;
    let mut out = Vec::with_capacity(parts);
    for k in 0..parts {
        let lo = k * per_part;
        let hi = ((k + 1) * per_part).min(n);
        let mut h = header.clone();
        h.part = k as u16;
        out.push((
            h,
            IndicationMessage::Detections {
                crossers: report.crossers as u64,
                dropped: report.dropped as u64,
                detections: report.detections[lo..hi].to_vec(),
            },
        ));
    }
    Ok(out)
}

/// Reassembles split reports on the receiving side, one node at a time
/// (parts of one report arrive in order on one association).
#[derive(Debug, Default)]
pub struct Reassembler {
    pending: Option<(IndicationHeader, u64, u64, Vec<Detection>)>,
    /// Reports abandoned because a part was missing (counted by the caller).
    pub incomplete: u64,
    max_detections: usize,
}

impl Reassembler {
    /// A reassembler refusing reports of more than `max_detections`.
    pub fn new(max_detections: usize) -> Reassembler {
        Reassembler {
            pending: None,
            incomplete: 0,
            max_detections,
        }
    }

    /// Take one part; returns the report when its last part has arrived.
    pub fn push(
        &mut self,
        h: IndicationHeader,
        crossers: u64,
        dropped: u64,
        detections: Vec<Detection>,
    ) -> Result<Option<(DetectionReport, u64)>, DecodeError> {
        if let Some((ph, _, _, _)) = &self.pending {
            if ph.sequence != h.sequence || ph.node_id != h.node_id || h.part == 0 {
                self.pending = None;
                self.incomplete += 1;
            }
        }
        if self.pending.is_none() {
            if h.part != 0 {
                self.incomplete += 1;
                return Err(DecodeError {
                    what: "SM-SENS reassembly".into(),
                    bit: 0,
                    kind: DecodeErrorKind::Invalid(format!(
                        "part {} of report {} without part 0",
                        h.part, h.sequence
                    )),
                });
            }
            self.pending = Some((h.clone(), crossers, dropped, Vec::new()));
        }
        let (ph, _, _, dets) = self.pending.as_mut().expect("set above");
        if h.part as usize != 0 && h.part != ph.part + 1 {
            self.pending = None;
            self.incomplete += 1;
            return Err(DecodeError {
                what: "SM-SENS reassembly".into(),
                bit: 0,
                kind: DecodeErrorKind::Invalid("part out of order".into()),
            });
        }
        ph.part = h.part;
        if dets.len() + detections.len() > self.max_detections {
            self.pending = None;
            self.incomplete += 1;
            return Err(DecodeError {
                what: "SM-SENS reassembly".into(),
                bit: 0,
                kind: DecodeErrorKind::Invalid(format!(
                    "report exceeds {} detections",
                    self.max_detections
                )),
            });
        }
        dets.extend(detections);
        if h.part + 1 < h.parts {
            return Ok(None);
        }
        let (ph, crossers, dropped, detections) = self.pending.take().expect("set above");
        let report = DetectionReport {
            schema_version: ph.schema_version,
            node_id: ph.node_id,
            sequence: ph.sequence,
            cpi: ph.cpi,
            t: ph.sensor_time_s,
            detections,
            crossers: crossers as usize,
            dropped: dropped as usize,
            geometry: ph.geometry,
            pair: ph.pair,
            operating: ph.operating,
            wall_s: ph.wall_time_s,
        };
        Ok(Some((report, ph.handoff_unix_ns)))
    }
}

/// The SM-SENS content of one RIC indication.
pub fn decode_indication(ind: &RicIndication) -> DResult<(IndicationHeader, IndicationMessage)> {
    Ok((
        IndicationHeader::decode(&ind.header)?,
        IndicationMessage::decode(&ind.message)?,
    ))
}
