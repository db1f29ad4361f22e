//! Untrusted bytes into the ray-tracer path-file reader and its validation
//! (`channel.path_file`): an error or a replay whose lookups never panic.
#![no_main]
use isac_channel::pathfile::{PathFile, Replay};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(pf) = PathFile::from_json_str(text, "fuzz.json") else {
        return;
    };
    let names: Vec<String> = ["UAV-A", "UAV-B", "UAV-C"].map(String::from).to_vec();
    for end_s in [0.0, 1.0, 64.0] {
        if let Ok(r) = Replay::new(&pf, "fuzz.json", pf.carrier_hz, &names, end_s) {
            let mut out = Vec::new();
            for t in [-1.0, 0.0, 0.5 * end_s, end_s, end_s + 1.0] {
                r.rays_at(t, &mut out);
            }
        }
    }
});
