//! The dashboard's connection handling: HTTP/1.1 only, every connection
//! bounded in time and in number.
//!
//! * A request header must arrive within `header_timeout_s` of the
//!   connection opening or of the previous response (a partial header sent
//!   a byte at a time, or an idle keep-alive connection, is closed).
//! * At most `max_connections` are open. At the cap a new connection evicts
//!   the oldest one that has not sent a request yet; when every open
//!   connection has (event streams, requests in progress), the new one is
//!   answered `503` with `Retry-After` at once and closed. Both are counted.
//! * `/api/frame/{cpi}` is computed by a fixed pool of `frame_workers`
//!   threads of its own ([`crate::pool`]); up to `frame_queue` more requests wait for one, and
//!   beyond that a request is answered `503` with `Retry-After`.

use crate::pool::FramePool;
use axum::Router;
use hyper::body::Incoming;
use hyper_util::rt::{TokioIo, TokioTimer};
use hyper_util::service::TowerToHyperService;
use serde::Serialize;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::net::TcpListener;
use tokio::sync::oneshot;

/// Bounds of the dashboard server.
#[derive(Debug, Clone, PartialEq)]
pub struct ServerLimits {
    /// Simultaneous connections (event streams included).
    pub max_connections: usize,
    /// A request header must arrive within this long, s.
    pub header_timeout_s: f64,
    /// Threads computing `/api/frame/{cpi}` (the CPI's tracks, truth and trails).
    pub frame_workers: usize,
    /// Frame requests waiting for a worker before `503`.
    pub frame_queue: usize,
}

impl Default for ServerLimits {
    fn default() -> Self {
        ServerLimits {
            max_connections: 512,
            header_timeout_s: 5.0,
            frame_workers: 2,
            frame_queue: 16,
        }
    }
}

impl ServerLimits {
    /// Check the bounds (all positive, the timeout finite).
    pub fn validate(&self) -> Result<(), String> {
        if !(self.header_timeout_s > 0.0 && self.header_timeout_s <= 1e6) {
            return Err(format!(
                "header_timeout_s must be in (0, 1e6] s, got {}",
                self.header_timeout_s
            ));
        }
        if self.max_connections == 0 || self.frame_workers == 0 {
            return Err("max_connections and frame_workers must be > 0".into());
        }
        Ok(())
    }
}

/// The server's own counters (`/api/server`).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct ServerStats {
    /// Connections open now.
    pub open_connections: u64,
    /// Connections accepted.
    pub connections: u64,
    /// Connections answered `503` at the cap.
    pub refused_connections: u64,
    /// Connections without a request closed to make room at the cap.
    pub evicted_connections: u64,
    /// Frame requests answered `503` (every worker busy, the queue full).
    pub frames_refused: u64,
    /// Frame requests computing or waiting now.
    pub frames_in_flight: u64,
}

#[derive(Default)]
pub(crate) struct Counters {
    connections: AtomicU64,
    refused: AtomicU64,
    evicted: AtomicU64,
    frames_refused: AtomicU64,
}

struct Slot {
    requested: Arc<AtomicBool>,
    kill: Option<oneshot::Sender<()>>,
}

/// The open connections, oldest first.
type Slots = Arc<Mutex<BTreeMap<u64, Slot>>>;

/// Limits and live state shared by the accept loop and the handlers.
pub(crate) struct Guard {
    pub(crate) limits: ServerLimits,
    pub(crate) counters: Counters,
    pub(crate) pool: FramePool,
    slots: Slots,
}

impl Guard {
    /// The guard, with its frame pool's threads started.
    pub(crate) fn new(limits: ServerLimits) -> std::io::Result<Guard> {
        Ok(Guard {
            pool: FramePool::new(&limits)?,
            limits,
            counters: Counters::default(),
            slots: Slots::default(),
        })
    }

    pub(crate) fn frame_refused(&self) {
        self.counters.frames_refused.fetch_add(1, Ordering::Relaxed);
    }

    /// The counters now.
    pub(crate) fn stats(&self) -> ServerStats {
        let c = &self.counters;
        ServerStats {
            open_connections: self.slots.lock().expect("slots").len() as u64,
            connections: c.connections.load(Ordering::Relaxed),
            refused_connections: c.refused.load(Ordering::Relaxed),
            evicted_connections: c.evicted.load(Ordering::Relaxed),
            frames_refused: c.frames_refused.load(Ordering::Relaxed),
            frames_in_flight: self.pool.in_flight() as u64,
        }
    }

    /// Room for one more connection: evict the oldest without a request if
    /// at the cap; `false` when every slot has one.
    fn admit(&self, slots: &mut BTreeMap<u64, Slot>) -> bool {
        if slots.len() < self.limits.max_connections {
            return true;
        }
        let Some(oldest) = slots
            .iter()
            .find(|(_, s)| !s.requested.load(Ordering::SeqCst))
            .map(|(id, _)| *id)
        else {
            return false;
        };
        if let Some(mut s) = slots.remove(&oldest) {
            if let Some(k) = s.kill.take() {
                let _ = k.send(());
            }
        }
        self.counters.evicted.fetch_add(1, Ordering::Relaxed);
        true
    }
}

/// The answer to a connection beyond the cap.
const BUSY: &[u8] = b"HTTP/1.1 503 Service Unavailable\r\nRetry-After: 1\r\n\
Content-Type: text/plain\r\nContent-Length: 25\r\nConnection: close\r\n\r\n\
connection limit reached\n";

/// Accept and serve connections until dropped; dropping it ends every
/// connection it accepted (they are tasks of its own set).
pub(crate) async fn serve(listener: TcpListener, app: Router, guard: Arc<Guard>) {
    let header_timeout = Duration::from_secs_f64(guard.limits.header_timeout_s);
    let mut next_id = 0u64;
    let mut conns = tokio::task::JoinSet::new();
    loop {
        let accepted = tokio::select! {
            a = listener.accept() => a,
            Some(_) = conns.join_next(), if !conns.is_empty() => continue,
        };
        let (stream, peer) = match accepted {
            Ok(x) => x,
            Err(e) => {
                tracing::warn!("dashboard: accept failed: {e}");
                tokio::time::sleep(Duration::from_millis(50)).await;
                continue;
            }
        };
        let requested = Arc::new(AtomicBool::new(false));
        let (kill_tx, kill_rx) = oneshot::channel::<()>();
        let admitted = {
            let mut slots = guard.slots.lock().expect("slots");
            let ok = guard.admit(&mut slots);
            if ok {
                next_id += 1;
                slots.insert(
                    next_id,
                    Slot {
                        requested: requested.clone(),
                        kill: Some(kill_tx),
                    },
                );
            }
            ok
        };
        if !admitted {
            guard.counters.refused.fetch_add(1, Ordering::Relaxed);
            tracing::warn!(%peer, "dashboard: connection refused at the cap");
            // Never wait on a refused peer: what the socket takes now, then close.
            let _ = stream.try_write(BUSY);
            // Take what the peer already sent (without waiting, at most 8 KiB)
            // so the close is a FIN, not a reset that could discard the 503
            // before the peer reads it.
            let mut sink = [0u8; 1024];
            for _ in 0..8 {
                if !matches!(stream.try_read(&mut sink), Ok(n) if n > 0) {
                    break;
                }
            }
            continue;
        }
        guard.counters.connections.fetch_add(1, Ordering::Relaxed);
        let id = next_id;
        let tower = TowerToHyperService::new(app.clone());
        let slots = guard.slots.clone();
        conns.spawn(async move {
            let svc = hyper::service::service_fn(move |req: hyper::Request<Incoming>| {
                requested.store(true, Ordering::SeqCst);
                hyper::service::Service::call(&tower, req)
            });
            let mut http = hyper::server::conn::http1::Builder::new();
            http.timer(TokioTimer::new())
                .header_read_timeout(header_timeout);
            let conn = http.serve_connection(TokioIo::new(stream), svc);
            tokio::select! {
                r = conn => {
                    if let Err(e) = r {
                        tracing::debug!(%peer, "dashboard: connection ended: {e}");
                    }
                }
                _ = kill_rx => tracing::debug!(%peer, "dashboard: idle connection evicted at the cap"),
            }
            slots.lock().expect("slots").remove(&id);
        });
    }
}
