//! The recording reader, and the data set built from what it accepts.
#![no_main]

use libfuzzer_sys::fuzz_target;
use planecal::identify::data::from_recordings;
use planecal::recording::Recording;

fuzz_target!(|data: &[u8]| {
    let Ok(rec) = Recording::from_bytes(data, "fuzz.mcap") else {
        return;
    };
    let _ = from_recordings(&[("fuzz.mcap".to_string(), rec)], None);
});
