//! Robot TOML: parse, and a robot that parses must round-trip through its own TOML.
#![no_main]
use libfuzzer_sys::fuzz_target;
use pkm_core::robot::Robot;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    if let Ok(r) = Robot::from_toml_str(&text, "fuzz.toml") {
        let again = Robot::from_toml_str(&r.to_toml_string(), "again.toml")
            .expect("a parsed robot's TOML parses");
        assert_eq!(again.name, r.name);
    }
});
