//! Trajectories between the toolkit's type and trajectory_msgs/JointTrajectory.

use super::msg::trajectory_msgs::{JointTrajectory as TrajectoryMsg, JointTrajectoryPoint};
use crate::trajectory::{JointTrajectory, TrajPoint};

fn duration_of(seconds: f64) -> rosrust::Duration {
    rosrust::Duration::from_nanos((seconds * 1e9).round() as i64)
}

/// A trajectory as a trajectory_msgs/JointTrajectory (times from its first
/// point, nanosecond resolution).
pub fn to_trajectory_msg(traj: &JointTrajectory) -> TrajectoryMsg {
    let t0 = traj.points.first().map_or(0.0, |p| p.time);
    TrajectoryMsg {
        joint_names: traj.joint_names.clone(),
        points: traj
            .points
            .iter()
            .map(|p| JointTrajectoryPoint {
                positions: p.positions.clone(),
                time_from_start: duration_of(p.time - t0),
                ..Default::default()
            })
            .collect(),
        ..Default::default()
    }
}

/// The inverse of [`to_trajectory_msg`].
pub fn from_trajectory_msg(m: &TrajectoryMsg) -> JointTrajectory {
    JointTrajectory {
        joint_names: m.joint_names.clone(),
        points: m
            .points
            .iter()
            .map(|p| TrajPoint {
                time: p.time_from_start.nanos() as f64 / 1e9,
                positions: p.positions.clone(),
                gripper: None,
            })
            .collect(),
    }
}
