//! The scenario parser and validator on arbitrary text: never a panic, always Ok or input errors.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let path = Path::new("fuzz.ron");
        if let Ok(s) = sypka::scenario::parse(text, path) {
            if let Ok(b) = sypka::scenario::build(&s, text, path) {
                let _ = b.check_resources();
            }
        }
    }
});
