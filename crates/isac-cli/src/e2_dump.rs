//! `isac e2 dump FILE.pcap`: every E2AP PDU of an `e2.pcap`, decoded, with
//! its SM-SENS and E2SM-KPM payloads decoded too (stock Wireshark decodes
//! every RAN-function payload as E2SM-KPM and marks SM-SENS malformed; this
//! always works). Which service model a RAN function id carries is learnt
//! from the capture's E2 Setup Requests (their RAN function OIDs); before
//! one is seen, SM-SENS is tried first, then KPM.

use anyhow::{bail, Context, Result};
use isac_e2::codec::*;
use isac_e2::kpm;
use isac_e2::smsens::{self, ActionDefinition, EventTrigger, RanFunctionDefinition};
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::PathBuf;

/// `isac e2`: tools for the E2 link.
#[derive(Debug, clap::Args)]
pub struct E2Args {
    #[command(subcommand)]
    cmd: E2Cmd,
}

#[derive(Debug, clap::Subcommand)]
enum E2Cmd {
    /// Print every PDU of an e2.pcap decoded: message, IEs and SM-SENS /
    /// E2SM-KPM payloads. Exits non-zero if any frame does not decode.
    Dump {
        /// The capture (an e2.pcap written by `isac run --e2 tcp`, `isac xapp`
        /// or `isac gnb --pcap`).
        file: PathBuf,
        /// Also check each PDU against what FlexRIC's decoder asserts
        /// (docs/e2-interop.md) and count the refusals as failures.
        #[arg(long)]
        strict: bool,
    },
}

/// Run `isac e2 ...`.
pub fn e2(a: E2Args) -> Result<()> {
    match a.cmd {
        E2Cmd::Dump { file, strict } => dump(&file, strict),
    }
}

fn dump(file: &std::path::Path, strict: bool) -> Result<()> {
    let recs = isac_e2::pcap::read(file).with_context(|| format!("reading {}", file.display()))?;
    let (mut bad, mut refused) = (0usize, 0usize);
    let mut out = String::new();
    let mut sms = HashMap::new();
    for (i, r) in recs.iter().enumerate() {
        let head = format!(
            "frame {} t={}.{:06} {} -> {} {} octets",
            i + 1,
            r.time.0,
            r.time.1,
            r.src,
            r.dst,
            r.pdu.len()
        );
        match E2apPdu::decode(&r.pdu) {
            Ok(pdu) => {
                let _ = writeln!(out, "{head} {}", pdu.name());
                if strict {
                    match check_flexric(&r.pdu, &pdu) {
                        Ok(()) => out.push_str("  flexric-strict: ok\n"),
                        Err(e) => {
                            refused += 1;
                            let _ = writeln!(out, "  flexric-strict: REFUSED {e}");
                        }
                    }
                }
                render(&mut out, &pdu, &mut sms);
            }
            Err(e) => {
                bad += 1;
                let _ = writeln!(out, "{head} UNDECODABLE: {e}");
            }
        }
        // Flush per frame: a capture can be large.
        print!("{out}");
        out.clear();
    }
    println!(
        "{} frames, {} decoded, {bad} undecodable{}",
        recs.len(),
        recs.len() - bad,
        if strict {
            format!(", {refused} refused by the FlexRIC strict check")
        } else {
            String::new()
        }
    );
    if bad > 0 || refused > 0 {
        bail!(
            "{}: {bad} undecodable, {refused} refused frames",
            file.display()
        );
    }
    Ok(())
}

fn hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02x}")).collect()
}

fn line(out: &mut String, indent: usize, text: impl std::fmt::Display) {
    let _ = writeln!(out, "{:indent$}{text}", "");
}

/// The service model of a RAN function, from the E2 Setup's OID.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Sm {
    Sens,
    Kpm,
}

/// Which payload of a service model. A KPM indication header is read in
/// the dialect of its message (FlexRIC's orders the timestamp's octets its
/// own way); SM-SENS has one.
#[derive(Debug, Clone, Copy)]
enum Part {
    Definition,
    Trigger,
    Action,
    Header(kpm::Dialect),
    Message,
}

/// The dialect a KPM indication message reads in (standard when neither).
fn message_dialect(message: &[u8]) -> kpm::Dialect {
    kpm::message::IndicationMessage::decode_any(message).map_or(kpm::Dialect::Standard, |(_, d)| d)
}

fn decode_sens(part: Part, b: &[u8]) -> Result<String, isac_e2::per::DecodeError> {
    Ok(match part {
        Part::Definition => format!("{:?}", RanFunctionDefinition::decode(b)?),
        Part::Trigger => format!("{:?}", EventTrigger::decode(b)?),
        Part::Action => format!("{:?}", ActionDefinition::decode(b)?),
        Part::Header(_) => format!("{:?}", smsens::IndicationHeader::decode(b)?),
        Part::Message => format!("{:?}", smsens::IndicationMessage::decode(b)?),
    })
}

fn decode_kpm(part: Part, b: &[u8]) -> Result<String, isac_e2::per::DecodeError> {
    Ok(match part {
        Part::Definition => format!("{:?}", kpm::RanFunctionDescription::decode(b)?),
        Part::Trigger => format!("{:?}", kpm::EventTrigger::decode(b)?),
        Part::Action => {
            let (a, d) = kpm::action::ActionDefinition::decode_any(b)?;
            format!("({} dialect) {a:?}", d.name())
        }
        Part::Header(d) => format!(
            "({} dialect) {:?}",
            d.name(),
            kpm::IndicationHeader::decode_in(b, d)?
        ),
        Part::Message => {
            let (m, d) = kpm::message::IndicationMessage::decode_any(b)?;
            format!("({} dialect) {m:?}", d.name())
        }
    })
}

/// A service-model payload: decoded as the RAN function's model (or, not
/// known yet, as whichever reads it), or why not, with its octets.
fn payload(out: &mut String, name: &str, b: &[u8], sm: Option<Sm>, part: Part) {
    let sens = || decode_sens(part, b).map(|v| ("SM-SENS", v));
    let kpm = || decode_kpm(part, b).map(|v| ("E2SM-KPM", v));
    let got = match sm {
        Some(Sm::Sens) => sens(),
        Some(Sm::Kpm) => kpm(),
        None => sens().or_else(|e| kpm().map_err(|_| e)),
    };
    match got {
        Ok((model, v)) => line(
            out,
            4,
            format_args!("{name} ({} octets, {model}): {v}", b.len()),
        ),
        Err(e) => {
            let model = if sm == Some(Sm::Kpm) {
                "E2SM-KPM"
            } else {
                "SM-SENS"
            };
            line(
                out,
                4,
                format_args!("{name} ({} octets) not {model} ({e}): {}", b.len(), hex(b)),
            )
        }
    }
}

fn request_id(r: &RicRequestId) -> String {
    format!("requestor {} instance {}", r.requestor, r.instance)
}

fn component(t: ComponentInterfaceType, id: &ComponentId) -> String {
    format!("interface {} id {id:?}", t.asn1_name())
}

fn render(out: &mut String, pdu: &E2apPdu, sms: &mut HashMap<u16, Sm>) {
    match pdu {
        E2apPdu::E2SetupRequest(m) => {
            for f in &m.ran_functions {
                if f.oid == smsens::SM_SENS_OID {
                    sms.insert(f.id, Sm::Sens);
                } else if f.oid == kpm::KPM_OID {
                    sms.insert(f.id, Sm::Kpm);
                }
            }
            line(out, 2, format_args!("TransactionID {}", m.transaction_id));
            line(out, 2, format_args!("GlobalE2node-ID {:?}", m.node_id));
            for f in &m.ran_functions {
                line(
                    out,
                    2,
                    format_args!(
                        "RANfunction id {} revision {} OID {}",
                        f.id, f.revision, f.oid
                    ),
                );
                payload(
                    out,
                    "ranFunctionDefinition",
                    &f.definition,
                    sms.get(&f.id).copied(),
                    Part::Definition,
                );
            }
            for c in &m.components {
                line(
                    out,
                    2,
                    format_args!(
                        "E2nodeComponentConfigAddition {}",
                        component(c.interface_type, &c.component_id)
                    ),
                );
                payload(
                    out,
                    "requestPart",
                    &c.request_part,
                    Some(Sm::Sens),
                    Part::Definition,
                );
                payload(
                    out,
                    "responsePart",
                    &c.response_part,
                    Some(Sm::Sens),
                    Part::Action,
                );
            }
        }
        E2apPdu::E2SetupResponse(m) => {
            line(out, 2, format_args!("TransactionID {}", m.transaction_id));
            line(out, 2, format_args!("GlobalRIC-ID {:?}", m.ric_id));
            line(
                out,
                2,
                format_args!("RANfunctionsAccepted (id, revision) {:?}", m.accepted),
            );
            line(
                out,
                2,
                format_args!("RANfunctionsRejected (id, cause) {:?}", m.rejected),
            );
            for a in &m.component_acks {
                line(
                    out,
                    2,
                    format_args!(
                        "E2nodeComponentConfigAdditionAck {} {} {:?}",
                        component(a.interface_type, &a.component_id),
                        a.outcome.asn1_name(),
                        a.failure_cause
                    ),
                );
            }
        }
        E2apPdu::E2SetupFailure(m) => {
            line(
                out,
                2,
                format_args!(
                    "TransactionID {} cause {:?} time-to-wait {:?}",
                    m.transaction_id, m.cause, m.time_to_wait
                ),
            );
        }
        E2apPdu::RicSubscriptionRequest(m) => {
            line(
                out,
                2,
                format_args!(
                    "RICrequestID {} RANfunctionID {}",
                    request_id(&m.request_id),
                    m.ran_function_id
                ),
            );
            let sm = sms.get(&m.ran_function_id).copied();
            payload(
                out,
                "ricEventTriggerDefinition",
                &m.event_trigger,
                sm,
                Part::Trigger,
            );
            for a in &m.actions {
                line(
                    out,
                    2,
                    format_args!(
                        "action {} {} subsequent {:?}",
                        a.id,
                        a.action_type.asn1_name(),
                        a.subsequent
                    ),
                );
                if let Some(d) = &a.definition {
                    payload(out, "ricActionDefinition", d, sm, Part::Action);
                }
            }
        }
        E2apPdu::RicSubscriptionResponse(m) => {
            line(
                out,
                2,
                format_args!(
                    "RICrequestID {} RANfunctionID {} admitted {:?} not-admitted {:?}",
                    request_id(&m.request_id),
                    m.ran_function_id,
                    m.admitted,
                    m.not_admitted
                ),
            );
        }
        E2apPdu::RicSubscriptionFailure(m) | E2apPdu::RicSubscriptionDeleteFailure(m) => {
            line(
                out,
                2,
                format_args!(
                    "RICrequestID {} RANfunctionID {} cause {:?}",
                    request_id(&m.request_id),
                    m.ran_function_id,
                    m.cause
                ),
            );
        }
        E2apPdu::RicSubscriptionDeleteRequest(m) | E2apPdu::RicSubscriptionDeleteResponse(m) => {
            line(
                out,
                2,
                format_args!(
                    "RICrequestID {} RANfunctionID {}",
                    request_id(&m.request_id),
                    m.ran_function_id
                ),
            );
        }
        E2apPdu::RicIndication(m) => {
            line(out, 2, format_args!("RICrequestID {} RANfunctionID {} action {} SN {:?} type {} call-process-id {:?}", request_id(&m.request_id), m.ran_function_id, m.action_id, m.sn, m.indication_type.asn1_name(), m.call_process_id.as_deref().map(hex)));
            let sm = sms.get(&m.ran_function_id).copied();
            if sm == Some(Sm::Kpm) {
                let d = message_dialect(&m.message);
                payload(out, "header", &m.header, sm, Part::Header(d));
                payload(out, "message", &m.message, sm, Part::Message);
            } else {
                match smsens::decode_indication(m) {
                    Ok((h, msg)) => {
                        line(
                            out,
                            4,
                            format_args!("header ({} octets, SM-SENS): {h:?}", m.header.len()),
                        );
                        line(
                            out,
                            4,
                            format_args!("message ({} octets, SM-SENS): {msg:?}", m.message.len()),
                        );
                    }
                    Err(_) if sm.is_none() && decode_kpm(Part::Message, &m.message).is_ok() => {
                        let d = message_dialect(&m.message);
                        payload(out, "header", &m.header, Some(Sm::Kpm), Part::Header(d));
                        payload(out, "message", &m.message, Some(Sm::Kpm), Part::Message);
                    }
                    Err(e) => line(
                        out,
                        4,
                        format_args!(
                            "not SM-SENS ({e}): header {} message {}",
                            hex(&m.header),
                            hex(&m.message)
                        ),
                    ),
                }
            }
        }
        E2apPdu::ErrorIndication(m) => {
            line(
                out,
                2,
                format_args!(
                    "TransactionID {:?} RICrequestID {:?} RANfunctionID {:?} cause {:?}",
                    m.transaction_id,
                    m.request_id.as_ref().map(request_id),
                    m.ran_function_id,
                    m.cause
                ),
            );
        }
    }
}
