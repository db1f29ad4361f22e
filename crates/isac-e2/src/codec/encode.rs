//! Encoding: each PDU as its `ProtocolIE-Container`, IEs in the order of the
//! procedure's definition.

use super::*;
use crate::per::PerWriter;

type IeFn<'a> = Box<dyn Fn(&mut PerWriter) + 'a>;

fn field(w: &mut PerWriter, id: u16, crit: Criticality, f: &dyn Fn(&mut PerWriter)) {
    w.constrained(id as u64, 0, 65535);
    crit.enc(w);
    w.open(f);
}

fn container(w: &mut PerWriter, ies: Vec<(u16, Criticality, IeFn<'_>)>) {
    w.bit(false); // message SEQUENCE extension bit
    w.constrained(ies.len() as u64, 0, 65535);
    for (id, c, f) in ies {
        field(w, id, c, &*f);
    }
}

fn list<T>(
    w: &mut PerWriter,
    items: &[T],
    lb: usize,
    ub: usize,
    id: u16,
    crit: Criticality,
    f: impl Fn(&mut PerWriter, &T),
) {
    w.constrained(items.len() as u64, lb as u64, ub as u64);
    for it in items {
        field(w, id, crit, &|w| f(w, it));
    }
}

fn ran_function_id(w: &mut PerWriter, id: u16) {
    w.constrained(id as u64, 0, 4095);
}

fn transaction_id(w: &mut PerWriter, t: u8) {
    w.bit(false);
    w.constrained(t as u64, 0, 255);
}

fn boxed<'a>(f: impl Fn(&mut PerWriter) + 'a) -> IeFn<'a> {
    Box::new(f)
}

use Criticality::{Ignore, Reject};

impl E2apPdu {
    /// (choice index, procedure code, procedure criticality, message name).
    pub(super) fn kind(&self) -> (u64, u8, Criticality, &'static str) {
        use proc_code::*;
        match self {
            E2apPdu::E2SetupRequest(_) => (0, E2_SETUP, Reject, "E2setupRequest"),
            E2apPdu::E2SetupResponse(_) => (1, E2_SETUP, Reject, "E2setupResponse"),
            E2apPdu::E2SetupFailure(_) => (2, E2_SETUP, Reject, "E2setupFailure"),
            E2apPdu::RicSubscriptionRequest(_) => {
                (0, RIC_SUBSCRIPTION, Reject, "RICsubscriptionRequest")
            }
            E2apPdu::RicSubscriptionResponse(_) => {
                (1, RIC_SUBSCRIPTION, Reject, "RICsubscriptionResponse")
            }
            E2apPdu::RicSubscriptionFailure(_) => {
                (2, RIC_SUBSCRIPTION, Reject, "RICsubscriptionFailure")
            }
            E2apPdu::RicSubscriptionDeleteRequest(_) => (
                0,
                RIC_SUBSCRIPTION_DELETE,
                Reject,
                "RICsubscriptionDeleteRequest",
            ),
            E2apPdu::RicSubscriptionDeleteResponse(_) => (
                1,
                RIC_SUBSCRIPTION_DELETE,
                Reject,
                "RICsubscriptionDeleteResponse",
            ),
            E2apPdu::RicSubscriptionDeleteFailure(_) => (
                2,
                RIC_SUBSCRIPTION_DELETE,
                Reject,
                "RICsubscriptionDeleteFailure",
            ),
            E2apPdu::RicIndication(_) => (0, RIC_INDICATION, Ignore, "RICindication"),
            E2apPdu::ErrorIndication(_) => (0, ERROR_INDICATION, Ignore, "ErrorIndication"),
        }
    }

    /// The message name as the specification spells it.
    pub fn name(&self) -> &'static str {
        self.kind().3
    }

    /// The procedure code.
    pub fn procedure_code(&self) -> u8 {
        self.kind().1
    }

    /// Encode as APER.
    ///
    /// # Panics
    /// If a value breaks its constraint (a list longer than its maximum, a
    /// non-printable OID, a gNB id length outside 22..=32): a caller bug.
    pub fn encode(&self) -> Vec<u8> {
        let (choice, code, crit, _) = self.kind();
        let mut w = PerWriter::new();
        w.bit(false);
        w.constrained(choice, 0, 2);
        w.constrained(code as u64, 0, 255);
        crit.enc(&mut w);
        w.open(|w| self.encode_message(w));
        w.finish()
    }

    fn encode_message(&self, w: &mut PerWriter) {
        use ie_id::*;
        match self {
            E2apPdu::E2SetupRequest(m) => container(
                w,
                vec![
                    (
                        TRANSACTION_ID,
                        Reject,
                        boxed(|w| transaction_id(w, m.transaction_id)),
                    ),
                    (GLOBAL_E2NODE_ID, Reject, boxed(|w| m.node_id.enc(w))),
                    (
                        RAN_FUNCTIONS_ADDED,
                        Reject,
                        boxed(|w| {
                            list(
                                w,
                                &m.ran_functions,
                                1,
                                MAX_RAN_FUNCTIONS,
                                RAN_FUNCTION_ITEM,
                                Ignore,
                                |w, f| {
                                    w.bit(false);
                                    ran_function_id(w, f.id);
                                    w.unconstrained_octets(&f.definition);
                                    w.constrained(f.revision as u64, 0, 4095);
                                    w.printable_ext(&f.oid, 1, 1000);
                                },
                            )
                        }),
                    ),
                    (
                        E2NODE_COMPONENT_CONFIG_ADDITION,
                        Reject,
                        boxed(|w| {
                            list(
                                w,
                                &m.components,
                                1,
                                MAX_E2NODE_COMPONENTS,
                                E2NODE_COMPONENT_CONFIG_ADDITION_ITEM,
                                Reject,
                                |w, c| {
                                    w.bit(false);
                                    c.interface_type.enc(w);
                                    c.component_id.enc(w);
                                    w.bit(false);
                                    w.unconstrained_octets(&c.request_part);
                                    w.unconstrained_octets(&c.response_part);
                                },
                            )
                        }),
                    ),
                ],
            ),
            E2apPdu::E2SetupResponse(m) => {
                let mut ies: Vec<(u16, Criticality, IeFn)> = vec![
                    (
                        TRANSACTION_ID,
                        Reject,
                        boxed(|w| transaction_id(w, m.transaction_id)),
                    ),
                    (GLOBAL_RIC_ID, Reject, boxed(|w| m.ric_id.enc(w))),
                ];
                if !m.accepted.is_empty() {
                    ies.push((
                        RAN_FUNCTIONS_ACCEPTED,
                        Reject,
                        boxed(|w| {
                            list(
                                w,
                                &m.accepted,
                                1,
                                MAX_RAN_FUNCTIONS,
                                RAN_FUNCTION_ID_ITEM,
                                Ignore,
                                |w, (id, rev)| {
                                    w.bit(false);
                                    ran_function_id(w, *id);
                                    w.constrained(*rev as u64, 0, 4095);
                                },
                            )
                        }),
                    ));
                }
                if !m.rejected.is_empty() {
                    ies.push((
                        RAN_FUNCTIONS_REJECTED,
                        Reject,
                        boxed(|w| {
                            list(
                                w,
                                &m.rejected,
                                1,
                                MAX_RAN_FUNCTIONS,
                                RAN_FUNCTION_IE_CAUSE_ITEM,
                                Ignore,
                                |w, (id, c)| {
                                    w.bit(false);
                                    ran_function_id(w, *id);
                                    c.enc(w);
                                },
                            )
                        }),
                    ));
                }
                ies.push((
                    E2NODE_COMPONENT_CONFIG_ADDITION_ACK,
                    Reject,
                    boxed(|w| {
                        list(
                            w,
                            &m.component_acks,
                            1,
                            MAX_E2NODE_COMPONENTS,
                            E2NODE_COMPONENT_CONFIG_ADDITION_ACK_ITEM,
                            Reject,
                            |w, a| {
                                w.bit(false);
                                a.interface_type.enc(w);
                                a.component_id.enc(w);
                                w.bit(false);
                                w.bit(a.failure_cause.is_some());
                                a.outcome.enc(w);
                                if let Some(c) = &a.failure_cause {
                                    c.enc(w);
                                }
                            },
                        )
                    }),
                ));
                container(w, ies)
            }
            E2apPdu::E2SetupFailure(m) => {
                let mut ies: Vec<(u16, Criticality, IeFn)> = vec![
                    (
                        TRANSACTION_ID,
                        Reject,
                        boxed(|w| transaction_id(w, m.transaction_id)),
                    ),
                    (CAUSE, Ignore, boxed(|w| m.cause.enc(w))),
                ];
                if let Some(t) = m.time_to_wait {
                    ies.push((TIME_TO_WAIT, Ignore, boxed(move |w| t.enc(w))));
                }
                container(w, ies)
            }
            E2apPdu::RicSubscriptionRequest(m) => container(
                w,
                vec![
                    (RIC_REQUEST_ID, Reject, boxed(|w| m.request_id.enc(w))),
                    (
                        RAN_FUNCTION_ID,
                        Reject,
                        boxed(|w| ran_function_id(w, m.ran_function_id)),
                    ),
                    (
                        RIC_SUBSCRIPTION_DETAILS,
                        Reject,
                        boxed(|w| {
                            w.bit(false);
                            w.unconstrained_octets(&m.event_trigger);
                            list(
                                w,
                                &m.actions,
                                1,
                                MAX_RIC_ACTIONS,
                                RIC_ACTION_TO_BE_SETUP_ITEM,
                                Ignore,
                                |w, a| {
                                    w.bit(false);
                                    w.bit(a.definition.is_some());
                                    w.bit(a.subsequent.is_some());
                                    w.constrained(a.id as u64, 0, 255);
                                    a.action_type.enc(w);
                                    if let Some(d) = &a.definition {
                                        w.unconstrained_octets(d);
                                    }
                                    if let Some(s) = &a.subsequent {
                                        w.bit(false);
                                        s.kind.enc(w);
                                        s.time_to_wait.enc(w);
                                    }
                                },
                            )
                        }),
                    ),
                ],
            ),
            E2apPdu::RicSubscriptionResponse(m) => {
                let mut ies: Vec<(u16, Criticality, IeFn)> = vec![
                    (RIC_REQUEST_ID, Reject, boxed(|w| m.request_id.enc(w))),
                    (
                        RAN_FUNCTION_ID,
                        Reject,
                        boxed(|w| ran_function_id(w, m.ran_function_id)),
                    ),
                    (
                        RIC_ACTIONS_ADMITTED,
                        Reject,
                        boxed(|w| {
                            list(
                                w,
                                &m.admitted,
                                1,
                                MAX_RIC_ACTIONS,
                                RIC_ACTION_ADMITTED_ITEM,
                                Ignore,
                                |w, id| {
                                    w.bit(false);
                                    w.constrained(*id as u64, 0, 255);
                                },
                            )
                        }),
                    ),
                ];
                if let Some(na) = &m.not_admitted {
                    ies.push((
                        RIC_ACTIONS_NOT_ADMITTED,
                        Reject,
                        boxed(move |w| {
                            list(
                                w,
                                na,
                                0,
                                MAX_RIC_ACTIONS,
                                RIC_ACTION_NOT_ADMITTED_ITEM,
                                // The standard's table says ignore; FlexRIC
                                // encodes and asserts reject (its decoder
                                // aborts on ignore), and no receiver acts on
                                // an item's criticality, so reject.
                                Reject,
                                |w, (id, c)| {
                                    w.bit(false);
                                    w.constrained(*id as u64, 0, 255);
                                    c.enc(w);
                                },
                            )
                        }),
                    ));
                }
                container(w, ies)
            }
            E2apPdu::RicSubscriptionFailure(m) => container(
                w,
                vec![
                    (RIC_REQUEST_ID, Reject, boxed(|w| m.request_id.enc(w))),
                    (
                        RAN_FUNCTION_ID,
                        Reject,
                        boxed(|w| ran_function_id(w, m.ran_function_id)),
                    ),
                    (CAUSE, Reject, boxed(|w| m.cause.enc(w))),
                ],
            ),
            E2apPdu::RicSubscriptionDeleteFailure(m) => container(
                w,
                vec![
                    (RIC_REQUEST_ID, Reject, boxed(|w| m.request_id.enc(w))),
                    (
                        RAN_FUNCTION_ID,
                        Reject,
                        boxed(|w| ran_function_id(w, m.ran_function_id)),
                    ),
                    (CAUSE, Ignore, boxed(|w| m.cause.enc(w))),
                ],
            ),
            E2apPdu::RicSubscriptionDeleteRequest(m)
            | E2apPdu::RicSubscriptionDeleteResponse(m) => container(
                w,
                vec![
                    (RIC_REQUEST_ID, Reject, boxed(|w| m.request_id.enc(w))),
                    (
                        RAN_FUNCTION_ID,
                        Reject,
                        boxed(|w| ran_function_id(w, m.ran_function_id)),
                    ),
                ],
            ),
            E2apPdu::RicIndication(m) => {
                let mut ies: Vec<(u16, Criticality, IeFn)> = vec![
                    (RIC_REQUEST_ID, Reject, boxed(|w| m.request_id.enc(w))),
                    (
                        RAN_FUNCTION_ID,
                        Reject,
                        boxed(|w| ran_function_id(w, m.ran_function_id)),
                    ),
                    (
                        RIC_ACTION_ID,
                        Reject,
                        boxed(|w| w.constrained(m.action_id as u64, 0, 255)),
                    ),
                ];
                if let Some(sn) = m.sn {
                    ies.push((
                        RIC_INDICATION_SN,
                        Reject,
                        boxed(move |w| w.constrained(sn as u64, 0, 65535)),
                    ));
                }
                ies.push((
                    RIC_INDICATION_TYPE,
                    Reject,
                    boxed(|w| m.indication_type.enc(w)),
                ));
                ies.push((
                    RIC_INDICATION_HEADER,
                    Reject,
                    boxed(|w| w.unconstrained_octets(&m.header)),
                ));
                ies.push((
                    RIC_INDICATION_MESSAGE,
                    Reject,
                    boxed(|w| w.unconstrained_octets(&m.message)),
                ));
                if let Some(c) = &m.call_process_id {
                    ies.push((
                        RIC_CALL_PROCESS_ID,
                        Reject,
                        boxed(move |w| w.unconstrained_octets(c)),
                    ));
                }
                container(w, ies)
            }
            E2apPdu::ErrorIndication(m) => {
                let mut ies: Vec<(u16, Criticality, IeFn)> = Vec::new();
                if let Some(t) = m.transaction_id {
                    ies.push((TRANSACTION_ID, Reject, boxed(move |w| transaction_id(w, t))));
                }
                if let Some(r) = &m.request_id {
                    ies.push((RIC_REQUEST_ID, Reject, boxed(move |w| r.enc(w))));
                }
                if let Some(f) = m.ran_function_id {
                    ies.push((
                        RAN_FUNCTION_ID,
                        Reject,
                        boxed(move |w| ran_function_id(w, f)),
                    ));
                }
                if let Some(c) = &m.cause {
                    ies.push((CAUSE, Ignore, boxed(move |w| c.enc(w))));
                }
                container(w, ies)
            }
        }
    }
}
