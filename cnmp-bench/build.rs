//! Tells the tests whether `../shared` (the LASA data and the UR10
//! recordings beside the repository, which CI has and a fresh clone does
//! not) is there (`cfg(no_shared)` when it is not): the tests that read it
//! are then ignored with that reason instead of passing without testing.
//! With no `rerun-if` line, cargo runs this again whenever a file of the
//! crate changes.

fn main() {
    println!("cargo::rustc-check-cfg=cfg(no_shared)");
    let shared = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data");
    if !shared.join("lasa").is_dir() || !shared.join("ur10").is_dir() {
        println!("cargo::rustc-cfg=no_shared");
    }
}
