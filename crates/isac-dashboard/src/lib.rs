//! The browser dashboard of isac-uav: plan view (gNB, UE, ground truth
//! dashed, tracks by identity, detections), altitude against y, the latest
//! range-Doppler map with its CFAR detections, the track table, SAPIENT
//! counters and the incremental metrics as they evolve.
//!
//! * Live: [`LiveObserver`] is an `isac run` observer that publishes one
//!   frame per CPI to a [`Hub`]; [`Dashboard`] serves the hub.
//! * A finished run: [`serve_run_dir`] reads the run directory and serves
//!   its frames by CPI (the page gets a CPI slider).
//!
//! The page is plain HTML and JavaScript embedded in the binary (no build
//! step), drawing on canvases; events are server-sent. Every client has a
//! bounded queue and a client too slow to drain it is dropped and counted
//! ([`HubStats::dropped_slow`]).
#![deny(missing_docs)]

pub mod accept;
pub mod frame;
pub mod hub;
pub mod live;
pub mod pool;
pub mod server;
pub mod view;

pub use accept::{ServerLimits, ServerStats};
pub use hub::{Hub, HubStats};
pub use live::LiveObserver;
pub use server::{run, Dashboard};
pub use view::RunView;

use anyhow::Result;
use isac_runtime::rt::Handle;
use std::net::SocketAddr;
use std::sync::Arc;

/// Messages a client may have queued before it counts as too slow.
pub const CLIENT_QUEUE: usize = 64;
/// Metric rows kept for a client that joins a live run late.
pub const LIVE_HISTORY: usize = 4096;

/// A hub with the default bounds.
pub fn live_hub() -> Arc<Hub> {
    Hub::new(CLIENT_QUEUE, LIVE_HISTORY)
}

/// Serve the finished run directory `dir` on `addr`: the scene, every
/// metric row, the last CPI's frame, and `/api/frame/{cpi}` for the rest.
/// The server is a task on `runtime`.
pub fn serve_run_dir(
    runtime: &Handle,
    dir: &std::path::Path,
    addr: SocketAddr,
) -> Result<Dashboard> {
    serve_run_dir_with_limits(runtime, dir, addr, ServerLimits::default())
}

/// [`serve_run_dir`] with explicit server bounds.
pub fn serve_run_dir_with_limits(
    runtime: &Handle,
    dir: &std::path::Path,
    addr: SocketAddr,
    limits: ServerLimits,
) -> Result<Dashboard> {
    let view = Arc::new(RunView::load(dir)?);
    let history = view.history();
    let hub = Hub::new(CLIENT_QUEUE, history.len());
    hub.set_scene(view.scene_json());
    let last = view.cpi_count().saturating_sub(1);
    let f = view.frame(last)?;
    let json = serde_json::to_string(&f)?;
    let mut rows = history.into_iter();
    // The history goes out with the last frame; earlier rows first.
    let final_row = rows.next_back();
    for r in rows {
        hub.publish_frame_history_only(r);
    }
    hub.publish_frame(&json, final_row);
    hub.finish(&serde_json::json!({ "dir": dir.display().to_string() }).to_string());
    Dashboard::start_with_limits(runtime, addr, hub, Some(view), limits)
}

/// Block the calling thread until Ctrl-C (SIGINT), waiting on `runtime`
/// (call it from a plain thread).
pub fn wait_for_ctrl_c(runtime: &Handle) -> Result<()> {
    isac_runtime::rt::block_on(runtime, "wait for Ctrl-C", tokio::signal::ctrl_c())??;
    Ok(())
}
