//! E2SM-KPM-ActionDefinition formats 1 and 4, with the test conditions
//! format 4 matches UEs by. Formats 2, 3 and 5 are refused by name.

use super::prim::{int_r, int_w, real_r, real_w};
use super::{done, ext_end, meas_list_r, meas_list_w, Dialect, MeasInfo};
use crate::per::{DResult, PerReader, PerWriter};

const U32MAX: u64 = u32::MAX as u64;
/// `maxnoofConditionInfoPerSub`.
pub const MAX_CONDITIONS: u64 = 32768;

/// The `TestCond-Type` alternatives in order; the standard's root holds the
/// first six, FlexRIC's all eleven.
pub const TEST_TYPES: [&str; 11] = [
    "gBR", "aMBR", "isStat", "isCatM", "rSRP", "rSRQ", "ul-rSRP", "cQI", "fiveQI", "qCI", "sNSSAI",
];
const STD_ROOT_TYPES: usize = 6;
/// The `TestCond-Expression` values.
pub const TEST_EXPRESSIONS: [&str; 5] = ["equal", "greaterthan", "lessthan", "contains", "present"];

/// A `TestCond-Value`. `valueBitS` is refused by name.
#[derive(Debug, Clone, PartialEq)]
pub enum TestValue {
    /// valueInt.
    Int(i64),
    /// valueEnum.
    Enum(i64),
    /// valueBool.
    Bool(bool),
    /// valueOctS.
    Octets(Vec<u8>),
    /// valuePrtS.
    Printable(String),
    /// valueReal (an extension alternative in the standard, root in FlexRIC's).
    Real(f64),
}

/// A `TestCondInfo`: which attribute, how compared, to what.
#[derive(Debug, Clone, PartialEq)]
pub struct TestCond {
    /// Index into [`TEST_TYPES`].
    pub test_type: usize,
    /// Index into [`TEST_EXPRESSIONS`], when given.
    pub expression: Option<usize>,
    /// The value compared with, when given.
    pub value: Option<TestValue>,
}

/// A `MatchingUeCondPerSubItem`: a condition, OR-ed with the next when `or`.
#[derive(Debug, Clone, PartialEq)]
pub struct UeCondition {
    /// testCondInfo.
    pub test: TestCond,
    /// logicalOR present (an extension addition in both dialects).
    pub or: bool,
}

/// E2SM-KPM-ActionDefinition-Format1: the measurements and the
/// granularity period. `cellGlobalID` and `distMeasBinRangeInfo` are
/// refused by name (the node has one cell and no distributions).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Format1 {
    /// measInfoList.
    pub measurements: Vec<MeasInfo>,
    /// granulPeriod, ms.
    pub granularity_ms: u32,
}

/// The action definition's format.
#[derive(Debug, Clone, PartialEq)]
pub enum ActionFormat {
    /// Format 1: node-level measurements (report style 1).
    F1(Format1),
    /// Format 4: measurements per UE matching every condition (report style 4).
    F4 {
        /// matchingUeCondList.
        conditions: Vec<UeCondition>,
        /// subscriptionInfo.
        subscription: Format1,
    },
}

/// E2SM-KPM-ActionDefinition.
#[derive(Debug, Clone, PartialEq)]
pub struct ActionDefinition {
    /// ric-Style-Type.
    pub style: i64,
    /// actionDefinition-formats.
    pub format: ActionFormat,
}

const FORMAT_NAMES: [&str; 5] = [
    "actionDefinition-Format1",
    "actionDefinition-Format2",
    "actionDefinition-Format3",
    "actionDefinition-Format4",
    "actionDefinition-Format5",
];

fn format1_w(w: &mut PerWriter, f: &Format1, d: Dialect) {
    w.bit(false);
    w.bit(false); // cellGlobalID
    if d == Dialect::FlexRic {
        w.bit(false); // distMeasBinRangeInfo (root in FlexRIC's)
    }
    meas_list_w(w, &f.measurements);
    w.constrained(f.granularity_ms.max(1) as u64, 1, U32MAX);
}

fn format1_r(r: &mut PerReader, d: Dialect) -> DResult<Format1> {
    let what = "E2SM-KPM-ActionDefinition-Format1";
    let ext = r.bit(what)?;
    if r.bit(what)? {
        return Err(r.unsupported("cellGlobalID", "a cell filter (the node has one cell)"));
    }
    if d == Dialect::FlexRic && r.bit(what)? {
        return Err(r.unsupported("distMeasBinRangeInfo", "distribution bins"));
    }
    let measurements = meas_list_r(r)?;
    let granularity_ms = r.constrained(1, U32MAX, "granulPeriod")? as u32;
    ext_end(r, ext, what)?;
    Ok(Format1 {
        measurements,
        granularity_ms,
    })
}

/// An `ENUMERATED {true, ...}` value: the extension bit only.
fn true_w(w: &mut PerWriter) {
    w.bit(false);
}
fn true_r(r: &mut PerReader, what: &str) -> DResult<()> {
    if r.bit(what)? {
        return Err(r.unsupported(what, "extension value"));
    }
    Ok(())
}

fn test_w(w: &mut PerWriter, t: &TestCond, d: Dialect) {
    w.bit(false);
    w.bit(t.expression.is_some());
    w.bit(t.value.is_some());
    match d {
        Dialect::FlexRic => {
            w.bit(false);
            w.constrained(t.test_type as u64, 0, 10);
            true_w(w);
        }
        Dialect::Standard if t.test_type < STD_ROOT_TYPES => {
            w.bit(false);
            w.constrained(t.test_type as u64, 0, 5);
            true_w(w);
        }
        Dialect::Standard => {
            w.bit(true);
            w.normally_small((t.test_type - STD_ROOT_TYPES) as u64);
            w.open(true_w);
        }
    }
    if let Some(e) = t.expression {
        w.bit(false);
        w.constrained(e as u64, 0, 4);
    }
    if let Some(v) = &t.value {
        let body = |w: &mut PerWriter| match v {
            TestValue::Int(i) | TestValue::Enum(i) => int_w(w, *i),
            TestValue::Bool(b) => w.bit(*b),
            TestValue::Octets(o) => w.unconstrained_octets(o),
            TestValue::Printable(s) => w.unconstrained_octets(s.as_bytes()),
            TestValue::Real(x) => real_w(w, *x),
        };
        let index = match v {
            TestValue::Int(_) => 0,
            TestValue::Enum(_) => 1,
            TestValue::Bool(_) => 2,
            TestValue::Octets(_) => 4,
            TestValue::Printable(_) => 5,
            TestValue::Real(_) => 6,
        };
        match d {
            Dialect::Standard if index == 6 => {
                w.bit(true);
                w.normally_small(0);
                w.open(body);
            }
            Dialect::Standard => {
                w.bit(false);
                w.constrained(index, 0, 5);
                body(w);
            }
            Dialect::FlexRic => {
                w.bit(false);
                w.constrained(index, 0, 6);
                body(w);
            }
        }
    }
}

fn value_body_r(r: &mut PerReader, index: u64) -> DResult<TestValue> {
    Ok(match index {
        0 => TestValue::Int(int_r(r, "valueInt")?),
        1 => TestValue::Enum(int_r(r, "valueEnum")?),
        2 => TestValue::Bool(r.bit("valueBool")?),
        3 => return Err(r.unsupported("valueBitS", "a bit-string test value")),
        4 => TestValue::Octets(r.unconstrained_octets("valueOctS")?.into_owned()),
        5 => {
            let b = r.unconstrained_octets("valuePrtS")?;
            if !b.iter().all(|&c| crate::per::is_printable(c)) {
                return Err(r.invalid("valuePrtS", "not a PrintableString"));
            }
            TestValue::Printable(String::from_utf8_lossy(&b).into_owned())
        }
        _ => TestValue::Real(real_r(r, "valueReal")?),
    })
}

fn test_r(r: &mut PerReader, d: Dialect) -> DResult<TestCond> {
    let ext = r.bit("TestCondInfo")?;
    let has_expr = r.bit("TestCondInfo")?;
    let has_value = r.bit("TestCondInfo")?;
    let alt_ext = r.bit("TestCond-Type")?;
    let test_type = match (d, alt_ext) {
        (Dialect::FlexRic, false) => r.constrained(0, 10, "TestCond-Type")? as usize,
        (Dialect::Standard, false) => r.constrained(0, 5, "TestCond-Type")? as usize,
        (Dialect::Standard, true) => {
            let i = r.normally_small("TestCond-Type")? as usize + STD_ROOT_TYPES;
            if i >= TEST_TYPES.len() {
                return Err(r.unsupported("TestCond-Type", format!("extension alternative {i}")));
            }
            let inner = r.open("TestCond-Type")?;
            let mut ir = PerReader::new(&inner);
            true_r(&mut ir, TEST_TYPES[i])?;
            done(&ir, i, TEST_TYPES[i])?
        }
        (Dialect::FlexRic, true) => {
            return Err(r.unsupported("TestCond-Type", "extension alternative"));
        }
    };
    if !alt_ext {
        true_r(r, TEST_TYPES[test_type])?;
    }
    let expression = if has_expr {
        if r.bit("testExpr")? {
            return Err(r.unsupported("testExpr", "extension value"));
        }
        Some(r.constrained(0, 4, "testExpr")? as usize)
    } else {
        None
    };
    let value = if has_value {
        let v_ext = r.bit("TestCond-Value")?;
        Some(match (d, v_ext) {
            (Dialect::Standard, false) => {
                let i = r.constrained(0, 5, "TestCond-Value")?;
                value_body_r(r, i)?
            }
            (Dialect::FlexRic, false) => {
                let i = r.constrained(0, 6, "TestCond-Value")?;
                value_body_r(r, i)?
            }
            (Dialect::Standard, true) => {
                if r.normally_small("TestCond-Value")? != 0 {
                    return Err(r.unsupported("TestCond-Value", "extension alternative"));
                }
                let inner = r.open("valueReal")?;
                let mut ir = PerReader::new(&inner);
                let v = value_body_r(&mut ir, 6)?;
                done(&ir, v, "valueReal")?
            }
            (Dialect::FlexRic, true) => {
                return Err(r.unsupported("TestCond-Value", "extension alternative"));
            }
        })
    } else {
        None
    };
    ext_end(r, ext, "TestCondInfo")?;
    Ok(TestCond {
        test_type,
        expression,
        value,
    })
}

impl ActionDefinition {
    /// APER encoding in `d`.
    pub fn encode(&self, d: Dialect) -> Vec<u8> {
        let mut w = PerWriter::new();
        w.bit(false);
        int_w(&mut w, self.style);
        let body = |w: &mut PerWriter| match &self.format {
            ActionFormat::F1(f) => format1_w(w, f, d),
            ActionFormat::F4 {
                conditions,
                subscription,
            } => {
                w.bit(false);
                w.constrained(conditions.len() as u64, 1, MAX_CONDITIONS);
                for c in conditions {
                    w.bit(c.or);
                    test_w(w, &c.test, d);
                    if c.or {
                        w.normally_small(0);
                        w.bit(true);
                        w.open(true_w);
                    }
                }
                format1_w(w, subscription, d);
            }
        };
        let index = match self.format {
            ActionFormat::F1(_) => 0,
            ActionFormat::F4 { .. } => 3,
        };
        match d {
            Dialect::FlexRic => {
                w.bit(false);
                w.constrained(index, 0, 4);
                body(&mut w);
            }
            Dialect::Standard if index < 3 => {
                w.bit(false);
                w.constrained(index, 0, 2);
                body(&mut w);
            }
            Dialect::Standard => {
                w.bit(true);
                w.normally_small(index - 3);
                w.open(body);
            }
        }
        w.finish()
    }

    /// Decode untrusted bytes written in `d`.
    pub fn decode(b: &[u8], d: Dialect) -> DResult<ActionDefinition> {
        let mut r = PerReader::new(b);
        let r = &mut r;
        let what = "E2SM-KPM-ActionDefinition";
        let ext = r.bit(what)?;
        let style = int_r(r, "ric-Style-Type")?;
        let alt_ext = r.bit("actionDefinition-formats")?;
        let index = match (d, alt_ext) {
            (Dialect::FlexRic, false) => r.constrained(0, 4, "actionDefinition-formats")?,
            (Dialect::Standard, false) => r.constrained(0, 2, "actionDefinition-formats")?,
            (Dialect::Standard, true) => r.normally_small("actionDefinition-formats")? + 3,
            (Dialect::FlexRic, true) => {
                return Err(r.unsupported("actionDefinition-formats", "extension alternative"));
            }
        };
        if index != 0 && index != 3 {
            let name = FORMAT_NAMES
                .get(index as usize)
                .copied()
                .unwrap_or("actionDefinition-formats");
            return Err(r.unsupported(name, "an action definition format other than 1 and 4"));
        }
        let parse = |r: &mut PerReader| -> DResult<ActionFormat> {
            if index == 0 {
                return Ok(ActionFormat::F1(format1_r(r, d)?));
            }
            let f_ext = r.bit("E2SM-KPM-ActionDefinition-Format4")?;
            let n = r.constrained(1, MAX_CONDITIONS, "matchingUeCondList")? as usize;
            if n > r.remaining_bits() {
                return Err(r.invalid(
                    "matchingUeCondList",
                    format!("{n} items claimed, fewer bits left"),
                ));
            }
            let mut conditions = Vec::with_capacity(n);
            for _ in 0..n {
                let i_ext = r.bit("MatchingUeCondPerSubItem")?;
                let test = test_r(r, d)?;
                let mut or = false;
                if i_ext {
                    let adds = r.extension_additions("MatchingUeCondPerSubItem")?;
                    if adds.iter().skip(1).any(Option::is_some) {
                        return Err(
                            r.unsupported("MatchingUeCondPerSubItem", "extension additions")
                        );
                    }
                    if let Some(Some(o)) = adds.first() {
                        let mut ir = PerReader::new(o);
                        true_r(&mut ir, "logicalOR")?;
                        or = true;
                    }
                }
                conditions.push(UeCondition { test, or });
            }
            let subscription = format1_r(r, d)?;
            ext_end(r, f_ext, "E2SM-KPM-ActionDefinition-Format4")?;
            Ok(ActionFormat::F4 {
                conditions,
                subscription,
            })
        };
        let format = if alt_ext {
            let inner = r.open("actionDefinition-Format4")?;
            let mut ir = PerReader::new(&inner);
            let f = parse(&mut ir)?;
            done(&ir, f, "actionDefinition-Format4")?
        } else {
            parse(r)?
        };
        ext_end(r, ext, what)?;
        done(r, ActionDefinition { style, format }, what)
    }

    /// Decode in whichever dialect reads the bytes whole, the standard
    /// first; the error is the standard's when neither does.
    pub fn decode_any(b: &[u8]) -> DResult<(ActionDefinition, Dialect)> {
        let std = ActionDefinition::decode(b, Dialect::Standard);
        match std {
            Ok(a) => Ok((a, Dialect::Standard)),
            Err(e) => ActionDefinition::decode(b, Dialect::FlexRic)
                .map(|a| (a, Dialect::FlexRic))
                .map_err(|_| e),
        }
    }

    /// The Format1 that says what to measure (format 4's subscription info).
    pub fn subscription(&self) -> &Format1 {
        match &self.format {
            ActionFormat::F1(f) => f,
            ActionFormat::F4 { subscription, .. } => subscription,
        }
    }
}
