//! Any text through the library parsers the command line uses: number lists
//! (`--obs`, `--tp`, `--start`), `--skill`, `--variant`, `--augment`,
//! `--schedule` (training and blend), `--search`, `--window`, `--strategy`
//! and `--levels`.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(s) = std::str::from_utf8(data) else {
        return;
    };
    let _ = cnmp_core::parse_numbers(s, "--obs");
    for part in s.split(';') {
        let _ = cnmp_core::parse_numbers(part, "--obs");
    }
    let _ = s.parse::<cnmp_core::Skill>();
    let _ = s.parse::<cnmp_core::Variant>();
    let _ = s.parse::<cnmp_train::Augment>();
    let _ = s.parse::<cnmp_train::LrSchedule>();
    let _ = s.parse::<blend::ScheduleKind>();
    let _ = s.parse::<blend::Search>();
    let _ = s.parse::<blend::Window>();
    let _ = s.parse::<concat_planner::Strategy>();
    let _ = s.parse::<env_state::Levels>();
});
