//! Hole catalogues: parse, and a catalogue that parses validates and counts its layouts.
#![no_main]
use libfuzzer_sys::fuzz_target;
use pkm_core::holes::Catalogue;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    if let Ok(c) = Catalogue::from_toml_str(&text, "fuzz.toml") {
        let _ = c.validate();
        let _ = c.layouts();
    }
});
