//! The URDF loading path: parse, build the chain, evaluate it, write it back.
#![no_main]

use libfuzzer_sys::fuzz_target;
use planecal::robot::{Chain, write_with_origins};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(chain) = Chain::from_urdf_str(text, "fuzz.urdf", "base_link", "probe_tip") else {
        return;
    };
    let q = vec![0.1; chain.dof()];
    let _ = chain.tip_pose(&q);
    let _ = chain.tip_position_jacobian(&q);
    let _ = chain.tip_ball_radius();
    if let Ok(out) = write_with_origins(text, "fuzz.urdf", &chain) {
        // What we write must load again.
        Chain::from_urdf_str(&out, "rewritten.urdf", "base_link", "probe_tip")
            .expect("a written URDF loads");
    }
});
