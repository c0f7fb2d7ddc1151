//! The ROS 1 backend of `cnmp robot play` and `record` (feature `ros1`).

use robots::ros1::{Ros1Arm, Ros1Settings, Ros1Target};

use super::*;
use crate::error::{CliError, CliResult};

pub(super) fn play_ros(p: &ToPlay) -> CliResult {
    let (a, arm, traj) = (p.args, &p.arm, &p.traj);
    if a.action.is_some() {
        return Err(CliError::input(
            "--action: the ROS 1 bridge publishes on a topic (--topic); FollowJointTrajectory actions are ROS 2's (--backend ros2)",
        ));
    }
    let mut settings = Ros1Settings {
        node_name: "cnmp_robot_play".into(),
        ..Ros1Settings::for_arm(arm)
    };
    if let Some(t) = &a.topic {
        settings.target = Some(Ros1Target::Trajectory(t.clone()));
    }
    if let Some(t) = &a.state_topic {
        settings.state_topic = t.clone();
    }
    if settings.target.is_none() {
        return Err(CliError::input(format!(
            "--backend ros: name the command topic of {arm}'s joint_trajectory_controller with --topic (for example /position_joint_trajectory_controller/command)"
        )));
    }
    if let (Some(rate), Some(Ros1Target::JointCommand { rate_hz, .. })) =
        (a.rate, settings.target.as_mut())
    {
        *rate_hz = rate;
    }
    let mut bridge = Ros1Arm::new(arm.clone(), settings)
        .and_then(|b| b.with_check(p.check.clone()))
        .map_err(robot_err(&a.input.traj))?;
    p.execute_on(&mut bridge)?;
    println!(
        "sent {} points ({:.3} s) to {} over ROS",
        traj.len(),
        traj.duration(),
        arm
    );
    Ok(())
}

pub(super) fn record_ros(a: &RecordArgs) -> CliResult {
    let arm = a.robot.arm()?;
    robots::check_rate(a.rate).map_err(|e| CliError::input(format!("--rate: {e}")))?;
    let duration = positive_seconds("--duration", a.duration)?;
    let mut settings = Ros1Settings {
        node_name: "cnmp_robot_record".into(),
        target: None,
        ..Ros1Settings::for_arm(&arm)
    };
    if let Some(t) = &a.topic {
        settings.state_topic = t.clone();
    }
    let mut bridge = Ros1Arm::new(arm, settings).map_err(robot_err(&a.out))?;
    let rec = bridge
        .record(duration, Some(a.rate))
        .map_err(robot_err(&a.out))?;
    let rows = write_recording(&rec, &a.out)?;
    eprintln!("recorded {rows} rows to {}", a.out.display());
    Ok(())
}
