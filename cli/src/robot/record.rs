//! `cnmp robot record`: joint states from a ROS bridge to a recorder CSV.

use std::path::PathBuf;

use super::*;
use crate::error::{CliError, CliResult};

#[derive(clap::Args, Debug)]
pub(super) struct RecordArgs {
    #[command(flatten)]
    // Read only by the ROS backends.
    #[cfg_attr(not(any(feature = "ros1", feature = "ros2")), allow(dead_code))]
    pub(super) robot: ArmArgs,
    /// Where the joint states come from (`ros` or `ros2`).
    #[arg(long, value_enum, default_value_t = Backend::Ros)]
    pub(super) backend: Backend,
    /// The sensor_msgs/JointState topic (default /joint_states; Baxter's
    /// /robot/joint_states over ROS 1).
    #[arg(long)]
    pub(super) topic: Option<String>,
    /// Recorder CSV to write.
    #[arg(long)]
    pub(super) out: PathBuf,
    /// Sampling rate (Hz, at most 10000) of `ros`; `ros2` records every
    /// message.
    #[arg(long, default_value_t = 100.0)]
    pub(super) rate: f64,
    /// How long to record (s).
    #[arg(long, default_value_t = 10.0)]
    pub(super) duration: f64,
}

pub(super) fn record(a: RecordArgs) -> CliResult {
    // The arm is checked (and its limit notes shown) whatever the backend.
    a.robot.arm()?;
    match a.backend {
        #[cfg(feature = "ros1")]
        Backend::Ros => super::ros1::record_ros(&a),
        #[cfg(not(feature = "ros1"))]
        Backend::Ros => Err(not_built(&a.out, "ROS", "ros1")),
        #[cfg(feature = "ros2")]
        Backend::Ros2 => super::ros2::record_ros2(&a),
        #[cfg(not(feature = "ros2"))]
        Backend::Ros2 => Err(not_built(&a.out, "ROS 2", "ros2")),
        Backend::Sim => Err(CliError::input(
            "record: only --backend ros or ros2 records",
        )),
    }
}
