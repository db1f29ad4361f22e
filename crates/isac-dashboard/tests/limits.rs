//! The dashboard's connection bounds over real loopback sockets: a header
//! trickled a byte at a time is cut off, idle connections beyond the cap do
//! not starve the API, and a full server refuses at once.

use isac_dashboard::{live_hub, Dashboard, ServerLimits};
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::{Duration, Instant};

/// The process's one runtime, which the server spawns onto.
fn rt() -> isac_runtime::rt::Handle {
    isac_runtime::rt::handle().expect("runtime")
}

fn start(limits: ServerLimits) -> Dashboard {
    Dashboard::start_with_limits(
        &rt(),
        "127.0.0.1:0".parse().unwrap(),
        live_hub(),
        None,
        limits,
    )
    .unwrap()
}

/// Send a GET and read the status line and headers (lower-case).
fn head(addr: SocketAddr, path: &str, timeout: Duration) -> (u16, String) {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(timeout)).unwrap();
    // One write; a server at its cap answers and closes without reading, so
    // the write may fail while the answer is already here to read.
    let req = format!("GET {path} HTTP/1.1\r\nHost: t\r\nConnection: close\r\n\r\n");
    let _ = s.write_all(req.as_bytes());
    let mut r = BufReader::new(s);
    let mut line = String::new();
    r.read_line(&mut line).unwrap();
    let status = line.split_whitespace().nth(1).unwrap().parse().unwrap();
    let mut headers = String::new();
    loop {
        line.clear();
        if r.read_line(&mut line).unwrap() == 0 || line == "\r\n" {
            break;
        }
        headers.push_str(&line.to_ascii_lowercase());
    }
    (status, headers)
}

/// Wait until `f` holds (or panic after `secs`).
fn wait_for(secs: f64, what: &str, mut f: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !f() {
        assert!(
            t0.elapsed().as_secs_f64() < secs,
            "timed out waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[test]
fn a_header_sent_a_byte_a_second_is_closed_within_seconds() {
    let d = start(ServerLimits {
        header_timeout_s: 1.0,
        ..ServerLimits::default()
    });
    let mut s = TcpStream::connect(d.addr()).unwrap();
    s.set_read_timeout(Some(Duration::from_millis(250)))
        .unwrap();
    let t0 = Instant::now();
    let mut closed = None;
    for b in b"GET /api/stats HTTP/1.1\r\nHost: trickle\r\nX-Pad: aaaaaaaaaaaaaaaa".iter() {
        if s.write_all(&[*b]).is_err() {
            closed = Some(t0.elapsed());
            break;
        }
        let mut buf = [0u8; 64];
        match s.read(&mut buf) {
            Ok(_) => {
                closed = Some(t0.elapsed());
                break;
            }
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {}
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
            Err(_) => {
                closed = Some(t0.elapsed());
                break;
            }
        }
    }
    let closed = closed.expect("the trickled header was never cut off");
    assert!(closed < Duration::from_secs(4), "{closed:?}");
    // The server is fine afterwards.
    assert_eq!(head(d.addr(), "/api/stats", Duration::from_secs(5)).0, 200);
    d.stop();
}

#[test]
fn eleven_hundred_idle_connections_do_not_starve_the_api() {
    let d = start(ServerLimits::default());
    let cap = ServerLimits::default().max_connections as u64;
    let idle: Vec<TcpStream> = (0..1100)
        .map(|_| TcpStream::connect(d.addr()).unwrap())
        .collect();
    wait_for(30.0, "1100 connections accepted", || {
        d.server_stats().connections >= 1100
    });
    let st = d.server_stats();
    assert!(st.open_connections <= cap, "{st:?}");
    // /api/stats answers at once: an idle connection makes room.
    let t0 = Instant::now();
    let (status, _) = head(d.addr(), "/api/stats", Duration::from_secs(5));
    assert_eq!(status, 200);
    assert!(t0.elapsed() < Duration::from_secs(2), "{:?}", t0.elapsed());
    let st = d.server_stats();
    assert!(st.evicted_connections >= 1101 - cap, "{st:?}");
    assert_eq!(st.refused_connections, 0, "{st:?}");
    drop(idle);
    d.stop();
}

#[test]
fn a_server_full_of_busy_connections_refuses_at_once_with_retry_after() {
    let d = start(ServerLimits {
        max_connections: 4,
        ..ServerLimits::default()
    });
    // Four event streams hold every slot (each has made its request).
    let streams: Vec<BufReader<TcpStream>> = (0..4)
        .map(|_| {
            let mut s = TcpStream::connect(d.addr()).unwrap();
            s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
            write!(s, "GET /events HTTP/1.1\r\nHost: t\r\n\r\n").unwrap();
            let mut r = BufReader::new(s);
            let mut line = String::new();
            r.read_line(&mut line).unwrap();
            assert!(line.contains(" 200 "), "{line}");
            r
        })
        .collect();
    let t0 = Instant::now();
    let (status, headers) = head(d.addr(), "/api/stats", Duration::from_secs(5));
    assert_eq!(status, 503);
    assert!(headers.contains("retry-after: 1"), "{headers}");
    assert!(t0.elapsed() < Duration::from_secs(2));
    assert_eq!(d.server_stats().refused_connections, 1);
    drop(streams);
    wait_for(10.0, "slots freed", || {
        d.server_stats().open_connections == 0
    });
    assert_eq!(head(d.addr(), "/api/stats", Duration::from_secs(5)).0, 200);
    d.stop();
}
