//! Trajectories and joint states between the toolkit's types and the ROS 2
//! messages.

use super::msg;
use crate::trajectory::JointTrajectory;

/// Velocities for the points of `traj` (rad/s): central differences of
/// the neighbours, one-sided differences never; zero at the first and the
/// last point, where the arm starts and ends at rest.
pub fn point_velocities(traj: &JointTrajectory) -> Vec<Vec<f64>> {
    let n = traj.points.len();
    let dof = traj.joint_names.len();
    (0..n)
        .map(|i| {
            if i == 0 || i + 1 == n {
                return vec![0.0; dof];
            }
            let (a, b) = (&traj.points[i - 1], &traj.points[i + 1]);
            let dt = b.time - a.time;
            (0..dof)
                .map(|j| (b.positions[j] - a.positions[j]) / dt)
                .collect()
        })
        .collect()
}

/// A trajectory as a trajectory_msgs/JointTrajectory: joint names,
/// positions, velocities ([`point_velocities`]) and `time_from_start` of
/// every point (from its first point, to the nanosecond). The header stamp
/// is zero: "start when received".
pub fn to_trajectory_msg(traj: &JointTrajectory) -> msg::JointTrajectory {
    let t0 = traj.points.first().map_or(0.0, |p| p.time);
    let vel = point_velocities(traj);
    msg::JointTrajectory {
        header: msg::Header::default(),
        joint_names: traj.joint_names.clone(),
        points: traj
            .points
            .iter()
            .zip(vel)
            .map(|(p, v)| msg::JointTrajectoryPoint {
                positions: p.positions.clone(),
                velocities: v,
                time_from_start: msg::Duration::from_secs_f64(p.time - t0),
                ..Default::default()
            })
            .collect(),
    }
}
