//! Scene files and cell plates files: any text must give a scene or an
//! error, never a panic.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use planecal::scene::{CellPlates, Scene};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(scene) = Scene::from_str(text, Path::new("fuzz.toml")) {
        // Planes of every plate must be finite for a validated scene.
        for p in &scene.plates {
            let plane = p.plane();
            assert!(plane.offset.is_finite() && plane.normal.iter().all(|v| v.is_finite()));
        }
    }
    let _ = CellPlates::from_str(text, "fuzz-plates.toml");
});
