//! Track-to-SAPIENT mapping: the sensor configuration, the Registration and
//! StatusReport the ASM sends, and the per-CPI DetectionReports with their
//! identity map and guardrails. Pure and synchronous; the socket lives in
//! [`crate::asm`].

use crate::geo::{enu_to_geodetic, Geodetic};
use crate::ids::{new_node_id, UlidGen};
use crate::proto::{
    self, detection_report, registration, sapient_message, status_report, DetectionReport,
    EnuVelocity, EnuVelocityUnits, Location, LocationOrRangeBearing, RangeBearing,
    RangeBearingCone, Registration, SapientMessage, StatusReport,
};
use isac_types::{AltitudeSource, PdCurve, TrackRecord, TrackSet, TrackStatus};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap, HashSet};
use std::time::{SystemTime, UNIX_EPOCH};

/// The exact ICD version string both DSTL implementations accept.
pub const ICD_VERSION: &str = "BSI Flex 335 v2.0";
/// The one mode this sensor declares and reports.
pub const MODE_NAME: &str = "default";
/// Most bistatic pairs (UEs) one node declares (the scenario's limit).
pub const MAX_PAIRS: usize = 8;
/// The Registration capability type that counts the node's bistatic pairs.
pub const PAIRS_CAPABILITY_TYPE: &str = "BistaticPairs";
/// The Registration capability type of one bistatic pair.
pub const PAIR_CAPABILITY_TYPE: &str = "BistaticPair";

/// The status-report entry type that carries the dropped-report count.
pub const DROPPED_STATUS_TYPE: &str = "dropped_reports";

/// The `track_info` type that carries a report's sensor time under the
/// wall clock ([`TimestampClock::Wall`]).
pub const SENSOR_TIME_TYPE: &str = "sensor_time";

/// Which clock stamps the envelope (`SapientMessage.timestamp`) of a
/// DetectionReport. Registration and StatusReport envelopes are always
/// stamped with the wall clock at send time.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TimestampClock {
    /// The CPI's measurement time (`epoch_unix_s` + sensor time). Exact for
    /// a paced run; an unpaced run runs ahead of real time, so a C2 that
    /// checks message timestamps against its clock (Apex strict mode:
    /// within 100 ms) refuses the reports. The embedded node's default.
    #[default]
    Sensor,
    /// The wall clock when the message is written to the socket (never
    /// going backwards); the CPI's measurement time is kept in the report as
    /// `track_info` entry `sensor_time` (Unix seconds, UTC, nanosecond
    /// digits), declared in the Registration. For an external C2.
    Wall,
}

/// The sensor-side configuration of the ASM.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AsmConfig {
    /// This node's id, a lower-case UUID v4 (a fresh one by default).
    pub node_id: String,
    /// Registration name.
    pub name: String,
    /// gNB receive-array phase centre, scene ENU metres.
    pub gnb_enu_m: [f64; 3],
    /// The illuminating UE, scene ENU metres (for the bistatic footprint).
    /// With several UEs, the first of `ues_enu_m`.
    pub ue_enu_m: [f64; 3],
    /// Every illuminating UE of a multistatic node, scene ENU metres, in
    /// pair order (pair `k` is `ues_enu_m[k - 1]`; at most
    /// [`MAX_PAIRS`]). Empty (the default) or one entry: the single pair of
    /// `ue_enu_m`, as before. The first entry must equal `ue_enu_m`. With two
    /// or more, the Registration lists the pairs, the footprint is the
    /// farthest pair's and a track inside any pair's range gate is
    /// reported.
    pub ues_enu_m: Vec<[f64; 3]>,
    /// Array boresight in the scene frame, degrees from +x towards +y (the
    /// convention of `isac_types::ArrayFrame::from_boresight_deg`).
    pub array_boresight_deg: f64,
    /// True heading of the array boresight, degrees clockwise from true north.
    /// With the default boresight of 0 (+x), 90 means the scene's +x is east.
    pub array_heading_deg: f64,
    /// Horizontal field of view, degrees (full width).
    pub fov_horizontal_deg: f64,
    /// Vertical field of view, degrees (full width, centred on the horizon).
    pub fov_vertical_deg: f64,
    /// Upper end of the detector's excess-range gate, m.
    pub max_excess_range_m: f64,
    /// The surveillance volume, scene ENU metres: `[min, max]` corners (the
    /// ground plane is `min[2] = 0`). A confirmed track outside it, or past
    /// `max_excess_range_m`, is never reported (counted in
    /// `SapientStats::outside_volume`). `None`: only the range gate holds.
    pub volume_m: Option<[[f64; 3]; 2]>,
    /// Surveyed WGS84 position of the array phase centre, if known.
    pub sensor_origin: Option<Geodetic>,
    /// Report a geodetic location (needs `sensor_origin`) instead of
    /// range-bearing from the array. Off by default.
    pub geodetic: bool,
    /// Status heartbeat period, s (> 0).
    pub status_interval_s: f64,
    /// Reports buffered while disconnected; the oldest are dropped beyond it.
    pub buffer_reports: usize,
    /// Capacity of the channel from the track sink to the ASM task, in CPIs.
    pub channel_cpis: usize,
    /// First reconnect delay, ms (doubles up to `reconnect_max_ms`).
    pub reconnect_initial_ms: u64,
    /// Largest reconnect delay, ms.
    pub reconnect_max_ms: u64,
    /// How long to wait for the RegistrationAck, ms.
    pub ack_timeout_ms: u64,
    /// How long `finish` may take to flush and say GOODBYE, ms.
    pub finish_timeout_ms: u64,
    /// After GOODBYE, how long to keep reading the fusion node's answers
    /// (Errors are counted) before closing, ms; the embedded node closes at
    /// once.
    pub drain_ms: u64,
    /// Maximum frame payload, bytes.
    pub max_frame: usize,
    /// UTC (Unix seconds) of sensor time 0. `None`: the first CPI is stamped
    /// with the wall clock at which it is published and later ones follow the
    /// sensor timeline from there.
    pub epoch_unix_s: Option<f64>,
    /// Which clock stamps DetectionReport envelopes.
    pub clock: TimestampClock,
}

impl Default for AsmConfig {
    fn default() -> Self {
        AsmConfig {
            node_id: new_node_id(),
            name: "isac-uav bistatic ISAC radar".into(),
            gnb_enu_m: [-75.0, 0.0, 10.0],
            ue_enu_m: [55.0, 0.0, 1.5],
            ues_enu_m: Vec::new(),
            array_boresight_deg: 0.0,
            array_heading_deg: 90.0,
            fov_horizontal_deg: 120.0,
            fov_vertical_deg: 120.0,
            max_excess_range_m: 250.0,
            volume_m: None,
            sensor_origin: None,
            geodetic: false,
            status_interval_s: 1.0,
            buffer_reports: 10_000,
            channel_cpis: 1024,
            reconnect_initial_ms: 100,
            reconnect_max_ms: 5_000,
            ack_timeout_ms: 5_000,
            finish_timeout_ms: 5_000,
            drain_ms: 1_000,
            max_frame: crate::frame::DEFAULT_MAX_FRAME,
            epoch_unix_s: None,
            clock: TimestampClock::Sensor,
        }
    }
}

impl AsmConfig {
    /// Check the configuration before starting.
    pub fn validate(&self) -> Result<(), String> {
        if !crate::ids::is_strict_uuid_v4(&self.node_id) {
            return Err(format!(
                "node_id {:?} is not a lower-case UUID v4",
                self.node_id
            ));
        }
        if !(self.status_interval_s > 0.0 && self.status_interval_s.is_finite()) {
            return Err("status_interval_s must be > 0".into());
        }
        if self.geodetic && self.sensor_origin.is_none() {
            return Err("geodetic reporting needs a surveyed sensor_origin".into());
        }
        if self.max_frame == 0 || self.channel_cpis == 0 {
            return Err("max_frame and channel_cpis must be > 0".into());
        }
        if self.ues_enu_m.len() > MAX_PAIRS {
            return Err(format!(
                "ues_enu_m lists {} UEs, at most {MAX_PAIRS}",
                self.ues_enu_m.len()
            ));
        }
        for (k, u) in self.ues_enu_m.iter().enumerate() {
            if u.iter().any(|x| !x.is_finite()) {
                return Err(format!("ues_enu_m[{k}] {u:?} must be finite"));
            }
        }
        if let Some(first) = self.ues_enu_m.first() {
            if *first != self.ue_enu_m {
                return Err(format!(
                    "ues_enu_m[0] {first:?} must equal ue_enu_m {:?} (pair 1)",
                    self.ue_enu_m
                ));
            }
        }
        Ok(())
    }

    /// The UEs of the node's bistatic pairs, in pair order: `ues_enu_m`, or
    /// `ue_enu_m` alone when that is empty.
    pub fn ues(&self) -> &[[f64; 3]] {
        if self.ues_enu_m.is_empty() {
            std::slice::from_ref(&self.ue_enu_m)
        } else {
            &self.ues_enu_m
        }
    }

    /// Rotation angle from the scene frame to true ENU, radians.
    fn scene_to_true_rad(&self) -> f64 {
        ((90.0 - self.array_heading_deg) - self.array_boresight_deg).to_radians()
    }

    /// Rotate a scene-frame horizontal vector into true ENU.
    pub fn to_true_enu(&self, v: [f64; 3]) -> [f64; 3] {
        let (s, c) = self.scene_to_true_rad().sin_cos();
        [c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]]
    }

    /// Baseline of the pair of UE `ue`, m.
    fn baseline_of(&self, ue: [f64; 3]) -> f64 {
        let d: Vec<f64> = (0..3).map(|i| ue[i] - self.gnb_enu_m[i]).collect();
        (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
    }

    /// The bistatic footprint as a range-bearing cone from the array: centred
    /// on the boresight's true heading, the field of view wide, out to the
    /// farthest point from the gNB on the ellipsoid of the largest gated
    /// total range (`R_max = gate + L`, farthest `(R_max + L) / 2`); with
    /// several pairs, the longest baseline's (the farthest of them).
    pub fn coverage_cone(&self) -> RangeBearingCone {
        let l = self
            .ues()
            .iter()
            .map(|&u| self.baseline_of(u))
            .fold(f64::NEG_INFINITY, f64::max);
        RangeBearingCone {
            elevation: Some(0.0),
            azimuth: Some(self.array_heading_deg.rem_euclid(360.0)),
            range: Some((self.max_excess_range_m + 2.0 * l) / 2.0),
            horizontal_extent: Some(self.fov_horizontal_deg),
            vertical_extent: Some(self.fov_vertical_deg),
            coordinate_system: Some(proto::RangeBearingCoordinateSystem::DegreesM as i32),
            datum: Some(proto::RangeBearingDatum::True as i32),
            ..Default::default()
        }
    }
}

fn range_bearing_location_type() -> registration::LocationType {
    use registration::location_type::{CoordinatesOneof, DatumOneof};
    registration::LocationType {
        coordinates_oneof: Some(CoordinatesOneof::RangeBearingUnits(
            proto::RangeBearingCoordinateSystem::DegreesM as i32,
        )),
        datum_oneof: Some(DatumOneof::RangeBearingDatum(
            proto::RangeBearingDatum::True as i32,
        )),
        zone: None,
    }
}

fn geodetic_location_type() -> registration::LocationType {
    use registration::location_type::{CoordinatesOneof, DatumOneof};
    registration::LocationType {
        coordinates_oneof: Some(CoordinatesOneof::LocationUnits(
            proto::LocationCoordinateSystem::LatLngDegM as i32,
        )),
        datum_oneof: Some(DatumOneof::LocationDatum(
            proto::LocationDatum::Wgs84E as i32,
        )),
        zone: None,
    }
}

fn seconds(v: f32) -> registration::Duration {
    registration::Duration {
        units: Some(registration::TimeUnits::Seconds as i32),
        value: Some(v),
    }
}

fn s(v: &str) -> Option<String> {
    Some(v.to_string())
}

/// The Registration's description of a multistatic node's bistatic pairs
/// (nothing for one pair): a `BistaticPairs` capability with their count
/// and, per pair, a `BistaticPair` capability whose value reads
/// `pair=K ue_enu_m=E,N,U baseline_m=L` (the scene frame the tracks'
/// positions are mapped from, metres, three decimals), followed by
/// ` ue_wgs84=LAT,LON,H` (degrees to 1e-7, metres) when the array's
/// surveyed origin is known.
pub fn pair_capabilities(cfg: &AsmConfig) -> Vec<registration::Capability> {
    let ues = cfg.ues();
    if ues.len() < 2 {
        return Vec::new();
    }
    let mut v = vec![registration::Capability {
        category: s("Sensor"),
        r#type: s(PAIRS_CAPABILITY_TYPE),
        value: Some(ues.len().to_string()),
        units: s("count"),
    }];
    for (k, &u) in ues.iter().enumerate() {
        let mut value = format!(
            "pair={} ue_enu_m={:.3},{:.3},{:.3} baseline_m={:.3}",
            k + 1,
            u[0],
            u[1],
            u[2],
            cfg.baseline_of(u)
        );
        if let Some(o) = cfg.sensor_origin {
            let g = cfg.gnb_enu_m;
            let d = cfg.to_true_enu([u[0] - g[0], u[1] - g[1], u[2] - g[2]]);
            let w = enu_to_geodetic(o, d);
            value.push_str(&format!(
                " ue_wgs84={:.7},{:.7},{:.3}",
                w.lat_deg, w.lon_deg, w.h_m
            ));
        }
        v.push(registration::Capability {
            category: s("Sensor"),
            r#type: s(PAIR_CAPABILITY_TYPE),
            value: Some(value),
            units: s("m"),
        });
    }
    v
}

/// The Registration this sensor sends.
pub fn registration(cfg: &AsmConfig) -> Registration {
    use registration::*;
    let track_field = |ty: &str, units: &str| registration::DetectionReport {
        category: Some(DetectionReportCategory::Track as i32),
        r#type: s(ty),
        units: s(units),
        on_change: Some(false),
    };
    let detection_definition = DetectionDefinition {
        location_type: Some(if cfg.geodetic {
            geodetic_location_type()
        } else {
            range_bearing_location_type()
        }),
        detection_report: {
            let mut v = vec![
                track_field("altitude_source", "measured|withheld|prior"),
                track_field("coasted", "bool"),
            ];
            if cfg.clock == TimestampClock::Wall {
                v.push(track_field(SENSOR_TIME_TYPE, "s since the Unix epoch, UTC"));
            }
            v
        },
        velocity_type: Some(VelocityType {
            velocity_units_oneof: Some(velocity_type::VelocityUnitsOneof::EnuVelocityUnits(
                EnuVelocityUnits {
                    east_north_rate_units: Some(proto::SpeedUnits::Ms as i32),
                    up_rate_units: Some(proto::SpeedUnits::Ms as i32),
                },
            )),
            datum_oneof: Some(velocity_type::DatumOneof::RangeBearingDatum(
                proto::RangeBearingDatum::True as i32,
            )),
            zone: None,
        }),
        ..Default::default()
    };
    Registration {
        node_definition: vec![NodeDefinition {
            node_type: Some(NodeType::Radar as i32),
            node_sub_type: vec!["Bistatic ISAC (5G NR SRS)".into()],
        }],
        icd_version: s(ICD_VERSION),
        name: Some(cfg.name.clone()),
        short_name: s("isac-uav"),
        capabilities: {
            let mut v = vec![
                Capability {
                    category: s("Sensor"),
                    r#type: s("Modality"),
                    value: s("bistatic radar on a 5G NR uplink (SRS)"),
                    units: None,
                },
                Capability {
                    category: s("Sensor"),
                    r#type: s("DetectionConfidence"),
                    value: s("detector-cell Pd at the cell S/N; not a track confidence"),
                    units: s("probability"),
                },
            ];
            v.extend(pair_capabilities(cfg));
            v
        },
        status_definition: Some(StatusDefinition {
            status_interval: Some(seconds(cfg.status_interval_s as f32)),
            location_definition: Some(geodetic_location_type()),
            coverage_definition: Some(range_bearing_location_type()),
            field_of_view_definition: Some(range_bearing_location_type()),
            status_report: vec![registration::StatusReport {
                category: Some(StatusReportCategory::Status as i32),
                r#type: s(DROPPED_STATUS_TYPE),
                units: s("count"),
                on_change: Some(true),
            }],
            ..Default::default()
        }),
        mode_definition: vec![ModeDefinition {
            mode_name: s(MODE_NAME),
            mode_type: Some(ModeType::Default as i32),
            mode_description: s("passive bistatic tracking on the scheduled UE's SRS"),
            settle_time: Some(seconds(1.0)),
            scan_type: Some(ScanType::Fixed as i32),
            tracking_type: Some(TrackingType::Track as i32),
            detection_definition: vec![detection_definition],
            task: Some(TaskDefinition {
                concurrent_tasks: Some(0),
                region_definition: Some(RegionDefinition {
                    region_type: vec![RegionType::AreaOfInterest as i32],
                    region_area: vec![range_bearing_location_type()],
                    ..Default::default()
                }),
                command: vec![],
            }),
            ..Default::default()
        }],
        config_data: vec![ConfigurationData {
            manufacturer: "isac-uav".into(),
            model: "isac-uav ISAC ASM".into(),
            software_version: s(env!("CARGO_PKG_VERSION")),
            ..Default::default()
        }],
        ..Default::default()
    }
}

/// Build a StatusReport (`dropped` > 0 adds a warning status entry).
pub fn status_report(
    cfg: &AsmConfig,
    report_id: String,
    system: status_report::System,
    info: status_report::Info,
    dropped: u64,
) -> StatusReport {
    let mut status = Vec::new();
    if dropped > 0 {
        status.push(status_report::Status {
            status_level: Some(status_report::StatusLevel::WarningStatus as i32),
            status_value: Some(format!("{DROPPED_STATUS_TYPE}={dropped}")),
            status_type: Some(status_report::StatusType::Other as i32),
        });
    }
    let cone = || LocationOrRangeBearing {
        fov_oneof: Some(proto::location_or_range_bearing::FovOneof::RangeBearing(
            cfg.coverage_cone(),
        )),
    };
    StatusReport {
        report_id: Some(report_id),
        system: Some(system as i32),
        info: Some(info as i32),
        mode: s(MODE_NAME),
        node_location: cfg.sensor_origin.map(|o| Location {
            x: Some(o.lon_deg),
            y: Some(o.lat_deg),
            z: Some(o.h_m),
            coordinate_system: Some(proto::LocationCoordinateSystem::LatLngDegM as i32),
            datum: Some(proto::LocationDatum::Wgs84E as i32),
            ..Default::default()
        }),
        field_of_view: Some(cone()),
        coverage: vec![cone()],
        status,
        ..Default::default()
    }
}

/// Wrap content in the envelope.
pub fn envelope(
    node_id: &str,
    timestamp: prost_types::Timestamp,
    content: sapient_message::Content,
) -> SapientMessage {
    SapientMessage {
        timestamp: Some(timestamp),
        node_id: Some(node_id.to_string()),
        destination_id: None,
        content: Some(content),
        additional_information: None,
    }
}

/// Unix seconds to a protobuf Timestamp.
pub fn timestamp_from_unix(t: f64) -> prost_types::Timestamp {
    let secs = t.floor();
    let nanos = (((t - secs) * 1e9).round() as i64).clamp(0, 999_999_999) as i32;
    prost_types::Timestamp {
        seconds: secs as i64,
        nanos,
    }
}

/// The wall clock as Unix seconds.
pub fn unix_now() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

/// Range, compass azimuth and elevation of a true-ENU offset `d` with their
/// one-sigma errors from the 3x3 position covariance `p` (true ENU),
/// propagated through the Jacobian: `C = J P J^T`. Degrees and metres.
pub fn range_bearing_with_errors(d: [f64; 3], p: [[f64; 3]; 3]) -> RangeBearing {
    let [e, n, u] = d;
    let rho2 = e * e + n * n;
    let rho = rho2.sqrt();
    let r2 = rho2 + u * u;
    let r = r2.sqrt();
    let az = e.atan2(n).to_degrees().rem_euclid(360.0);
    let el = u.atan2(rho).to_degrees();
    let deg = 180.0 / std::f64::consts::PI;
    let jr = [e / r, n / r, u / r];
    let sigma = |j: [f64; 3]| -> Option<f64> {
        let mut v = 0.0;
        for a in 0..3 {
            for b in 0..3 {
                v += j[a] * p[a][b] * j[b];
            }
        }
        (v.is_finite() && v >= 0.0).then(|| v.sqrt())
    };
    let (az_err, el_err) = if rho > 1e-9 && r > 1e-9 {
        let jaz = [n / rho2 * deg, -e / rho2 * deg, 0.0];
        let jel = [
            -u * e / (r2 * rho) * deg,
            -u * n / (r2 * rho) * deg,
            rho / r2 * deg,
        ];
        (sigma(jaz), sigma(jel))
    } else {
        (None, None)
    };
    RangeBearing {
        elevation: Some(el),
        azimuth: Some(az),
        range: Some(r),
        elevation_error: el_err,
        azimuth_error: az_err,
        range_error: if r > 1e-9 { sigma(jr) } else { None },
        coordinate_system: Some(proto::RangeBearingCoordinateSystem::DegreesM as i32),
        datum: Some(proto::RangeBearingDatum::True as i32),
    }
}

/// The reports of one CPI, all under one timestamp.
#[derive(Debug, Clone)]
pub struct CpiBatch {
    /// CPI index.
    pub cpi: u64,
    /// The CPI's measurement time, UTC.
    pub timestamp: prost_types::Timestamp,
    /// One DetectionReport per exported (confirmed) track.
    pub reports: Vec<DetectionReport>,
}

#[derive(Debug, Clone, Default)]
struct TrackState {
    records_seen: u64,
    object_id: Option<String>,
}

/// Turns published TrackSets into DetectionReports: the identity map and
/// the guardrails. It takes only `TrackSet`s and the sensor configuration,
/// so ground truth cannot reach it.
#[derive(Debug)]
pub struct Mapper {
    cfg: AsmConfig,
    curve: PdCurve,
    ids: UlidGen,
    tracks: HashMap<u64, TrackState>,
    object_ids: BTreeMap<u64, Vec<String>>,
    epoch_unix_s: Option<f64>,
    last_ts: Option<prost_types::Timestamp>,
    outside_volume: u64,
}

impl Mapper {
    /// A mapper for this sensor, with the detector's Pd(S/N) curve.
    pub fn new(cfg: AsmConfig, curve: PdCurve) -> Mapper {
        Mapper {
            epoch_unix_s: cfg.epoch_unix_s,
            cfg,
            curve,
            ids: UlidGen::new(),
            tracks: HashMap::new(),
            object_ids: BTreeMap::new(),
            last_ts: None,
            outside_volume: 0,
        }
    }

    /// Confirmed track records withheld so far for lying outside the
    /// surveillance volume or the range gate.
    pub fn outside_volume(&self) -> u64 {
        self.outside_volume
    }

    /// Whether a record's position is inside the volume and the range gate.
    fn inside(&self, rec: &TrackRecord) -> bool {
        let p = [rec.state[0], rec.state[1], rec.state[2]];
        let in_box = self
            .cfg
            .volume_m
            .is_none_or(|[lo, hi]| (0..3).all(|k| p[k] >= lo[k] && p[k] <= hi[k]));
        let dist = |a: [f64; 3]| {
            ((p[0] - a[0]).powi(2) + (p[1] - a[1]).powi(2) + (p[2] - a[2]).powi(2)).sqrt()
        };
        let g = self.cfg.gnb_enu_m;
        // Inside the range gate of at least one pair (one pair: its own).
        let gated = self.cfg.ues().iter().any(|&u| {
            let excess_range_m = dist(g) + dist(u) - {
                let d = [g[0] - u[0], g[1] - u[1], g[2] - u[2]];
                (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
            };
            excess_range_m <= self.cfg.max_excess_range_m
        });
        in_box && gated
    }

    /// The object ids each track was exported under, by track id.
    pub fn object_ids(&self) -> &BTreeMap<u64, Vec<String>> {
        &self.object_ids
    }

    /// Map one CPI. Tentative tracks are never exported, nor a track before
    /// its first measured (non-coasted) confirmed update; a track absent from
    /// the set has ended, and its id gets a new object id if it ever returns.
    pub fn map(&mut self, set: &TrackSet) -> CpiBatch {
        let present: HashSet<u64> = set.records.iter().map(|r| r.id).collect();
        self.tracks.retain(|id, _| present.contains(id));
        let epoch = *self.epoch_unix_s.get_or_insert_with(|| unix_now() - set.t);
        let mut timestamp = timestamp_from_unix(epoch + set.t);
        // Never stamp a CPI earlier than the previous one.
        if let Some(prev) = self.last_ts {
            if (timestamp.seconds, timestamp.nanos) < (prev.seconds, prev.nanos) {
                timestamp = prev;
            }
        }
        self.last_ts = Some(timestamp);
        let mut reports = Vec::new();
        for rec in &set.records {
            let inside = self.inside(rec);
            let st = self.tracks.entry(rec.id).or_default();
            st.records_seen += 1;
            let first_record = st.records_seen == 1;
            if rec.status != TrackStatus::Confirmed {
                continue;
            }
            if !inside {
                self.outside_volume += 1;
                continue;
            }
            if st.object_id.is_none() {
                if rec.coasted {
                    // No export before the track's first real update.
                    continue;
                }
                let oid = self.ids.next_string();
                self.object_ids.entry(rec.id).or_default().push(oid.clone());
                st.object_id = Some(oid);
            }
            let object_id = st.object_id.clone().expect("set above");
            let report_id = self.ids.next_string();
            let mut r = self.report(rec, report_id, object_id, first_record);
            if self.cfg.clock == TimestampClock::Wall {
                r.track_info.push(detection_report::TrackObjectInfo {
                    r#type: s(SENSOR_TIME_TYPE),
                    value: Some(format!("{}.{:09}", timestamp.seconds, timestamp.nanos)),
                    error: None,
                });
            }
            reports.push(r);
        }
        CpiBatch {
            cpi: set.cpi,
            timestamp,
            reports,
        }
    }

    fn report(
        &self,
        rec: &TrackRecord,
        report_id: String,
        object_id: String,
        first_record: bool,
    ) -> DetectionReport {
        let cfg = &self.cfg;
        let g = cfg.gnb_enu_m;
        let d_scene = [
            rec.state[0] - g[0],
            rec.state[1] - g[1],
            rec.state[2] - g[2],
        ];
        let d = cfg.to_true_enu(d_scene);
        let pos_cov = rotate_cov(cfg, &rec.covariance, 0);
        let location = if cfg.geodetic {
            let origin = cfg.sensor_origin.expect("validated");
            let geo = enu_to_geodetic(origin, d);
            let m_per_deg_lat = 111_132.954;
            let m_per_deg_lon = (m_per_deg_lat * geo.lat_deg.to_radians().cos()).max(1e-6);
            let sd = |i: usize| {
                let v = pos_cov[i][i];
                (v.is_finite() && v >= 0.0).then(|| v.sqrt())
            };
            detection_report::LocationOneof::Location(Location {
                x: Some(geo.lon_deg),
                y: Some(geo.lat_deg),
                z: Some(geo.h_m),
                x_error: sd(0).map(|e| e / m_per_deg_lon),
                y_error: sd(1).map(|e| e / m_per_deg_lat),
                z_error: sd(2),
                coordinate_system: Some(proto::LocationCoordinateSystem::LatLngDegM as i32),
                datum: Some(proto::LocationDatum::Wgs84E as i32),
                utm_zone: None,
            })
        } else {
            detection_report::LocationOneof::RangeBearing(range_bearing_with_errors(d, pos_cov))
        };
        let v = cfg.to_true_enu([rec.state[3], rec.state[4], rec.state[5]]);
        let vel_cov = rotate_cov(cfg, &rec.covariance, 3);
        let has_velocity =
            !first_record && v.iter().all(|x| x.is_finite()) && v[0] != 0.0 && v[1] != 0.0;
        let vsd = |i: usize| {
            let x = vel_cov[i][i];
            (x.is_finite() && x >= 0.0).then(|| x.sqrt())
        };
        let velocity_oneof = has_velocity.then(|| {
            detection_report::VelocityOneof::EnuVelocity(EnuVelocity {
                east_rate: Some(v[0]),
                north_rate: Some(v[1]),
                up_rate: Some(v[2]),
                east_rate_error: vsd(0),
                north_rate_error: vsd(1),
                up_rate_error: vsd(2),
            })
        });
        let info = |ty: &str, value: &str| detection_report::TrackObjectInfo {
            r#type: s(ty),
            value: s(value),
            error: None,
        };
        DetectionReport {
            report_id: Some(report_id),
            object_id: Some(object_id),
            location_oneof: Some(location),
            detection_confidence: self
                .curve
                .pd_at(rec.last_snr_db)
                .map(|p| p.clamp(0.0, 1.0) as f32),
            track_info: vec![
                info("altitude_source", altitude_str(rec.altitude_source)),
                info("coasted", if rec.coasted { "true" } else { "false" }),
            ],
            velocity_oneof,
            ..Default::default()
        }
    }
}

fn altitude_str(a: AltitudeSource) -> &'static str {
    a.as_str()
}

/// The 3x3 block at `off` of a 6x6 covariance, rotated into true ENU.
fn rotate_cov(cfg: &AsmConfig, c: &[[f64; 6]; 6], off: usize) -> [[f64; 3]; 3] {
    let (sn, cs) = cfg.scene_to_true_rad().sin_cos();
    let r = [[cs, -sn, 0.0], [sn, cs, 0.0], [0.0, 0.0, 1.0]];
    let mut out = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let mut v = 0.0;
            for a in 0..3 {
                for b in 0..3 {
                    v += r[i][a] * c[off + a][off + b] * r[j][b];
                }
            }
            out[i][j] = v;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn three_ues() -> AsmConfig {
        AsmConfig {
            ues_enu_m: vec![[55.0, 0.0, 1.5], [-75.0, 80.0, 1.5], [0.0, -60.0, 10.0]],
            ..AsmConfig::default()
        }
    }

    /// One UE (with or without the list): today's Registration, bit for
    /// bit. Three: a count and one capability per pair, baselines by hand
    /// (the gNB at (-75, 0, 10): 130.2776, 80.4503, 96.0469 m).
    #[test]
    fn the_registration_lists_the_pairs_of_a_multistatic_node() {
        let one = AsmConfig::default();
        let listed = AsmConfig {
            ues_enu_m: vec![one.ue_enu_m],
            node_id: one.node_id.clone(),
            ..AsmConfig::default()
        };
        assert_eq!(registration(&one), registration(&listed));
        assert!(pair_capabilities(&listed).is_empty());
        assert_eq!(one.coverage_cone(), listed.coverage_cone());
        let cfg = three_ues();
        cfg.validate().unwrap();
        let r = registration(&cfg);
        let caps: Vec<(&str, &str)> = r
            .capabilities
            .iter()
            .filter(|c| {
                c.r#type
                    .as_deref()
                    .is_some_and(|t| t.starts_with("Bistatic"))
            })
            .map(|c| (c.r#type.as_deref().unwrap(), c.value.as_deref().unwrap()))
            .collect();
        assert_eq!(
            caps,
            vec![
                (PAIRS_CAPABILITY_TYPE, "3"),
                (
                    PAIR_CAPABILITY_TYPE,
                    "pair=1 ue_enu_m=55.000,0.000,1.500 baseline_m=130.278"
                ),
                (
                    PAIR_CAPABILITY_TYPE,
                    "pair=2 ue_enu_m=-75.000,80.000,1.500 baseline_m=80.450"
                ),
                (
                    PAIR_CAPABILITY_TYPE,
                    "pair=3 ue_enu_m=0.000,-60.000,10.000 baseline_m=96.047"
                ),
            ]
        );
        // The footprint is the longest baseline's: (250 + 2 x 130.278) / 2.
        let range = cfg.coverage_cone().range.unwrap();
        assert!(
            (range - (250.0 + 2.0 * 130.2776) / 2.0).abs() < 1e-3,
            "{range}"
        );
        // With a surveyed origin, each UE's WGS84 position follows; UE 2 is
        // 80 m north of the gNB in the scene, which (boresight +x = east)
        // is true north: latitude up by 80 m / (M + h), longitude unchanged.
        let origin = Geodetic {
            lat_deg: 51.0,
            lon_deg: -1.0,
            h_m: 100.0,
        };
        let with = AsmConfig {
            sensor_origin: Some(origin),
            ..three_ues()
        };
        let v = pair_capabilities(&with)[2].value.clone().unwrap();
        let w = v.split(" ue_wgs84=").nth(1).expect("geodetic part");
        let f: Vec<f64> = w.split(',').map(|x| x.parse().unwrap()).collect();
        assert!((f[1] - -1.0).abs() < 1e-7, "{v}");
        assert!((f[0] - 51.0 - 80.0 / 111_250.0).abs() < 2e-5, "{v}");
        assert!((f[2] - (100.0 - 8.5)).abs() < 0.01, "{v}");
    }

    #[test]
    fn a_ue_list_that_contradicts_ue_enu_m_is_refused_naming_both() {
        let mut cfg = three_ues();
        cfg.ue_enu_m = [0.0, 0.0, 0.0];
        let e = cfg.validate().unwrap_err();
        assert!(e.contains("ues_enu_m[0]") && e.contains("ue_enu_m"), "{e}");
        let mut cfg = three_ues();
        cfg.ues_enu_m[2][1] = f64::NAN;
        assert!(cfg.validate().unwrap_err().contains("ues_enu_m[2]"));
        let mut cfg = three_ues();
        cfg.ues_enu_m = vec![cfg.ue_enu_m; MAX_PAIRS + 1];
        assert!(cfg.validate().unwrap_err().contains("at most 8"));
    }

    /// A track past pair 1's range gate but inside pair 2's is reported
    /// with both pairs, withheld with pair 1 alone. At (-75, 120, 20), the
    /// gNB at (-75, 0, 10): pair 1 (UE (55, 0, 1.5), L 130.28 m) excess
    /// 120.42 + 177.88 - 130.28 = 168.0 m; pair 2 (UE (-75, 80, 1.5), L
    /// 80.45 m) 120.42 + 44.07 - 80.45 = 84.0 m; gate 120 m.
    #[test]
    fn a_track_inside_any_pairs_gate_is_reported() {
        let mut rec = TrackRecord {
            t: 0.0,
            id: 1,
            state: [-75.0, 120.0, 20.0, 0.0, 0.0, 0.0],
            covariance: [[0.0; 6]; 6],
            status: TrackStatus::Confirmed,
            coasted: false,
            altitude_source: AltitudeSource::Measured,
            last_snr_db: 10.0,
        };
        for i in 0..6 {
            rec.covariance[i][i] = 1.0;
        }
        let one = AsmConfig {
            max_excess_range_m: 120.0,
            ..AsmConfig::default()
        };
        let two = AsmConfig {
            ues_enu_m: vec![one.ue_enu_m, [-75.0, 80.0, 1.5]],
            ..one.clone()
        };
        let curve = PdCurve::new(vec![isac_types::PdCurvePoint {
            snr_db: 0.0,
            pd: 0.5,
        }]);
        assert!(!Mapper::new(one, curve.clone()).inside(&rec));
        assert!(Mapper::new(two, curve.clone()).inside(&rec));
        // 170 m: past both.
        let wide = AsmConfig {
            max_excess_range_m: 170.0,
            ..AsmConfig::default()
        };
        assert!(Mapper::new(wide, curve).inside(&rec));
    }

    #[test]
    fn range_bearing_jacobian_matches_numeric() {
        let d = [30.0, 40.0, 20.0];
        let p = [[4.0, 1.0, 0.5], [1.0, 9.0, 0.3], [0.5, 0.3, 2.0]];
        let rb = range_bearing_with_errors(d, p);
        assert!((rb.range.unwrap() - (2900.0f64).sqrt()).abs() < 1e-12);
        assert!((rb.azimuth.unwrap() - 30.0f64.atan2(40.0).to_degrees()).abs() < 1e-12);
        // Numeric Jacobian.
        let f = |d: [f64; 3]| {
            let r = range_bearing_with_errors(d, [[0.0; 3]; 3]);
            [r.range.unwrap(), r.azimuth.unwrap(), r.elevation.unwrap()]
        };
        let h = 1e-6;
        let mut j = [[0.0; 3]; 3];
        for k in 0..3 {
            let mut a = d;
            let mut b = d;
            a[k] += h;
            b[k] -= h;
            let (fa, fb) = (f(a), f(b));
            for i in 0..3 {
                j[i][k] = (fa[i] - fb[i]) / (2.0 * h);
            }
        }
        let var = |i: usize| {
            let mut v = 0.0;
            for a in 0..3 {
                for b in 0..3 {
                    v += j[i][a] * p[a][b] * j[i][b];
                }
            }
            v.sqrt()
        };
        assert!((rb.range_error.unwrap() - var(0)).abs() < 1e-6);
        assert!((rb.azimuth_error.unwrap() - var(1)).abs() < 1e-6);
        assert!((rb.elevation_error.unwrap() - var(2)).abs() < 1e-6);
    }

    #[test]
    fn heading_rotates_scene_into_true_north() {
        // Default: boresight +x, heading 90: the scene is true ENU.
        let cfg = AsmConfig::default();
        let v = cfg.to_true_enu([1.0, 2.0, 3.0]);
        assert!((v[0] - 1.0).abs() < 1e-12 && (v[1] - 2.0).abs() < 1e-12);
        // Boresight (+x) heading north: scene +x is true north, +y true west.
        let cfg = AsmConfig {
            array_heading_deg: 0.0,
            ..AsmConfig::default()
        };
        let v = cfg.to_true_enu([1.0, 0.0, 0.0]);
        assert!(v[0].abs() < 1e-12 && (v[1] - 1.0).abs() < 1e-12);
        let rb = range_bearing_with_errors(cfg.to_true_enu([0.0, 1.0, 0.0]), [[0.0; 3]; 3]);
        assert!((rb.azimuth.unwrap() - 270.0).abs() < 1e-9);
    }
}
