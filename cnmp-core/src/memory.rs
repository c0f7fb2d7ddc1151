//! How much memory the machine has free, for the checks that refuse work
//! too large for it before allocating (a data file, a search tree).

/// Bytes of memory available for new allocations, where the system says
/// (`MemAvailable` of `/proc/meminfo` on Linux); `None` elsewhere, and
/// then the callers' fixed bounds are the only check.
pub fn available_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb.saturating_mul(1024))
}
