//! Trajectory TOML: a path that parses is sampled (at most 2,000 samples) without panic, and
//! every sampled pose is finite.
#![no_main]
use libfuzzer_sys::fuzz_target;
use pkm_core::trajectory::{dense, Path, Trajectory};

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    if let Ok(p) = Path::from_toml_str(&text, "fuzz.toml") {
        let t = Trajectory::Analytic(p);
        let dt = (t.duration() / 2000.0).max(1e-3);
        if let Ok(s) = dense(&t, dt) {
            for st in &s.states {
                assert!(st.pose.iter().all(|v| v.is_finite()), "{:?}", st.pose);
            }
        }
    }
});
