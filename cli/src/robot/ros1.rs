//! The ROS 1 backend of `cnmp robot play` and `record` (feature `ros`).

use robots::{Arm, Robot, SafetyCheck};

use super::*;
use crate::error::{CliError, CliResult};

pub(super) fn play_ros(
    a: &PlayArgs,
    arm: &Arm,
    check: &SafetyCheck,
    traj: &robots::JointTrajectory,
    rec: &Recording,
) -> CliResult {
    use robots::ros;
    let kind = builtin_for_ros1(arm)?;
    ros::init("cnmp_robot_play").map_err(robot_err(&a.traj))?;
    let mut bridge = ros::RosArm::connect(kind, std::time::Duration::from_secs(10))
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
        arm
    );
    Ok(())
}

pub(super) fn record_ros(a: &RecordArgs) -> CliResult {
    use robots::ros;
    let kind = builtin_for_ros1(&a.robot.arm()?)?;
    robots::check_rate(a.rate).map_err(|e| CliError::input(format!("--rate: {e}")))?;
    ros::init("cnmp_robot_record").map_err(robot_err(&a.out))?;
    let mut bridge = ros::RosArm::connect(kind, std::time::Duration::from_secs(10))
        .map_err(robot_err(&a.out))?;
    let rec = bridge
        .record(a.rate, a.duration)
        .map_err(robot_err(&a.out))?;
    rec.write(&a.out).map_err(robot_err(&a.out))?;
    eprintln!("recorded {} rows to {}", rec.samples.len(), a.out.display());
    Ok(())
}

/// The built-in arm whose ROS 1 topics the bridge knows.
fn builtin_for_ros1(arm: &Arm) -> CliResult<robots::RobotKind> {
    arm.kind().ok_or_else(|| {
        CliError::input(format!(
            "--backend ros: the ROS 1 bridge speaks the built-in arms' topics (ur10, baxter-left, baxter-right), not {}; use --backend ros2 for a URDF arm",
            arm
        ))
    })
}
