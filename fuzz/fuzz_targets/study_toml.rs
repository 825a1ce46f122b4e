//! Study files (their exercises are built-in names; files named in them are read if present).
#![no_main]
use libfuzzer_sys::fuzz_target;
use pkm_core::workflow::{MobileRule, StudySetup};

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let _ = StudySetup::new(Some((&text, "fuzz.toml")), MobileRule::Median);
});
