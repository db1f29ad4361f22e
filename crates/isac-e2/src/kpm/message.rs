//! E2SM-KPM-IndicationMessage formats 1 (node-level) and 3 (per UE).

use super::prim::{count_r, count_w, real_r, real_w};
use super::{done, ext_end, meas_list_r, meas_list_w, Dialect, GnbUeId, MeasInfo};
use super::{MAX_LABEL_INFO, MAX_MEAS_INFO};
use crate::per::{DResult, PerReader, PerWriter};

const U32MAX: u64 = u32::MAX as u64;

/// A `MeasurementRecordItem`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Record {
    /// integer (0..=2^32-1).
    Integer(u32),
    /// real.
    Real(f64),
    /// noValue.
    NoValue,
}

/// A `MeasurementDataItem`: one value per measurement of the info list.
#[derive(Debug, Clone, PartialEq)]
pub struct DataItem {
    /// measRecord.
    pub record: Vec<Record>,
    /// incompleteFlag present.
    pub incomplete: bool,
}

/// E2SM-KPM-IndicationMessage-Format1.
#[derive(Debug, Clone, PartialEq)]
pub struct Format1 {
    /// measData: one item per granularity period.
    pub data: Vec<DataItem>,
    /// measInfoList: what each record position measures, when sent.
    pub info: Option<Vec<MeasInfo>>,
    /// granulPeriod, ms, when sent.
    pub granularity_ms: Option<u32>,
}

/// E2SM-KPM-IndicationMessage.
#[derive(Debug, Clone, PartialEq)]
pub enum IndicationMessage {
    /// Format 1 (report style 1).
    F1(Format1),
    /// Format 3 (report styles 4 and 5): one report per UE.
    F3(Vec<(GnbUeId, Format1)>),
}

fn format1_w(w: &mut PerWriter, f: &Format1) {
    w.bit(false);
    w.bit(f.info.is_some());
    w.bit(f.granularity_ms.is_some());
    count_w(w, f.data.len(), 1, MAX_MEAS_INFO);
    for d in &f.data {
        w.bit(false);
        w.bit(d.incomplete);
        count_w(w, d.record.len(), 1, MAX_LABEL_INFO);
        for rec in &d.record {
            w.bit(false);
            match rec {
                Record::Integer(v) => {
                    w.constrained(0, 0, 2);
                    w.constrained(*v as u64, 0, U32MAX);
                }
                Record::Real(x) => {
                    w.constrained(1, 0, 2);
                    real_w(w, *x);
                }
                Record::NoValue => w.constrained(2, 0, 2),
            }
        }
        if d.incomplete {
            w.bit(false);
        }
    }
    if let Some(info) = &f.info {
        meas_list_w(w, info);
    }
    if let Some(g) = f.granularity_ms {
        w.constrained(g.max(1) as u64, 1, U32MAX);
    }
}

fn format1_r(r: &mut PerReader) -> DResult<Format1> {
    let what = "E2SM-KPM-IndicationMessage-Format1";
    let ext = r.bit(what)?;
    let has_info = r.bit(what)?;
    let has_gp = r.bit(what)?;
    let n = count_r(r, 1, MAX_MEAS_INFO, "measData")?;
    let mut data = Vec::with_capacity(n);
    for _ in 0..n {
        let d_ext = r.bit("MeasurementDataItem")?;
        let has_flag = r.bit("MeasurementDataItem")?;
        let m = count_r(r, 1, MAX_LABEL_INFO, "measRecord")?;
        let mut record = Vec::with_capacity(m);
        for _ in 0..m {
            if r.bit("MeasurementRecordItem")? {
                return Err(r.unsupported("MeasurementRecordItem", "extension alternative"));
            }
            record.push(match r.constrained(0, 2, "MeasurementRecordItem")? {
                0 => Record::Integer(r.constrained(0, U32MAX, "integer")? as u32),
                1 => Record::Real(real_r(r, "real")?),
                2 => Record::NoValue,
                k => return Err(r.invalid("MeasurementRecordItem", format!("index {k}"))),
            });
        }
        if has_flag && r.bit("incompleteFlag")? {
            return Err(r.unsupported("incompleteFlag", "extension value"));
        }
        ext_end(r, d_ext, "MeasurementDataItem")?;
        data.push(DataItem {
            record,
            incomplete: has_flag,
        });
    }
    let info = if has_info {
        Some(meas_list_r(r)?)
    } else {
        None
    };
    let granularity_ms = if has_gp {
        Some(r.constrained(1, U32MAX, "granulPeriod")? as u32)
    } else {
        None
    };
    ext_end(r, ext, what)?;
    Ok(Format1 {
        data,
        info,
        granularity_ms,
    })
}

fn format3_w(w: &mut PerWriter, reports: &[(GnbUeId, Format1)]) {
    w.bit(false);
    count_w(w, reports.len(), 1, MAX_MEAS_INFO);
    for (ue, f) in reports {
        w.bit(false);
        ue.encode(w);
        format1_w(w, f);
    }
}

fn format3_r(r: &mut PerReader) -> DResult<Vec<(GnbUeId, Format1)>> {
    let what = "E2SM-KPM-IndicationMessage-Format3";
    let ext = r.bit(what)?;
    let n = count_r(r, 1, MAX_MEAS_INFO, "ueMeasReportList")?;
    let mut v = Vec::with_capacity(n);
    for _ in 0..n {
        let i_ext = r.bit("UEMeasurementReportItem")?;
        let ue = GnbUeId::decode(r)?;
        let f = format1_r(r)?;
        ext_end(r, i_ext, "UEMeasurementReportItem")?;
        v.push((ue, f));
    }
    ext_end(r, ext, what)?;
    Ok(v)
}

impl IndicationMessage {
    /// APER encoding in `d` (they differ for format 3 only).
    pub fn encode(&self, d: Dialect) -> Vec<u8> {
        let mut w = PerWriter::new();
        w.bit(false);
        match (self, d) {
            (IndicationMessage::F1(f), Dialect::Standard) => {
                w.bit(false);
                w.constrained(0, 0, 1);
                format1_w(&mut w, f);
            }
            (IndicationMessage::F1(f), Dialect::FlexRic) => {
                w.bit(false);
                w.constrained(0, 0, 2);
                format1_w(&mut w, f);
            }
            (IndicationMessage::F3(v), Dialect::Standard) => {
                w.bit(true);
                w.normally_small(0);
                w.open(|w| format3_w(w, v));
            }
            (IndicationMessage::F3(v), Dialect::FlexRic) => {
                w.bit(false);
                w.constrained(2, 0, 2);
                format3_w(&mut w, v);
            }
        }
        w.finish()
    }

    /// Decode untrusted bytes written in `d`.
    pub fn decode(b: &[u8], d: Dialect) -> DResult<IndicationMessage> {
        let mut r = PerReader::new(b);
        let r = &mut r;
        let what = "E2SM-KPM-IndicationMessage";
        let ext = r.bit(what)?;
        let alt_ext = r.bit("indicationMessage-formats")?;
        let index = match (d, alt_ext) {
            (Dialect::Standard, false) => r.constrained(0, 1, "indicationMessage-formats")?,
            (Dialect::FlexRic, false) => r.constrained(0, 2, "indicationMessage-formats")?,
            (Dialect::Standard, true) => r.normally_small("indicationMessage-formats")? + 2,
            (Dialect::FlexRic, true) => {
                return Err(r.unsupported("indicationMessage-formats", "extension alternative"));
            }
        };
        let m = match index {
            0 => IndicationMessage::F1(format1_r(r)?),
            1 => {
                return Err(r.unsupported(
                    "indicationMessage-Format2",
                    "a message format other than 1 and 3",
                ));
            }
            2 if alt_ext => {
                let inner = r.open("indicationMessage-Format3")?;
                let mut ir = PerReader::new(&inner);
                let v = format3_r(&mut ir)?;
                IndicationMessage::F3(done(&ir, v, "indicationMessage-Format3")?)
            }
            2 => IndicationMessage::F3(format3_r(r)?),
            k => {
                return Err(r.unsupported(
                    "indicationMessage-formats",
                    format!("extension alternative {k}"),
                ))
            }
        };
        ext_end(r, ext, what)?;
        done(r, m, what)
    }

    /// Decode in whichever dialect reads the bytes whole, the standard first.
    pub fn decode_any(b: &[u8]) -> DResult<(IndicationMessage, Dialect)> {
        match IndicationMessage::decode(b, Dialect::Standard) {
            Ok(m) => Ok((m, Dialect::Standard)),
            Err(e) => IndicationMessage::decode(b, Dialect::FlexRic)
                .map(|m| (m, Dialect::FlexRic))
                .map_err(|_| e),
        }
    }
}
