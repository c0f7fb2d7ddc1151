//! Any bytes as a model file: an error or a model, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let p = std::path::Path::new("fuzz.cnmp");
    if let Ok(mut c) = cnmp_core::Container::from_bytes(data, p) {
        let _ = cnmp_core::Cnmp::from_container(&mut c, p);
    }
});
