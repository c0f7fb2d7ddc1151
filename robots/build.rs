//! With the `ros1` feature, points rosrust's message generator at the
//! message files it needs: this crate's `msg/` (baxter_core_msgs) and
//! Debian's `ros-*-msgs` packages under /usr/share, unless
//! ROSRUST_MSG_PATH is already set.

fn main() {
    println!("cargo:rerun-if-env-changed=ROSRUST_MSG_PATH");
    println!("cargo:rerun-if-changed=msg");
    if std::env::var_os("CARGO_FEATURE_ROS1").is_some()
        && std::env::var_os("ROSRUST_MSG_PATH").is_none()
    {
        let dir = std::env::var("CARGO_MANIFEST_DIR").unwrap_or_else(|_| ".".into());
        println!("cargo:rustc-env=ROSRUST_MSG_PATH={dir}/msg:/usr/share");
    }
}
