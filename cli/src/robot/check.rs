//! `cnmp robot check|fk`: the safety check and the forward kinematics of a
//! recorder file.

use std::path::PathBuf;

use robots::SafetyCheck;

use super::*;
use crate::error::CliResult;

#[derive(clap::Args, Debug)]
pub(super) struct CheckArgs {
    #[command(flatten)]
    pub(super) input: RecordingArgs,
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
    pub(super) input: RecordingArgs,
    /// Recorder CSV to write.
    #[arg(long)]
    pub(super) out: PathBuf,
}

pub(super) fn check(a: CheckArgs) -> CliResult {
    let path = &a.input.traj;
    let (arm, rec, traj) = a.input.trajectory()?;
    let current = a
        .current
        .as_deref()
        .map(|s| joints_of(s, &arm, "--current"))
        .transpose()?;
    let check = SafetyCheck::new(&arm)
        .with_max_step(a.max_step)
        .map_err(robot_err(path))?;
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
            Err(traj_err(path, &rec)(e))
        }
    }
}

pub(super) fn fk(a: ConvertArgs) -> CliResult {
    let (arm, mut rec, index) = a.input.load()?;
    rec.compute_arm_poses(index, &arm)
        .map_err(robot_err(&a.input.traj))?;
    let rows = write_recording(&rec, &a.out)?;
    eprintln!("wrote {rows} rows with poses to {}", a.out.display());
    Ok(())
}
