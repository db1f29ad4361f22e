//! Cross-implementation vectors for the pycrate tests.
//!
//! `e2_vectors write OUT_DIR`: one `<name>.aper` per sample PDU plus
//! `expected.json` ({name: pycrate-shaped value}).
//! `e2_vectors decode FILE...`: decode each file and print JSON
//! {file: {"ok": bool, "value": .., "reencoded": "hex", "error": ..}}.
//! `e2_vectors sens-write OUT_DIR` / `sens-decode TYPE FILE...`: the same for
//! the SM-SENS service-model types (`sens_expected.json` gives each vector's
//! ASN.1 type and value; TYPE is an ASN.1 type name of docs/sm-sens.md; a
//! sealed message names the header vector its `crc32` covers, `sealedFor`).
//! `e2_vectors kpm-write OUT_DIR` / `kpm-decode TYPE DIALECT FILE...`: the
//! same for E2SM-KPM v03.00, each sample in both dialects (`standard`,
//! `flexric`): `<name>.<dialect>.aper` and `kpm_expected.json`
//! ({"<name>.<dialect>": {"type", "dialect", "value"}}).
//! `e2_vectors sens-verify HEADER_FILE MESSAGE_FILE`: check the message's
//! `crc32` against the header octets; prints {"ok": bool, "error": ..}.
use isac_e2::integrity::SealedMessage;
use isac_e2::kpm::pyval::{self as kpm, KpmValue};
use isac_e2::kpm::Dialect;
use isac_e2::smsens_vectors::{sample_sens, SensValue, SEALED_FOR, SENS_TYPES};
use isac_e2::vectors::sample_pdus;
use isac_e2::E2apPdu;
use serde_json::{json, Map, Value};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("write") if args.len() == 2 => {
            let dir = std::path::Path::new(&args[1]);
            std::fs::create_dir_all(dir).expect("create OUT_DIR");
            let mut expected = Map::new();
            for (name, pdu) in sample_pdus() {
                std::fs::write(dir.join(format!("{name}.aper")), pdu.encode())
                    .expect("write vector");
                expected.insert(name.to_string(), pdu.to_pyval());
            }
            std::fs::write(
                dir.join("expected.json"),
                serde_json::to_string_pretty(&Value::Object(expected)).unwrap(),
            )
            .expect("write expected.json");
        }
        Some("sens-write") if args.len() == 2 => {
            let dir = std::path::Path::new(&args[1]);
            std::fs::create_dir_all(dir).expect("create OUT_DIR");
            let mut expected = Map::new();
            for (name, v) in sample_sens() {
                std::fs::write(dir.join(format!("{name}.aper")), v.encode()).expect("write vector");
                let mut e = json!({"type": v.type_name(), "value": v.to_pyval()});
                if name.ends_with("_sealed") {
                    e["sealedFor"] = json!(SEALED_FOR);
                }
                expected.insert(name.to_string(), e);
            }
            std::fs::write(
                dir.join("sens_expected.json"),
                serde_json::to_string_pretty(&Value::Object(expected)).unwrap(),
            )
            .expect("write sens_expected.json");
        }
        Some("kpm-write") if args.len() == 2 => {
            let dir = std::path::Path::new(&args[1]);
            std::fs::create_dir_all(dir).expect("create OUT_DIR");
            let mut expected = Map::new();
            for (name, v) in kpm::samples() {
                for d in Dialect::ALL {
                    let key = format!("{name}.{}", d.name());
                    std::fs::write(dir.join(format!("{key}.aper")), v.encode(d))
                        .expect("write vector");
                    expected.insert(
                        key,
                        json!({"type": v.type_name(), "dialect": d.name(), "value": v.to_pyval()}),
                    );
                }
            }
            std::fs::write(
                dir.join("kpm_expected.json"),
                serde_json::to_string_pretty(&Value::Object(expected)).unwrap(),
            )
            .expect("write kpm_expected.json");
        }
        Some("kpm-decode") if args.len() >= 3 => {
            let Some(d) = Dialect::ALL.into_iter().find(|d| d.name() == args[2]) else {
                eprintln!("unknown dialect {} (standard, flexric)", args[2]);
                std::process::exit(2);
            };
            let mut out = Map::new();
            for f in &args[3..] {
                let bytes = std::fs::read(f).expect("read file");
                let v = match KpmValue::decode(&args[1], d, &bytes) {
                    None => {
                        eprintln!("unknown E2SM-KPM type {}", args[1]);
                        std::process::exit(2);
                    }
                    Some(Ok(v)) => {
                        let re: String = v.encode(d).iter().map(|b| format!("{b:02x}")).collect();
                        json!({"ok": true, "value": v.to_pyval(), "reencoded": re})
                    }
                    Some(Err(e)) => json!({"ok": false, "error": e.to_string()}),
                };
                out.insert(f.clone(), v);
            }
            println!(
                "{}",
                serde_json::to_string_pretty(&Value::Object(out)).unwrap()
            );
        }
        Some("sens-decode") if args.len() >= 2 => {
            let mut out = Map::new();
            for f in &args[2..] {
                let bytes = std::fs::read(f).expect("read file");
                let v = match SensValue::decode(&args[1], &bytes) {
                    None => {
                        eprintln!("unknown type {:?}: one of {SENS_TYPES:?}", args[1]);
                        std::process::exit(2);
                    }
                    Some(Ok(v)) => {
                        let re: String = v.encode().iter().map(|b| format!("{b:02x}")).collect();
                        json!({"ok": true, "value": v.to_pyval(), "reencoded": re})
                    }
                    Some(Err(e)) => json!({"ok": false, "error": e.to_string()}),
                };
                out.insert(f.clone(), v);
            }
            println!("{}", serde_json::to_string(&Value::Object(out)).unwrap());
        }
        Some("sens-verify") if args.len() == 3 => {
            let header = std::fs::read(&args[1]).expect("read HEADER_FILE");
            let message = std::fs::read(&args[2]).expect("read MESSAGE_FILE");
            let v = match SealedMessage::decode(&message) {
                Ok(m) => match m.verify(&header, true) {
                    Ok(()) => json!({"ok": true}),
                    Err(e) => json!({"ok": false, "error": e.to_string()}),
                },
                Err(e) => json!({"ok": false, "error": e.to_string()}),
            };
            println!("{v}");
        }
        Some("decode") => {
            let mut out = Map::new();
            for f in &args[1..] {
                let bytes = std::fs::read(f).expect("read file");
                let v = match E2apPdu::decode(&bytes) {
                    Ok(p) => {
                        let re: String = p.encode().iter().map(|b| format!("{b:02x}")).collect();
                        json!({"ok": true, "value": p.to_pyval(), "reencoded": re})
                    }
                    Err(e) => json!({"ok": false, "error": e.to_string()}),
                };
                out.insert(f.clone(), v);
            }
            println!("{}", serde_json::to_string(&Value::Object(out)).unwrap());
        }
        _ => {
            eprintln!(
                "usage: e2_vectors write OUT_DIR | decode FILE... | sens-write OUT_DIR | kpm-write OUT_DIR | kpm-decode TYPE DIALECT FILE... | sens-decode TYPE FILE... | sens-verify HEADER_FILE MESSAGE_FILE"
            );
            std::process::exit(2);
        }
    }
}
