//! The node's side of KPM: which KPIs it measures, what subscription it
//! admits, and the indication it sends for each CPI's report.
//!
//! The node sends one KPM indication per CPI (the CPI is its measurement
//! granularity; the subscription's reporting period is recorded, not used
//! to batch). A subscription names measurements; the node reports those of
//! [`KPIS`] it was asked for, in the order asked. Names it does not measure
//! are left out of the report and logged once per subscription (a stock
//! xApp asking only for 3GPP DRB counters gets every KPI of the node
//! instead, with the measurement names in the message, so what it reads is
//! never unnamed). Report style 4's UE conditions are taken as met by the
//! sensing UE, the one UE the node serves (it has no slices or QoS state to
//! test them against); format 3 carries that UE's report.

use super::action::{ActionDefinition, ActionFormat};
use super::message::{DataItem, Format1, IndicationMessage, Record};
use super::{Dialect, EventTrigger, GnbUeId, IndicationHeader, MeasInfo, MeasType};
use isac_types::DetectionReport;

/// One KPI the node measures per CPI.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Kpi {
    /// The measurement name (not a 3GPP TS 28.552 name: these are the
    /// sensing node's own).
    pub name: &'static str,
    /// What it is, with its unit.
    pub meaning: &'static str,
}

/// The node's KPIs, in the order the RAN function description lists them.
pub const KPIS: [Kpi; 4] = [
    Kpi {
        name: "ISAC.DetPerCpi",
        meaning: "detections reported in the CPI (integer)",
    },
    Kpi {
        name: "ISAC.CfarCrossers",
        meaning: "CFAR threshold crossings before non-maximum suppression (integer)",
    },
    Kpi {
        name: "ISAC.DetDropped",
        meaning: "cells or detections lost to a capacity cap in the CPI (integer)",
    },
    Kpi {
        name: "ISAC.PfaNominal",
        meaning: "the detector's nominal false-alarm probability per cell (real)",
    },
];

/// The KPI's value for one report.
pub fn measure(kpi: usize, r: &DetectionReport) -> Record {
    let sat = |n: usize| Record::Integer(n.min(u32::MAX as usize) as u32);
    match kpi {
        0 => sat(r.detections.len()),
        1 => sat(r.crossers),
        2 => sat(r.dropped),
        _ => Record::Real(r.operating.pfa_nominal),
    }
}

/// An admitted KPM subscription's plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The dialect of the action definition, used for every indication.
    pub dialect: Dialect,
    /// The report style asked for (1 or 4).
    pub style: i64,
    /// Format 3 (per UE) rather than format 1.
    pub per_ue: bool,
    /// Indices into [`KPIS`], in the order reported.
    pub kpis: Vec<usize>,
    /// Requested names the node does not measure (left out).
    pub unknown: Vec<String>,
    /// The event trigger's reporting period, ms.
    pub period_ms: u32,
    /// The action's granularity period, ms.
    pub granularity_ms: u32,
}

/// Admit a KPM REPORT action: `Err` says why not (for the log; the
/// subscription is then refused with "action not supported").
pub fn admit(event_trigger: &[u8], action_definition: Option<&[u8]>) -> Result<Plan, String> {
    let trigger = EventTrigger::decode(event_trigger).map_err(|e| format!("event trigger: {e}"))?;
    let def = action_definition.ok_or("a KPM action needs an action definition")?;
    let (a, dialect) =
        ActionDefinition::decode_any(def).map_err(|e| format!("action definition: {e}"))?;
    let per_ue = match (&a.format, a.style) {
        (ActionFormat::F1(_), 1) => false,
        (ActionFormat::F4 { .. }, 4) => true,
        (_, s) => return Err(format!("report style {s} with a format it does not use")),
    };
    let sub = a.subscription();
    let mut kpis = Vec::new();
    let mut unknown = Vec::new();
    for m in &sub.measurements {
        let found = match &m.meas {
            MeasType::Name(n) => KPIS.iter().position(|k| k.name == n),
            MeasType::Id(i) => (*i as usize).checked_sub(1).filter(|&i| i < KPIS.len()),
        };
        match found {
            Some(k) if !kpis.contains(&k) => kpis.push(k),
            Some(_) => {}
            None => unknown.push(match &m.meas {
                MeasType::Name(n) => n.clone(),
                MeasType::Id(i) => format!("id {i}"),
            }),
        }
    }
    if kpis.is_empty() {
        kpis = (0..KPIS.len()).collect();
    }
    Ok(Plan {
        dialect,
        style: a.style,
        per_ue,
        kpis,
        unknown,
        period_ms: trigger.period_ms,
        granularity_ms: sub.granularity_ms,
    })
}

/// The sensing UE's id in format 3: AMF UE NGAP id 1 under the node's
/// PLMN, AMF region 1, set 1, pointer 0.
pub fn sensing_ue(plmn: [u8; 3]) -> GnbUeId {
    GnbUeId {
        amf_ue_ngap_id: 1,
        plmn,
        amf_region: 1,
        amf_set: 1,
        amf_pointer: 0,
    }
}

/// The (header, message) of the KPM indication for one report; the
/// header's collection start is `collect_start_us` (Unix µs).
pub fn indication(
    plan: &Plan,
    r: &DetectionReport,
    collect_start_us: u64,
    plmn: [u8; 3],
) -> (IndicationHeader, IndicationMessage) {
    let header = IndicationHeader {
        collect_start: collect_start_us,
        sender_name: Some("isac-uav".into()),
        sender_type: Some("gNB".into()),
        vendor_name: None,
    };
    let f1 = Format1 {
        data: vec![DataItem {
            record: plan.kpis.iter().map(|&k| measure(k, r)).collect(),
            incomplete: false,
        }],
        info: Some(
            plan.kpis
                .iter()
                .map(|&k| MeasInfo::named(KPIS[k].name))
                .collect(),
        ),
        granularity_ms: Some(plan.granularity_ms.max(1)),
    };
    let message = if plan.per_ue {
        IndicationMessage::F3(vec![(sensing_ue(plmn), f1)])
    } else {
        IndicationMessage::F1(f1)
    };
    (header, message)
}
