//! Geometry TOML, and a model built from a layout that parses evaluates a pose without panic.
#![no_main]
use libfuzzer_sys::fuzz_target;
use pkm_core::kinematics::Pose;
use pkm_core::robot::Geometry;
use pkm_core::statics::{ExternalLoad, StaticsOptions};
use pkm_core::Model;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    if let Ok(g) = Geometry::from_toml_str(&text, "fuzz.toml") {
        if let Ok(m) = Model::preset("cf1").and_then(|m| m.with_geometry(g)) {
            let _ = m.evaluate(
                &Pose::new(0.0, 0.7, 0.0, 0.0),
                &Pose::zeros(),
                &ExternalLoad::paper(),
                &StaticsOptions::default(),
            );
        }
    }
});
