//! Untrusted bytes into the `tracks.csv` and `truth.csv` readers: an error
//! naming the line and field, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(rows) = isac_record::parse_tracks_csv(text, "tracks.csv") {
        for r in &rows {
            assert!(r.t.is_finite() && r.state.iter().all(|v| v.is_finite()));
        }
    }
    if let Ok(rows) = isac_record::read_truth_csv(text, "truth.csv") {
        let mut buf = Vec::new();
        isac_record::write_truth_csv(&mut buf, &rows).expect("write to memory");
        let again = isac_record::read_truth_csv(std::str::from_utf8(&buf).unwrap(), "again")
            .expect("what we write reads back");
        assert_eq!(again.len(), rows.len());
    }
});
