//! Any bytes as a training checkpoint: an error or a checked checkpoint.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = cnmp_train::Checkpoint::from_bytes(data, std::path::Path::new("fuzz.ckpt"));
});
