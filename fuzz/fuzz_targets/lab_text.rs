//! Lab pose files (`x z θ ψ` rows, or `t x z θ ψ`) and joint-file rows.
#![no_main]
use libfuzzer_sys::fuzz_target;
use pkm_core::trajectory::{lab, Recorded, Trajectory};

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let _ = lab::parse_rows(&text, "fuzz.txt");
    if let Ok(r) = Recorded::from_cart_text(&text, "fuzz.txt", "fuzz") {
        let t = Trajectory::Recorded(r);
        let d = t.duration();
        for k in 0..=8 {
            let s = t.state(d * k as f64 / 8.0).expect("a time inside the recording");
            assert!(s.pose.iter().all(|v| v.is_finite()));
        }
    }
});
