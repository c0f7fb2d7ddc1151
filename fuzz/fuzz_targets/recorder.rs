//! Any bytes as a robot recorder CSV: an error or a recording, by the
//! same csv-table rules the dataset loader follows.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = robots::Recording::from_reader(data, "fuzz.csv");
});
