//! The OBJ loader on arbitrary bytes: never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = sypka::surfaces::mesh_io::parse_obj(data);
});
