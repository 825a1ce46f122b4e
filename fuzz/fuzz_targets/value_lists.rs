//! The command line's value lists: `--pose`, `--tolerance`, `--geometry-values`, `--set`.
#![no_main]
use libfuzzer_sys::fuzz_target;
use pkm_core::robot::{parse_list, Geometry};

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    if let Ok(v) = parse_list::<4>(&text, "--pose") {
        assert!(v.iter().all(|x| x.is_finite()));
    }
    let _ = parse_list::<2>(&text, "--tolerance");
    let _ = Geometry::from_values(&text);
    let mut g = Geometry::preset("cf1").expect("cf1 is built in");
    if g.apply_assignments(&text).is_ok() {
        let _ = g.validate();
    }
});
