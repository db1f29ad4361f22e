//! The Redis store against a real `redis-server` on loopback: the same TTL
//! rule and counts as the embedded store, keys an outside reader can decode.

use isac_runtime::{MemoryTrackStore, TrackStore};
use isac_store::server::{RedisServer, SilentServer, StallingProxy};
use isac_store::{RedisLimits, RedisTrackStore, StoreClock, StoredRecord};
use isac_types::{AltitudeSource, TrackRecord, TrackStatus};
use std::time::{Duration, Instant};

/// Limits short enough for a test: 300 ms timeouts, 3 attempts, 1.5 s budget.
fn quick() -> RedisLimits {
    RedisLimits {
        connect_timeout: Duration::from_millis(300),
        io_timeout: Duration::from_millis(300),
        attempts: 3,
        backoff: Duration::from_millis(20),
        budget: Duration::from_millis(1500),
    }
}

fn rec(id: u64, t: f64) -> TrackRecord {
    TrackRecord {
        t,
        id,
        state: [1.0 / 3.0, -2.5, 55.0 + t, 0.1, 2.0, -0.0],
        covariance: [[0.25; 6]; 6],
        status: TrackStatus::Confirmed,
        coasted: id.is_multiple_of(2),
        altitude_source: AltitudeSource::Measured,
        last_snr_db: 12.345678901234567,
    }
}

#[test]
fn redis_store_matches_the_embedded_store_step_for_step() {
    let Some(server) = RedisServer::start_for_test() else {
        return;
    };
    let mut redis =
        RedisTrackStore::connect(&server.url(), "test:a", 5.0, StoreClock::Sensor).unwrap();
    let mut mem = MemoryTrackStore::new(5.0);
    // Writes and reads on a 0.64 s CPI grid; track 1 stops at 2 s, track 3
    // starts late, track 2 is refreshed after a gap longer than the TTL.
    for k in 0..30u64 {
        let t = k as f64 * 0.64;
        for id in [1u64, 2, 3] {
            let write = match id {
                1 => t < 2.0,
                2 => !(3.0..9.0).contains(&t),
                _ => t > 4.0,
            };
            if write {
                redis.put(&rec(id, t), t).unwrap();
                mem.put(&rec(id, t), t).unwrap();
            }
        }
        assert_eq!(redis.live(t).unwrap(), mem.live(t).unwrap(), "CPI {k}");
        assert_eq!(redis.stats(), mem.stats(), "CPI {k}");
    }
    assert!(mem.stats().expired >= 2, "the scene must exercise expiry");
}

#[test]
fn keys_are_plain_json_an_outside_reader_can_decode() {
    let Some(server) = RedisServer::start_for_test() else {
        return;
    };
    let mut store =
        RedisTrackStore::connect(&server.url(), "test:b", 5.0, StoreClock::Sensor).unwrap();
    store.put(&rec(7, 1.28), 1.28).unwrap();
    store.live(1.92).unwrap();
    // A second, independent client reads the documented keys.
    let client = redis::Client::open(server.url()).unwrap();
    let mut con = client.get_connection().unwrap();
    let ids: Vec<u64> = redis::cmd("SMEMBERS")
        .arg("test:b:tracks")
        .query(&mut con)
        .unwrap();
    assert_eq!(ids, vec![7]);
    let v: String = redis::cmd("GET")
        .arg("test:b:track:7")
        .query(&mut con)
        .unwrap();
    let stored: StoredRecord = serde_json::from_str(&v).unwrap();
    assert_eq!(stored.record, rec(7, 1.28));
    assert_eq!(stored.written_s, 1.28);
    assert_eq!(stored.clock, StoreClock::Sensor);
    let clock: f64 = redis::cmd("GET")
        .arg("test:b:clock")
        .query::<String>(&mut con)
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(clock, 1.92);
    let meta: serde_json::Value = serde_json::from_str(
        &redis::cmd("GET")
            .arg("test:b:meta")
            .query::<String>(&mut con)
            .unwrap(),
    )
    .unwrap();
    assert_eq!(meta["ttl_s"], 5.0);
    assert_eq!(meta["clock"], "sensor");
    let ttl_ms: i64 = redis::cmd("PTTL")
        .arg("test:b:track:7")
        .query(&mut con)
        .unwrap();
    assert!(ttl_ms > 0, "every track key carries a Redis expiry");
    // A new store on the same prefix starts clean.
    let mut again =
        RedisTrackStore::connect(&server.url(), "test:b", 5.0, StoreClock::Sensor).unwrap();
    assert!(again.live(2.0).unwrap().is_empty());
}

#[test]
fn wall_clock_keys_expire_in_redis_itself() {
    let Some(server) = RedisServer::start_for_test() else {
        return;
    };
    let mut store =
        RedisTrackStore::connect(&server.url(), "test:c", 0.05, StoreClock::Wall).unwrap();
    store.put(&rec(1, 0.0), 0.0).unwrap();
    std::thread::sleep(std::time::Duration::from_millis(120));
    // The read at "0.01 s" would still call it alive; Redis has dropped it.
    assert!(store.live(0.01).unwrap().is_empty());
    assert_eq!(store.stats().expired, 1);
}

#[test]
fn a_foreign_value_is_a_named_error_not_a_panic() {
    let Some(server) = RedisServer::start_for_test() else {
        return;
    };
    let mut store =
        RedisTrackStore::connect(&server.url(), "test:d", 5.0, StoreClock::Sensor).unwrap();
    store.put(&rec(4, 0.0), 0.0).unwrap();
    let client = redis::Client::open(server.url()).unwrap();
    let mut con = client.get_connection().unwrap();
    redis::cmd("SET")
        .arg("test:d:track:4")
        .arg("{\"written_s\": \"soon\"}")
        .query::<()>(&mut con)
        .unwrap();
    let e = store.live(0.64).unwrap_err().to_string();
    assert!(
        e.contains("test:d:track:4") && e.contains("expected f64"),
        "{e}"
    );
}

#[test]
fn an_unreachable_server_is_a_named_error() {
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let url = format!("redis://127.0.0.1:{port}");
    let e = RedisTrackStore::connect(&url, "x", 5.0, StoreClock::Sensor)
        .err()
        .expect("nothing listens there")
        .to_string();
    assert!(e.contains(&url), "{e}");
}

#[test]
fn a_server_that_never_answers_fails_the_connect_in_bounded_time() {
    let silent = SilentServer::start().unwrap();
    let t0 = Instant::now();
    let e = RedisTrackStore::connect_with(&silent.url(), "x", 5.0, StoreClock::Sensor, quick())
        .err()
        .expect("a silent server is no store")
        .to_string();
    let took = t0.elapsed();
    assert!(
        e.contains(&silent.url()) && e.contains("gave up after 3 attempts"),
        "{e}"
    );
    // Three attempts of at most one 300 ms connect-and-handshake each, plus backoff.
    assert!(took < Duration::from_secs(3), "took {took:?}");
}

#[test]
fn a_server_that_stalls_mid_run_fails_the_write_in_bounded_time() {
    let Some(server) = RedisServer::start_for_test() else {
        return;
    };
    let proxy = StallingProxy::start(([127, 0, 0, 1], server.port()).into()).unwrap();
    let mut store =
        RedisTrackStore::connect_with(&proxy.url(), "test:s", 5.0, StoreClock::Sensor, quick())
            .unwrap();
    store.put(&rec(1, 0.0), 0.0).unwrap();
    proxy.stall();
    let t0 = Instant::now();
    let e = store.put(&rec(1, 0.64), 0.64).unwrap_err().to_string();
    assert!(
        e.contains(&proxy.url()) && e.contains("write a track"),
        "{e}"
    );
    assert!(
        t0.elapsed() < Duration::from_secs(3),
        "took {:?}",
        t0.elapsed()
    );
    assert_eq!(
        store.stats().puts,
        1,
        "the failed write is not counted as done"
    );
}

#[test]
fn a_dropped_connection_is_reopened_and_the_write_goes_through() {
    let Some(server) = RedisServer::start_for_test() else {
        return;
    };
    let mut store =
        RedisTrackStore::connect_with(&server.url(), "test:r", 5.0, StoreClock::Sensor, quick())
            .unwrap();
    store.put(&rec(1, 0.0), 0.0).unwrap();
    // The server drops every other client (what a restart or a proxy does).
    let client = redis::Client::open(server.url()).unwrap();
    let mut admin = client.get_connection().unwrap();
    let killed: i64 = redis::cmd("CLIENT")
        .arg("KILL")
        .arg("TYPE")
        .arg("normal")
        .arg("SKIPME")
        .arg("yes")
        .query(&mut admin)
        .unwrap();
    assert_eq!(killed, 1);
    store.put(&rec(2, 0.64), 0.64).unwrap();
    assert_eq!(store.reconnects(), 1);
    let ids: Vec<u64> = redis::cmd("SMEMBERS")
        .arg("test:r:tracks")
        .query(&mut admin)
        .unwrap();
    assert_eq!(ids, vec![1, 2]);
}

#[test]
fn a_killed_server_fails_the_write_after_bounded_retries() {
    let Some(mut server) = RedisServer::start_for_test() else {
        return;
    };
    let url = server.url();
    let mut store =
        RedisTrackStore::connect_with(&url, "test:k", 5.0, StoreClock::Sensor, quick()).unwrap();
    store.put(&rec(1, 0.0), 0.0).unwrap();
    server.kill();
    let t0 = Instant::now();
    let e = store.put(&rec(1, 0.64), 0.64).unwrap_err().to_string();
    assert!(
        e.contains(&url) && e.contains("gave up after 3 attempts"),
        "{e}"
    );
    assert!(
        t0.elapsed() < Duration::from_secs(3),
        "took {:?}",
        t0.elapsed()
    );
}

#[test]
fn a_ttl_redis_cannot_keep_is_refused_before_connecting() {
    // Nothing listens here: the TTL is refused before any connect.
    let e = RedisTrackStore::connect("redis://127.0.0.1:1", "x", 1e308, StoreClock::Wall)
        .err()
        .expect("1e308 s is no TTL")
        .to_string();
    // The library names the setting and the value; the CLI adds its flag.
    assert!(
        e.contains("store TTL") && e.contains("1e308") && !e.contains("--"),
        "{e}"
    );
}
