//! The E2AP v2.03 subset, ALIGNED PER: typed PDUs, `encode` and `decode`.
//!
//! Procedures (O-RAN.WG3.E2AP v02.03, procedure code, procedure criticality):
//! E2 Setup (1, reject: request / response / failure), RIC Subscription
//! (8, reject), RIC Subscription Delete (9, reject), RIC Indication (5,
//! ignore, report only), Error Indication (2, ignore).
//!
//! Every message is a `ProtocolIE-Container`: IEs of (id, criticality, open
//! type value), the id selecting the value's type. The IEs are encoded in
//! the order the procedure's definition lists them (FlexRIC's decoder relies
//! on it). The types here are written from the specification's tables (IE
//! ids, criticality, presence, value ranges and sizes), not generated.
//!
//! The primitives are in [`crate::per`] (see there for why they are
//! hand-written). Decoding is total on untrusted bytes: it returns a
//! [`DecodeError`](crate::per::DecodeError) naming the field and bit, never panics, and never
//! allocates a claimed length before checking it against the input left.
//! A received IE whose id this subset does not model is skipped when its
//! criticality is `ignore` or `notify` (e.g. CriticalityDiagnostics) and
//! refused (`Unsupported`) when it is `reject`; extension additions of
//! SEQUENCEs are skipped; extension values of CHOICEs and ENUMERATEDs and
//! the non-gNB E2 node types are refused.
//!
//! [`E2apPdu::decode_strict`] with [`Strictness::FlexRic`] also refuses,
//! naming the IE, what FlexRIC's v2.03 decoder asserts beyond the ASN.1
//! (non-empty strings, IE positions and criticalities, id ranges; see
//! `docs/e2-interop.md`).
//!
//! With the `testkit` feature, `E2apPdu::to_pyval` renders a PDU in the
//! shape of pycrate's `get_val()` (tuples as arrays, octets as `"hex:.."`
//! strings), for the cross-implementation tests.

mod decode;
mod encode;
mod ies;
#[cfg(feature = "testkit")]
mod pyval;
mod strict;

pub use ies::*;
pub use strict::{
    check_flexric, check_flexric_stock_ric, StrictDecodeError, StrictError, Strictness,
    FLEXRIC_MAX_RAN_FUNCTION_ID, FLEXRIC_RECV_BUFFER, FLEXRIC_STOCK_RAN_FUNCTIONS,
};

/// Procedure codes (E2AP-Constants).
pub mod proc_code {
    /// E2 Setup.
    pub const E2_SETUP: u8 = 1;
    /// Error Indication.
    pub const ERROR_INDICATION: u8 = 2;
    /// RIC Indication.
    pub const RIC_INDICATION: u8 = 5;
    /// RIC Subscription.
    pub const RIC_SUBSCRIPTION: u8 = 8;
    /// RIC Subscription Delete.
    pub const RIC_SUBSCRIPTION_DELETE: u8 = 9;
}

/// Protocol IE ids (E2AP-Constants) used by the subset.
pub mod ie_id {
    #![allow(missing_docs)]
    pub const CAUSE: u16 = 1;
    pub const CRITICALITY_DIAGNOSTICS: u16 = 2;
    pub const GLOBAL_E2NODE_ID: u16 = 3;
    pub const GLOBAL_RIC_ID: u16 = 4;
    pub const RAN_FUNCTION_ID: u16 = 5;
    pub const RAN_FUNCTION_ID_ITEM: u16 = 6;
    pub const RAN_FUNCTION_IE_CAUSE_ITEM: u16 = 7;
    pub const RAN_FUNCTION_ITEM: u16 = 8;
    pub const RAN_FUNCTIONS_ACCEPTED: u16 = 9;
    pub const RAN_FUNCTIONS_ADDED: u16 = 10;
    pub const RAN_FUNCTIONS_REJECTED: u16 = 13;
    pub const RIC_ACTION_ADMITTED_ITEM: u16 = 14;
    pub const RIC_ACTION_ID: u16 = 15;
    pub const RIC_ACTION_NOT_ADMITTED_ITEM: u16 = 16;
    pub const RIC_ACTIONS_ADMITTED: u16 = 17;
    pub const RIC_ACTIONS_NOT_ADMITTED: u16 = 18;
    pub const RIC_ACTION_TO_BE_SETUP_ITEM: u16 = 19;
    pub const RIC_CALL_PROCESS_ID: u16 = 20;
    pub const RIC_INDICATION_HEADER: u16 = 25;
    pub const RIC_INDICATION_MESSAGE: u16 = 26;
    pub const RIC_INDICATION_SN: u16 = 27;
    pub const RIC_INDICATION_TYPE: u16 = 28;
    pub const RIC_REQUEST_ID: u16 = 29;
    pub const RIC_SUBSCRIPTION_DETAILS: u16 = 30;
    pub const TIME_TO_WAIT: u16 = 31;
    pub const TRANSACTION_ID: u16 = 49;
    pub const E2NODE_COMPONENT_CONFIG_ADDITION: u16 = 50;
    pub const E2NODE_COMPONENT_CONFIG_ADDITION_ITEM: u16 = 51;
    pub const E2NODE_COMPONENT_CONFIG_ADDITION_ACK: u16 = 52;
    pub const E2NODE_COMPONENT_CONFIG_ADDITION_ACK_ITEM: u16 = 53;
}

/// `maxofRANfunctionID`.
pub const MAX_RAN_FUNCTIONS: usize = 256;
/// `maxofE2nodeComponents`.
pub const MAX_E2NODE_COMPONENTS: usize = 1024;
/// `maxofRICactionID`.
pub const MAX_RIC_ACTIONS: usize = 16;

/// One E2AP PDU of the subset.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum E2apPdu {
    /// initiatingMessage E2setupRequest.
    E2SetupRequest(E2SetupRequest),
    /// successfulOutcome E2setupResponse.
    E2SetupResponse(E2SetupResponse),
    /// unsuccessfulOutcome E2setupFailure.
    E2SetupFailure(E2SetupFailure),
    /// initiatingMessage RICsubscriptionRequest.
    RicSubscriptionRequest(RicSubscriptionRequest),
    /// successfulOutcome RICsubscriptionResponse.
    RicSubscriptionResponse(RicSubscriptionResponse),
    /// unsuccessfulOutcome RICsubscriptionFailure.
    RicSubscriptionFailure(RicSubscriptionFailure),
    /// initiatingMessage RICsubscriptionDeleteRequest.
    RicSubscriptionDeleteRequest(RicSubscriptionRef),
    /// successfulOutcome RICsubscriptionDeleteResponse.
    RicSubscriptionDeleteResponse(RicSubscriptionRef),
    /// unsuccessfulOutcome RICsubscriptionDeleteFailure.
    RicSubscriptionDeleteFailure(RicSubscriptionFailure),
    /// initiatingMessage RICindication.
    RicIndication(RicIndication),
    /// initiatingMessage ErrorIndication.
    ErrorIndication(ErrorIndication),
}
