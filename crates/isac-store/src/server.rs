//! A throwaway `redis-server` on loopback for tests (no persistence, a free
//! port, killed on drop).

use std::net::{TcpListener, TcpStream};
use std::process::{Child, Command, Stdio};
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
