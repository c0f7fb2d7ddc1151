//! With the `ros1` feature, points rosrust's message generator at the
//! message files it needs: this crate's `msg/` (baxter_core_msgs) and
//! Debian's `ros-*-msgs` packages under /usr/share, unless
//! ROSRUST_MSG_PATH is already set. Tells the tests whether `../shared`
//! (the URDFs and UR10 recordings beside the repository, which CI has and a
//! fresh clone does not) is there (`cfg(no_shared)` when it is not): the
//! tests that read it are then ignored with that reason instead of passing
//! without testing.

fn main() {
    println!("cargo::rustc-check-cfg=cfg(no_shared)");
    let here = std::path::PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_default());
    // The path cargo gives the script when it runs (not the one it was
    // compiled at); the script runs again when the folders appear or go.
    for d in ["../../shared/urdf", "../../shared/data/ur10"] {
        println!("cargo::rerun-if-changed={}", here.join(d).display());
    }
    if !(here.join("../../shared/urdf").is_dir() && here.join("../../shared/data/ur10").is_dir()) {
        println!("cargo::rustc-cfg=no_shared");
    }
    println!("cargo:rerun-if-env-changed=ROSRUST_MSG_PATH");
    println!("cargo:rerun-if-changed=msg");
    if std::env::var_os("CARGO_FEATURE_ROS1").is_some()
        && std::env::var_os("ROSRUST_MSG_PATH").is_none()
    {
        let dir = std::env::var("CARGO_MANIFEST_DIR").unwrap_or_else(|_| ".".into());
        println!("cargo:rustc-env=ROSRUST_MSG_PATH={dir}/msg:/usr/share");
    }
}
