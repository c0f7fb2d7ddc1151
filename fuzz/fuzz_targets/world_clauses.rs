//! Any text as `--constraint` and as `--goal-dims` on the two-arm world.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let world = env_state::World::two_arms();
    let _ = env_state::Constraint::parse(&world, text);
    let _ = env_state::DimGoal::parse(&world, text, 0.1);
});
