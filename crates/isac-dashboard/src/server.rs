//! The HTTP side: the page (embedded, no build step), the event stream and
//! a small JSON API, served by a task on the application's runtime so a
//! synchronous run can feed it from its own thread.
//!
//! | path | what |
//! | --- | --- |
//! | `/` , `/app.js` | the page |
//! | `/events` | server-sent events: `scene`, `history`, `frame`, `done` |
//! | `/api/scene` | the scene JSON |
//! | `/api/state` | the last frame JSON |
//! | `/api/stats` | the hub's counters (clients, slow clients dropped, ...) |
//! | `/api/frame/{cpi}` | a finished run's frame of one CPI (it kept no map: the frame says so) |
//! | `/api/server` | the server's counters (connections, refusals, frame pool) |
//!
//! Connections and frame computations are bounded ([`ServerLimits`]; see
//! [`crate::accept`]).

use crate::accept::{Guard, ServerLimits, ServerStats};
use crate::hub::Hub;
use crate::view::RunView;
use anyhow::{Context, Result};
use axum::body::{Body, Bytes};
use axum::extract::{Path, State};
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use isac_runtime::rt::Handle;
use std::convert::Infallible;
use std::future::Future;
use std::net::SocketAddr;
use std::sync::Arc;
use tokio_stream::StreamExt;

const INDEX_HTML: &str = include_str!("../assets/index.html");
const APP_JS: &str = include_str!("../assets/app.js");

struct AppState {
    hub: Arc<Hub>,
    view: Option<Arc<RunView>>,
    guard: Arc<Guard>,
}

/// A running dashboard server, a task on the application's runtime;
/// [`Dashboard::stop`] (or drop) ends it.
pub struct Dashboard {
    addr: SocketAddr,
    hub: Arc<Hub>,
    guard: Arc<Guard>,
    runtime: Handle,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    task: Option<tokio::task::JoinHandle<()>>,
}

impl Dashboard {
    /// Serve `hub` (and a finished run's frames, with `view`) on `addr`
    /// (port 0 for any free port) as a task on `runtime`. Non-loopback
    /// addresses are served but warned about: the dashboard has no
    /// authentication.
    pub fn start(
        runtime: &Handle,
        addr: SocketAddr,
        hub: Arc<Hub>,
        view: Option<Arc<RunView>>,
    ) -> Result<Dashboard> {
        Dashboard::start_with_limits(runtime, addr, hub, view, ServerLimits::default())
    }

    /// [`Dashboard::start`] with explicit bounds.
    pub fn start_with_limits(
        runtime: &Handle,
        addr: SocketAddr,
        hub: Arc<Hub>,
        view: Option<Arc<RunView>>,
        limits: ServerLimits,
    ) -> Result<Dashboard> {
        limits
            .validate()
            .map_err(|e| anyhow::anyhow!("dashboard: {e}"))?;
        let listener = bind(runtime, addr)?;
        let local = listener.local_addr()?;
        let guard = Arc::new(Guard::new(limits).context("dashboard: start the frame pool")?);
        let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
        let state = Arc::new(AppState {
            hub: hub.clone(),
            view,
            guard: guard.clone(),
        });
        let task = runtime.spawn(serve_until(listener, state, async move {
            let _ = stop_rx.await;
        }));
        tracing::info!(addr = %local, "dashboard serving");
        Ok(Dashboard {
            addr: local,
            hub,
            guard,
            runtime: runtime.clone(),
            stop: Some(stop_tx),
            task: Some(task),
        })
    }

    /// The bound address.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// The hub it serves.
    pub fn hub(&self) -> &Arc<Hub> {
        &self.hub
    }

    /// The server's counters (connections, refusals, the frame pool).
    pub fn server_stats(&self) -> ServerStats {
        self.guard.stats()
    }

    /// Stop serving: every open connection and event stream ends. Waits
    /// for the server's task from a plain thread; from inside a runtime it
    /// only signals the stop.
    pub fn stop(mut self) {
        self.shutdown();
    }

    fn shutdown(&mut self) {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        if let Some(t) = self.task.take() {
            if let Err(e) = isac_runtime::rt::block_on(&self.runtime, "dashboard stop", t) {
                tracing::debug!("{e}");
            }
        }
    }
}

/// Bind `addr` for the server (a plain socket, registered with `runtime`).
fn bind(runtime: &Handle, addr: SocketAddr) -> Result<tokio::net::TcpListener> {
    if !addr.ip().is_loopback() {
        tracing::warn!(%addr, "dashboard: serving beyond loopback, without authentication");
    }
    let std_listener =
        std::net::TcpListener::bind(addr).with_context(|| format!("dashboard: bind {addr}"))?;
    std_listener.set_nonblocking(true)?;
    let _entered = runtime.enter();
    tokio::net::TcpListener::from_std(std_listener).context("dashboard: listener")
}

/// Serve `hub` (and a finished run's frames, with `view`) on `listener`
/// until `shutdown` resolves, in the mini-redis shape. When it returns,
/// every connection and event stream it opened has ended.
pub async fn run(
    listener: tokio::net::TcpListener,
    hub: Arc<Hub>,
    view: Option<Arc<RunView>>,
    limits: ServerLimits,
    shutdown: impl Future<Output = ()>,
) -> Result<()> {
    limits
        .validate()
        .map_err(|e| anyhow::anyhow!("dashboard: {e}"))?;
    let state = Arc::new(AppState {
        hub,
        view,
        guard: Arc::new(Guard::new(limits).context("dashboard: start the frame pool")?),
    });
    serve_until(listener, state, shutdown).await;
    Ok(())
}

async fn serve_until(
    listener: tokio::net::TcpListener,
    state: Arc<AppState>,
    shutdown: impl Future<Output = ()>,
) {
    let guard = state.guard.clone();
    let app = router(state);
    tokio::select! {
        _ = crate::accept::serve(listener, app, guard) => {}
        _ = shutdown => {}
    }
}

impl Drop for Dashboard {
    fn drop(&mut self) {
        self.shutdown();
    }
}

fn router(state: Arc<AppState>) -> Router {
    Router::new()
        .route("/", get(index))
        .route("/app.js", get(app_js))
        .route("/events", get(events))
        .route("/api/scene", get(scene))
        .route("/api/state", get(last_state))
        .route("/api/stats", get(stats))
        .route("/api/frame/{cpi}", get(frame))
        .route("/api/server", get(server_stats))
        .with_state(state)
}

async fn index() -> impl IntoResponse {
    (
        [(header::CONTENT_TYPE, "text/html; charset=utf-8")],
        INDEX_HTML,
    )
}

async fn app_js() -> impl IntoResponse {
    (
        [(header::CONTENT_TYPE, "text/javascript; charset=utf-8")],
        APP_JS,
    )
}

fn json_response(body: String) -> Response {
    ([(header::CONTENT_TYPE, "application/json")], body).into_response()
}

/// The `data:` JSON of an encoded SSE message.
fn data_of(m: &str) -> String {
    m.lines()
        .find_map(|l| l.strip_prefix("data: "))
        .unwrap_or("null")
        .to_string()
}

async fn events(State(st): State<Arc<AppState>>) -> Response {
    let (id, rx) = st.hub.subscribe();
    tracing::debug!(client = id, "dashboard: client subscribed");
    // Counted open until the body (and so the guard) is dropped.
    let open = st.hub.stream_opened();
    let stream = tokio_stream::wrappers::ReceiverStream::new(rx).map(move |m| {
        let _ = &open;
        Ok::<Bytes, Infallible>(Bytes::from(m.as_bytes().to_vec()))
    });
    Response::builder()
        .header(header::CONTENT_TYPE, "text/event-stream")
        .header(header::CACHE_CONTROL, "no-cache")
        .body(Body::from_stream(stream))
        .unwrap_or_else(|_| StatusCode::INTERNAL_SERVER_ERROR.into_response())
}

async fn scene(State(st): State<Arc<AppState>>) -> Response {
    match st.hub.scene() {
        Some(m) => json_response(data_of(&m)),
        None => (StatusCode::SERVICE_UNAVAILABLE, "no scene yet").into_response(),
    }
}

async fn last_state(State(st): State<Arc<AppState>>) -> Response {
    match st.hub.last_frame() {
        Some(m) => json_response(data_of(&m)),
        None => (StatusCode::SERVICE_UNAVAILABLE, "no frame yet").into_response(),
    }
}

async fn stats(State(st): State<Arc<AppState>>) -> Response {
    json_response(serde_json::to_string(&st.hub.stats()).unwrap_or_default())
}

async fn server_stats(State(st): State<Arc<AppState>>) -> Response {
    json_response(serde_json::to_string(&st.guard.stats()).unwrap_or_default())
}

async fn frame(State(st): State<Arc<AppState>>, Path(cpi): Path<String>) -> Response {
    let Some(view) = st.view.clone() else {
        return (
            StatusCode::NOT_FOUND,
            "frames by CPI are served for a finished run (isac view RUN_DIR)",
        )
            .into_response();
    };
    let Ok(k) = cpi.parse::<u64>() else {
        return (
            StatusCode::BAD_REQUEST,
            format!("cpi: `{cpi}` is not a CPI index"),
        )
            .into_response();
    };
    // A place in the fixed pool or its queue, else 503 at once.
    let (tx, rx) = tokio::sync::oneshot::channel();
    let job = move |ticket: crate::pool::Ticket| {
        let r = view
            .frame(k)
            .and_then(|f| serde_json::to_string(&f).map_err(anyhow::Error::from));
        // Computed: the place is free before the answer is sent.
        drop(ticket);
        let _ = tx.send(r);
    };
    if st.guard.pool.submit(job).is_err() {
        st.guard.frame_refused();
        return (
            StatusCode::SERVICE_UNAVAILABLE,
            [(header::RETRY_AFTER, "1")],
            "busy: every frame worker is taken and the queue is full; retry",
        )
            .into_response();
    }
    let r = rx.await;
    match r {
        Ok(Ok(json)) => json_response(json),
        Ok(Err(e)) => (StatusCode::BAD_REQUEST, format!("{e:#}")).into_response(),
        Err(_) => (
            StatusCode::INTERNAL_SERVER_ERROR,
            "the frame computation ended without an answer (see the server log)",
        )
            .into_response(),
    }
}
