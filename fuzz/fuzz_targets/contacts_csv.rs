//! The contacts CSV reader against a fixed cell (plates and joints).
#![no_main]

use libfuzzer_sys::fuzz_target;
use planecal::recording::contacts_csv::parse_contacts;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let plates = ["plate1".to_string(), "plate2".to_string()];
    let joints: Vec<String> = (1..=6).map(|i| format!("joint{i}")).collect();
    if let Ok(rows) = parse_contacts(text, "fuzz.csv", &plates, &joints) {
        for r in rows {
            assert!(r.plate < plates.len() && r.q.len() == joints.len());
            assert!(r.q.iter().all(|v| v.is_finite()));
        }
    }
});
