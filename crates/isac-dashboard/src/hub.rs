//! The fan-out of server-sent events to browser clients. Every client has a
//! bounded queue; a publish never blocks: a client whose queue is full is
//! dropped (its stream ends, the browser reconnects) and counted.

use serde::Serialize;
use std::collections::VecDeque;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use tokio::sync::mpsc;

/// One encoded SSE message (`event:` and `data:` lines, blank line).
pub type Message = Arc<str>;

/// Counters of the hub, for `/api/stats` and the page.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct HubStats {
    /// Clients the hub still sends to (a finished run has none).
    pub clients: u64,
    /// Event streams being served now: pages with their `/events` open.
    pub streams_open: u64,
    /// Clients ever subscribed.
    pub subscribed: u64,
    /// Clients dropped because their queue was full (too slow).
    pub dropped_slow: u64,
    /// Messages published.
    pub published: u64,
    /// Messages queued to clients, summed over clients.
    pub queued: u64,
}

struct Client {
    id: u64,
    tx: mpsc::Sender<Message>,
}

struct Inner {
    scene: Option<Message>,
    last_frame: Option<Message>,
    history: VecDeque<serde_json::Value>,
    clients: Vec<Client>,
    next_id: u64,
    done: Option<Message>,
}

/// Bounded fan-out of events to every subscribed client.
pub struct Hub {
    queue_len: usize,
    history_len: usize,
    inner: Mutex<Inner>,
    subscribed: AtomicU64,
    streams_open: Arc<AtomicU64>,
    dropped_slow: AtomicU64,
    published: AtomicU64,
    queued: AtomicU64,
}

/// An open event stream, counted in [`HubStats::streams_open`] while alive.
#[derive(Debug)]
pub struct StreamGuard(Arc<AtomicU64>);

impl Drop for StreamGuard {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::Relaxed);
    }
}

/// Encode one SSE message of type `event` with JSON `data` (one line).
pub fn sse(event: &str, data: &str) -> Message {
    // serde_json never writes a raw newline, so `data` is a single line.
    Arc::from(format!("event: {event}\ndata: {data}\n\n"))
}

impl Hub {
    /// A hub whose clients each queue at most `queue_len` messages and that
    /// keeps the last `history_len` metric rows for late joiners.
    pub fn new(queue_len: usize, history_len: usize) -> Arc<Hub> {
        Arc::new(Hub {
            queue_len: queue_len.max(1),
            history_len,
            inner: Mutex::new(Inner {
                scene: None,
                last_frame: None,
                history: VecDeque::new(),
                clients: Vec::new(),
                next_id: 0,
                done: None,
            }),
            subscribed: AtomicU64::new(0),
            streams_open: Arc::new(AtomicU64::new(0)),
            dropped_slow: AtomicU64::new(0),
            published: AtomicU64::new(0),
            queued: AtomicU64::new(0),
        })
    }

    /// Set the scene (sent first to every client, now and later).
    pub fn set_scene(&self, json: &str) {
        let m = sse("scene", json);
        let mut inner = self.inner.lock().expect("hub");
        inner.scene = Some(m.clone());
        self.fan_out(&mut inner, &m);
    }

    /// The scene JSON message, if set.
    pub fn scene(&self) -> Option<Message> {
        self.inner.lock().expect("hub").scene.clone()
    }

    /// The last frame message, if any.
    pub fn last_frame(&self) -> Option<Message> {
        self.inner.lock().expect("hub").last_frame.clone()
    }

    /// Publish one frame; `metric_row` joins the bounded history.
    pub fn publish_frame(&self, json: &str, metric_row: Option<serde_json::Value>) {
        let m = sse("frame", json);
        let mut inner = self.inner.lock().expect("hub");
        if let Some(row) = metric_row {
            if inner.history.len() == self.history_len {
                inner.history.pop_front();
            }
            if self.history_len > 0 {
                inner.history.push_back(row);
            }
        }
        inner.last_frame = Some(m.clone());
        self.fan_out(&mut inner, &m);
    }

    /// Add a metric row to the history without publishing a frame (a
    /// finished run's rows before its last frame).
    pub fn publish_frame_history_only(&self, metric_row: serde_json::Value) {
        let mut inner = self.inner.lock().expect("hub");
        if self.history_len == 0 {
            return;
        }
        if inner.history.len() == self.history_len {
            inner.history.pop_front();
        }
        inner.history.push_back(metric_row);
    }

    /// Publish any other event to every client (not kept for late joiners).
    pub fn publish(&self, event: &str, json: &str) {
        let m = sse(event, json);
        let mut inner = self.inner.lock().expect("hub");
        self.fan_out(&mut inner, &m);
    }

    fn fan_out(&self, inner: &mut Inner, m: &Message) {
        self.published.fetch_add(1, Ordering::Relaxed);
        inner.clients.retain(|c| match c.tx.try_send(m.clone()) {
            Ok(()) => {
                self.queued.fetch_add(1, Ordering::Relaxed);
                true
            }
            Err(mpsc::error::TrySendError::Full(_)) => {
                self.dropped_slow.fetch_add(1, Ordering::Relaxed);
                tracing::warn!(client = c.id, "dashboard: client too slow, dropped");
                false
            }
            Err(mpsc::error::TrySendError::Closed(_)) => false,
        });
    }

    /// The run is over: send `done` to every client and end their streams
    /// (each still gets what it has queued). Later clients get the scene,
    /// history, last frame and `done`, then the end of the stream, so a page
    /// (or a headless browser) is not left waiting on an open request.
    pub fn finish(&self, json: &str) {
        let m = sse("done", json);
        let mut inner = self.inner.lock().expect("hub");
        self.fan_out(&mut inner, &m);
        inner.done = Some(m);
        inner.clients.clear();
    }

    /// A new client: its queue already holds the scene, the metric history
    /// and the last frame (and `done`, when the run is over).
    pub fn subscribe(&self) -> (u64, mpsc::Receiver<Message>) {
        // Room for the catch-up messages on top of the live queue.
        let (tx, rx) = mpsc::channel(self.queue_len + 4);
        let mut inner = self.inner.lock().expect("hub");
        let id = inner.next_id;
        inner.next_id += 1;
        if let Some(s) = &inner.scene {
            let _ = tx.try_send(s.clone());
        }
        if !inner.history.is_empty() {
            let rows: Vec<&serde_json::Value> = inner.history.iter().collect();
            let json = serde_json::to_string(&rows).unwrap_or_else(|_| "[]".into());
            let _ = tx.try_send(sse("history", &json));
        }
        if let Some(f) = &inner.last_frame {
            let _ = tx.try_send(f.clone());
        }
        self.subscribed.fetch_add(1, Ordering::Relaxed);
        match &inner.done {
            // Dropping the sender ends the stream once the queue is drained.
            Some(d) => {
                let _ = tx.try_send(d.clone());
            }
            None => inner.clients.push(Client { id, tx }),
        }
        (id, rx)
    }

    /// Count one event stream as open until the guard is dropped (the
    /// server holds it in the response body).
    pub fn stream_opened(&self) -> StreamGuard {
        self.streams_open.fetch_add(1, Ordering::Relaxed);
        StreamGuard(self.streams_open.clone())
    }

    /// The counters now.
    pub fn stats(&self) -> HubStats {
        let clients = {
            let mut inner = self.inner.lock().expect("hub");
            inner.clients.retain(|c| !c.tx.is_closed());
            inner.clients.len() as u64
        };
        HubStats {
            clients,
            subscribed: self.subscribed.load(Ordering::Relaxed),
            streams_open: self.streams_open.load(Ordering::Relaxed),
            dropped_slow: self.dropped_slow.load(Ordering::Relaxed),
            published: self.published.load(Ordering::Relaxed),
            queued: self.queued.load(Ordering::Relaxed),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_client_that_does_not_drain_is_dropped_and_counted() {
        let hub = Hub::new(4, 8);
        hub.set_scene("{}");
        let (_a, mut fast) = hub.subscribe();
        let (_b, slow) = hub.subscribe();
        for i in 0..20 {
            hub.publish_frame(
                &format!("{{\"cpi\":{i}}}"),
                Some(serde_json::json!({"cpi": i})),
            );
            while let Ok(m) = fast.try_recv() {
                assert!(m.starts_with("event: "));
            }
        }
        let s = hub.stats();
        assert_eq!(s.dropped_slow, 1, "{s:?}");
        assert_eq!(s.clients, 1);
        assert_eq!(s.subscribed, 2);
        assert_eq!(s.streams_open, 0, "no server stream was opened");
        let g = hub.stream_opened();
        assert_eq!(hub.stats().streams_open, 1);
        drop(g);
        assert_eq!(hub.stats().streams_open, 0);
        drop(slow);
        // A late joiner gets the scene, the bounded history and the last frame.
        let (_c, mut late) = hub.subscribe();
        let first = late.try_recv().unwrap();
        assert!(first.starts_with("event: scene"));
        let hist = late.try_recv().unwrap();
        assert!(hist.starts_with("event: history"));
        let rows: Vec<serde_json::Value> =
            serde_json::from_str(hist.lines().nth(1).unwrap().trim_start_matches("data: "))
                .unwrap();
        assert_eq!(rows.len(), 8);
        assert_eq!(rows[0]["cpi"], 12);
        let last = late.try_recv().unwrap();
        assert!(last.contains("\"cpi\":19"));
        // After the end every stream closes: live ones and later ones.
        hub.finish("{}");
        assert!(fast.try_recv().unwrap().starts_with("event: done"));
        assert!(matches!(
            fast.try_recv(),
            Err(mpsc::error::TryRecvError::Disconnected)
        ));
        let (_d, mut after) = hub.subscribe();
        let kinds: Vec<String> = std::iter::from_fn(|| after.try_recv().ok())
            .map(|m| m.lines().next().unwrap().to_string())
            .collect();
        assert_eq!(
            kinds,
            [
                "event: scene",
                "event: history",
                "event: frame",
                "event: done"
            ]
        );
        assert!(matches!(
            after.try_recv(),
            Err(mpsc::error::TryRecvError::Disconnected)
        ));
    }
}
