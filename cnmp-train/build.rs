//! Tells the tests whether `../shared` (the LASA data beside the
//! repository, which CI has and a fresh clone does not) is there
//! (`cfg(no_shared)` when it is not): the tests that read it are then
//! ignored with that reason instead of passing without testing. The path
//! is the one cargo gives the script when it runs (not the one it was
//! compiled at: a build script compiled in another checkout that shares
//! the target folder would look beside that one), and the script runs
//! again when the folder appears, goes or changes.

fn main() {
    println!("cargo::rustc-check-cfg=cfg(no_shared)");
    let dir = std::path::PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_default())
        .join("../../shared/data/lasa");
    println!("cargo::rerun-if-changed={}", dir.display());
    if !dir.is_dir() {
        println!("cargo::rustc-cfg=no_shared");
    }
}
