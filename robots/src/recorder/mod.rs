//! The recorder CSV layout used on the UR10 and Baxter, read and written
//! by the rules of `csv-table` (line-accurate errors, finite numbers), and
//! conversion of recordings to and from joint trajectories and named rows.
//!
//! Columns: `Time` (ms from the start), `ROS secs`, `ROS nsecs`, then per
//! arm the pose `________p_x________` ... `________q_w________`,
//! `gripper_position`, `gripper_force` and the joint columns by name. With
//! both Baxter arms the second arm's columns follow the first's.

use crate::arm::{Arm, Pose};
use crate::error::{Error, Result};
use crate::ik::IkConfig;
use crate::trajectory::{JointTrajectory, TrajPoint};

/// The seven pose columns, underscore-padded as the recorder writes them.
pub const POSE_COLUMNS: [&str; 7] = [
    "________p_x________",
    "________p_y________",
    "________p_z________",
    "________q_x________",
    "________q_y________",
    "________q_z________",
    "________q_w________",
];
/// The time column (ms).
pub const TIME_COLUMN: &str = "Time";
/// ROS time, whole seconds.
pub const ROS_SECS_COLUMN: &str = "ROS secs";
/// ROS time, nanoseconds within the second.
pub const ROS_NSECS_COLUMN: &str = "ROS nsecs";
/// Gripper aperture.
pub const GRIPPER_POSITION_COLUMN: &str = "gripper_position";
/// Gripper force.
pub const GRIPPER_FORCE_COLUMN: &str = "gripper_force";

/// The columns of one arm in a recording.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ArmColumns {
    /// Joint names, in column order.
    pub joint_names: Vec<String>,
    /// Whether the pose columns are present.
    pub has_pose: bool,
    /// Whether the gripper columns are present.
    pub has_gripper: bool,
}

/// One arm's values in one row.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmSample {
    /// `p_x, p_y, p_z, q_x, q_y, q_z, q_w` (NaN when the file has no pose).
    pub pose: [f64; 7],
    /// Gripper aperture (NaN when absent).
    pub gripper_position: f64,
    /// Gripper force (NaN when absent).
    pub gripper_force: f64,
    /// Joint positions (rad), in [`ArmColumns::joint_names`] order.
    pub joints: Vec<f64>,
}

/// One row of a recording.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// Time from the start (ms).
    pub time_ms: f64,
    /// ROS time, whole seconds.
    pub ros_secs: i64,
    /// ROS time, nanoseconds.
    pub ros_nsecs: i64,
    /// One entry per arm.
    pub arms: Vec<ArmSample>,
}

/// A recording: the columns of each arm and the rows.
///
/// Two recordings are equal when their columns and rows are; where the
/// rows stood in a file ([`lines`](Self::lines)) is not compared, so a
/// recording written and read back equals the one written.
#[derive(Clone, Debug, Default)]
pub struct Recording {
    /// Columns of each arm, in file order.
    pub arms: Vec<ArmColumns>,
    /// The rows.
    pub samples: Vec<Sample>,
    /// The 1-based line of each sample in the file it was read from,
    /// counted as an editor shows them (blank lines and a header on a later
    /// line included); empty for a recording built in memory.
    /// [`Recording::line`] reads it.
    pub lines: Vec<usize>,
}

impl PartialEq for Recording {
    fn eq(&self, other: &Recording) -> bool {
        self.arms == other.arms && self.samples == other.samples
    }
}

impl Recording {
    /// The 1-based file line of sample `index`: the line it was read from,
    /// or, for a sample built in memory, the line it takes when the
    /// recording is written (the header is line 1, then one row a line).
    pub fn line(&self, index: usize) -> usize {
        self.lines.get(index).copied().unwrap_or(index + 2)
    }
}

fn strip(name: &str) -> &str {
    name.trim().trim_matches('_')
}

#[derive(Default)]
struct ArmIdx {
    pose: Option<[usize; 7]>,
    gripper_position: Option<usize>,
    gripper_force: Option<usize>,
    joints: Vec<(String, usize)>,
}

impl ArmIdx {
    fn is_empty(&self) -> bool {
        self.pose.is_none()
            && self.gripper_position.is_none()
            && self.gripper_force.is_none()
            && self.joints.is_empty()
    }
}

pub use csv_table::Table;
pub use named::{check_duration, MAX_RECORDING_SECONDS};

mod motion;
mod named;
mod read;
mod write;
