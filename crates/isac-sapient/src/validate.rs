//! The fusion node's ICD checks (facts file sections 2-10): the schema (no
//! unknown fields, no unknown enum numbers), mandatory fields and oneofs, ID
//! formats, the DSTL test harness's extra rules (no zero enums where it
//! forbids them, exact icd_version, confidences in 0..1, non-zero Duration
//! values and ENU rates, concurrent_tasks present, LocationType pairing), and
//! the per-node order rules (registration first and accepted, node_id
//! constant, status NEW before UNCHANGED, report ids monotonic, timestamps not
//! going backwards).

use crate::ids::{is_strict_ulid, is_strict_uuid_v4};
use crate::mapping::ICD_VERSION;
use crate::proto::{
    self, detection_report, location_or_range_bearing, registration, sapient_message::Content,
    status_report, Location, LocationOrRangeBearing, RangeBearing, RangeBearingCone, Registration,
    SapientMessage,
};
use prost_reflect::{DescriptorPool, DynamicMessage, Kind, MessageDescriptor, Value};
use std::sync::OnceLock;

/// The full name of the envelope in the descriptor pool.
pub const ENVELOPE: &str = "sapient_msg.bsi_flex_335_v2_0.SapientMessage";

/// The package of the ICD version the node speaks.
const V2_PACKAGE: &str = "sapient_msg.bsi_flex_335_v2_0";

/// The v2.0 descriptor pool, from sapient-rs's compiled descriptor set: the
/// v2.0 files and the well-known types they use, chosen and trimmed on the
/// wire ([`v2_files`]) and decoded once, so building it is a small part of a
/// short run's set-up.
pub fn pool() -> &'static DescriptorPool {
    static POOL: OnceLock<DescriptorPool> = OnceLock::new();
    POOL.get_or_init(|| {
        build_pool(sapient_rs::FILE_DESCRIPTOR_SET_BYTES)
            .expect("sapient-rs ships a valid descriptor set")
    })
}

/// The file of the SAPIENT field options (`is_mandatory` and the like).
/// Neither the schema walk nor the JSON reads an option, so the file, and
/// `google/protobuf/descriptor.proto`, which only it imports, stay out.
const OPTIONS_FILE: &str = "sapient_msg/proto_options.proto";

/// A protobuf varint at `b[*at..]`, advancing `at`.
fn varint(b: &[u8], at: &mut usize) -> Result<u64, String> {
    let mut v = 0u64;
    for shift in (0..64).step_by(7) {
        let byte = *b
            .get(*at)
            .ok_or_else(|| format!("descriptor set: varint runs past byte {at}"))?;
        *at += 1;
        v |= u64::from(byte & 0x7f) << shift;
        if byte & 0x80 == 0 {
            return Ok(v);
        }
    }
    Err(format!("descriptor set: varint too long at byte {at}"))
}

/// One top-level field of an encoded message: its number, and its whole
/// encoding (key included) and its payload as byte ranges of the message.
struct WireField {
    number: u64,
    wire: u64,
    whole: std::ops::Range<usize>,
    payload: std::ops::Range<usize>,
}

/// The top-level fields of the encoded message `b` (`what` names it in errors).
fn wire_fields(b: &[u8], what: &str) -> Result<Vec<WireField>, String> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let start = i;
        let key = varint(b, &mut i)?;
        let len = match key & 7 {
            0 => {
                varint(b, &mut i)?;
                0
            }
            1 => 8,
            2 => varint(b, &mut i)? as usize,
            5 => 4,
            w => return Err(format!("descriptor set: wire type {w} in {what}")),
        };
        let end = i
            .checked_add(len)
            .filter(|&e| e <= b.len())
            .ok_or_else(|| {
                format!(
                    "descriptor set: a field of {what} runs past byte {}",
                    b.len()
                )
            })?;
        out.push(WireField {
            number: key >> 3,
            wire: key & 7,
            whole: start..end,
            payload: i..end,
        });
        i = end;
    }
    Ok(out)
}

/// A string field's text.
fn wire_str<'a>(b: &'a [u8], f: &WireField) -> Result<&'a str, String> {
    std::str::from_utf8(&b[f.payload.clone()]).map_err(|_| {
        format!(
            "descriptor set: a name at byte {} is not UTF-8",
            f.payload.start
        )
    })
}

/// The `FileDescriptorSet` `set` cut to the files of `package` and what they
/// import, [`OPTIONS_FILE`] left out (and dropped from each file's imports),
/// each file's `source_code_info` (field 9 of `FileDescriptorProto`) cut:
/// all on the wire, so nothing left out is ever parsed.
fn v2_files(set: &[u8], package: &str) -> Result<Vec<u8>, String> {
    // FileDescriptorSet.file = 1; FileDescriptorProto: name = 1,
    // package = 2, dependency = 3.
    let mut files = Vec::new();
    for f in wire_fields(set, "the set")? {
        if f.number != 1 || f.wire != 2 {
            return Err(format!(
                "descriptor set: field {} (wire type {}) at byte {} where a file was expected",
                f.number, f.wire, f.whole.start
            ));
        }
        let bytes = &set[f.payload];
        let fields = wire_fields(bytes, "a file")?;
        let (mut name, mut pkg, mut deps) = ("", "", Vec::new());
        for g in &fields {
            match g.number {
                1 => name = wire_str(bytes, g)?,
                2 => pkg = wire_str(bytes, g)?,
                3 => deps.push(wire_str(bytes, g)?),
                _ => {}
            }
        }
        files.push((name, pkg, deps, bytes, fields));
    }
    let mut wanted: Vec<&str> = files
        .iter()
        .filter(|f| f.1 == package)
        .map(|f| f.0)
        .collect();
    let mut keep = std::collections::BTreeSet::new();
    while let Some(name) = wanted.pop() {
        if name == OPTIONS_FILE || !keep.insert(name) {
            continue;
        }
        let f = files
            .iter()
            .find(|f| f.0 == name)
            .ok_or_else(|| format!("descriptor set: import {name} is not in it"))?;
        wanted.extend(f.2.iter().copied());
    }
    let mut out = Vec::with_capacity(set.len() / 4);
    for (name, _, _, bytes, fields) in &files {
        if !keep.contains(name) {
            continue;
        }
        let mut kept = Vec::with_capacity(bytes.len());
        for g in fields {
            let dropped_import = g.number == 3 && wire_str(bytes, g)? == OPTIONS_FILE;
            if g.number != 9 && !dropped_import {
                kept.extend_from_slice(&bytes[g.whole.clone()]);
            }
        }
        prost::encoding::encode_key(1, prost::encoding::WireType::LengthDelimited, &mut out);
        prost::encoding::encode_varint(kept.len() as u64, &mut out);
        out.extend_from_slice(&kept);
    }
    Ok(out)
}

/// The pool of [`v2_files`] of the descriptor set `bytes`.
fn build_pool(bytes: &[u8]) -> Result<DescriptorPool, String> {
    DescriptorPool::decode(v2_files(bytes, V2_PACKAGE)?.as_slice()).map_err(|e| e.to_string())
}

/// The envelope's descriptor.
pub fn envelope_descriptor() -> MessageDescriptor {
    pool()
        .get_message_by_name(ENVELOPE)
        .expect("SapientMessage in the pool")
}

/// Decode a payload dynamically (for JSON and the schema walk).
pub fn dynamic(payload: &[u8]) -> Result<DynamicMessage, prost::DecodeError> {
    DynamicMessage::decode(envelope_descriptor(), payload)
}

/// Schema checks on the raw payload: unknown fields (Apex
/// `no_unknown_fields`) and unknown enum numbers (`no_unknown_enum_values`).
pub fn check_schema(payload: &[u8]) -> Vec<String> {
    check_decoded(&dynamic(payload))
}

/// [`check_schema`] of a payload already decoded by [`dynamic`] (a caller
/// that also wants the decoded message, for JSON, decodes once).
pub fn check_decoded(decoded: &Result<DynamicMessage, prost::DecodeError>) -> Vec<String> {
    let mut errs = Vec::new();
    match decoded {
        Ok(m) => walk(m, "", &mut errs),
        Err(e) => errs.push(format!("payload: does not decode: {e}")),
    }
    errs
}

fn walk(m: &DynamicMessage, path: &str, errs: &mut Vec<String>) {
    for u in m.unknown_fields() {
        errs.push(format!(
            "{}: unknown field number {} (not in the v2.0 schema)",
            if path.is_empty() { "<root>" } else { path },
            u.number()
        ));
    }
    for (fd, v) in m.fields() {
        let p = if path.is_empty() {
            fd.name().to_string()
        } else {
            format!("{path}.{}", fd.name())
        };
        let check = |v: &Value, p: &str, errs: &mut Vec<String>| match (v, fd.kind()) {
            (Value::EnumNumber(n), Kind::Enum(ed)) if ed.get_value(*n).is_none() => {
                errs.push(format!("{p}: unknown enum value {n} for {}", ed.name()))
            }
            (Value::Message(sub), _) => walk(sub, p, errs),
            _ => {}
        };
        match v {
            Value::List(items) => {
                for (i, it) in items.iter().enumerate() {
                    check(it, &format!("{p}[{i}]"), errs);
                }
            }
            other => check(other, &p, errs),
        }
    }
}

/// The content's type name as in the oneof (`registration`, ...).
pub fn content_name(c: &Content) -> &'static str {
    match c {
        Content::Registration(_) => "registration",
        Content::RegistrationAck(_) => "registration_ack",
        Content::StatusReport(_) => "status_report",
        Content::DetectionReport(_) => "detection_report",
        Content::Task(_) => "task",
        Content::TaskAck(_) => "task_ack",
        Content::Alert(_) => "alert",
        Content::AlertAck(_) => "alert_ack",
        Content::Error(_) => "error",
    }
}

#[derive(Default)]
struct V {
    errs: Vec<String>,
}

impl V {
    fn err(&mut self, path: &str, msg: impl std::fmt::Display) {
        self.errs.push(format!("{path}: {msg}"));
    }
    fn req<'a, T>(&mut self, path: &str, o: &'a Option<T>) -> Option<&'a T> {
        if o.is_none() {
            self.err(path, "mandatory field missing");
        }
        o.as_ref()
    }
    fn req_str(&mut self, path: &str, o: &Option<String>) {
        match o {
            None => self.err(path, "mandatory field missing"),
            Some(s) if s.is_empty() => self.err(path, "mandatory field is empty"),
            _ => {}
        }
    }
    /// A mandatory enum that must not be 0.
    fn enum_nz(&mut self, path: &str, o: Option<i32>) {
        match o {
            None => self.err(path, "mandatory field missing"),
            Some(0) => self.err(path, "enum must not be 0 (UNSPECIFIED)"),
            _ => {}
        }
    }
    /// An optional enum that, if present, must not be 0.
    fn enum_opt_nz(&mut self, path: &str, o: Option<i32>) {
        if o == Some(0) {
            self.err(path, "enum must not be 0 (UNSPECIFIED)");
        }
    }
    fn ulid(&mut self, path: &str, o: &Option<String>, mandatory: bool) {
        match o {
            None if mandatory => self.err(path, "mandatory ULID missing"),
            Some(s) if !is_strict_ulid(s) => {
                self.err(path, format!("{s:?} is not an upper-case ULID"))
            }
            _ => {}
        }
    }
    fn uuid(&mut self, path: &str, o: Option<&String>, mandatory: bool) {
        match o {
            None if mandatory => self.err(path, "mandatory UUID missing"),
            Some(s) if !is_strict_uuid_v4(s) => {
                self.err(path, format!("{s:?} is not a lower-case UUID v4"))
            }
            _ => {}
        }
    }
    fn confidence(&mut self, path: &str, c: Option<f32>) {
        if let Some(c) = c {
            if !(0.0..=1.0).contains(&c) {
                self.err(path, format!("confidence {c} outside 0..1"));
            }
        }
    }
    fn nonempty<T>(&mut self, path: &str, v: &[T]) {
        if v.is_empty() {
            self.err(path, "mandatory repeated field has no element");
        }
    }
    fn duration(&mut self, path: &str, d: Option<&registration::Duration>) {
        let Some(d) = d else { return };
        self.enum_nz(&format!("{path}.units"), d.units);
        match d.value {
            None => self.err(&format!("{path}.value"), "mandatory field missing"),
            Some(v) if v == 0.0 || !v.is_finite() => self.err(
                &format!("{path}.value"),
                format!("{v} is not a positive duration"),
            ),
            _ => {}
        }
    }
    fn location_type(&mut self, path: &str, lt: Option<&registration::LocationType>) {
        use registration::location_type::{CoordinatesOneof as C, DatumOneof as D};
        let Some(lt) = lt else { return };
        match (&lt.coordinates_oneof, &lt.datum_oneof) {
            (None, _) => self.err(
                &format!("{path}.coordinates_oneof"),
                "mandatory oneof unset",
            ),
            (_, None) => self.err(&format!("{path}.datum_oneof"), "mandatory oneof unset"),
            (Some(C::LocationUnits(u)), Some(D::LocationDatum(d))) => {
                self.enum_nz(&format!("{path}.location_units"), Some(*u));
                self.enum_nz(&format!("{path}.location_datum"), Some(*d));
                if *u == proto::LocationCoordinateSystem::UtmM as i32
                    && lt.zone.as_deref().unwrap_or("").is_empty()
                {
                    self.err(&format!("{path}.zone"), "UTM units need a zone");
                }
            }
            (Some(C::RangeBearingUnits(u)), Some(D::RangeBearingDatum(d))) => {
                self.enum_nz(&format!("{path}.range_bearing_units"), Some(*u));
                self.enum_nz(&format!("{path}.range_bearing_datum"), Some(*d));
            }
            _ => self.err(path, "units and datum are from different families"),
        }
    }
    fn location(&mut self, path: &str, l: &Location) {
        self.req(&format!("{path}.x"), &l.x);
        self.req(&format!("{path}.y"), &l.y);
        self.enum_nz(&format!("{path}.coordinate_system"), l.coordinate_system);
        self.enum_nz(&format!("{path}.datum"), l.datum);
        if l.coordinate_system == Some(proto::LocationCoordinateSystem::LatLngDegM as i32) {
            if let (Some(x), Some(y)) = (l.x, l.y) {
                if !(-180.0..=180.0).contains(&x) || !(-90.0..=90.0).contains(&y) {
                    self.err(path, format!("lon {x} / lat {y} out of range"));
                }
            }
        }
    }
    fn range_bearing(&mut self, path: &str, r: &RangeBearing) {
        self.enum_nz(&format!("{path}.coordinate_system"), r.coordinate_system);
        self.enum_nz(&format!("{path}.datum"), r.datum);
        if let Some(rg) = r.range {
            if rg < 0.0 || !rg.is_finite() {
                self.err(&format!("{path}.range"), format!("{rg} is not a range"));
            }
        }
    }
    fn cone(&mut self, path: &str, r: &RangeBearingCone) {
        self.enum_nz(&format!("{path}.coordinate_system"), r.coordinate_system);
        self.enum_nz(&format!("{path}.datum"), r.datum);
    }
    fn lorb(&mut self, path: &str, l: &LocationOrRangeBearing) {
        match &l.fov_oneof {
            None => self.err(&format!("{path}.fov_oneof"), "mandatory oneof unset"),
            Some(location_or_range_bearing::FovOneof::RangeBearing(c)) => {
                self.cone(&format!("{path}.range_bearing"), c)
            }
            Some(location_or_range_bearing::FovOneof::LocationList(ll)) => {
                self.nonempty(&format!("{path}.location_list.locations"), &ll.locations);
                for (i, l) in ll.locations.iter().enumerate() {
                    self.location(&format!("{path}.location_list.locations[{i}]"), l);
                }
            }
        }
    }
}

/// Stateless ICD checks of one decoded message (schema checks aside).
pub fn check_message(msg: &SapientMessage) -> Vec<String> {
    let mut v = V::default();
    match &msg.timestamp {
        None => v.err("timestamp", "mandatory field missing"),
        Some(t) if !(0..1_000_000_000).contains(&t.nanos) || t.seconds < 0 => v.err(
            "timestamp",
            format!("invalid timestamp {}s {}ns", t.seconds, t.nanos),
        ),
        _ => {}
    }
    v.uuid("node_id", msg.node_id.as_ref(), true);
    v.uuid("destination_id", msg.destination_id.as_ref(), false);
    match &msg.content {
        None => v.err("content", "mandatory oneof unset"),
        Some(Content::Registration(r)) => check_registration(&mut v, r),
        Some(Content::StatusReport(s)) => check_status(&mut v, s),
        Some(Content::DetectionReport(d)) => check_detection(&mut v, d),
        Some(Content::Alert(a)) => {
            v.ulid("alert.alert_id", &a.alert_id, true);
            v.ulid("alert.region_id", &a.region_id, false);
            v.confidence("alert.confidence", a.confidence);
        }
        Some(Content::TaskAck(t)) => {
            v.ulid("task_ack.task_id", &t.task_id, true);
            v.enum_nz("task_ack.task_status", t.task_status);
        }
        Some(Content::Error(e)) => {
            v.req("error.packet", &e.packet);
            v.nonempty("error.error_message", &e.error_message);
        }
        Some(c @ (Content::RegistrationAck(_) | Content::Task(_) | Content::AlertAck(_))) => v.err(
            "content",
            format!(
                "{} flows from a fusion node to an edge node, not the other way",
                content_name(c)
            ),
        ),
    }
    v.errs
}

fn check_registration(v: &mut V, r: &Registration) {
    let p = "registration";
    v.nonempty(&format!("{p}.node_definition"), &r.node_definition);
    for (i, nd) in r.node_definition.iter().enumerate() {
        v.enum_nz(&format!("{p}.node_definition[{i}].node_type"), nd.node_type);
    }
    match &r.icd_version {
        None => v.err(&format!("{p}.icd_version"), "mandatory field missing"),
        Some(s) if s != ICD_VERSION => v.err(
            &format!("{p}.icd_version"),
            format!("{s:?} is not {ICD_VERSION:?}"),
        ),
        _ => {}
    }
    v.nonempty(&format!("{p}.capabilities"), &r.capabilities);
    for (i, c) in r.capabilities.iter().enumerate() {
        v.req_str(&format!("{p}.capabilities[{i}].category"), &c.category);
        v.req_str(&format!("{p}.capabilities[{i}].type"), &c.r#type);
    }
    if let Some(sd) = v.req(&format!("{p}.status_definition"), &r.status_definition) {
        let q = format!("{p}.status_definition");
        let iv = v.req(&format!("{q}.status_interval"), &sd.status_interval);
        v.duration(&format!("{q}.status_interval"), iv);
        if let Some(ld) = &sd.location_definition {
            if matches!(
                ld.coordinates_oneof,
                Some(registration::location_type::CoordinatesOneof::RangeBearingUnits(_))
            ) {
                v.err(
                    &format!("{q}.location_definition"),
                    "must be in location units, not range-bearing",
                );
            }
        }
        v.location_type(
            &format!("{q}.location_definition"),
            sd.location_definition.as_ref(),
        );
        v.location_type(
            &format!("{q}.coverage_definition"),
            sd.coverage_definition.as_ref(),
        );
        v.location_type(
            &format!("{q}.obscuration_definition"),
            sd.obscuration_definition.as_ref(),
        );
        v.location_type(
            &format!("{q}.field_of_view_definition"),
            sd.field_of_view_definition.as_ref(),
        );
        for (i, s) in sd.status_report.iter().enumerate() {
            v.enum_nz(&format!("{q}.status_report[{i}].category"), s.category);
            v.req_str(&format!("{q}.status_report[{i}].type"), &s.r#type);
        }
    }
    v.nonempty(&format!("{p}.mode_definition"), &r.mode_definition);
    for (i, m) in r.mode_definition.iter().enumerate() {
        let q = format!("{p}.mode_definition[{i}]");
        v.req_str(&format!("{q}.mode_name"), &m.mode_name);
        v.enum_nz(&format!("{q}.mode_type"), m.mode_type);
        let st = v.req(&format!("{q}.settle_time"), &m.settle_time);
        v.duration(&format!("{q}.settle_time"), st);
        v.duration(&format!("{q}.maximum_latency"), m.maximum_latency.as_ref());
        v.duration(&format!("{q}.duration"), m.duration.as_ref());
        v.enum_opt_nz(&format!("{q}.scan_type"), m.scan_type);
        v.enum_opt_nz(&format!("{q}.tracking_type"), m.tracking_type);
        for (j, mp) in m.mode_parameter.iter().enumerate() {
            v.req_str(&format!("{q}.mode_parameter[{j}].type"), &mp.r#type);
            v.req_str(&format!("{q}.mode_parameter[{j}].value"), &mp.value);
        }
        for (j, dd) in m.detection_definition.iter().enumerate() {
            let d = format!("{q}.detection_definition[{j}]");
            let lt = v.req(&format!("{d}.location_type"), &dd.location_type);
            v.location_type(&format!("{d}.location_type"), lt);
            for (k, dr) in dd.detection_report.iter().enumerate() {
                v.enum_nz(&format!("{d}.detection_report[{k}].category"), dr.category);
                v.req_str(&format!("{d}.detection_report[{k}].type"), &dr.r#type);
                v.req_str(&format!("{d}.detection_report[{k}].units"), &dr.units);
            }
            for (k, pv) in dd.detection_performance.iter().enumerate() {
                v.req_str(&format!("{d}.detection_performance[{k}].type"), &pv.r#type);
                v.req_str(&format!("{d}.detection_performance[{k}].units"), &pv.units);
                v.req_str(
                    &format!("{d}.detection_performance[{k}].unit_value"),
                    &pv.unit_value,
                );
            }
            if let Some(vt) = &dd.velocity_type {
                use registration::velocity_type::{DatumOneof, VelocityUnitsOneof};
                match &vt.velocity_units_oneof {
                    None => v.err(
                        &format!("{d}.velocity_type.velocity_units_oneof"),
                        "mandatory oneof unset",
                    ),
                    Some(VelocityUnitsOneof::EnuVelocityUnits(u)) => v.enum_nz(
                        &format!("{d}.velocity_type.enu_velocity_units.east_north_rate_units"),
                        u.east_north_rate_units,
                    ),
                }
                match &vt.datum_oneof {
                    None => v.err(
                        &format!("{d}.velocity_type.datum_oneof"),
                        "mandatory oneof unset",
                    ),
                    Some(DatumOneof::LocationDatum(x)) | Some(DatumOneof::RangeBearingDatum(x)) => {
                        v.enum_nz(&format!("{d}.velocity_type.datum"), Some(*x))
                    }
                }
            }
        }
        if let Some(t) = v.req(&format!("{q}.task"), &m.task) {
            v.req(&format!("{q}.task.concurrent_tasks"), &t.concurrent_tasks);
            if let Some(rd) = v.req(&format!("{q}.task.region_definition"), &t.region_definition) {
                let r = format!("{q}.task.region_definition");
                v.nonempty(&format!("{r}.region_type"), &rd.region_type);
                for (k, rt) in rd.region_type.iter().enumerate() {
                    v.enum_nz(&format!("{r}.region_type[{k}]"), Some(*rt));
                }
                v.duration(&format!("{r}.settle_time"), rd.settle_time.as_ref());
                v.nonempty(&format!("{r}.region_area"), &rd.region_area);
                for (k, ra) in rd.region_area.iter().enumerate() {
                    v.location_type(&format!("{r}.region_area[{k}]"), Some(ra));
                }
            }
            for (k, c) in t.command.iter().enumerate() {
                let cq = format!("{q}.task.command[{k}]");
                v.req_str(&format!("{cq}.units"), &c.units);
                let ct = v.req(&format!("{cq}.completion_time"), &c.completion_time);
                v.duration(&format!("{cq}.completion_time"), ct);
                v.enum_nz(&format!("{cq}.type"), c.r#type);
            }
        }
    }
    for (i, d) in r.dependent_nodes.iter().enumerate() {
        v.uuid(&format!("{p}.dependent_nodes[{i}]"), Some(d), true);
    }
    for (i, l) in r.reporting_region.iter().enumerate() {
        v.lorb(&format!("{p}.reporting_region[{i}]"), l);
    }
    v.nonempty(&format!("{p}.config_data"), &r.config_data);
    fn config(v: &mut V, path: &str, c: &registration::ConfigurationData) {
        if c.manufacturer.is_empty() {
            v.err(&format!("{path}.manufacturer"), "mandatory field is empty");
        }
        if c.model.is_empty() {
            v.err(&format!("{path}.model"), "mandatory field is empty");
        }
        for (i, s) in c.sub_components.iter().enumerate() {
            config(v, &format!("{path}.sub_components[{i}]"), s);
        }
    }
    for (i, c) in r.config_data.iter().enumerate() {
        config(v, &format!("{p}.config_data[{i}]"), c);
    }
}

fn check_status(v: &mut V, s: &proto::StatusReport) {
    let p = "status_report";
    v.ulid(&format!("{p}.report_id"), &s.report_id, true);
    v.enum_nz(&format!("{p}.system"), s.system);
    if s.system == Some(4) {
        v.err(&format!("{p}.system"), "value 4 (TAMPER) is reserved");
    }
    v.enum_nz(&format!("{p}.info"), s.info);
    v.ulid(&format!("{p}.active_task_id"), &s.active_task_id, false);
    v.req_str(&format!("{p}.mode"), &s.mode);
    if let Some(pw) = &s.power {
        if let Some(l) = pw.level {
            if !(0..=100).contains(&l) {
                v.err(&format!("{p}.power.level"), format!("{l} outside 0..100"));
            }
        }
    }
    if let Some(l) = &s.node_location {
        v.location(&format!("{p}.node_location"), l);
    }
    if let Some(f) = &s.field_of_view {
        v.lorb(&format!("{p}.field_of_view"), f);
    }
    for (i, o) in s.obscuration.iter().enumerate() {
        v.lorb(&format!("{p}.obscuration[{i}]"), o);
    }
    for (i, c) in s.coverage.iter().enumerate() {
        v.lorb(&format!("{p}.coverage[{i}]"), c);
    }
    for (i, st) in s.status.iter().enumerate() {
        v.enum_nz(&format!("{p}.status[{i}].status_type"), st.status_type);
        v.enum_opt_nz(&format!("{p}.status[{i}].status_level"), st.status_level);
    }
}

const BEHAVIOURS: &[&str] = &[
    "walking",
    "running",
    "crawling",
    "climbing",
    "digging",
    "throwing",
    "loitering",
    "active",
    "passive",
    "other",
];

fn check_detection(v: &mut V, d: &proto::DetectionReport) {
    let p = "detection_report";
    v.ulid(&format!("{p}.report_id"), &d.report_id, true);
    v.ulid(&format!("{p}.object_id"), &d.object_id, true);
    v.ulid(&format!("{p}.task_id"), &d.task_id, false);
    match &d.location_oneof {
        None => v.err(&format!("{p}.location_oneof"), "mandatory oneof unset"),
        Some(detection_report::LocationOneof::RangeBearing(r)) => {
            v.range_bearing(&format!("{p}.range_bearing"), r)
        }
        Some(detection_report::LocationOneof::Location(l)) => {
            v.location(&format!("{p}.location"), l)
        }
    }
    v.confidence(&format!("{p}.detection_confidence"), d.detection_confidence);
    for (name, infos) in [
        ("track_info", &d.track_info),
        ("object_info", &d.object_info),
    ] {
        for (i, t) in infos.iter().enumerate() {
            v.req_str(&format!("{p}.{name}[{i}].type"), &t.r#type);
            v.req_str(&format!("{p}.{name}[{i}].value"), &t.value);
        }
    }
    if let Some(pl) = &d.prediction_location {
        use detection_report::predicted_location::PredictedLocationOneof as P;
        match &pl.predicted_location_oneof {
            Some(P::RangeBearing(r)) => {
                v.range_bearing(&format!("{p}.prediction_location.range_bearing"), r)
            }
            Some(P::Location(l)) => v.location(&format!("{p}.prediction_location.location"), l),
            None => {}
        }
    }
    for (i, c) in d.classification.iter().enumerate() {
        v.req_str(&format!("{p}.classification[{i}].type"), &c.r#type);
        v.confidence(&format!("{p}.classification[{i}].confidence"), c.confidence);
        fn sub(v: &mut V, path: &str, s: &detection_report::SubClass) {
            v.req_str(&format!("{path}.type"), &s.r#type);
            v.req(&format!("{path}.level"), &s.level);
            v.confidence(&format!("{path}.confidence"), s.confidence);
            for (i, x) in s.sub_class.iter().enumerate() {
                sub(v, &format!("{path}.sub_class[{i}]"), x);
            }
        }
        for (j, s) in c.sub_class.iter().enumerate() {
            sub(v, &format!("{p}.classification[{i}].sub_class[{j}]"), s);
        }
    }
    for (i, b) in d.behaviour.iter().enumerate() {
        v.req_str(&format!("{p}.behaviour[{i}].type"), &b.r#type);
        if let Some(t) = &b.r#type {
            if !BEHAVIOURS.contains(&t.to_ascii_lowercase().as_str()) {
                v.err(
                    &format!("{p}.behaviour[{i}].type"),
                    format!("{t:?} is not a harness behaviour"),
                );
            }
        }
        v.confidence(&format!("{p}.behaviour[{i}].confidence"), b.confidence);
    }
    for (i, f) in d.associated_file.iter().enumerate() {
        v.req_str(&format!("{p}.associated_file[{i}].type"), &f.r#type);
        v.req_str(&format!("{p}.associated_file[{i}].url"), &f.url);
    }
    for (i, s) in d.signal.iter().enumerate() {
        for (n, x) in [
            ("amplitude", s.amplitude),
            ("centre_frequency", s.centre_frequency),
        ] {
            match x {
                None => v.err(&format!("{p}.signal[{i}].{n}"), "mandatory field missing"),
                Some(0.0) => v.err(&format!("{p}.signal[{i}].{n}"), "must not be 0"),
                _ => {}
            }
        }
    }
    for (i, a) in d.associated_detection.iter().enumerate() {
        v.uuid(
            &format!("{p}.associated_detection[{i}].node_id"),
            a.node_id.as_ref(),
            true,
        );
        v.ulid(
            &format!("{p}.associated_detection[{i}].object_id"),
            &a.object_id,
            true,
        );
    }
    for (i, a) in d.derived_detection.iter().enumerate() {
        v.uuid(
            &format!("{p}.derived_detection[{i}].node_id"),
            a.node_id.as_ref(),
            true,
        );
        v.ulid(
            &format!("{p}.derived_detection[{i}].object_id"),
            &a.object_id,
            true,
        );
    }
    if let Some(detection_report::VelocityOneof::EnuVelocity(e)) = &d.velocity_oneof {
        for (n, x) in [("east_rate", e.east_rate), ("north_rate", e.north_rate)] {
            match x {
                None => v.err(&format!("{p}.enu_velocity.{n}"), "mandatory field missing"),
                Some(0.0) => v.err(
                    &format!("{p}.enu_velocity.{n}"),
                    "exact 0 is rejected by the harness; leave the velocity out instead",
                ),
                _ => {}
            }
        }
    }
}

fn ts_key(t: &Option<prost_types::Timestamp>) -> Option<(i64, i32)> {
    t.as_ref().map(|t| (t.seconds, t.nanos))
}

/// Per-node order state: what the fusion node remembers about one edge node
/// (one connection; the capture reader keys it by node id).
#[derive(Debug, Clone, Default)]
pub struct NodeState {
    /// The node id of the accepted registration.
    pub node_id: Option<String>,
    /// Mode names the node declared.
    pub modes: Vec<String>,
    /// System of the last StatusReport with info NEW.
    pub last_new_system: Option<i32>,
    last_status_id: Option<String>,
    last_detection_id: Option<String>,
    last_detection_ts: Option<(i64, i32)>,
    last_status_ts: Option<(i64, i32)>,
}

impl NodeState {
    /// True once a registration was accepted.
    pub fn registered(&self) -> bool {
        self.node_id.is_some()
    }

    /// Order checks for one message that passed (or failed) the stateless
    /// checks with `stateless_errs`. A valid registration is recorded here
    /// (when `accept` is true).
    pub fn check_order(
        &mut self,
        msg: &SapientMessage,
        stateless_ok: bool,
        accept: bool,
    ) -> Vec<String> {
        let mut errs = Vec::new();
        let node = msg.node_id.clone().unwrap_or_default();
        if let Some(Content::Registration(r)) = &msg.content {
            if let Some(prev) = &self.node_id {
                if *prev != node {
                    errs.push(format!(
                        "node_id: re-registration as {node} on a connection registered as {prev}"
                    ));
                    return errs;
                }
            }
            if stateless_ok && accept {
                self.node_id = Some(node);
                self.modes = r
                    .mode_definition
                    .iter()
                    .filter_map(|m| m.mode_name.clone())
                    .collect();
                self.last_new_system = None;
            }
            return errs;
        }
        let Some(reg) = &self.node_id else {
            errs.push("order: Registration message expected (no accepted registration yet)".into());
            return errs;
        };
        if *reg != node {
            errs.push(format!("node_id: expected node ID {reg}, got {node}"));
        }
        match &msg.content {
            Some(Content::StatusReport(s)) => {
                if let Some(m) = &s.mode {
                    if !self.modes.contains(m) {
                        errs.push(format!(
                            "status_report.mode: {m:?} is not a registered mode"
                        ));
                    }
                }
                let t = ts_key(&msg.timestamp);
                if let (Some(prev), Some(t)) = (self.last_status_ts, t) {
                    if t < prev {
                        errs.push("timestamp: status report earlier than the previous one".into());
                    }
                }
                if t.is_some() {
                    self.last_status_ts = t;
                }
                if s.info == Some(status_report::Info::New as i32) {
                    self.last_new_system = s.system;
                } else if s.info == Some(status_report::Info::Unchanged as i32) {
                    match self.last_new_system {
                        None => errs.push("status_report.info: UNCHANGED before the first NEW".into()),
                        Some(sys) if Some(sys) != s.system => errs.push(
                            "status_report.info: UNCHANGED with a system differing from the last NEW".into(),
                        ),
                        _ => {}
                    }
                }
                if let Some(id) = &s.report_id {
                    bump_report_id(
                        &mut self.last_status_id,
                        id,
                        &mut errs,
                        "status_report.report_id",
                    );
                }
            }
            Some(Content::DetectionReport(d)) => {
                let t = ts_key(&msg.timestamp);
                if let (Some(prev), Some(t)) = (self.last_detection_ts, t) {
                    if t < prev {
                        errs.push(
                            "timestamp: detection report earlier than the previous one".into(),
                        );
                    }
                }
                if t.is_some() {
                    self.last_detection_ts = t;
                }
                if let Some(id) = &d.report_id {
                    bump_report_id(
                        &mut self.last_detection_id,
                        id,
                        &mut errs,
                        "detection_report.report_id",
                    );
                }
            }
            _ => {}
        }
        errs
    }
}

/// Report ids of one kind must increase (the harness logs "Non Consecutive"
/// when a report id's time goes backwards).
fn bump_report_id(last: &mut Option<String>, id: &str, errs: &mut Vec<String>, path: &str) {
    if !is_strict_ulid(id) {
        return;
    }
    if let Some(prev) = last {
        if id <= prev.as_str() {
            errs.push(format!(
                "{path}: {id} does not sort after the previous report id {prev}"
            ));
        }
    }
    *last = Some(id.to_string());
}

#[cfg(test)]
mod pool_tests {
    use super::*;

    #[test]
    fn the_trimmed_pool_holds_every_v2_message_with_the_same_fields() {
        let full = DescriptorPool::decode(sapient_rs::FILE_DESCRIPTOR_SET_BYTES).unwrap();
        let trimmed = pool();
        let mut n = 0;
        for m in full
            .all_messages()
            .filter(|m| m.full_name().starts_with(V2_PACKAGE))
        {
            let t = trimmed
                .get_message_by_name(m.full_name())
                .unwrap_or_else(|| panic!("{} missing", m.full_name()));
            let fields = |d: &MessageDescriptor| {
                d.fields()
                    .map(|f| (f.number(), f.name().to_string(), format!("{:?}", f.kind())))
                    .collect::<Vec<_>>()
            };
            assert_eq!(fields(&m), fields(&t), "{}", m.full_name());
            n += 1;
        }
        assert!(n > 20, "only {n} v2.0 messages");
        assert!(trimmed.get_message_by_name(ENVELOPE).is_some());
        // The v1.0 files, the options and the source locations are what was dropped.
        assert!(trimmed.files().all(|f| !f.package_name().contains("v1_0")));
        assert!(trimmed.get_file_by_name(OPTIONS_FILE).is_none());
        assert!(trimmed
            .file_descriptor_protos()
            .all(|f| f.source_code_info.is_none()));
    }

    #[test]
    fn the_set_is_cut_on_the_wire_to_the_v2_files_and_nothing_else() {
        use prost::Message as _;
        let bytes = sapient_rs::FILE_DESCRIPTOR_SET_BYTES;
        let cut = v2_files(bytes, V2_PACKAGE).unwrap();
        assert!(
            cut.len() < bytes.len() / 4,
            "{} of {}",
            cut.len(),
            bytes.len()
        );
        // The same files as choosing them after a full decode, minus
        // source info and the options file.
        let full = prost_types::FileDescriptorSet::decode(bytes).unwrap();
        let mut want: Vec<_> = full
            .file
            .iter()
            .filter(|f| f.package() == V2_PACKAGE || f.name() == "google/protobuf/timestamp.proto")
            .cloned()
            .collect();
        for f in &mut want {
            f.source_code_info = None;
            f.dependency.retain(|d| d != OPTIONS_FILE);
        }
        let got = prost_types::FileDescriptorSet::decode(cut.as_slice()).unwrap();
        let names = |v: &[prost_types::FileDescriptorProto]| {
            let mut n: Vec<String> = v.iter().map(|f| f.name().to_string()).collect();
            n.sort();
            n
        };
        assert_eq!(names(&got.file), names(&want));
        for g in &got.file {
            let w = want.iter().find(|w| w.name() == g.name()).unwrap();
            assert_eq!(g, w, "{}", g.name());
        }
        // Damaged input is an error naming what is wrong, never a panic.
        for n in [1, 2, 7, bytes.len() / 3, bytes.len() - 1] {
            assert!(v2_files(&bytes[..n], V2_PACKAGE).is_err(), "cut at {n}");
        }
        let e = v2_files(&[0x08, 0x01], V2_PACKAGE).unwrap_err();
        assert!(e.contains("field 1 (wire type 0) at byte 0"), "{e}");
        let e = v2_files(&[0x12, 0x00], V2_PACKAGE).unwrap_err();
        assert!(e.contains("field 2 (wire type 2) at byte 0"), "{e}");
    }
}
