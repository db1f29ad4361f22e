//! Decoding: total on untrusted bytes (see the module docs of [`super`]).

use super::*;
use crate::per::{DResult, DecodeError, PerReader};
use std::borrow::Cow;

/// One decoded IE: id, criticality and its open-type octets.
struct RawIe<'a> {
    id: u16,
    crit: Criticality,
    value: Cow<'a, [u8]>,
}

fn raw_field<'a>(r: &mut PerReader<'a>, what: &str) -> DResult<RawIe<'a>> {
    let id = r.constrained(0, 65535, what)? as u16;
    let crit = Criticality::dec(r)?;
    let value = r.open(what)?;
    Ok(RawIe { id, crit, value })
}

/// Decode one IE value with its own reader (open types restart at bit 0).
fn inner<T>(ie: &RawIe<'_>, f: impl FnOnce(&mut PerReader) -> DResult<T>) -> DResult<T> {
    let mut r = PerReader::new(&ie.value);
    f(&mut r).map_err(|mut e| {
        e.what = format!("IE {} / {}", ie.id, e.what);
        e
    })
}

/// A SEQUENCE OF ProtocolIE-SingleContainer with the given item id.
fn dec_list<T>(
    r: &mut PerReader,
    lb: usize,
    ub: usize,
    item_id: u16,
    what: &str,
    f: impl Fn(&mut PerReader) -> DResult<T>,
) -> DResult<Vec<T>> {
    // Each item is at least id (16) + criticality (2) + a length octet.
    let n = r.count(lb, ub, 24, what)?;
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let ie = raw_field(r, what)?;
        if ie.id != item_id {
            return Err(r.invalid(
                what,
                format!("item IE id {} where {item_id} is required", ie.id),
            ));
        }
        out.push(inner(&ie, &f)?);
    }
    Ok(out)
}

fn seq_ext(r: &mut PerReader, what: &str) -> DResult<bool> {
    r.bit(what)
}

fn end_seq(r: &mut PerReader, ext: bool, what: &str) -> DResult<()> {
    if ext {
        r.skip_extensions(what)?;
    }
    Ok(())
}

fn dec_transaction_id(r: &mut PerReader) -> DResult<u8> {
    if r.bit("TransactionID")? {
        return Err(r.unsupported("TransactionID", "value outside 0..255"));
    }
    Ok(r.constrained(0, 255, "TransactionID")? as u8)
}

fn dec_ran_function_id(r: &mut PerReader) -> DResult<u16> {
    Ok(r.constrained(0, 4095, "RANfunctionID")? as u16)
}

fn dec_octets(r: &mut PerReader, what: &str) -> DResult<Vec<u8>> {
    Ok(r.unconstrained_octets(what)?.into_owned())
}

/// The IEs of a message, looked up by id, each taken at most once.
struct Ies<'a> {
    ies: Vec<Option<RawIe<'a>>>,
    message: &'static str,
}

impl<'a> Ies<'a> {
    fn read(r: &mut PerReader<'a>, message: &'static str, known: &[u16]) -> DResult<Ies<'a>> {
        let ext = r.bit(message)?;
        let n = r.count(0, 65535, 24, message)?;
        let mut ies: Vec<Option<RawIe<'a>>> = Vec::with_capacity(n);
        for _ in 0..n {
            let ie = raw_field(r, message)?;
            if !known.contains(&ie.id) {
                if ie.crit == Criticality::Reject {
                    return Err(r.unsupported(
                        message,
                        format!("IE id {} (criticality reject) not understood", ie.id),
                    ));
                }
                tracing::debug!(
                    message,
                    id = ie.id,
                    "skipping an IE this subset does not model"
                );
                continue;
            }
            if ies.iter().flatten().any(|x| x.id == ie.id) {
                return Err(r.invalid(message, format!("IE id {} twice", ie.id)));
            }
            ies.push(Some(ie));
        }
        if ext {
            r.skip_extensions(message)?;
        }
        Ok(Ies { ies, message })
    }

    fn take(&mut self, id: u16) -> Option<RawIe<'a>> {
        self.ies
            .iter_mut()
            .find(|x| x.as_ref().is_some_and(|i| i.id == id))
            .and_then(|x| x.take())
    }

    fn opt<T>(
        &mut self,
        id: u16,
        f: impl FnOnce(&mut PerReader) -> DResult<T>,
    ) -> DResult<Option<T>> {
        match self.take(id) {
            Some(ie) => inner(&ie, f).map(Some),
            None => Ok(None),
        }
    }

    fn req<T>(&mut self, id: u16, f: impl FnOnce(&mut PerReader) -> DResult<T>) -> DResult<T> {
        let message = self.message;
        self.opt(id, f)?.ok_or_else(|| DecodeError {
            what: message.to_string(),
            bit: 0,
            kind: crate::per::DecodeErrorKind::Invalid(format!("mandatory IE id {id} missing")),
        })
    }
}

fn dec_component_config_addition(r: &mut PerReader) -> DResult<ComponentConfigAddition> {
    let what = "E2nodeComponentConfigAddition-Item";
    let ext = seq_ext(r, what)?;
    let interface_type = ComponentInterfaceType::dec(r)?;
    let component_id = ComponentId::dec(r)?;
    let cext = seq_ext(r, "E2nodeComponentConfiguration")?;
    let request_part = dec_octets(r, "e2nodeComponentRequestPart")?;
    let response_part = dec_octets(r, "e2nodeComponentResponsePart")?;
    end_seq(r, cext, "E2nodeComponentConfiguration")?;
    end_seq(r, ext, what)?;
    Ok(ComponentConfigAddition {
        interface_type,
        component_id,
        request_part,
        response_part,
    })
}

fn dec_component_ack(r: &mut PerReader) -> DResult<ComponentConfigAdditionAck> {
    let what = "E2nodeComponentConfigAdditionAck-Item";
    let ext = seq_ext(r, what)?;
    let interface_type = ComponentInterfaceType::dec(r)?;
    let component_id = ComponentId::dec(r)?;
    let aext = seq_ext(r, "E2nodeComponentConfigurationAck")?;
    let has_cause = r.bit(what)?;
    let outcome = UpdateOutcome::dec(r)?;
    let failure_cause = if has_cause {
        Some(Cause::dec(r)?)
    } else {
        None
    };
    end_seq(r, aext, "E2nodeComponentConfigurationAck")?;
    end_seq(r, ext, what)?;
    Ok(ComponentConfigAdditionAck {
        interface_type,
        component_id,
        outcome,
        failure_cause,
    })
}

fn dec_action(r: &mut PerReader) -> DResult<RicActionToBeSetup> {
    let what = "RICaction-ToBeSetup-Item";
    let ext = seq_ext(r, what)?;
    let (has_def, has_sub) = (r.bit(what)?, r.bit(what)?);
    let id = r.constrained(0, 255, "ricActionID")? as u8;
    let action_type = RicActionType::dec(r)?;
    let definition = if has_def {
        Some(dec_octets(r, "ricActionDefinition")?)
    } else {
        None
    };
    let subsequent = if has_sub {
        let sext = seq_ext(r, "RICsubsequentAction")?;
        let kind = SubsequentActionType::dec(r)?;
        let time_to_wait = RicTimeToWait::dec(r)?;
        end_seq(r, sext, "RICsubsequentAction")?;
        Some(SubsequentAction { kind, time_to_wait })
    } else {
        None
    };
    end_seq(r, ext, what)?;
    Ok(RicActionToBeSetup {
        id,
        action_type,
        definition,
        subsequent,
    })
}

fn dec_ref(mut ies: Ies) -> DResult<RicSubscriptionRef> {
    Ok(RicSubscriptionRef {
        request_id: ies.req(ie_id::RIC_REQUEST_ID, RicRequestId::dec)?,
        ran_function_id: ies.req(ie_id::RAN_FUNCTION_ID, dec_ran_function_id)?,
    })
}

impl E2apPdu {
    /// Decode one APER-encoded PDU from untrusted bytes.
    pub fn decode(bytes: &[u8]) -> Result<E2apPdu, DecodeError> {
        use ie_id::*;
        let mut r = PerReader::new(bytes);
        if r.bit("E2AP-PDU")? {
            return Err(r.unsupported("E2AP-PDU", "extension alternative"));
        }
        let choice = r.constrained(0, 2, "E2AP-PDU")?;
        let code = r.constrained(0, 255, "procedureCode")? as u8;
        let _crit = Criticality::dec(&mut r)?;
        let value = r.open("value")?;
        let mut r = PerReader::new(&value);
        let r = &mut r;
        use proc_code::*;
        let pdu = match (choice, code) {
            (0, E2_SETUP) => {
                let mut ies = Ies::read(
                    r,
                    "E2setupRequest",
                    &[
                        TRANSACTION_ID,
                        GLOBAL_E2NODE_ID,
                        RAN_FUNCTIONS_ADDED,
                        E2NODE_COMPONENT_CONFIG_ADDITION,
                    ],
                )?;
                E2apPdu::E2SetupRequest(E2SetupRequest {
                    transaction_id: ies.req(TRANSACTION_ID, dec_transaction_id)?,
                    node_id: ies.req(GLOBAL_E2NODE_ID, GlobalE2NodeId::dec)?,
                    ran_functions: ies.req(RAN_FUNCTIONS_ADDED, |r| {
                        dec_list(
                            r,
                            1,
                            MAX_RAN_FUNCTIONS,
                            RAN_FUNCTION_ITEM,
                            "RANfunctions-List",
                            |r| {
                                let ext = seq_ext(r, "RANfunction-Item")?;
                                let id = dec_ran_function_id(r)?;
                                let definition = dec_octets(r, "ranFunctionDefinition")?;
                                let revision =
                                    r.constrained(0, 4095, "ranFunctionRevision")? as u16;
                                let oid = r.printable_ext(1, 1000, "ranFunctionOID")?;
                                end_seq(r, ext, "RANfunction-Item")?;
                                Ok(RanFunction {
                                    id,
                                    definition,
                                    revision,
                                    oid,
                                })
                            },
                        )
                    })?,
                    components: ies.req(E2NODE_COMPONENT_CONFIG_ADDITION, |r| {
                        dec_list(
                            r,
                            1,
                            MAX_E2NODE_COMPONENTS,
                            E2NODE_COMPONENT_CONFIG_ADDITION_ITEM,
                            "E2nodeComponentConfigAddition-List",
                            dec_component_config_addition,
                        )
                    })?,
                })
            }
            (1, E2_SETUP) => {
                let mut ies = Ies::read(
                    r,
                    "E2setupResponse",
                    &[
                        TRANSACTION_ID,
                        GLOBAL_RIC_ID,
                        RAN_FUNCTIONS_ACCEPTED,
                        RAN_FUNCTIONS_REJECTED,
                        E2NODE_COMPONENT_CONFIG_ADDITION_ACK,
                    ],
                )?;
                E2apPdu::E2SetupResponse(E2SetupResponse {
                    transaction_id: ies.req(TRANSACTION_ID, dec_transaction_id)?,
                    ric_id: ies.req(GLOBAL_RIC_ID, GlobalRicId::dec)?,
                    accepted: ies
                        .opt(RAN_FUNCTIONS_ACCEPTED, |r| {
                            dec_list(
                                r,
                                1,
                                MAX_RAN_FUNCTIONS,
                                RAN_FUNCTION_ID_ITEM,
                                "RANfunctionsID-List",
                                |r| {
                                    let ext = seq_ext(r, "RANfunctionID-Item")?;
                                    let id = dec_ran_function_id(r)?;
                                    let rev = r.constrained(0, 4095, "ranFunctionRevision")? as u16;
                                    end_seq(r, ext, "RANfunctionID-Item")?;
                                    Ok((id, rev))
                                },
                            )
                        })?
                        .unwrap_or_default(),
                    rejected: ies
                        .opt(RAN_FUNCTIONS_REJECTED, |r| {
                            dec_list(
                                r,
                                1,
                                MAX_RAN_FUNCTIONS,
                                RAN_FUNCTION_IE_CAUSE_ITEM,
                                "RANfunctionsIDcause-List",
                                |r| {
                                    let ext = seq_ext(r, "RANfunctionIDcause-Item")?;
                                    let id = dec_ran_function_id(r)?;
                                    let c = Cause::dec(r)?;
                                    end_seq(r, ext, "RANfunctionIDcause-Item")?;
                                    Ok((id, c))
                                },
                            )
                        })?
                        .unwrap_or_default(),
                    component_acks: ies.req(E2NODE_COMPONENT_CONFIG_ADDITION_ACK, |r| {
                        dec_list(
                            r,
                            1,
                            MAX_E2NODE_COMPONENTS,
                            E2NODE_COMPONENT_CONFIG_ADDITION_ACK_ITEM,
                            "E2nodeComponentConfigAdditionAck-List",
                            dec_component_ack,
                        )
                    })?,
                })
            }
            (2, E2_SETUP) => {
                let mut ies =
                    Ies::read(r, "E2setupFailure", &[TRANSACTION_ID, CAUSE, TIME_TO_WAIT])?;
                E2apPdu::E2SetupFailure(E2SetupFailure {
                    transaction_id: ies.req(TRANSACTION_ID, dec_transaction_id)?,
                    cause: ies.req(CAUSE, Cause::dec)?,
                    time_to_wait: ies.opt(TIME_TO_WAIT, TimeToWait::dec)?,
                })
            }
            (0, RIC_SUBSCRIPTION) => {
                let mut ies = Ies::read(
                    r,
                    "RICsubscriptionRequest",
                    &[RIC_REQUEST_ID, RAN_FUNCTION_ID, RIC_SUBSCRIPTION_DETAILS],
                )?;
                let request_id = ies.req(RIC_REQUEST_ID, RicRequestId::dec)?;
                let ran_function_id = ies.req(RAN_FUNCTION_ID, dec_ran_function_id)?;
                let (event_trigger, actions) = ies.req(RIC_SUBSCRIPTION_DETAILS, |r| {
                    let ext = seq_ext(r, "RICsubscriptionDetails")?;
                    let et = dec_octets(r, "ricEventTriggerDefinition")?;
                    let actions = dec_list(
                        r,
                        1,
                        MAX_RIC_ACTIONS,
                        RIC_ACTION_TO_BE_SETUP_ITEM,
                        "RICactions-ToBeSetup-List",
                        dec_action,
                    )?;
                    end_seq(r, ext, "RICsubscriptionDetails")?;
                    Ok((et, actions))
                })?;
                E2apPdu::RicSubscriptionRequest(RicSubscriptionRequest {
                    request_id,
                    ran_function_id,
                    event_trigger,
                    actions,
                })
            }
            (1, RIC_SUBSCRIPTION) => {
                let mut ies = Ies::read(
                    r,
                    "RICsubscriptionResponse",
                    &[
                        RIC_REQUEST_ID,
                        RAN_FUNCTION_ID,
                        RIC_ACTIONS_ADMITTED,
                        RIC_ACTIONS_NOT_ADMITTED,
                    ],
                )?;
                E2apPdu::RicSubscriptionResponse(RicSubscriptionResponse {
                    request_id: ies.req(RIC_REQUEST_ID, RicRequestId::dec)?,
                    ran_function_id: ies.req(RAN_FUNCTION_ID, dec_ran_function_id)?,
                    admitted: ies.req(RIC_ACTIONS_ADMITTED, |r| {
                        dec_list(
                            r,
                            1,
                            MAX_RIC_ACTIONS,
                            RIC_ACTION_ADMITTED_ITEM,
                            "RICaction-Admitted-List",
                            |r| {
                                let ext = seq_ext(r, "RICaction-Admitted-Item")?;
                                let id = r.constrained(0, 255, "ricActionID")? as u8;
                                end_seq(r, ext, "RICaction-Admitted-Item")?;
                                Ok(id)
                            },
                        )
                    })?,
                    not_admitted: ies.opt(RIC_ACTIONS_NOT_ADMITTED, |r| {
                        dec_list(
                            r,
                            0,
                            MAX_RIC_ACTIONS,
                            RIC_ACTION_NOT_ADMITTED_ITEM,
                            "RICaction-NotAdmitted-List",
                            |r| {
                                let ext = seq_ext(r, "RICaction-NotAdmitted-Item")?;
                                let id = r.constrained(0, 255, "ricActionID")? as u8;
                                let c = Cause::dec(r)?;
                                end_seq(r, ext, "RICaction-NotAdmitted-Item")?;
                                Ok((id, c))
                            },
                        )
                    })?,
                })
            }
            (2, RIC_SUBSCRIPTION) | (2, RIC_SUBSCRIPTION_DELETE) => {
                let name = if code == RIC_SUBSCRIPTION {
                    "RICsubscriptionFailure"
                } else {
                    "RICsubscriptionDeleteFailure"
                };
                let mut ies = Ies::read(r, name, &[RIC_REQUEST_ID, RAN_FUNCTION_ID, CAUSE])?;
                let f = RicSubscriptionFailure {
                    request_id: ies.req(RIC_REQUEST_ID, RicRequestId::dec)?,
                    ran_function_id: ies.req(RAN_FUNCTION_ID, dec_ran_function_id)?,
                    cause: ies.req(CAUSE, Cause::dec)?,
                };
                if code == RIC_SUBSCRIPTION {
                    E2apPdu::RicSubscriptionFailure(f)
                } else {
                    E2apPdu::RicSubscriptionDeleteFailure(f)
                }
            }
            (0, RIC_SUBSCRIPTION_DELETE) => {
                E2apPdu::RicSubscriptionDeleteRequest(dec_ref(Ies::read(
                    r,
                    "RICsubscriptionDeleteRequest",
                    &[RIC_REQUEST_ID, RAN_FUNCTION_ID],
                )?)?)
            }
            (1, RIC_SUBSCRIPTION_DELETE) => {
                E2apPdu::RicSubscriptionDeleteResponse(dec_ref(Ies::read(
                    r,
                    "RICsubscriptionDeleteResponse",
                    &[RIC_REQUEST_ID, RAN_FUNCTION_ID],
                )?)?)
            }
            (0, RIC_INDICATION) => {
                let mut ies = Ies::read(
                    r,
                    "RICindication",
                    &[
                        RIC_REQUEST_ID,
                        RAN_FUNCTION_ID,
                        RIC_ACTION_ID,
                        RIC_INDICATION_SN,
                        RIC_INDICATION_TYPE,
                        RIC_INDICATION_HEADER,
                        RIC_INDICATION_MESSAGE,
                        RIC_CALL_PROCESS_ID,
                    ],
                )?;
                E2apPdu::RicIndication(RicIndication {
                    request_id: ies.req(RIC_REQUEST_ID, RicRequestId::dec)?,
                    ran_function_id: ies.req(RAN_FUNCTION_ID, dec_ran_function_id)?,
                    action_id: ies.req(RIC_ACTION_ID, |r| {
                        Ok(r.constrained(0, 255, "RICactionID")? as u8)
                    })?,
                    sn: ies.opt(RIC_INDICATION_SN, |r| {
                        Ok(r.constrained(0, 65535, "RICindicationSN")? as u16)
                    })?,
                    indication_type: ies.req(RIC_INDICATION_TYPE, RicIndicationType::dec)?,
                    header: ies.req(RIC_INDICATION_HEADER, |r| {
                        dec_octets(r, "RICindicationHeader")
                    })?,
                    message: ies.req(RIC_INDICATION_MESSAGE, |r| {
                        dec_octets(r, "RICindicationMessage")
                    })?,
                    call_process_id: ies
                        .opt(RIC_CALL_PROCESS_ID, |r| dec_octets(r, "RICcallProcessID"))?,
                })
            }
            (0, ERROR_INDICATION) => {
                let mut ies = Ies::read(
                    r,
                    "ErrorIndication",
                    &[TRANSACTION_ID, RIC_REQUEST_ID, RAN_FUNCTION_ID, CAUSE],
                )?;
                E2apPdu::ErrorIndication(ErrorIndication {
                    transaction_id: ies.opt(TRANSACTION_ID, dec_transaction_id)?,
                    request_id: ies.opt(RIC_REQUEST_ID, RicRequestId::dec)?,
                    ran_function_id: ies.opt(RAN_FUNCTION_ID, dec_ran_function_id)?,
                    cause: ies.opt(CAUSE, Cause::dec)?,
                })
            }
            (c, p) => {
                return Err(DecodeError {
                    what: "E2AP-PDU".into(),
                    bit: 0,
                    kind: crate::per::DecodeErrorKind::Unsupported(format!(
                        "procedure code {p} as {} is not in this subset",
                        [
                            "initiatingMessage",
                            "successfulOutcome",
                            "unsuccessfulOutcome"
                        ][c as usize]
                    )),
                })
            }
        };
        Ok(pdu)
    }
}
