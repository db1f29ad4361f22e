//! Servers for tests, all on loopback and gone on drop: a throwaway
//! `redis-server` (no persistence, a free port, killed on drop), a
//! [`StallingProxy`] in front of it that can stop answering mid-run, and a
//! [`SilentServer`] that accepts connections and never answers.

use std::io::{ErrorKind, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// A `redis-server` child process listening on `127.0.0.1:port`.
pub struct RedisServer {
    child: Child,
    port: u16,
}

impl RedisServer {
    /// Start one on a free loopback port, or `None` (with the reason on
    /// stderr) when `redis-server` is not installed. Under CI (the `CI`
    /// variable set) a missing server panics: CI must not skip these tests.
    pub fn start_for_test() -> Option<RedisServer> {
        if Command::new("redis-server")
            .arg("--version")
            .stdout(Stdio::null())
            .status()
            .is_err()
        {
            let why = "redis-server is not on PATH (apt-get install -y redis-server)";
            if std::env::var_os("CI").is_some() {
                panic!("{why}: CI must run the Redis tests");
            }
            eprintln!("skipping: {why}");
            return None;
        }
        let mut last = String::new();
        for _ in 0..3 {
            match Self::try_start() {
                Ok(s) => return Some(s),
                Err(e) => last = e,
            }
        }
        panic!("redis-server did not start: {last}");
    }

    fn try_start() -> Result<RedisServer, String> {
        let port = TcpListener::bind("127.0.0.1:0")
            .and_then(|l| l.local_addr())
            .map_err(|e| format!("no free port: {e}"))?
            .port();
        let child = Command::new("redis-server")
            .args(["--port", &port.to_string()])
            .args(["--bind", "127.0.0.1", "--save", "", "--appendonly", "no"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .map_err(|e| format!("spawn: {e}"))?;
        let mut server = RedisServer { child, port };
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(5) {
            if let Ok(Some(status)) = server.child.try_wait() {
                return Err(format!("exited with {status} (port {port} taken?)"));
            }
            if TcpStream::connect(("127.0.0.1", port)).is_ok() {
                return Ok(server);
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = server.child.kill();
        Err(format!("not listening on {port} after 5 s"))
    }

    /// Kill it now (SIGKILL, as a crash would), for a test of a server dying mid-run.
    pub fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }

    /// The port it listens on.
    pub fn port(&self) -> u16 {
        self.port
    }

    /// Its URL, `redis://127.0.0.1:PORT`.
    pub fn url(&self) -> String {
        format!("redis://127.0.0.1:{}", self.port)
    }
}

impl Drop for RedisServer {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Most connections a test server holds; later ones are closed at once.
const MAX_HELD: usize = 64;

/// The accept loop of a test server: hands each connection to `serve`
/// until `stop`; at most [`MAX_HELD`] connections.
struct Acceptor {
    addr: SocketAddr,
    stop: Arc<AtomicBool>,
    threads: Arc<Mutex<Vec<JoinHandle<()>>>>,
    accept: Option<JoinHandle<()>>,
}

impl Acceptor {
    fn start(
        serve: impl Fn(TcpStream, &Arc<AtomicBool>) -> Option<JoinHandle<()>> + Send + 'static,
    ) -> std::io::Result<Acceptor> {
        let listener = TcpListener::bind("127.0.0.1:0")?;
        let addr = listener.local_addr()?;
        let stop = Arc::new(AtomicBool::new(false));
        let threads: Arc<Mutex<Vec<JoinHandle<()>>>> = Arc::default();
        let (st, th) = (stop.clone(), threads.clone());
        let accept = std::thread::Builder::new()
            .name("test-server".into())
            .spawn(move || {
                let mut held = 0;
                for con in listener.incoming() {
                    if st.load(Ordering::SeqCst) {
                        break;
                    }
                    let Ok(con) = con else { continue };
                    if held >= MAX_HELD {
                        continue;
                    }
                    held += 1;
                    if let Some(h) = serve(con, &st) {
                        th.lock().expect("threads lock").push(h);
                    }
                }
            })?;
        Ok(Acceptor {
            addr,
            stop,
            threads,
            accept: Some(accept),
        })
    }
}

impl Drop for Acceptor {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        // Wake the blocking accept.
        let _ = TcpStream::connect_timeout(&self.addr, Duration::from_secs(1));
        if let Some(h) = self.accept.take() {
            let _ = h.join();
        }
        for h in self.threads.lock().expect("threads lock").drain(..) {
            let _ = h.join();
        }
    }
}

/// Copy `from` to `to` until either closes or `stop`; while `stalled`, what
/// is read is dropped (the peer waits for a reply that never comes). With a
/// `budget`, the copy stalls for good once that many bytes went through it
/// (shared by every connection holding the same budget).
fn pump(
    mut from: TcpStream,
    mut to: TcpStream,
    stalled: Arc<AtomicBool>,
    stop: Arc<AtomicBool>,
    budget: Option<Arc<AtomicU64>>,
) {
    if from
        .set_read_timeout(Some(Duration::from_millis(50)))
        .is_err()
    {
        return;
    }
    let mut buf = [0u8; 4096];
    while !stop.load(Ordering::SeqCst) {
        match from.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => {
                let mut n = n;
                if let Some(b) = &budget {
                    let left = b
                        .fetch_update(Ordering::SeqCst, Ordering::SeqCst, |l| {
                            Some(l.saturating_sub(n as u64))
                        })
                        .unwrap_or(0);
                    n = n.min(left as usize);
                    if n == 0 {
                        stalled.store(true, Ordering::SeqCst);
                    }
                }
                if !stalled.load(Ordering::SeqCst) && to.write_all(&buf[..n]).is_err() {
                    break;
                }
            }
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {}
            Err(_) => break,
        }
    }
}

/// A TCP proxy on loopback in front of a server that forwards both ways
/// until [`StallingProxy::stall`]; from then on it keeps every connection
/// (old and new) open and answers nothing, as a hung server would.
pub struct StallingProxy {
    stalled: Arc<AtomicBool>,
    acceptor: Acceptor,
}

impl StallingProxy {
    /// Forward to `upstream` (`127.0.0.1:PORT`).
    pub fn start(upstream: SocketAddr) -> std::io::Result<StallingProxy> {
        Self::start_with(upstream, None)
    }

    /// Forward to `upstream` and stall by itself once `reply_bytes` bytes of
    /// replies went back to the clients (a server that hangs part way
    /// through a run, for a test that cannot call [`StallingProxy::stall`]).
    pub fn stalling_after(
        upstream: SocketAddr,
        reply_bytes: u64,
    ) -> std::io::Result<StallingProxy> {
        Self::start_with(upstream, Some(Arc::new(AtomicU64::new(reply_bytes))))
    }

    fn start_with(
        upstream: SocketAddr,
        budget: Option<Arc<AtomicU64>>,
    ) -> std::io::Result<StallingProxy> {
        let stalled = Arc::new(AtomicBool::new(false));
        let s = stalled.clone();
        let acceptor = Acceptor::start(move |client, stop| {
            let (stop, stalled, budget) = (stop.clone(), s.clone(), budget.clone());
            std::thread::Builder::new()
                .name("test-proxy".into())
                .spawn(move || {
                    let Ok(up) = TcpStream::connect_timeout(&upstream, Duration::from_secs(2))
                    else {
                        return;
                    };
                    let (Ok(c2), Ok(u2)) = (client.try_clone(), up.try_clone()) else {
                        return;
                    };
                    let (st2, stop2) = (stalled.clone(), stop.clone());
                    let back = std::thread::spawn(move || pump(u2, c2, st2, stop2, budget));
                    pump(client, up, stalled, stop, None);
                    let _ = back.join();
                })
                .ok()
        })?;
        Ok(StallingProxy { stalled, acceptor })
    }

    /// Stop answering, from now on.
    pub fn stall(&self) {
        self.stalled.store(true, Ordering::SeqCst);
    }

    /// Its URL, `redis://127.0.0.1:PORT`.
    pub fn url(&self) -> String {
        format!("redis://{}", self.acceptor.addr)
    }
}

/// A listener on loopback that accepts connections, holds them open and
/// never sends a byte (a stalled server, from the first connection on).
pub struct SilentServer {
    acceptor: Acceptor,
}

impl SilentServer {
    /// Start one on a free port.
    pub fn start() -> std::io::Result<SilentServer> {
        let acceptor = Acceptor::start(|con, stop| {
            let stop = stop.clone();
            std::thread::Builder::new()
                .name("test-silent".into())
                .spawn(move || {
                    let Ok(sink) = con.try_clone() else { return };
                    pump(con, sink, Arc::new(AtomicBool::new(true)), stop, None);
                })
                .ok()
        })?;
        Ok(SilentServer { acceptor })
    }

    /// Its URL, `redis://127.0.0.1:PORT`.
    pub fn url(&self) -> String {
        format!("redis://{}", self.acceptor.addr)
    }
}
