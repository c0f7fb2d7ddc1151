//! `cnmp robot check|fk|ik`: the safety check and the kinematics of a recorder file.

use std::path::PathBuf;

use robots::{IkConfig, SafetyCheck};

use super::*;
use crate::error::CliResult;

#[derive(clap::Args, Debug)]
pub(super) struct CheckArgs {
    #[command(flatten)]
    pub(super) robot: RobotArg,
    /// Recorder CSV (`Time` in ms, joint columns by name).
    #[arg(long)]
    pub(super) traj: PathBuf,
    /// The arm's current joint positions `q1,q2,...`; the first point must
    /// then be near them.
    #[arg(long)]
    pub(super) current: Option<String>,
    /// Largest change of one joint between two points (rad).
    #[arg(long, default_value_t = SafetyCheck::DEFAULT_MAX_STEP)]
    pub(super) max_step: f64,
    /// Print the result as one JSON object.
    #[arg(long)]
    pub(super) json: bool,
}

#[derive(clap::Args, Debug)]
pub(super) struct ConvertArgs {
    #[command(flatten)]
    pub(super) robot: RobotArg,
    /// Recorder CSV to read.
    #[arg(long)]
    pub(super) traj: PathBuf,
    /// Recorder CSV to write.
    #[arg(long)]
    pub(super) out: PathBuf,
}

#[derive(clap::Args, Debug)]
pub(super) struct IkArgs {
    #[command(flatten)]
    pub(super) convert: ConvertArgs,
    /// Joint positions `q1,q2,...` to seed the first row (default: home).
    /// With a pose trajectory, also the arm's current state that the
    /// safety check measures the first point from.
    #[arg(long)]
    pub(super) seed: Option<String>,
    /// Seconds per unit of phase of a pose trajectory written by `cnmp
    /// plan`, `blend` or `predict` (its `t` column).
    #[arg(long, default_value_t = 10.0)]
    pub(super) seconds_per_phase: f64,
    /// Largest change of one joint between two points (rad) in the safety
    /// check of a pose trajectory.
    #[arg(long, default_value_t = SafetyCheck::DEFAULT_MAX_STEP)]
    pub(super) max_step: f64,
}

pub(super) fn check(a: CheckArgs) -> CliResult {
    let (arm, rec, index) = load(&a.robot, &a.traj)?;
    let traj = trajectory(&rec, index, &arm, &a.traj)?;
    let current = a
        .current
        .as_deref()
        .map(|s| joints_of(s, &arm, "--current"))
        .transpose()?;
    let check = SafetyCheck::new(&arm)
        .with_max_step(a.max_step)
        .map_err(robot_err(&a.traj))?;
    match check.check(&traj, current.as_deref()) {
        Ok(()) => {
            if a.json {
                println!(
                    "{}",
                    serde_json::json!({"safe": true, "points": traj.len(), "duration_s": traj.duration(), "robot": arm.name(), "joints": arm.joint_names()})
                );
            } else {
                println!(
                    "safe: {} points over {:.3} s for {}",
                    traj.len(),
                    traj.duration(),
                    arm
                );
            }
            Ok(())
        }
        Err(e) => {
            if a.json {
                if let robots::Error::Unsafe {
                    point,
                    joint,
                    fault,
                } = &e
                {
                    println!(
                        "{}",
                        serde_json::json!({"safe": false, "point": point, "joint": joint, "reason": fault.to_string()})
                    );
                }
            }
            Err(traj_err(&a.traj, &rec)(e))
        }
    }
}

pub(super) fn fk(a: ConvertArgs) -> CliResult {
    let (arm, mut rec, index) = load(&a.robot, &a.traj)?;
    rec.compute_arm_poses(index, &arm)
        .map_err(robot_err(&a.traj))?;
    rec.write(&a.out).map_err(robot_err(&a.out))?;
    eprintln!(
        "wrote {} rows with poses to {}",
        rec.samples.len(),
        a.out.display()
    );
    Ok(())
}

pub(super) fn ik(a: IkArgs) -> CliResult {
    let c = &a.convert;
    if !super::pose_ik::is_recorder(&c.traj)? {
        return super::pose_ik::ik_of_poses(&a);
    }
    let (arm, mut rec, index) = load(&c.robot, &c.traj)?;
    let seed = match &a.seed {
        Some(s) => joints_of(s, &arm, "--seed")?,
        None => arm.home().to_vec(),
    };
    rec.compute_arm_joints(index, &arm, &seed, &IkConfig::default())
        .map_err(robot_err(&c.traj))?;
    rec.write(&c.out).map_err(robot_err(&c.out))?;
    eprintln!(
        "wrote {} rows with joints to {}",
        rec.samples.len(),
        c.out.display()
    );
    Ok(())
}
