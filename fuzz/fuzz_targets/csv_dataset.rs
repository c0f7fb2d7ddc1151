//! Any bytes as a CSV demo file in a folder: an error or a dataset.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let dir = std::env::temp_dir().join(format!("cnmp-fuzz-csv-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    if std::fs::write(dir.join("demo.csv"), data).is_ok() {
        let _ = cnmp_train::Dataset::from_dir(&dir, None);
    }
});
