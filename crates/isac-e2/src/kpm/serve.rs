//! The node's side of KPM: which KPIs it measures, what subscription it
//! admits, and the indications it sends.
//!
//! Each CPI is one granularity period: one `MeasurementDataItem` of the
//! node's KPIs. The subscription's reporting period, on the sensor clock
//! (the reports' CPI times), decides how many go in one indication: the
//! CPIs of a period are sent together once the period is complete (as soon
//! as the next CPI, at the last spacing, would fall past it), so a period
//! shorter than the CPI gives one indication per CPI. A subscription names
//! measurements; the node reports those of [`KPIS`] it was asked for, in
//! the order asked. Names it does not measure are left out of the report
//! and logged once per subscription (a stock xApp asking only for 3GPP DRB
//! counters gets every KPI of the node instead, with the measurement names
//! in the message, so what it reads is never unnamed). Report style 4's UE
//! conditions are taken as met by the sensing UE, the one UE the node
//! serves (it has no slices or QoS state to test them against); format 3
//! carries that UE's report.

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

/// The node's KPIs, in the order the RAN function description lists them
/// (a subscription's `measID` k is the k-th, from 1).
pub const KPIS: [Kpi; 8] = [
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
    Kpi {
        name: "ISAC.CfarCrossRate",
        meaning: "CFAR crossings per cell tested in the CPI: the realized false-alarm rate where no target is present, above it where targets are (real; 0 when the cells are unknown)",
    },
    Kpi {
        name: "ISAC.CellsTested",
        meaning: "CFAR cells under test in the CPI (integer)",
    },
    Kpi {
        name: "ISAC.CpiLatencyMs",
        meaning: "the PHY's time on the CPI plus the report's wait in the node until its KPM indication is encoded, ms (real)",
    },
    Kpi {
        name: "ISAC.SrsPrbs",
        meaning: "PRBs of the SRS the node senses (integer; 0 when not configured)",
    },
];

/// What a KPI needs beyond the report: figures the node measured or was
/// configured with for this CPI.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CpiInputs {
    /// PHY time on the CPI plus the wait in the node, ms.
    pub latency_ms: f64,
    /// CFAR cells under test (0: unknown).
    pub cells_tested: usize,
    /// PRBs of the sensed SRS (0: not configured).
    pub srs_prbs: u32,
}

/// The KPI's value for one report.
pub fn measure(kpi: usize, r: &DetectionReport, cpi: &CpiInputs) -> Record {
    let sat = |n: usize| Record::Integer(n.min(u32::MAX as usize) as u32);
    match kpi {
        0 => sat(r.detections.len()),
        1 => sat(r.crossers),
        2 => sat(r.dropped),
        3 => Record::Real(r.operating.pfa_nominal),
        4 => Record::Real(if cpi.cells_tested > 0 {
            r.crossers as f64 / cpi.cells_tested as f64
        } else {
            0.0
        }),
        5 => sat(cpi.cells_tested),
        6 => Record::Real(cpi.latency_ms.max(0.0)),
        _ => Record::Integer(cpi.srs_prbs),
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

/// One CPI's measurements: the plan's KPIs of report `r`.
pub fn record(plan: &Plan, r: &DetectionReport, cpi: &CpiInputs) -> DataItem {
    DataItem {
        record: plan.kpis.iter().map(|&k| measure(k, r, cpi)).collect(),
        incomplete: false,
    }
}

/// The (header, message) of one KPM indication carrying `items` (one per
/// CPI, oldest first), collected from `collect_start_us` (Unix µs); each
/// item's granularity period is `granularity_ms` (the CPI; 0: the one the
/// subscription asked for).
pub fn batch_indication(
    plan: &Plan,
    items: Vec<DataItem>,
    granularity_ms: u32,
    collect_start_us: u64,
    plmn: [u8; 3],
) -> (IndicationHeader, IndicationMessage) {
    let header = IndicationHeader {
        collect_start: collect_start_us,
        sender_name: Some("isac-uav".into()),
        sender_type: Some("gNB".into()),
        vendor_name: None,
    };
    let granularity = if granularity_ms > 0 {
        granularity_ms
    } else {
        plan.granularity_ms
    };
    let f1 = Format1 {
        data: items,
        info: Some(
            plan.kpis
                .iter()
                .map(|&k| MeasInfo::named(KPIS[k].name))
                .collect(),
        ),
        granularity_ms: Some(granularity.max(1)),
    };
    let message = if plan.per_ue {
        IndicationMessage::F3(vec![(sensing_ue(plmn), f1)])
    } else {
        IndicationMessage::F1(f1)
    };
    (header, message)
}

/// The (header, message) of a KPM indication of one report alone; the
/// header's collection start is `collect_start_us` (Unix µs).
pub fn indication(
    plan: &Plan,
    r: &DetectionReport,
    cpi: &CpiInputs,
    collect_start_us: u64,
    plmn: [u8; 3],
) -> (IndicationHeader, IndicationMessage) {
    batch_indication(plan, vec![record(plan, r, cpi)], 0, collect_start_us, plmn)
}

/// A subscription's CPIs held until their reporting period is complete,
/// on the sensor clock. Periods start at the first CPI's time.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Batch {
    /// End of the period being filled, s; `None` before the first CPI.
    boundary_s: Option<f64>,
    /// The previous CPI's time, s (its spacing predicts the next CPI's).
    last_t_s: Option<f64>,
    /// Unix µs at the batch's first CPI (its collection start).
    start_us: u64,
    items: Vec<DataItem>,
}

/// A batch ready to send: its collection start (Unix µs) and its CPIs.
pub type Ready = (u64, Vec<DataItem>);

impl Batch {
    /// CPIs held, not yet sent.
    pub fn held(&self) -> usize {
        self.items.len()
    }

    /// Add the CPI at sensor time `t_s` (received at `now_us`) under a
    /// reporting period of `period_s`: the batches it completes, oldest
    /// first (none, or one; two when the CPI jumped past a period the last
    /// spacing did not foresee).
    pub fn push(&mut self, period_s: f64, t_s: f64, now_us: u64, item: DataItem) -> Vec<Ready> {
        // Within a microsecond counts as on the boundary.
        const EPS_S: f64 = 1e-6;
        let period = period_s.max(1e-3);
        let mut out = Vec::new();
        let boundary = match self.boundary_s {
            None => t_s + period,
            Some(b) if t_s >= b - EPS_S => {
                out.extend(self.take());
                b + (((t_s - b) / period).floor() + 1.0) * period
            }
            Some(b) => b,
        };
        if self.items.is_empty() {
            self.start_us = now_us;
        }
        self.items.push(item);
        let next_t = self.last_t_s.map(|prev| t_s + (t_s - prev));
        self.last_t_s = Some(t_s);
        self.boundary_s = Some(boundary);
        if next_t.is_some_and(|n| n >= boundary - EPS_S) {
            out.extend(self.take());
        }
        out
    }

    /// Whatever is held (at the end of the stream or of the subscription).
    pub fn take(&mut self) -> Option<Ready> {
        (!self.items.is_empty()).then(|| (self.start_us, std::mem::take(&mut self.items)))
    }
}

/// The node's KPM RAN function item for E2 Setup, under `id`.
pub fn ran_function(id: u16) -> crate::codec::RanFunction {
    crate::codec::RanFunction {
        id,
        definition: super::RanFunctionDescription::node().encode(),
        revision: super::KPM_REVISION,
        oid: super::KPM_OID.into(),
    }
}

/// An admitted KPM subscription.
#[derive(Debug, Clone, PartialEq)]
pub struct Subscription {
    /// RICrequestID.
    pub request_id: crate::codec::RicRequestId,
    /// RANfunctionID (the node's KPM id).
    pub ran_function_id: u16,
    /// The admitted action.
    pub action_id: u8,
    /// What to report and how.
    pub plan: Plan,
    /// The CPIs of the reporting period not yet sent.
    pub batch: Batch,
}

/// Answer a KPM RIC Subscription Request: the first REPORT action whose
/// definition [`admit`] takes is admitted, every other one not admitted
/// ("action not supported"); none admitted is a Subscription Failure.
pub fn answer(
    req: &crate::codec::RicSubscriptionRequest,
) -> (crate::codec::E2apPdu, Option<Subscription>) {
    use crate::codec::{
        Cause, CauseRicRequest, E2apPdu, RicActionType, RicSubscriptionFailure,
        RicSubscriptionResponse,
    };
    let mut chosen: Option<Subscription> = None;
    let mut not_admitted = Vec::new();
    for a in &req.actions {
        let plan = if a.action_type != RicActionType::Report {
            Err("not a REPORT action".to_string())
        } else if chosen.is_some() {
            Err("one KPM action per subscription".to_string())
        } else {
            admit(&req.event_trigger, a.definition.as_deref())
        };
        match plan {
            Ok(plan) => {
                if !plan.unknown.is_empty() {
                    tracing::warn!(
                        unknown = ?plan.unknown,
                        reported = ?plan.kpis.iter().map(|&k| KPIS[k].name).collect::<Vec<_>>(),
                        "e2 node: KPM subscription names measurements the node does not make; they are left out"
                    );
                }
                tracing::info!(
                    action = a.id,
                    dialect = plan.dialect.name(),
                    style = plan.style,
                    period_ms = plan.period_ms,
                    "e2 node: KPM action admitted"
                );
                chosen = Some(Subscription {
                    request_id: req.request_id,
                    ran_function_id: req.ran_function_id,
                    action_id: a.id,
                    plan,
                    batch: Batch::default(),
                });
            }
            Err(why) => {
                tracing::warn!(action = a.id, %why, "e2 node: KPM action not admitted");
                not_admitted.push((a.id, Cause::RicRequest(CauseRicRequest::ActionNotSupported)));
            }
        }
    }
    match chosen {
        Some(s) => (
            E2apPdu::RicSubscriptionResponse(RicSubscriptionResponse {
                request_id: req.request_id,
                ran_function_id: req.ran_function_id,
                admitted: vec![s.action_id],
                not_admitted: (!not_admitted.is_empty()).then_some(not_admitted),
            }),
            Some(s),
        ),
        None => (
            E2apPdu::RicSubscriptionFailure(RicSubscriptionFailure {
                request_id: req.request_id,
                ran_function_id: req.ran_function_id,
                cause: Cause::RicRequest(CauseRicRequest::ActionNotSupported),
            }),
            None,
        ),
    }
}

/// The RIC Indication carrying one report's KPM measurements alone.
pub fn indication_pdu(
    s: &Subscription,
    r: &DetectionReport,
    cpi: &CpiInputs,
    sn: u16,
    collect_start_us: u64,
    plmn: [u8; 3],
) -> crate::codec::E2apPdu {
    batch_pdu(
        s,
        (collect_start_us, vec![record(&s.plan, r, cpi)]),
        0,
        sn,
        plmn,
    )
}

/// The RIC Indication carrying one batch (see [`batch_indication`]).
pub fn batch_pdu(
    s: &Subscription,
    (collect_start_us, items): Ready,
    granularity_ms: u32,
    sn: u16,
    plmn: [u8; 3],
) -> crate::codec::E2apPdu {
    use crate::codec::{E2apPdu, RicIndication, RicIndicationType};
    let (h, m) = batch_indication(&s.plan, items, granularity_ms, collect_start_us, plmn);
    E2apPdu::RicIndication(RicIndication {
        request_id: s.request_id,
        ran_function_id: s.ran_function_id,
        action_id: s.action_id,
        sn: Some(sn),
        indication_type: RicIndicationType::Report,
        header: h.encode_in(s.plan.dialect),
        message: m.encode(s.plan.dialect),
        call_process_id: None,
    })
}
