//! The information elements of the subset: typed values with their PER
//! encoders and decoders (their pycrate renderings are in `pyval`).

use crate::per::{DResult, PerReader, PerWriter};

macro_rules! aper_enum {
    ($(#[$m:meta])* $name:ident, ext = $ext:expr, [$($(#[$vm:meta])* $v:ident = $s:literal),+ $(,)?]) => {
        $(#[$m])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum $name { $($(#[$vm])* $v),+ }
        impl $name {
            const ALL: &'static [$name] = &[$($name::$v),+];
            const NAMES: &'static [&'static str] = &[$($s),+];
            pub(super) fn enc(self, w: &mut PerWriter) {
                if $ext { w.bit(false); }
                w.constrained(self as u64, 0, Self::ALL.len() as u64 - 1);
            }
            pub(super) fn dec(r: &mut PerReader) -> DResult<$name> {
                let what = stringify!($name);
                if $ext && r.bit(what)? {
                    return Err(r.unsupported(what, "extension value"));
                }
                let i = r.constrained(0, Self::ALL.len() as u64 - 1, what)?;
                Ok(Self::ALL[i as usize])
            }
            /// The ASN.1 name of the value.
            pub fn asn1_name(self) -> &'static str { Self::NAMES[self as usize] }
        }
    };
}

aper_enum!(
    /// Criticality of a procedure or an IE.
    Criticality, ext = false, [
    /// Reject the message if not understood.
    Reject = "reject",
    /// Ignore the IE if not understood.
    Ignore = "ignore",
    /// Ignore and notify the sender.
    Notify = "notify"]);

aper_enum!(
    /// CauseRICrequest (root values).
    CauseRicRequest, ext = true, [
    #[allow(missing_docs)] RanFunctionIdInvalid = "ran-function-id-invalid",
    #[allow(missing_docs)] ActionNotSupported = "action-not-supported",
    #[allow(missing_docs)] ExcessiveActions = "excessive-actions",
    #[allow(missing_docs)] DuplicateAction = "duplicate-action",
    #[allow(missing_docs)] DuplicateEventTrigger = "duplicate-event-trigger",
    #[allow(missing_docs)] FunctionResourceLimit = "function-resource-limit",
    #[allow(missing_docs)] RequestIdUnknown = "request-id-unknown",
    #[allow(missing_docs)] InconsistentActionSubsequentActionSequence = "inconsistent-action-subsequent-action-sequence",
    #[allow(missing_docs)] ControlMessageInvalid = "control-message-invalid",
    #[allow(missing_docs)] RicCallProcessIdInvalid = "ric-call-process-id-invalid",
    #[allow(missing_docs)] ControlTimerExpired = "control-timer-expired",
    #[allow(missing_docs)] ControlFailedToExecute = "control-failed-to-execute",
    #[allow(missing_docs)] SystemNotReady = "system-not-ready",
    #[allow(missing_docs)] Unspecified = "unspecified"]);

aper_enum!(
    /// CauseRICservice.
    CauseRicService, ext = true, [
    #[allow(missing_docs)] RanFunctionNotSupported = "ran-function-not-supported",
    #[allow(missing_docs)] ExcessiveFunctions = "excessive-functions",
    #[allow(missing_docs)] RicResourceLimit = "ric-resource-limit"]);

aper_enum!(
    /// CauseE2node.
    CauseE2Node, ext = true, [
    #[allow(missing_docs)] E2nodeComponentUnknown = "e2node-component-unknown"]);

aper_enum!(
    /// CauseTransport.
    CauseTransport, ext = true, [
    #[allow(missing_docs)] Unspecified = "unspecified",
    #[allow(missing_docs)] TransportResourceUnavailable = "transport-resource-unavailable"]);

aper_enum!(
    /// CauseProtocol.
    CauseProtocol, ext = true, [
    #[allow(missing_docs)] TransferSyntaxError = "transfer-syntax-error",
    #[allow(missing_docs)] AbstractSyntaxErrorReject = "abstract-syntax-error-reject",
    #[allow(missing_docs)] AbstractSyntaxErrorIgnoreAndNotify = "abstract-syntax-error-ignore-and-notify",
    #[allow(missing_docs)] MessageNotCompatibleWithReceiverState = "message-not-compatible-with-receiver-state",
    #[allow(missing_docs)] SemanticError = "semantic-error",
    #[allow(missing_docs)] AbstractSyntaxErrorFalselyConstructedMessage = "abstract-syntax-error-falsely-constructed-message",
    #[allow(missing_docs)] Unspecified = "unspecified"]);

aper_enum!(
    /// CauseMisc.
    CauseMisc, ext = true, [
    #[allow(missing_docs)] ControlProcessingOverload = "control-processing-overload",
    #[allow(missing_docs)] HardwareFailure = "hardware-failure",
    #[allow(missing_docs)] OmIntervention = "om-intervention",
    #[allow(missing_docs)] Unspecified = "unspecified"]);

aper_enum!(
    /// TimeToWait (E2 Setup Failure).
    TimeToWait, ext = true, [
    #[allow(missing_docs)] V1s = "v1s", #[allow(missing_docs)] V2s = "v2s",
    #[allow(missing_docs)] V5s = "v5s", #[allow(missing_docs)] V10s = "v10s",
    #[allow(missing_docs)] V20s = "v20s", #[allow(missing_docs)] V60s = "v60s"]);

impl TimeToWait {
    /// The wait in seconds.
    pub fn seconds(self) -> u64 {
        [1, 2, 5, 10, 20, 60][self as usize]
    }
}

aper_enum!(
    /// E2nodeComponentInterfaceType.
    ComponentInterfaceType, ext = true, [
    #[allow(missing_docs)] Ng = "ng", #[allow(missing_docs)] Xn = "xn",
    #[allow(missing_docs)] E1 = "e1", #[allow(missing_docs)] F1 = "f1",
    #[allow(missing_docs)] W1 = "w1", #[allow(missing_docs)] S1 = "s1",
    #[allow(missing_docs)] X2 = "x2"]);

aper_enum!(
    /// RICactionType.
    RicActionType, ext = true, [
    #[allow(missing_docs)] Report = "report", #[allow(missing_docs)] Insert = "insert",
    #[allow(missing_docs)] Policy = "policy"]);

aper_enum!(
    /// RICsubsequentActionType.
    SubsequentActionType, ext = true, [
    #[allow(missing_docs)] Continue = "continue", #[allow(missing_docs)] Wait = "wait"]);

aper_enum!(
    /// RICtimeToWait.
    RicTimeToWait, ext = true, [
    #[allow(missing_docs)] W1ms = "w1ms", #[allow(missing_docs)] W2ms = "w2ms",
    #[allow(missing_docs)] W5ms = "w5ms", #[allow(missing_docs)] W10ms = "w10ms",
    #[allow(missing_docs)] W20ms = "w20ms", #[allow(missing_docs)] W30ms = "w30ms",
    #[allow(missing_docs)] W40ms = "w40ms", #[allow(missing_docs)] W50ms = "w50ms",
    #[allow(missing_docs)] W100ms = "w100ms", #[allow(missing_docs)] W200ms = "w200ms",
    #[allow(missing_docs)] W500ms = "w500ms", #[allow(missing_docs)] W1s = "w1s",
    #[allow(missing_docs)] W2s = "w2s", #[allow(missing_docs)] W5s = "w5s",
    #[allow(missing_docs)] W10s = "w10s", #[allow(missing_docs)] W20s = "w20s",
    #[allow(missing_docs)] W60s = "w60s"]);

aper_enum!(
    /// RICindicationType.
    RicIndicationType, ext = true, [
    #[allow(missing_docs)] Report = "report", #[allow(missing_docs)] Insert = "insert"]);

aper_enum!(
    /// updateOutcome of E2nodeComponentConfigurationAck.
    UpdateOutcome, ext = true, [
    #[allow(missing_docs)] Success = "success", #[allow(missing_docs)] Failure = "failure"]);

/// Cause: a CHOICE of six categories (extensible).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Cause {
    /// ricRequest.
    RicRequest(CauseRicRequest),
    /// ricService.
    RicService(CauseRicService),
    /// e2Node.
    E2Node(CauseE2Node),
    /// transport.
    Transport(CauseTransport),
    /// protocol.
    Protocol(CauseProtocol),
    /// misc.
    Misc(CauseMisc),
}

impl Cause {
    pub(super) fn enc(&self, w: &mut PerWriter) {
        w.bit(false);
        let (i, f): (u64, &dyn Fn(&mut PerWriter)) = match self {
            Cause::RicRequest(c) => (0, &|w| c.enc(w)),
            Cause::RicService(c) => (1, &|w| c.enc(w)),
            Cause::E2Node(c) => (2, &|w| c.enc(w)),
            Cause::Transport(c) => (3, &|w| c.enc(w)),
            Cause::Protocol(c) => (4, &|w| c.enc(w)),
            Cause::Misc(c) => (5, &|w| c.enc(w)),
        };
        w.constrained(i, 0, 5);
        f(w);
    }
    pub(super) fn dec(r: &mut PerReader) -> DResult<Cause> {
        if r.bit("Cause")? {
            return Err(r.unsupported("Cause", "extension alternative"));
        }
        Ok(match r.constrained(0, 5, "Cause")? {
            0 => Cause::RicRequest(CauseRicRequest::dec(r)?),
            1 => Cause::RicService(CauseRicService::dec(r)?),
            2 => Cause::E2Node(CauseE2Node::dec(r)?),
            3 => Cause::Transport(CauseTransport::dec(r)?),
            4 => Cause::Protocol(CauseProtocol::dec(r)?),
            _ => Cause::Misc(CauseMisc::dec(r)?),
        })
    }
}

/// PLMN-Identity: three octets (MCC / MNC in BCD).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Plmn(pub [u8; 3]);

impl Plmn {
    /// The test PLMN 001/01.
    pub const TEST: Plmn = Plmn([0x00, 0xF1, 0x10]);
    pub(super) fn enc(&self, w: &mut PerWriter) {
        w.sized_octets(&self.0, 3, 3);
    }
    pub(super) fn dec(r: &mut PerReader) -> DResult<Plmn> {
        let b = r.octets(3, "PLMN-Identity")?;
        Ok(Plmn([b[0], b[1], b[2]]))
    }
}

/// A gNB id: `bits` (22..=32) low bits of `value`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct GnbId {
    /// The id.
    pub value: u32,
    /// Its length in bits, 22..=32.
    pub bits: u8,
}

/// GlobalgNB-ID (also the shape of GlobalenGNB-ID).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct GlobalGnbId {
    /// PLMN.
    pub plmn: Plmn,
    /// gNB id.
    pub gnb_id: GnbId,
}

impl GlobalGnbId {
    pub(super) fn enc(&self, w: &mut PerWriter) {
        w.bit(false);
        self.plmn.enc(w);
        w.bit(false); // GNB-ID-Choice extension bit; one root alternative
        w.sized_bits(self.gnb_id.value as u64, self.gnb_id.bits as u32, 22, 32);
    }
    pub(super) fn dec(r: &mut PerReader, what: &str) -> DResult<GlobalGnbId> {
        let ext = r.bit(what)?;
        let plmn = Plmn::dec(r)?;
        if r.bit(what)? {
            return Err(r.unsupported(what, "gNB-ID choice extension"));
        }
        let (v, n) = r.sized_bits(22, 32, "gNB-ID")?;
        if ext {
            r.skip_extensions(what)?;
        }
        Ok(GlobalGnbId {
            plmn,
            gnb_id: GnbId {
                value: v as u32,
                bits: n as u8,
            },
        })
    }
}

/// GlobalE2node-ID, gNB alternative (the only node type this subset models).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct GlobalE2NodeId {
    /// global-gNB-ID.
    pub gnb: GlobalGnbId,
    /// global-en-gNB-ID (optional).
    pub en_gnb: Option<GlobalGnbId>,
    /// gNB-CU-UP-ID (optional, 0..2^36-1).
    pub cu_up_id: Option<u64>,
    /// gNB-DU-ID (optional, 0..2^36-1).
    pub du_id: Option<u64>,
}

const ID36: u64 = (1 << 36) - 1;

impl GlobalE2NodeId {
    /// A gNB node id with no optional parts.
    pub fn gnb(plmn: Plmn, gnb_id: u32, bits: u8) -> GlobalE2NodeId {
        GlobalE2NodeId {
            gnb: GlobalGnbId {
                plmn,
                gnb_id: GnbId {
                    value: gnb_id,
                    bits,
                },
            },
            en_gnb: None,
            cu_up_id: None,
            du_id: None,
        }
    }
    pub(super) fn enc(&self, w: &mut PerWriter) {
        w.bit(false);
        w.constrained(0, 0, 3); // gNB
        w.bit(false);
        w.bit(self.en_gnb.is_some());
        w.bit(self.cu_up_id.is_some());
        w.bit(self.du_id.is_some());
        self.gnb.enc(w);
        if let Some(e) = &self.en_gnb {
            e.enc(w);
        }
        if let Some(v) = self.cu_up_id {
            w.constrained(v, 0, ID36);
        }
        if let Some(v) = self.du_id {
            w.constrained(v, 0, ID36);
        }
    }
    pub(super) fn dec(r: &mut PerReader) -> DResult<GlobalE2NodeId> {
        let what = "GlobalE2node-ID";
        if r.bit(what)? {
            return Err(r.unsupported(what, "extension alternative"));
        }
        if r.constrained(0, 3, what)? != 0 {
            return Err(r.unsupported(what, "only the gNB node type is modelled"));
        }
        let ext = r.bit(what)?;
        let (e, c, d) = (r.bit(what)?, r.bit(what)?, r.bit(what)?);
        let gnb = GlobalGnbId::dec(r, "global-gNB-ID")?;
        let en_gnb = if e {
            Some(GlobalGnbId::dec(r, "global-en-gNB-ID")?)
        } else {
            None
        };
        let cu_up_id = if c {
            Some(r.constrained(0, ID36, "gNB-CU-UP-ID")?)
        } else {
            None
        };
        let du_id = if d {
            Some(r.constrained(0, ID36, "gNB-DU-ID")?)
        } else {
            None
        };
        if ext {
            r.skip_extensions(what)?;
        }
        Ok(GlobalE2NodeId {
            gnb,
            en_gnb,
            cu_up_id,
            du_id,
        })
    }
}

/// GlobalRIC-ID.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct GlobalRicId {
    /// PLMN.
    pub plmn: Plmn,
    /// ric-ID, 20 bits.
    pub ric_id: u32,
}

impl GlobalRicId {
    pub(super) fn enc(&self, w: &mut PerWriter) {
        w.bit(false);
        self.plmn.enc(w);
        w.sized_bits(self.ric_id as u64 & 0xFFFFF, 20, 20, 20);
    }
    pub(super) fn dec(r: &mut PerReader) -> DResult<GlobalRicId> {
        let ext = r.bit("GlobalRIC-ID")?;
        let plmn = Plmn::dec(r)?;
        let (v, _) = r.sized_bits(20, 20, "ric-ID")?;
        if ext {
            r.skip_extensions("GlobalRIC-ID")?;
        }
        Ok(GlobalRicId {
            plmn,
            ric_id: v as u32,
        })
    }
}

/// RANfunction-Item: one RAN function offered by the node.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RanFunction {
    /// ranFunctionID, 0..=4095.
    pub id: u16,
    /// ranFunctionDefinition: the service model's own encoding.
    pub definition: Vec<u8>,
    /// ranFunctionRevision, 0..=4095.
    pub revision: u16,
    /// ranFunctionOID, the service model's OID (1..1000 printable chars).
    pub oid: String,
}

/// E2nodeComponentID (the alternatives this subset models).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ComponentId {
    /// NG: the AMF name.
    Ng {
        /// amf-name.
        amf_name: String,
    },
    /// E1: the gNB-CU-UP id.
    E1 {
        /// gNB-CU-UP-ID.
        gnb_cu_up_id: u64,
    },
    /// F1: the gNB-DU id.
    F1 {
        /// gNB-DU-ID.
        gnb_du_id: u64,
    },
    /// W1: the ng-eNB-DU id.
    W1 {
        /// ng-eNB-DU-ID.
        ng_enb_du_id: u64,
    },
    /// S1: the MME name.
    S1 {
        /// mme-name.
        mme_name: String,
    },
}

impl ComponentId {
    pub(super) fn enc(&self, w: &mut PerWriter) {
        w.bit(false);
        let idx = match self {
            ComponentId::Ng { .. } => 0,
            ComponentId::E1 { .. } => 2,
            ComponentId::F1 { .. } => 3,
            ComponentId::W1 { .. } => 4,
            ComponentId::S1 { .. } => 5,
        };
        w.constrained(idx, 0, 6);
        w.bit(false); // the interface SEQUENCE's extension bit
        match self {
            ComponentId::Ng { amf_name: s } | ComponentId::S1 { mme_name: s } => {
                w.printable_ext(s, 1, 150)
            }
            ComponentId::E1 { gnb_cu_up_id: v }
            | ComponentId::F1 { gnb_du_id: v }
            | ComponentId::W1 { ng_enb_du_id: v } => w.constrained(*v, 0, ID36),
        }
    }
    pub(super) fn dec(r: &mut PerReader) -> DResult<ComponentId> {
        let what = "E2nodeComponentID";
        if r.bit(what)? {
            return Err(r.unsupported(what, "extension alternative"));
        }
        let idx = r.constrained(0, 6, what)?;
        let ext = r.bit(what)?;
        let v = match idx {
            0 => ComponentId::Ng {
                amf_name: r.printable_ext(1, 150, "amf-name")?,
            },
            2 => ComponentId::E1 {
                gnb_cu_up_id: r.constrained(0, ID36, "gNB-CU-UP-ID")?,
            },
            3 => ComponentId::F1 {
                gnb_du_id: r.constrained(0, ID36, "gNB-DU-ID")?,
            },
            4 => ComponentId::W1 {
                ng_enb_du_id: r.constrained(0, ID36, "ng-eNB-DU-ID")?,
            },
            5 => ComponentId::S1 {
                mme_name: r.printable_ext(1, 150, "mme-name")?,
            },
            _ => return Err(r.unsupported(what, "Xn / X2 component ids are not modelled")),
        };
        if ext {
            r.skip_extensions(what)?;
        }
        Ok(v)
    }
}

/// E2nodeComponentConfigAddition-Item.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ComponentConfigAddition {
    /// e2nodeComponentInterfaceType.
    pub interface_type: ComponentInterfaceType,
    /// e2nodeComponentID.
    pub component_id: ComponentId,
    /// e2nodeComponentRequestPart.
    pub request_part: Vec<u8>,
    /// e2nodeComponentResponsePart.
    pub response_part: Vec<u8>,
}

/// E2nodeComponentConfigAdditionAck-Item.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ComponentConfigAdditionAck {
    /// e2nodeComponentInterfaceType.
    pub interface_type: ComponentInterfaceType,
    /// e2nodeComponentID.
    pub component_id: ComponentId,
    /// updateOutcome.
    pub outcome: UpdateOutcome,
    /// failureCause (optional).
    pub failure_cause: Option<Cause>,
}

impl ComponentConfigAdditionAck {
    /// A successful acknowledgement of every component of an E2 Setup
    /// Request, in its order: what a RIC answers when it takes them all.
    pub fn all_succeeded(components: &[ComponentConfigAddition]) -> Vec<Self> {
        components
            .iter()
            .map(|c| ComponentConfigAdditionAck {
                interface_type: c.interface_type,
                component_id: c.component_id.clone(),
                outcome: UpdateOutcome::Success,
                failure_cause: None,
            })
            .collect()
    }
}

/// RICrequestID.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct RicRequestId {
    /// ricRequestorID.
    pub requestor: u16,
    /// ricInstanceID.
    pub instance: u16,
}

impl RicRequestId {
    pub(super) fn enc(&self, w: &mut PerWriter) {
        w.bit(false);
        w.constrained(self.requestor as u64, 0, 65535);
        w.constrained(self.instance as u64, 0, 65535);
    }
    pub(super) fn dec(r: &mut PerReader) -> DResult<RicRequestId> {
        let ext = r.bit("RICrequestID")?;
        let requestor = r.constrained(0, 65535, "ricRequestorID")? as u16;
        let instance = r.constrained(0, 65535, "ricInstanceID")? as u16;
        if ext {
            r.skip_extensions("RICrequestID")?;
        }
        Ok(RicRequestId {
            requestor,
            instance,
        })
    }
}

/// RICsubsequentAction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SubsequentAction {
    /// ricSubsequentActionType.
    pub kind: SubsequentActionType,
    /// ricTimeToWait.
    pub time_to_wait: RicTimeToWait,
}

/// RICaction-ToBeSetup-Item.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RicActionToBeSetup {
    /// ricActionID, 0..=255.
    pub id: u8,
    /// ricActionType.
    pub action_type: RicActionType,
    /// ricActionDefinition (service-model encoding, optional).
    pub definition: Option<Vec<u8>>,
    /// ricSubsequentAction (optional).
    pub subsequent: Option<SubsequentAction>,
}

/// E2setupRequest.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct E2SetupRequest {
    /// TransactionID, 0..=255.
    pub transaction_id: u8,
    /// GlobalE2node-ID.
    pub node_id: GlobalE2NodeId,
    /// RANfunctionsAdded (1..=256).
    pub ran_functions: Vec<RanFunction>,
    /// E2nodeComponentConfigAddition (1..=1024).
    pub components: Vec<ComponentConfigAddition>,
}

/// E2setupResponse.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct E2SetupResponse {
    /// TransactionID.
    pub transaction_id: u8,
    /// GlobalRIC-ID.
    pub ric_id: GlobalRicId,
    /// RANfunctionsAccepted: (id, revision); absent when empty.
    pub accepted: Vec<(u16, u16)>,
    /// RANfunctionsRejected: (id, cause); absent when empty.
    pub rejected: Vec<(u16, Cause)>,
    /// E2nodeComponentConfigAdditionAck (1..=1024).
    pub component_acks: Vec<ComponentConfigAdditionAck>,
}

/// E2setupFailure.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct E2SetupFailure {
    /// TransactionID.
    pub transaction_id: u8,
    /// Cause.
    pub cause: Cause,
    /// TimeToWait (optional).
    pub time_to_wait: Option<TimeToWait>,
}

/// RICsubscriptionRequest.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RicSubscriptionRequest {
    /// RICrequestID.
    pub request_id: RicRequestId,
    /// RANfunctionID.
    pub ran_function_id: u16,
    /// ricEventTriggerDefinition (service-model encoding).
    pub event_trigger: Vec<u8>,
    /// ricAction-ToBeSetup-List (1..=16).
    pub actions: Vec<RicActionToBeSetup>,
}

/// RICsubscriptionResponse.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RicSubscriptionResponse {
    /// RICrequestID.
    pub request_id: RicRequestId,
    /// RANfunctionID.
    pub ran_function_id: u16,
    /// RICactions-Admitted: action ids (1..=16).
    pub admitted: Vec<u8>,
    /// RICactions-NotAdmitted (optional IE, 0..=16 items).
    pub not_admitted: Option<Vec<(u8, Cause)>>,
}

/// RICsubscriptionFailure (and RICsubscriptionDeleteFailure, same IEs).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RicSubscriptionFailure {
    /// RICrequestID.
    pub request_id: RicRequestId,
    /// RANfunctionID.
    pub ran_function_id: u16,
    /// Cause.
    pub cause: Cause,
}

/// RICsubscriptionDeleteRequest / Response (the same two IEs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RicSubscriptionRef {
    /// RICrequestID.
    pub request_id: RicRequestId,
    /// RANfunctionID.
    pub ran_function_id: u16,
}

/// RICindication.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RicIndication {
    /// RICrequestID.
    pub request_id: RicRequestId,
    /// RANfunctionID.
    pub ran_function_id: u16,
    /// RICactionID.
    pub action_id: u8,
    /// RICindicationSN (optional).
    pub sn: Option<u16>,
    /// RICindicationType.
    pub indication_type: RicIndicationType,
    /// RICindicationHeader (service-model encoding).
    pub header: Vec<u8>,
    /// RICindicationMessage (service-model encoding).
    pub message: Vec<u8>,
    /// RICcallProcessID (optional).
    pub call_process_id: Option<Vec<u8>>,
}

/// ErrorIndication (every IE optional).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct ErrorIndication {
    /// TransactionID.
    pub transaction_id: Option<u8>,
    /// RICrequestID.
    pub request_id: Option<RicRequestId>,
    /// RANfunctionID.
    pub ran_function_id: Option<u16>,
    /// Cause.
    pub cause: Option<Cause>,
}
