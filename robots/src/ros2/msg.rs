//! The ROS 2 message types the bridge speaks, declared field by field in
//! the order of their `.msg` / `.action` files so that serde's CDR encoding
//! gives the bytes of the generated C++ types (XCDR1, as every ROS 2 RMW
//! sends). Names follow the ROS packages (Humble and Jazzy definitions).

use ros2_client::{Action, Message};
use serde::{Deserialize, Serialize};

/// builtin_interfaces/Time.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Time {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds, in [0, 1e9).
    pub nanosec: u32,
}

/// builtin_interfaces/Duration.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Duration {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds, in [0, 1e9).
    pub nanosec: u32,
}

fn split_nanos(ns: i64) -> (i32, u32) {
    (
        ns.div_euclid(1_000_000_000) as i32,
        ns.rem_euclid(1_000_000_000) as u32,
    )
}

impl Time {
    /// `seconds` rounded to the nanosecond.
    pub fn from_secs_f64(seconds: f64) -> Time {
        let (sec, nanosec) = split_nanos((seconds * 1e9).round() as i64);
        Time { sec, nanosec }
    }
    /// Nanoseconds since the epoch.
    pub fn nanos(&self) -> i64 {
        i64::from(self.sec) * 1_000_000_000 + i64::from(self.nanosec)
    }
    /// Seconds since the epoch.
    pub fn secs_f64(&self) -> f64 {
        self.nanos() as f64 / 1e9
    }
    /// Now, by the system clock.
    pub fn now() -> Time {
        let d = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap_or_default();
        Time {
            sec: d.as_secs() as i32,
            nanosec: d.subsec_nanos(),
        }
    }
}

impl Duration {
    /// `seconds` rounded to the nanosecond.
    pub fn from_secs_f64(seconds: f64) -> Duration {
        let (sec, nanosec) = split_nanos((seconds * 1e9).round() as i64);
        Duration { sec, nanosec }
    }
    /// The duration in nanoseconds.
    pub fn nanos(&self) -> i64 {
        i64::from(self.sec) * 1_000_000_000 + i64::from(self.nanosec)
    }
    /// The duration in seconds.
    pub fn secs_f64(&self) -> f64 {
        self.nanos() as f64 / 1e9
    }
}

/// std_msgs/Header.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// Time of the data.
    pub stamp: Time,
    /// Coordinate frame.
    pub frame_id: String,
}

/// trajectory_msgs/JointTrajectoryPoint.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct JointTrajectoryPoint {
    /// Joint positions (rad).
    pub positions: Vec<f64>,
    /// Joint velocities (rad/s).
    pub velocities: Vec<f64>,
    /// Joint accelerations (rad/s²).
    pub accelerations: Vec<f64>,
    /// Joint efforts.
    pub effort: Vec<f64>,
    /// Time of the point from the trajectory's start.
    pub time_from_start: Duration,
}

/// trajectory_msgs/JointTrajectory.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct JointTrajectory {
    /// Header (a zero stamp means "start now").
    pub header: Header,
    /// Joint names, in the order of the points' values.
    pub joint_names: Vec<String>,
    /// The points.
    pub points: Vec<JointTrajectoryPoint>,
}

/// sensor_msgs/JointState.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct JointState {
    /// Header (stamp: time of the reading).
    pub header: Header,
    /// Joint names.
    pub name: Vec<String>,
    /// Positions (rad).
    pub position: Vec<f64>,
    /// Velocities (rad/s).
    pub velocity: Vec<f64>,
    /// Efforts.
    pub effort: Vec<f64>,
}

/// std_msgs/MultiArrayDimension.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MultiArrayDimension {
    /// Label of the dimension.
    pub label: String,
    /// Its size.
    pub size: u32,
    /// Its stride.
    pub stride: u32,
}

/// std_msgs/MultiArrayLayout.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MultiArrayLayout {
    /// The dimensions (empty: a flat array).
    pub dim: Vec<MultiArrayDimension>,
    /// Padding elements at the front of the data.
    pub data_offset: u32,
}

/// std_msgs/Float64MultiArray: what ros2_controllers' forward command
/// controllers take (one value per joint of the controller, in its order).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Float64MultiArray {
    /// The layout (empty for a forward command controller).
    pub layout: MultiArrayLayout,
    /// The values.
    pub data: Vec<f64>,
}

/// geometry_msgs/Vector3.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// geometry_msgs/Quaternion.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

/// geometry_msgs/Transform.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Transform {
    /// Translation.
    pub translation: Vector3,
    /// Rotation.
    pub rotation: Quaternion,
}

/// geometry_msgs/Twist.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Twist {
    /// Linear velocity.
    pub linear: Vector3,
    /// Angular velocity.
    pub angular: Vector3,
}

/// trajectory_msgs/MultiDOFJointTrajectoryPoint.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MultiDofJointTrajectoryPoint {
    /// Transforms.
    pub transforms: Vec<Transform>,
    /// Velocities.
    pub velocities: Vec<Twist>,
    /// Accelerations.
    pub accelerations: Vec<Twist>,
    /// Time from the start.
    pub time_from_start: Duration,
}

/// trajectory_msgs/MultiDOFJointTrajectory.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MultiDofJointTrajectory {
    /// Header.
    pub header: Header,
    /// Joint names.
    pub joint_names: Vec<String>,
    /// Points.
    pub points: Vec<MultiDofJointTrajectoryPoint>,
}

/// control_msgs/JointTolerance.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct JointTolerance {
    /// Joint name.
    pub name: String,
    /// Position tolerance.
    pub position: f64,
    /// Velocity tolerance.
    pub velocity: f64,
    /// Acceleration tolerance.
    pub acceleration: f64,
}

/// control_msgs/JointComponentTolerance.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct JointComponentTolerance {
    /// Joint name.
    pub joint_name: String,
    /// Component (X_AXIS = 1 ...).
    pub component: u16,
    /// Position tolerance.
    pub position: f64,
    /// Velocity tolerance.
    pub velocity: f64,
    /// Acceleration tolerance.
    pub acceleration: f64,
}

/// control_msgs/action/FollowJointTrajectory goal.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FollowJointTrajectoryGoal {
    /// The trajectory.
    pub trajectory: JointTrajectory,
    /// Multi-DOF trajectory (empty here).
    pub multi_dof_trajectory: MultiDofJointTrajectory,
    /// Path tolerances (empty: the controller's).
    pub path_tolerance: Vec<JointTolerance>,
    /// Component path tolerances.
    pub component_path_tolerance: Vec<JointComponentTolerance>,
    /// Goal tolerances (empty: the controller's).
    pub goal_tolerance: Vec<JointTolerance>,
    /// Component goal tolerances.
    pub component_goal_tolerance: Vec<JointComponentTolerance>,
    /// Time allowed past the last point.
    pub goal_time_tolerance: Duration,
}

/// control_msgs/action/FollowJointTrajectory result.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FollowJointTrajectoryResult {
    /// 0 on success, else one of the negative codes.
    pub error_code: i32,
    /// The controller's explanation.
    pub error_string: String,
}

impl FollowJointTrajectoryResult {
    /// error_code: success.
    pub const SUCCESSFUL: i32 = 0;
    /// error_code: invalid goal.
    pub const INVALID_GOAL: i32 = -1;
    /// error_code: invalid joints.
    pub const INVALID_JOINTS: i32 = -2;
    /// error_code: old header timestamp.
    pub const OLD_HEADER_TIMESTAMP: i32 = -3;
    /// error_code: path tolerance violated.
    pub const PATH_TOLERANCE_VIOLATED: i32 = -4;
    /// error_code: goal tolerance violated.
    pub const GOAL_TOLERANCE_VIOLATED: i32 = -5;

    /// The name of an error code.
    pub fn code_name(code: i32) -> &'static str {
        match code {
            0 => "SUCCESSFUL",
            -1 => "INVALID_GOAL",
            -2 => "INVALID_JOINTS",
            -3 => "OLD_HEADER_TIMESTAMP",
            -4 => "PATH_TOLERANCE_VIOLATED",
            -5 => "GOAL_TOLERANCE_VIOLATED",
            _ => "unknown error code",
        }
    }
}

/// control_msgs/action/FollowJointTrajectory feedback.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FollowJointTrajectoryFeedback {
    /// Header.
    pub header: Header,
    /// Joint names.
    pub joint_names: Vec<String>,
    /// Where the arm should be.
    pub desired: JointTrajectoryPoint,
    /// Where it is.
    pub actual: JointTrajectoryPoint,
    /// The difference.
    pub error: JointTrajectoryPoint,
    /// Multi-DOF joint names.
    pub multi_dof_joint_names: Vec<String>,
    /// Multi-DOF desired.
    pub multi_dof_desired: MultiDofJointTrajectoryPoint,
    /// Multi-DOF actual.
    pub multi_dof_actual: MultiDofJointTrajectoryPoint,
    /// Multi-DOF error.
    pub multi_dof_error: MultiDofJointTrajectoryPoint,
}

impl Message for JointTrajectory {}
impl Message for JointState {}
impl Message for Float64MultiArray {}
impl Message for FollowJointTrajectoryGoal {}
impl Message for FollowJointTrajectoryResult {}
impl Message for FollowJointTrajectoryFeedback {}

/// control_msgs/action/FollowJointTrajectory.
pub type FollowJointTrajectory =
    Action<FollowJointTrajectoryGoal, FollowJointTrajectoryResult, FollowJointTrajectoryFeedback>;
