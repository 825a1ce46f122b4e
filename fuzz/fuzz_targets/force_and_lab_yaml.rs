//! Force files (the lab's 4 columns or pkm's 6) and the lab controller's config_params.yaml.
#![no_main]
use libfuzzer_sys::fuzz_target;
use pkm_core::robot::import::import_lab_config;
use pkm_core::trajectory::ForceSeries;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    if let Ok(f) = ForceSeries::from_text(&text, "fuzz.txt") {
        let d = f.duration();
        for k in 0..=8 {
            let w = f.at(d * k as f64 / 8.0);
            assert!(w.iter().all(|v| v.is_finite()));
        }
    }
    for key in ["robot_3ups_rpu", "robot_5p"] {
        if let Ok(r) = import_lab_config(&text, "fuzz.yaml", key) {
            // What the import accepts is a valid robot that round-trips.
            let back = pkm_core::robot::Robot::from_toml_str(&r.to_toml_string(), "r.toml")
                .expect("an imported robot round-trips");
            assert_eq!(back, r);
        }
    }
});
