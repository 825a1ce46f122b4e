//! The command line's value lists: `--pose`, `--tolerance`, `--geometry-values`, `--set`,
//! `--joint-limits`.
#![no_main]
use libfuzzer_sys::fuzz_target;
use pkm_core::robot::{parse_list, Geometry, JointLimitsChoice, LayoutChanges};

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    if let Ok(v) = parse_list::<4>(&text, "--pose") {
        assert!(v.iter().all(|x| x.is_finite()));
    }
    let _ = parse_list::<2>(&text, "--tolerance");
    let _ = Geometry::from_values(&text);
    let mut g = Geometry::preset("cf1").expect("cf1 is built in");
    if let Ok(c) = text.parse::<LayoutChanges>() {
        g.apply_changes(&c);
        let _ = g.validate();
        // The typed form written and read back is the same change.
        let json = serde_json::to_string(&c).expect("changes serialize");
        let back: LayoutChanges = serde_json::from_str(&json).expect("changes read back");
        let mut h = Geometry::preset("cf1").expect("cf1 is built in");
        h.apply_changes(&back);
        assert_eq!(g, h);
    }
    if let Ok(j) = text.parse::<JointLimitsChoice>() {
        let _ = pkm_core::robot::Robot::upv_3ups_rpu().with_joint_limits(&j);
    }
});
