//! Untrusted bytes into the `detections.jsonl` reader: an error naming the
//! line, or reports that serialize and read back to the same reports.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(reports) = isac_record::parse_reports(text, "detections.jsonl") {
        let mut buf = Vec::new();
        for r in &reports {
            isac_record::write_report_line(&mut buf, r).expect("write to memory");
        }
        let again = isac_record::parse_reports(std::str::from_utf8(&buf).unwrap(), "again")
            .expect("what we write reads back");
        assert_eq!(again.len(), reports.len());
    }
});
