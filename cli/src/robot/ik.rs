//! `cnmp robot ik`: the joints of a recorder file's poses, or of a pose
//! trajectory (the `t` column and the seven pose columns, their `_mean`s,
//! of a `cnmp plan`, `blend` or `predict` output) by IK warm-started along
//! the path, the safety check, and the recorder layout with the poses (by
//! FK of the joints) and the joints.

use std::path::Path;

use csv_table::CsvText;
use robots::{Arm, IkConfig, JointTrajectory, Pose, Recording, SafetyCheck, TIME_COLUMN};

use super::check::ConvertArgs;
use super::{joints_of, robot_err, write_recording};
use crate::error::{CliError, CliResult};
use crate::plot::sheet::Sheet;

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

impl IkArgs {
    /// The joints `--seed` gives for `arm`, else its home pose.
    fn seed(&self, arm: &Arm) -> CliResult<Vec<f64>> {
        match &self.seed {
            Some(s) => joints_of(s, arm, "--seed"),
            None => Ok(arm.home().to_vec()),
        }
    }
}

pub(super) fn ik(a: IkArgs) -> CliResult {
    let c = &a.convert;
    if !is_recorder(&c.input.traj)? {
        return ik_of_poses(&a);
    }
    let (arm, mut rec, index) = c.input.load()?;
    let seed = a.seed(&arm)?;
    rec.compute_arm_joints(index, &arm, &seed, &IkConfig::default())
        .map_err(robot_err(&c.input.traj))?;
    let rows = write_recording(&rec, &c.out)?;
    eprintln!("wrote {rows} rows with joints to {}", c.out.display());
    Ok(())
}

/// Whether the file at `path` is in the recorder layout (a `Time` column).
fn is_recorder(path: &Path) -> CliResult<bool> {
    let text = CsvText::read(path)?;
    let header = text.records().header()?;
    Ok(header.names.iter().any(|n| n == TIME_COLUMN))
}

/// The pose components in recorder order, by their short names.
const SHORT: [[&str; 2]; 7] = [
    ["p_x", "x"],
    ["p_y", "y"],
    ["p_z", "z"],
    ["q_x", "qx"],
    ["q_y", "qy"],
    ["q_z", "qz"],
    ["q_w", "qw"],
];

/// The column of pose component `k` among `names`: the recorder's padded
/// name, its short form (`p_x`, `x`, `qx`, ...), each possibly as a
/// `<name>_mean` column.
fn pose_column(names: &[String], k: usize) -> Option<usize> {
    names.iter().position(|n| {
        let n = n.strip_suffix("_mean").unwrap_or(n);
        let n = n.trim_matches('_');
        SHORT[k].contains(&n)
    })
}

fn ik_of_poses(a: &IkArgs) -> CliResult {
    let c = &a.convert;
    let path = &c.input.traj;
    if !(a.seconds_per_phase > 0.0 && a.seconds_per_phase.is_finite()) {
        return Err(CliError::input(format!(
            "--seconds-per-phase must be positive and finite, got {}",
            a.seconds_per_phase
        )));
    }
    let sheet = Sheet::read(path)?;
    let t_col = sheet.col("t").ok_or_else(|| {
        CliError::input(format!(
            "{}: neither a recorder file (no `{TIME_COLUMN}` column) nor a pose trajectory (no `t` column)",
            path.display()
        ))
    })?;
    let cols: Vec<usize> = (0..7)
        .map(|k| {
            pose_column(&sheet.names, k).ok_or_else(|| {
                CliError::input(format!(
                    "{}: no pose column `{}` (or `{}_mean`); a pose trajectory has p_x, p_y, p_z, q_x, q_y, q_z, q_w",
                    path.display(),
                    SHORT[k][0],
                    SHORT[k][0]
                ))
            })
        })
        .collect::<CliResult<_>>()?;
    let t = sheet.numbers(t_col)?;
    let values: Vec<Vec<f64>> = cols
        .iter()
        .map(|&j| sheet.numbers(j))
        .collect::<CliResult<_>>()?;
    let arm = c.input.model.arm()?;
    let seed = a.seed(&arm)?;
    let poses: Vec<[f64; 7]> = (0..sheet.len())
        .map(|i| std::array::from_fn(|k| values[k][i]))
        .collect();
    let current = a.seed.as_ref().map(|_| seed.as_slice());
    let PoseJoints {
        rec,
        position_error: dp,
        orientation_error: dq,
        merged,
    } = pose_path_to_joints(
        &arm,
        &t,
        &poses,
        &seed,
        current,
        a.seconds_per_phase,
        a.max_step,
    )
    .map_err(robot_err(path))?;
    rec.write(&c.out).map_err(robot_err(&c.out))?;
    let junctions = if merged > 0 {
        format!("; {merged} rows repeating the previous phase (skill junctions) left out")
    } else {
        String::new()
    };
    eprintln!(
        "wrote {} rows with poses and joints to {} (safe for {}; FK within {dp:.1e} m, {dq:.1e} rad of the poses{junctions})",
        rec.samples.len(),
        c.out.display(),
        arm
    );
    Ok(())
}

/// A pose path turned into joints: the recorder layout with the poses (FK
/// of the joints) and the joints, and how far FK lies from the path.
pub(crate) struct PoseJoints {
    /// The checked recording, one row per kept point.
    pub(crate) rec: Recording,
    /// The largest distance between a point's FK and its pose (m).
    pub(crate) position_error: f64,
    /// The largest angle between a point's FK and its pose (rad).
    pub(crate) orientation_error: f64,
    /// Rows left out because their phase repeats the previous one.
    pub(crate) merged: usize,
}

/// Solves `arm`'s IK along the poses `poses` (position, then the
/// quaternion x, y, z, w) at phases `t`, each point warm-started from the
/// previous solution and the first from `seed`, times them with
/// `seconds_per_phase` and runs the safety check (from `current`, the
/// arm's state, when given).
pub(crate) fn pose_path_to_joints(
    arm: &robots::Arm,
    t: &[f64],
    poses: &[[f64; 7]],
    seed: &[f64],
    current: Option<&[f64]>,
    seconds_per_phase: f64,
    max_step: f64,
) -> robots::Result<PoseJoints> {
    // A plan repeats the phase where one skill ends and the next starts:
    // the robot goes from the end of one to the next point of the other
    // (the safety check judges that step), so a row whose time does not
    // increase is left out.
    let keep: Vec<usize> = (0..t.len().min(poses.len()))
        .filter(|&i| i == 0 || t[i] > t[i - 1])
        .collect();
    let merged = t.len() - keep.len();
    let poses: Vec<Pose> = keep.iter().map(|&i| Pose::from_array(poses[i])).collect();
    let joints = arm.ik_path(&poses, seed, &IkConfig::default())?;
    let times: Vec<f64> = keep
        .iter()
        .map(|&i| (t[i] - t[0]) * seconds_per_phase)
        .collect();
    let traj = JointTrajectory::new(arm.joint_names().to_vec(), &times, joints)?;
    SafetyCheck::new(arm)
        .with_max_step(max_step)?
        .check(&traj, current)?;
    let rec = Recording::from_trajectory(arm, &traj)?;
    let (mut dp, mut dq) = (0.0f64, 0.0f64);
    for (s, target) in rec.samples.iter().zip(&poses) {
        let got = Pose::from_array(s.arms[0].pose);
        dp = dp.max(got.position_distance(target));
        dq = dq.max(got.orientation_distance(target));
    }
    Ok(PoseJoints {
        rec,
        position_error: dp,
        orientation_error: dq,
        merged,
    })
}
