//! Any text as a dataset.toml beside two small demos: an error or a dataset.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let dir = std::env::temp_dir().join(format!("cnmp-fuzz-manifest-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let _ = std::fs::write(dir.join("a.csv"), "t,x,y\n0,0,1\n0.5,1,0\n1,0,1\n");
    let _ = std::fs::write(dir.join("b.csv"), "Time,x,y\n0,1,1\n10,2,0\n");
    if std::fs::write(dir.join("dataset.toml"), data).is_ok() {
        let _ = cnmp_train::Dataset::from_dir(&dir, None);
    }
});
