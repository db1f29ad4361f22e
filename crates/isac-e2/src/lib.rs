//! The E2 link of isac-uav: the sensing node speaks real E2AP (v2.03,
//! ALIGNED PER) with our SM-SENS service model to an xApp, so it could face
//! a real RIC.
//!
//! * [`codec`]: the E2AP subset (E2 Setup, RIC Subscription, RIC
//!   Subscription Delete, RIC Indication, Error Indication), typed IEs,
//!   APER on the hand-written primitives of [`per`].
//! * [`smsens`]: SM-SENS (ASN.1 in `docs/sm-sens.md`): RAN function
//!   definition, event trigger, action definition, indication header and
//!   message; reports are split across indications to stay under FlexRIC's
//!   32 KiB buffer and reassembled by the receiver.
//! * [`kpm`]: E2SM-KPM v03.00 beside SM-SENS (the sensing node's KPIs for
//!   a stock KPM monitor xApp), in the standard and FlexRIC's dialect.
//! * [`integrity`]: the CRC-32 each SM-SENS indication carries (an
//!   extension addition), checked by the xApp before a report is delivered.
//! * [`pcap`]: `e2.pcap` of every PDU, dissected by `tshark -r` as E2AP.
//! * [`transport`]: SCTP (standard, PPID 70, port 36421) where the kernel
//!   has it, and a **non-standard** TCP framing with a 4-byte length prefix.
//! * [`node`] / [`xapp`]: the two endpoints behind the runtime seams.
//!
//! With the `testkit` feature (tests, fuzz seeds and the pycrate
//! cross-check only; product builds leave it off): `vectors` and
//! `smsens_vectors`, sample values of every PDU and SM-SENS type,
//! `E2apPdu::to_pyval`, their rendering in pycrate's value shape, and
//! `E2NodeSink::kill`, a simulated crash.
//!
//! # Use
//!
//! ```no_run
//! use isac_e2::{E2Node, NodeConfig, XApp, XAppConfig};
//! use isac_runtime::{DetectionSink, DetectionSource};
//! # fn reports() -> Vec<isac_types::DetectionReport> { vec![] }
//! // Both ends spawn their tasks onto the application's one runtime.
//! let rt = isac_runtime::rt::handle().unwrap();
//! // RIC side: listen (port 0 picks one), a DetectionSource feeding the tracker.
//! let (mut xapp, xapp_stats) = XApp::listen(&rt, "127.0.0.1:0".parse().unwrap(), XAppConfig::default()).unwrap();
//! // gNB side: a DetectionSink fed by the PHY stage; waits for the first subscription.
//! let (mut node, node_stats) = E2Node::connect(&rt, xapp.local_addr(), NodeConfig::default()).unwrap();
//! for r in reports() {
//!     node.send_report(&r).unwrap();
//! }
//! node.finish().unwrap(); // flush, end of stream, close
//! // A Ctrl-C handler calls `stop.shutdown()`: subscriptions are deleted
//! // and the loop below ends once the queued reports are taken.
//! let stop = xapp.shutdown_handle();
//! while let Some(r) = xapp.next_report().unwrap() {
//!     // A new epoch for r.node_id means that node restarted: re-base it.
//!     let _epoch = xapp.stream_epoch();
//!     // track r
//! }
//! // Counters to print; a non-zero exit when data was lost.
//! let lost = xapp_stats.snapshot().lost_data();
//! // The `e2` record of summary.json:
//! let summary = xapp_stats.snapshot().summary(Some(&node_stats.snapshot()));
//! ```
//!
//! Both endpoints run as tasks on the runtime handle they are given (the
//! application's one, `isac_runtime::rt`) behind the synchronous traits;
//! drive them from plain threads (their blocking calls refuse to run
//! inside a runtime). Set
//! `NodeConfig::pcap` / `XAppConfig::pcap` to capture, and
//! `transport: Transport::Sctp` for the standard transport.
#![deny(missing_docs)]

pub mod codec;
pub mod integrity;
pub mod kpm;
pub mod node;
pub mod pcap;
pub mod per;
pub mod smsens;
#[cfg(feature = "testkit")]
pub mod smsens_vectors;
pub mod stats;
pub mod transport;
#[cfg(feature = "testkit")]
pub mod vectors;
pub mod xapp;

pub use codec::E2apPdu;
pub use node::{E2Node, E2NodeSink, NodeConfig};
pub use stats::{E2Summary, NodeStats, StatsHandle, StreamAccount, XAppStats, MAX_STREAM_ACCOUNTS};
pub use transport::Transport;
pub use xapp::{XApp, XAppConfig, XAppSource};
