//! Hostile and unlucky peers over loopback TCP: idle connections filling the
//! cap, a slow-loris sender, a flood of garbage connections; and the ASM's
//! clock choice and its count of the errors a C2 answers with.

mod common;
use common::*;

use isac_runtime::TrackSink;
use isac_sapient::proto::{sapient_message::Content, Error as SapientError, RegistrationAck};
use isac_sapient::{frame, mapping, FusionConfig, SapientExporter, TimestampClock};
use isac_types::TrackStatus::Confirmed;
use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::time::{Duration, Instant};

fn two_tracks(cpi: u64) -> isac_types::TrackSet {
    let t = cpi as f64 * 0.1;
    set(
        cpi,
        vec![rec(1, t, Confirmed, false), rec(2, t, Confirmed, false)],
    )
}

#[test]
fn idle_connections_at_the_cap_do_not_lock_out_an_exporter() {
    let node = Node::start(
        "127.0.0.1:0",
        FusionConfig {
            max_connections: 64,
            idle_timeout_s: 2.0,
            ..FusionConfig::default()
        },
    );
    // 70 peers connect and say nothing: the table stays at the cap.
    let idle: Vec<TcpStream> = (0..70)
        .map(|_| TcpStream::connect(node.addr).unwrap())
        .collect();
    wait_for(10.0, "70 connections seen", || {
        node.handle.get().connections >= 70
    });
    assert_eq!(node.handle.open_connections(), 64);
    // A real exporter gets in (an unregistered idle peer is evicted) and
    // every report it sends is accepted.
    let mut asm = SapientExporter::spawn(&rt(), cfg(), curve(), node.addr.to_string()).unwrap();
    for cpi in 0..20 {
        asm.publish(&two_tracks(cpi)).unwrap();
    }
    asm.finish().unwrap();
    let st = asm.stats();
    assert_eq!(st.detection_reports, 40, "{st:?}");
    assert_eq!((st.dropped, st.errors), (0, 0), "{st:?}");
    // The idle peers are closed by the idle timeout, in seconds.
    wait_for(10.0, "idle peers closed", || {
        node.handle.open_connections() == 0
    });
    drop(idle);
    let s = node.stop();
    assert_eq!(s.registrations_accepted, 1);
    assert_eq!(s.messages_by_type.get("detection_report"), Some(&40));
    assert_eq!(s.validation_error_count, 0, "{:?}", s.validation_errors);
    assert!(s.evicted_connections >= 6, "{s:?}");
    let idle_closed = s.closed_by_kind.get("idle_timeout").copied().unwrap_or(0);
    assert_eq!(idle_closed + s.evicted_connections, 70, "{s:?}");
    assert_eq!(s.refused_connections, 0);
}

#[test]
fn a_slow_loris_sender_is_closed_within_the_frame_timeout() {
    let node = Node::start(
        "127.0.0.1:0",
        FusionConfig {
            idle_timeout_s: 30.0,
            frame_timeout_s: 0.5,
            ..FusionConfig::default()
        },
    );
    let mut s = TcpStream::connect(node.addr).unwrap();
    s.set_read_timeout(Some(Duration::from_millis(100)))
        .unwrap();
    // A 100-byte frame, one byte every 100 ms (each byte well inside the idle
    // timeout): the node must cut it off near 0.5 s, long before 10 s.
    let mut bytes = vec![100u8, 0, 0, 0];
    bytes.extend(std::iter::repeat_n(0x0a, 96));
    let t0 = Instant::now();
    let mut closed_after = None;
    for b in bytes.iter().take(100) {
        if s.write_all(&[*b]).is_err() {
            closed_after = Some(t0.elapsed());
            break;
        }
        let mut buf = [0u8; 16];
        match s.read(&mut buf) {
            Ok(0) | Err(_) if node.handle.get().closed_count > 0 => {
                closed_after = Some(t0.elapsed());
                break;
            }
            _ => {}
        }
    }
    let closed_after = closed_after.expect("the node never closed the slow sender");
    assert!(closed_after < Duration::from_secs(5), "{closed_after:?}");
    let sum = node.stop();
    assert_eq!(sum.closed_by_kind.get("frame_timeout"), Some(&1), "{sum:?}");
    assert!(sum.closed[0].contains("frame timeout"), "{:?}", sum.closed);
    assert_eq!(sum.frames, 0);
}

#[test]
fn a_thousand_garbage_connections_leave_bounded_state() {
    let node = Node::start(
        "127.0.0.1:0",
        FusionConfig {
            max_closed_kept: 16,
            max_errors_kept: 16,
            ..FusionConfig::default()
        },
    );
    let t0 = Instant::now();
    for i in 0..1000u32 {
        let mut s = TcpStream::connect(node.addr).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        // Alternately a zero-length prefix and an oversize one.
        let junk: [u8; 4] = if i % 2 == 0 {
            [0, 0, 0, 0]
        } else {
            [0xff, 0xff, 0xff, 0x7f]
        };
        let _ = s.write_all(&junk);
        let mut sink = Vec::new();
        let _ = s.read_to_end(&mut sink);
        assert!(t0.elapsed() < Duration::from_secs(60), "too slow at {i}");
    }
    wait_for(10.0, "every garbage connection closed", || {
        node.handle.get().closed_count == 1000
    });
    assert_eq!(node.handle.open_connections(), 0);
    assert_eq!(node.handle.registered_nodes(), 0);
    let s = node.stop();
    assert_eq!(s.connections, 1000);
    assert_eq!(s.closed.len(), 16);
    assert_eq!(s.closed_by_kind.get("framing"), Some(&1000), "{s:?}");
    assert_eq!(s.validation_error_count, 1000);
    assert_eq!(s.validation_errors.len(), 16);
    assert!(s.node_ids.is_empty() && s.object_ids.is_empty());
}

#[test]
fn the_wall_clock_stamps_reports_now_and_keeps_sensor_time() {
    let dir = tempfile::tempdir().unwrap();
    let cap = dir.path().join("sapient.capture");
    let node = Node::start(
        "127.0.0.1:0",
        FusionConfig {
            capture: Some(cap.clone()),
            ..FusionConfig::default()
        },
    );
    // Sensor time 0 is an hour ahead of the wall clock (an unpaced run).
    let epoch = mapping::unix_now() + 3600.0;
    let c = isac_sapient::AsmConfig {
        epoch_unix_s: Some(epoch),
        clock: TimestampClock::Wall,
        ..cfg()
    };
    let mut asm = SapientExporter::spawn(&rt(), c, curve(), node.addr.to_string()).unwrap();
    for cpi in 0..5 {
        asm.publish(&two_tracks(cpi)).unwrap();
    }
    asm.finish().unwrap();
    let s = node.stop();
    assert_eq!(s.validation_error_count, 0, "{:?}", s.validation_errors);
    let now = mapping::unix_now();
    let mut reports = 0;
    for m in read_capture(&cap) {
        let ts = m.timestamp.unwrap();
        let t = ts.seconds as f64 + ts.nanos as f64 * 1e-9;
        assert!(
            (now - t).abs() < 30.0,
            "envelope {t} is not the wall clock {now}"
        );
        if let Some(Content::DetectionReport(d)) = m.content {
            let st = d
                .track_info
                .iter()
                .find(|i| i.r#type.as_deref() == Some(mapping::SENSOR_TIME_TYPE))
                .expect("sensor_time kept");
            let sensor: f64 = st.value.as_deref().unwrap().parse().unwrap();
            assert!(sensor >= epoch - 1e-6 && sensor < epoch + 0.5, "{sensor}");
            reports += 1;
        }
    }
    assert_eq!(reports, 10);
}

/// Read one frame from a blocking stream (None at a clean end).
fn read_frame(s: &mut TcpStream) -> Option<Vec<u8>> {
    let mut hdr = [0u8; 4];
    s.read_exact(&mut hdr).ok()?;
    let mut raw = hdr.to_vec();
    raw.resize(4 + u32::from_le_bytes(hdr) as usize, 0);
    s.read_exact(&mut raw[4..]).ok()?;
    Some(raw)
}

#[test]
fn errors_the_c2_answers_are_all_counted_even_after_goodbye() {
    // A strict C2: accepts the registration, refuses every report with an
    // Error, and answers the last ones only after the GOODBYE.
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap();
    let c2 = std::thread::spawn(move || {
        let (mut s, _) = listener.accept().unwrap();
        s.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
        let reply = |s: &mut TcpStream, c: Content| {
            let m = mapping::envelope(&cfg().node_id, mapping::timestamp_from_unix(0.0), c);
            s.write_all(&frame::encode_frame(&m, frame::DEFAULT_MAX_FRAME).unwrap())
                .unwrap();
        };
        let mut held = Vec::new();
        while let Some(raw) = read_frame(&mut s) {
            match frame::decode_frame(&raw).unwrap().content {
                Some(Content::Registration(_)) => reply(
                    &mut s,
                    Content::RegistrationAck(RegistrationAck {
                        acceptance: Some(true),
                        ack_response_reason: vec![],
                    }),
                ),
                Some(Content::DetectionReport(_)) => held.push(raw),
                _ => {}
            }
        }
        // The ASM has said GOODBYE and half-closed: answer now.
        let n = held.len();
        for raw in held {
            reply(
                &mut s,
                Content::Error(SapientError {
                    packet: Some(raw[4..].to_vec()),
                    error_message: vec!["message timestamp reasonable: delta > 0.1 s".into()],
                }),
            );
        }
        n
    });
    let mut asm = SapientExporter::spawn(&rt(), cfg(), curve(), addr.to_string()).unwrap();
    for cpi in 0..6 {
        asm.publish(&two_tracks(cpi)).unwrap();
    }
    asm.finish().unwrap();
    let refused = c2.join().unwrap();
    let st = asm.stats();
    assert_eq!(refused, 12);
    assert_eq!(st.detection_reports, 12, "{st:?}");
    assert_eq!(st.errors, 12, "{st:?}");
    assert!(
        st.first_error.as_deref().unwrap().contains("timestamp"),
        "{st:?}"
    );
}
