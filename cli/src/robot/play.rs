//! `cnmp robot play`: a checked trajectory to the simulated arm or a ROS bridge.

use std::path::PathBuf;

use robots::{SafetyCheck, SimArm};

use super::*;
use crate::error::{CliError, CliResult};

#[derive(clap::Args, Debug)]
pub(super) struct PlayArgs {
    #[command(flatten)]
    pub(super) input: RecordingArgs,
    /// Where the motion goes.
    #[arg(long, value_enum, default_value_t = Backend::Sim)]
    pub(super) backend: Backend,
    /// Controller rate (Hz, at most 10000, and at most 1e7 ticks over the trajectory); default the robot's (UR10 125, Baxter 100, a URDF arm 100).
    #[arg(long)]
    pub(super) rate: Option<f64>,
    /// Bring the arm to the first point first, at this fraction of its
    /// velocity and acceleration limits (else a far first point is refused).
    #[arg(long)]
    pub(super) approach: Option<f64>,
    /// Where the simulated arm starts.
    #[arg(long, value_enum, default_value_t = SimStart::First)]
    pub(super) start: SimStart,
    /// Write what the simulated arm executed here (recorder CSV).
    #[arg(long)]
    pub(super) out: Option<PathBuf>,
    /// ROS 1 and 2: publish one trajectory_msgs/JointTrajectory on this
    /// topic (a joint_trajectory_controller's; default ROS 2
    /// /scaled_joint_trajectory_controller/joint_trajectory, ROS 1 the
    /// built-in arm's: the UR10's /scaled_pos_joint_traj_controller/command,
    /// Baxter's JointCommand stream). A URDF arm over ROS 1 needs it.
    #[arg(long, conflicts_with = "action")]
    pub(super) topic: Option<String>,
    /// ROS 2: send a control_msgs/action/FollowJointTrajectory goal to this
    /// action instead (the UR driver's is
    /// /scaled_joint_trajectory_controller/follow_joint_trajectory) and wait
    /// for its result; Ctrl-C cancels it.
    #[arg(long)]
    pub(super) action: Option<String>,
    /// ROS 1 and 2: the joint-state topic read before moving (default
    /// /joint_states; Baxter's /robot/joint_states over ROS 1).
    #[arg(long)]
    pub(super) state_topic: Option<String>,
    /// ROS 2: how long to wait for the subscriber or action server (s).
    #[arg(long, default_value_t = 10.0)]
    pub(super) discovery_timeout: f64,
}

pub(super) fn play(a: PlayArgs) -> CliResult {
    if let Some(r) = a.rate {
        robots::check_rate(r).map_err(|e| CliError::input(format!("--rate: {e}")))?;
    }
    let path = &a.input.traj;
    let (arm, rec, traj) = a.input.trajectory()?;
    let check = SafetyCheck::new(&arm);
    // Refuse before anything starts, whatever the backend.
    check.check(&traj, None).map_err(traj_err(path, &rec))?;
    let p = ToPlay {
        args: &a,
        arm,
        check,
        traj,
        rec,
    };
    match a.backend {
        Backend::Sim => play_sim(&p),
        #[cfg(feature = "ros1")]
        Backend::Ros => super::ros1::play_ros(&p),
        #[cfg(not(feature = "ros1"))]
        Backend::Ros => Err(not_built(path, "ROS", "ros1")),
        #[cfg(feature = "ros2")]
        Backend::Ros2 => super::ros2::play_ros2(&p),
        #[cfg(not(feature = "ros2"))]
        Backend::Ros2 => Err(not_built(path, "ROS 2", "ros2")),
    }
}

/// `--backend sim`: the simulated arm, what it executed written to `--out`.
fn play_sim(p: &ToPlay) -> CliResult {
    let (a, arm, traj) = (p.args, &p.arm, &p.traj);
    let err = traj_err(&a.input.traj, &p.rec);
    let rate = a.rate.unwrap_or(SimArm::rate_of(arm));
    let mut sim = SimArm::new(arm.clone(), rate).map_err(&err)?;
    if a.start == SimStart::First {
        sim.set_positions(&traj.points[0].positions).map_err(&err)?;
    }
    p.execute_on(&mut sim)?;
    println!(
        "played {} points ({:.3} s) on the simulated {} at {rate} Hz: {} controller ticks",
        traj.len(),
        traj.duration(),
        arm,
        sim.executed().len()
    );
    if let Some(out) = &a.out {
        let r = sim.recording().map_err(robot_err(out))?;
        r.write(out).map_err(robot_err(out))?;
        eprintln!("wrote what was executed to {}", out.display());
    }
    Ok(())
}
