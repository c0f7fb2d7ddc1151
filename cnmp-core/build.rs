//! Tells the tests whether root builds them (`cfg(running_as_root)`): a test
//! of file permissions means nothing for root, who may write anywhere, so it
//! is ignored there (it shows as ignored, with its reason) and `.ci/run`
//! runs it as an unprivileged user.

fn main() {
    println!("cargo::rustc-check-cfg=cfg(running_as_root)");
    println!("cargo::rerun-if-changed=build.rs");
    let root = std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            let uid = s.lines().find(|l| l.starts_with("Uid:"))?;
            // Uid: real, effective, saved, filesystem.
            Some(uid.split_whitespace().nth(2) == Some("0"))
        })
        .unwrap_or(false);
    if root {
        println!("cargo::rustc-cfg=running_as_root");
    }
}
