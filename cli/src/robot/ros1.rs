//! The ROS 1 backend of `cnmp robot play` (feature `ros`).

#[cfg(not(feature = "ros"))]
use std::path::Path;

#[cfg(feature = "ros")]
use robots::Robot;
use robots::{Arm, SafetyCheck};

use super::*;
#[cfg(not(feature = "ros"))]
use crate::error::CliError;
use crate::error::CliResult;

#[cfg(feature = "ros")]
pub(super) fn play_ros(
    a: &PlayArgs,
    arm: &Arm,
    check: &SafetyCheck,
    traj: &robots::JointTrajectory,
    rec: &Recording,
) -> CliResult {
    use robots::ros;
    ros::init("cnmp_robot_play").map_err(robot_err(&a.traj))?;
    let mut bridge = ros::RosArm::connect(arm.kind(), std::time::Duration::from_secs(10))
        .map_err(robot_err(&a.traj))?;
    if let Some(rate) = a.rate {
        bridge = bridge.with_rate(rate).map_err(robot_err(&a.traj))?;
    }
    match a.approach {
        Some(f) => bridge.execute_from_here(check, traj, f),
        None => bridge.execute(traj),
    }
    .map_err(traj_err(&a.traj, rec))?;
    println!(
        "sent {} points ({:.3} s) to {} over ROS",
        traj.len(),
        traj.duration(),
        arm.kind()
    );
    Ok(())
}

#[cfg(not(feature = "ros"))]
pub(super) fn play_ros(
    a: &PlayArgs,
    _: &Arm,
    _: &SafetyCheck,
    _: &robots::JointTrajectory,
    _: &Recording,
) -> CliResult {
    Err(no_ros(&a.traj))
}

#[cfg(not(feature = "ros"))]
pub(super) fn no_ros(path: &Path) -> CliError {
    CliError::input(format!(
        "{}: this cnmp was built without ROS; rebuild with `cargo build -p cnmp-cli --features ros`",
        path.display()
    ))
}
