//! Tells the tests whether `../shared` (the LASA data and the UR10
//! recordings beside the repository, which CI has and a fresh clone does
//! not) is there (`cfg(no_shared)` when it is not): the tests that read it
//! are then ignored with that reason instead of passing without testing.
//! The path is the one cargo gives the script when it runs (not the one it
//! was compiled at), and the script runs again when the folders appear, go
//! or change.

fn main() {
    println!("cargo::rustc-check-cfg=cfg(no_shared)");
    let shared =
        std::path::PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_default())
            .join("../../shared/data");
    for d in ["lasa", "ur10"] {
        println!("cargo::rerun-if-changed={}", shared.join(d).display());
    }
    if !shared.join("lasa").is_dir() || !shared.join("ur10").is_dir() {
        println!("cargo::rustc-cfg=no_shared");
    }
}
