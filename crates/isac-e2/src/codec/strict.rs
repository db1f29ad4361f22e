//! The strict check: what FlexRIC's E2AP v2.03 decoder (and its nearRT-RIC
//! handlers) assert beyond the ASN.1. A PDU that passes [`E2apPdu::decode`]
//! but fails here is one that FlexRIC's default (asserting) build aborts on.
//! Each refusal names the message, the IE and where FlexRIC asserts the rule
//! (the full list, with its reasons, is `docs/e2-interop.md`).
//!
//! Rules on the wire form (IE positions and criticalities) are checked on an
//! outline of the PDU read here; rules on values on the typed PDU.

use super::*;
use crate::per::{DecodeError, PerReader};

/// How a received PDU is checked beyond its decoding.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Strictness {
    /// The ASN.1 only (what [`E2apPdu::decode`] checks).
    #[default]
    Asn1,
    /// Also everything FlexRIC's v2.03 decoder and RIC handlers assert.
    FlexRic,
}

/// A PDU FlexRIC's asserting build would abort on.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{message}: {ie}: {rule} (asserted in FlexRIC's {file}, {function})")]
pub struct StrictError {
    /// The E2AP message (e.g. `E2setupRequest`).
    pub message: &'static str,
    /// The IE or field the rule is about (e.g. `e2nodeComponentRequestPart`).
    pub ie: String,
    /// What is wrong.
    pub rule: String,
    /// FlexRIC's source file that asserts the rule.
    pub file: &'static str,
    /// The function in it.
    pub function: &'static str,
}

/// Why a strict decode failed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum StrictDecodeError {
    /// Not even valid for the ASN.1 (see [`E2apPdu::decode`]).
    #[error("{0}")]
    Decode(#[from] DecodeError),
    /// Valid ASN.1 that FlexRIC refuses.
    #[error("{0}")]
    Refused(#[from] StrictError),
}

const DEC: &str = "src/lib/e2ap/v2_03/dec/e2ap_msg_dec_asn.c";
const RIC: &str = "src/ric/msg_handler_ric.c";

/// FlexRIC's receive buffer (`src/lib/ep/e2ap_ep.c`): a message must be
/// strictly shorter.
pub const FLEXRIC_RECV_BUFFER: usize = 32 * 1024;
/// FlexRIC reads the RAN function id of a subscription response against
/// `MAX_NUM_RAN_FUNC_ID` (256), not the ASN.1's 4095.
pub const FLEXRIC_MAX_RAN_FUNCTION_ID: u16 = 255;

/// The RAN function ids a stock nearRT-RIC has service-model plugins for
/// (the `SM_*_ID` constants of FlexRIC's `src/sm/`): KPM 2, RC 3, MAC 142,
/// RLC 143, PDCP 144, SLICE 145, TC 146, GTP 148.
pub const FLEXRIC_STOCK_RAN_FUNCTIONS: [u16; 8] = [2, 3, 142, 143, 144, 145, 146, 148];

/// What a stock nearRT-RIC (the plugins of [`FLEXRIC_STOCK_RAN_FUNCTIONS`])
/// does with an E2 Setup beyond its decoder: `accept_ran_func` looks every
/// offered RAN function up among its plugins and asserts on the first it has
/// none for ("Unknown RAN function ID from the agent received"), which ends
/// the RIC. Not part of [`check_flexric`]: a RIC with other plugins (an
/// SM-SENS one) accepts other ids.
pub fn check_flexric_stock_ric(setup: &E2SetupRequest) -> Result<(), StrictError> {
    match setup
        .ran_functions
        .iter()
        .find(|f| !FLEXRIC_STOCK_RAN_FUNCTIONS.contains(&f.id))
    {
        None => Ok(()),
        Some(f) => Err(StrictError {
            message: "E2setupRequest",
            ie: format!("RANfunction-Item {} ({})", f.id, f.oid),
            rule: format!(
                "no service-model plugin for RAN function {} in a stock nearRT-RIC (it has {:?}): \"Unknown RAN function ID from the agent received\"",
                f.id, FLEXRIC_STOCK_RAN_FUNCTIONS
            ),
            file: "src/ric/generate_setup_response.c",
            function: "accept_ran_func",
        }),
    }
}

impl E2apPdu {
    /// Decode, then check with `strictness`.
    pub fn decode_strict(
        bytes: &[u8],
        strictness: Strictness,
    ) -> Result<E2apPdu, StrictDecodeError> {
        let pdu = E2apPdu::decode(bytes)?;
        if strictness == Strictness::FlexRic {
            check_flexric(bytes, &pdu)?;
        }
        Ok(pdu)
    }
}

/// The wire form of one PDU: the procedure's criticality and each IE's id,
/// criticality and value octets, in order.
struct Outline {
    crit: Criticality,
    ies: Vec<(u16, Criticality, Vec<u8>)>,
}

fn outline(bytes: &[u8]) -> Result<Outline, DecodeError> {
    let mut r = PerReader::new(bytes);
    r.bit("E2AP-PDU")?;
    r.constrained(0, 2, "E2AP-PDU")?;
    r.constrained(0, 255, "procedureCode")?;
    let crit = Criticality::dec(&mut r)?;
    let value = r.open("value")?;
    let mut r = PerReader::new(&value);
    r.bit("protocolIEs")?;
    let n = r.count(0, 65535, 24, "protocolIEs")?;
    let mut ies = Vec::with_capacity(n);
    for _ in 0..n {
        let id = r.constrained(0, 65535, "ProtocolIE-ID")? as u16;
        let c = Criticality::dec(&mut r)?;
        ies.push((id, c, r.open("ProtocolIE value")?.into_owned()));
    }
    Ok(Outline { crit, ies })
}

/// The (id, criticality) of each item of a ProtocolIE-SingleContainer list
/// that is a whole IE value.
fn items(value: &[u8], lb: usize, ub: usize) -> Result<Vec<(u16, Criticality)>, DecodeError> {
    let mut r = PerReader::new(value);
    let n = r.count(lb, ub, 24, "list")?;
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let id = r.constrained(0, 65535, "ProtocolIE-ID")? as u16;
        let c = Criticality::dec(&mut r)?;
        r.open("item")?;
        out.push((id, c));
    }
    Ok(out)
}

/// A rule checker for one message.
struct Rules<'a> {
    message: &'static str,
    file: &'static str,
    function: &'static str,
    o: &'a Outline,
}

type Res = Result<(), StrictError>;

impl Rules<'_> {
    fn fail(&self, ie: impl Into<String>, rule: impl Into<String>) -> StrictError {
        StrictError {
            message: self.message,
            ie: ie.into(),
            rule: rule.into(),
            file: self.file,
            function: self.function,
        }
    }
    fn ensure(&self, ok: bool, ie: impl Into<String>, rule: impl Into<String>) -> Res {
        if ok {
            Ok(())
        } else {
            Err(self.fail(ie, rule))
        }
    }
    fn proc_crit(&self, want: Criticality) -> Res {
        self.ensure(
            self.o.crit == want,
            "procedure criticality",
            format!(
                "{} where {} is required",
                self.o.crit.asn1_name(),
                want.asn1_name()
            ),
        )
    }
    fn count(&self, lo: usize, hi: usize) -> Res {
        let n = self.o.ies.len();
        self.ensure(
            (lo..=hi).contains(&n),
            "protocolIEs",
            format!("{n} IEs where {lo}..={hi} are read"),
        )
    }
    /// The IE at position `i` must be `id` with criticality `crit`.
    fn at(&self, i: usize, id: u16, crit: Criticality, name: &str) -> Res {
        match self.o.ies.get(i) {
            Some((got, c, _)) if *got == id => self.ensure(
                *c == crit,
                name,
                format!(
                    "criticality {} where {} is required",
                    c.asn1_name(),
                    crit.asn1_name()
                ),
            ),
            Some((got, _, _)) => Err(self.fail(
                name,
                format!("IE {i} is id {got}; FlexRIC reads {name} (id {id}) at that position"),
            )),
            None => Err(self.fail(name, format!("missing at position {i}"))),
        }
    }
    /// Every IE from position `from` must be one of `allowed` (id,
    /// criticality, name).
    fn rest(&self, from: usize, allowed: &[(u16, Criticality, &str)]) -> Res {
        for (id, c, _) in self.o.ies.iter().skip(from) {
            let Some((_, want, name)) = allowed.iter().find(|a| a.0 == *id) else {
                return Err(self.fail(
                    format!("IE id {id}"),
                    "not an IE FlexRIC decodes at this place in this message",
                ));
            };
            self.ensure(
                c == want,
                *name,
                format!(
                    "criticality {} where {} is required",
                    c.asn1_name(),
                    want.asn1_name()
                ),
            )?;
        }
        Ok(())
    }
    /// The items of list IE `id` must be `item_id` with `crit`.
    fn list_items(
        &self,
        id: u16,
        lb: usize,
        ub: usize,
        item_id: u16,
        crit: Criticality,
        name: &str,
    ) -> Res {
        let Some((_, _, v)) = self.o.ies.iter().find(|x| x.0 == id) else {
            return Ok(());
        };
        let its = items(v, lb, ub).map_err(|e| self.fail(name, e.to_string()))?;
        for (i, (got, c)) in its.into_iter().enumerate() {
            self.ensure(
                got == item_id,
                format!("{name}[{i}]"),
                format!("item IE id {got} where FlexRIC asserts {item_id}"),
            )?;
            self.ensure(
                c == crit,
                format!("{name}[{i}]"),
                format!(
                    "criticality {} where {} is required",
                    c.asn1_name(),
                    crit.asn1_name()
                ),
            )?;
        }
        Ok(())
    }
    fn non_empty(&self, b: &[u8], ie: impl Into<String>) -> Res {
        self.ensure(
            !b.is_empty(),
            ie,
            "empty OCTET STRING (FlexRIC's copy_ostring_to_ba asserts size > 0)",
        )
    }
}

/// A Cause: FlexRIC's `copy_cause` takes every root value; `lists` says
/// the cause is in a RANfunctionsRejected or RICaction-NotAdmitted item,
/// whose inline copy knows ricRequest values 0..=10 only and no e2Node.
fn cause(r: &Rules, c: &Cause, ie: &str, lists: bool) -> Res {
    match c {
        Cause::E2Node(_) if lists => Err(r.fail(
            ie,
            "an e2Node cause, which this list's decoder does not handle",
        )),
        Cause::RicRequest(v) if lists && (*v as u8) > 10 => Err(r.fail(
            ie,
            format!(
                "ricRequest cause {} past the 11 values this list's decoder knows",
                v.asn1_name()
            ),
        )),
        _ => Ok(()),
    }
}

fn component(r: &Rules, t: ComponentInterfaceType, id: &ComponentId, ie: &str) -> Res {
    let matches = matches!(
        (t, id),
        (ComponentInterfaceType::Ng, ComponentId::Ng { .. })
            | (ComponentInterfaceType::E1, ComponentId::E1 { .. })
            | (ComponentInterfaceType::F1, ComponentId::F1 { .. })
            | (ComponentInterfaceType::W1, ComponentId::W1 { .. })
            | (ComponentInterfaceType::S1, ComponentId::S1 { .. })
    );
    r.ensure(
        matches,
        ie,
        format!(
            "e2nodeComponentID does not match interface type {} (e2ap_dec_node_component_id)",
            t.asn1_name()
        ),
    )
}

/// Check `pdu` (decoded from `bytes`) against FlexRIC's rules.
pub fn check_flexric(bytes: &[u8], pdu: &E2apPdu) -> Result<(), StrictError> {
    use ie_id::*;
    use Criticality::{Ignore, Reject};
    let o = outline(bytes).map_err(|e| StrictError {
        message: "E2AP-PDU",
        ie: e.what.clone(),
        rule: e.to_string(),
        file: DEC,
        function: "e2ap_create_pdu",
    })?;
    let name = pdu.name();
    let size = Rules {
        message: name,
        file: "src/lib/ep/e2ap_ep.c",
        function: "e2ap_recv_sctp_msg",
        o: &o,
    };
    size.ensure(
        bytes.len() < FLEXRIC_RECV_BUFFER,
        "PDU",
        format!(
            "{} octets; the receive buffer is {FLEXRIC_RECV_BUFFER}",
            bytes.len()
        ),
    )?;
    let r = |function| Rules {
        message: name,
        file: DEC,
        function,
        o: &o,
    };
    match pdu {
        E2apPdu::E2SetupRequest(m) => {
            let r = r("e2ap_dec_setup_request");
            r.proc_crit(Reject)?;
            r.count(2, 4)?;
            r.at(0, TRANSACTION_ID, Reject, "TransactionID")?;
            r.at(1, GLOBAL_E2NODE_ID, Reject, "GlobalE2node-ID")?;
            r.rest(
                2,
                &[
                    (RAN_FUNCTIONS_ADDED, Reject, "RANfunctionsAdded"),
                    (
                        E2NODE_COMPONENT_CONFIG_ADDITION,
                        Reject,
                        "E2nodeComponentConfigAddition",
                    ),
                ],
            )?;
            r.ensure(
                m.ran_functions.len() < MAX_RAN_FUNCTIONS,
                "RANfunctionsAdded",
                format!(
                    "{} RAN functions; at most {} are read",
                    m.ran_functions.len(),
                    MAX_RAN_FUNCTIONS - 1
                ),
            )?;
            for (i, f) in m.ran_functions.iter().enumerate() {
                r.non_empty(
                    &f.definition,
                    format!("RANfunction-Item[{i}].ranFunctionDefinition"),
                )?;
                let sub = Rules {
                    function: "e2ap_dec_subscription_response",
                    ..r
                };
                sub.ensure(
                    f.id <= FLEXRIC_MAX_RAN_FUNCTION_ID,
                    format!("RANfunction-Item[{i}].ranFunctionID"),
                    format!("id {} is accepted here but every subscription response for it aborts (id < 256)", f.id),
                )?;
            }
            r.ensure(
                m.components.len() < MAX_E2NODE_COMPONENTS,
                "E2nodeComponentConfigAddition",
                format!(
                    "{} components; at most {} are read",
                    m.components.len(),
                    MAX_E2NODE_COMPONENTS - 1
                ),
            )?;
            r.list_items(
                E2NODE_COMPONENT_CONFIG_ADDITION,
                1,
                MAX_E2NODE_COMPONENTS,
                E2NODE_COMPONENT_CONFIG_ADDITION_ITEM,
                Reject,
                "E2nodeComponentConfigAddition-Item",
            )?;
            for (i, c) in m.components.iter().enumerate() {
                let item = format!("E2nodeComponentConfigAddition-Item[{i}]");
                component(&r, c.interface_type, &c.component_id, &item)?;
                r.non_empty(
                    &c.request_part,
                    format!("{item}.e2nodeComponentRequestPart"),
                )?;
                r.non_empty(
                    &c.response_part,
                    format!("{item}.e2nodeComponentResponsePart"),
                )?;
            }
        }
        E2apPdu::E2SetupResponse(m) => {
            let r = r("e2ap_dec_setup_response_success");
            r.proc_crit(Reject)?;
            r.count(2, 4)?;
            r.at(0, TRANSACTION_ID, Reject, "TransactionID")?;
            r.at(1, GLOBAL_RIC_ID, Reject, "GlobalRIC-ID")?;
            r.rest(
                2,
                &[
                    (RAN_FUNCTIONS_ACCEPTED, Reject, "RANfunctionsAccepted"),
                    (RAN_FUNCTIONS_REJECTED, Reject, "RANfunctionsRejected"),
                    (
                        E2NODE_COMPONENT_CONFIG_ADDITION_ACK,
                        Reject,
                        "E2nodeComponentConfigAdditionAck",
                    ),
                ],
            )?;
            r.list_items(
                RAN_FUNCTIONS_ACCEPTED,
                1,
                MAX_RAN_FUNCTIONS,
                RAN_FUNCTION_ID_ITEM,
                Ignore,
                "RANfunctionID-Item",
            )?;
            // FlexRIC reads rejected items as id 6 (RANfunctionID-Item)
            // where the standard has 7: any standard rejected item aborts.
            r.list_items(
                RAN_FUNCTIONS_REJECTED,
                1,
                MAX_RAN_FUNCTIONS,
                RAN_FUNCTION_ID_ITEM,
                Ignore,
                "RANfunctionIDcause-Item",
            )?;
            for (i, (_, c)) in m.rejected.iter().enumerate() {
                cause(&r, c, &format!("RANfunctionIDcause-Item[{i}].cause"), true)?;
            }
            r.list_items(
                E2NODE_COMPONENT_CONFIG_ADDITION_ACK,
                1,
                MAX_E2NODE_COMPONENTS - 1,
                E2NODE_COMPONENT_CONFIG_ADDITION_ACK_ITEM,
                Reject,
                "E2nodeComponentConfigAdditionAck-Item",
            )?;
            for (i, a) in m.component_acks.iter().enumerate() {
                component(
                    &r,
                    a.interface_type,
                    &a.component_id,
                    &format!("E2nodeComponentConfigAdditionAck-Item[{i}]"),
                )?;
            }
        }
        E2apPdu::E2SetupFailure(_) => {
            let r = r("e2ap_dec_setup_failure");
            r.proc_crit(Reject)?;
            r.count(2, 4)?;
            r.at(0, TRANSACTION_ID, Reject, "TransactionID")?;
            r.at(1, CAUSE, Ignore, "Cause")?;
            r.rest(2, &[(TIME_TO_WAIT, Ignore, "TimeToWait")])?;
        }
        E2apPdu::RicSubscriptionRequest(m) => {
            let r = r("e2ap_dec_subscription_request");
            r.count(3, 3)?;
            r.at(0, RIC_REQUEST_ID, Reject, "RICrequestID")?;
            r.at(1, RAN_FUNCTION_ID, Reject, "RANfunctionID")?;
            r.at(
                2,
                RIC_SUBSCRIPTION_DETAILS,
                Reject,
                "RICsubscriptionDetails",
            )?;
            for (i, a) in m.actions.iter().enumerate() {
                if let Some(d) = &a.definition {
                    r.non_empty(
                        d,
                        format!("RICaction-ToBeSetup-Item[{i}].ricActionDefinition"),
                    )?;
                }
            }
        }
        E2apPdu::RicSubscriptionResponse(m) => {
            let r = r("e2ap_dec_subscription_response");
            r.proc_crit(Reject)?;
            r.count(3, 4)?;
            r.at(0, RIC_REQUEST_ID, Reject, "RICrequestID")?;
            r.at(1, RAN_FUNCTION_ID, Reject, "RANfunctionID")?;
            r.at(2, RIC_ACTIONS_ADMITTED, Reject, "RICactions-Admitted")?;
            r.rest(
                3,
                &[(RIC_ACTIONS_NOT_ADMITTED, Reject, "RICactions-NotAdmitted")],
            )?;
            r.ensure(
                m.ran_function_id <= FLEXRIC_MAX_RAN_FUNCTION_ID,
                "RANfunctionID",
                format!("{} where < 256 is asserted", m.ran_function_id),
            )?;
            r.list_items(
                RIC_ACTIONS_ADMITTED,
                1,
                MAX_RIC_ACTIONS,
                RIC_ACTION_ADMITTED_ITEM,
                Ignore,
                "RICaction-Admitted-Item",
            )?;
            r.list_items(
                RIC_ACTIONS_NOT_ADMITTED,
                0,
                MAX_RIC_ACTIONS,
                RIC_ACTION_NOT_ADMITTED_ITEM,
                Reject,
                "RICaction-NotAdmitted-Item",
            )?;
            for (i, (_, c)) in m.not_admitted.iter().flatten().enumerate() {
                cause(
                    &r,
                    c,
                    &format!("RICaction-NotAdmitted-Item[{i}].cause"),
                    true,
                )?;
            }
        }
        E2apPdu::RicSubscriptionFailure(_) => {
            let r = r("e2ap_dec_subscription_failure");
            r.proc_crit(Reject)?;
            r.count(3, 3)?;
            r.at(0, RIC_REQUEST_ID, Reject, "RICrequestID")?;
            r.at(1, RAN_FUNCTION_ID, Reject, "RANfunctionID")?;
            r.at(2, CAUSE, Reject, "Cause")?;
            let h = Rules {
                file: RIC,
                function: "e2ap_handle_subscription_failure_ric",
                ..r
            };
            return Err(h.fail(
                "RICsubscriptionFailure",
                "decoded, then the nearRT-RIC's handler aborts (not implemented)",
            ));
        }
        E2apPdu::RicSubscriptionDeleteRequest(_) | E2apPdu::RicSubscriptionDeleteResponse(_) => {
            let r = r(if matches!(pdu, E2apPdu::RicSubscriptionDeleteRequest(_)) {
                "e2ap_dec_subscription_delete_request"
            } else {
                "e2ap_dec_subscription_delete_response"
            });
            r.proc_crit(Reject)?;
            r.count(2, 2)?;
            r.at(0, RIC_REQUEST_ID, Reject, "RICrequestID")?;
            r.at(1, RAN_FUNCTION_ID, Reject, "RANfunctionID")?;
        }
        E2apPdu::RicSubscriptionDeleteFailure(_) => {
            let r = r("e2ap_dec_subscription_delete_failure");
            return Err(r.fail(
                "RICsubscriptionDeleteFailure",
                "the decoder aborts on every one (untested code)",
            ));
        }
        E2apPdu::RicIndication(m) => {
            let r = r("e2ap_dec_indication");
            r.proc_crit(Ignore)?;
            r.count(5, 8)?;
            r.at(0, RIC_REQUEST_ID, Reject, "RICrequestID")?;
            r.at(1, RAN_FUNCTION_ID, Reject, "RANfunctionID")?;
            r.at(2, RIC_ACTION_ID, Reject, "RICactionID")?;
            r.rest(
                3,
                &[
                    (RIC_INDICATION_SN, Reject, "RICindicationSN"),
                    (RIC_INDICATION_TYPE, Reject, "RICindicationType"),
                    (RIC_INDICATION_HEADER, Reject, "RICindicationHeader"),
                    (RIC_INDICATION_MESSAGE, Reject, "RICindicationMessage"),
                    (RIC_CALL_PROCESS_ID, Reject, "RICcallProcessID"),
                ],
            )?;
            r.non_empty(&m.header, "RICindicationHeader")?;
            r.non_empty(&m.message, "RICindicationMessage")?;
            if let Some(c) = &m.call_process_id {
                r.non_empty(c, "RICcallProcessID")?;
            }
        }
        E2apPdu::ErrorIndication(_) => {
            let r = r("e2ap_dec_error_indication");
            return Err(r.fail(
                "ErrorIndication",
                "the decoder aborts on every one (untested code), and so does the RIC's handler",
            ));
        }
    }
    Ok(())
}
