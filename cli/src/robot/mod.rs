//! `cnmp robot check|fk|ik|play|record|run`: trajectories on the UR10,
//! Baxter or any arm of a URDF file, in the recorder CSV layout, and skills
//! run closed loop.

use std::path::{Path, PathBuf};

use clap::{Subcommand, ValueEnum};
use robots::{Arm, JointTrajectory, Recording, Robot, SafetyCheck};

use crate::error::{CliError, CliResult};
use crate::util::parse_f64_list;

mod arm_arg;
mod check;
pub(crate) mod ik;
mod play;
mod record;
#[cfg(feature = "ros1")]
mod ros1;
#[cfg(feature = "ros2")]
mod ros2;
mod run;

pub(crate) use arm_arg::{load_arm, ArmArgs};
use check::{CheckArgs, ConvertArgs};
use ik::IkArgs;
use play::PlayArgs;
use record::RecordArgs;
use run::RunArgs;

/// Check, convert, play and record robot trajectories.
#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    #[command(subcommand)]
    command: RobotCommand,
}

#[derive(Subcommand, Debug)]
enum RobotCommand {
    /// Run the safety check on a trajectory: exit 0 if safe, else 1 naming
    /// the first offending point and joint.
    Check(CheckArgs),
    /// Compute the pose columns of a recorder file from its joints.
    Fk(ConvertArgs),
    /// Compute the joint columns of a recorder file from its pose columns,
    /// or turn a pose trajectory of `cnmp plan`, `blend` or `predict` (a
    /// `t` column and the seven pose columns' means) into joints
    /// (warm-started IK along the path), run the safety check on it and
    /// write it in the recorder layout with both poses and joints.
    Ik(IkArgs),
    /// Play a trajectory on the simulated arm or through ROS.
    Play(PlayArgs),
    /// Record the joint states of a robot through ROS.
    Record(RecordArgs),
    /// Run a skill closed loop: re-condition the model on the measured
    /// joint state at every control tick (phase stopping, pushes absorbed,
    /// faults stop the run).
    Run(RunArgs),
}

/// Where motion goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Backend {
    /// The simulated arm of the robots crate.
    Sim,
    /// ROS 1 topics (needs a cnmp built with `--features ros1`).
    #[value(alias = "ros1")]
    Ros,
    /// ROS 2 over DDS (needs a cnmp built with `--features ros2`); the
    /// domain comes from ROS_DOMAIN_ID, ROS_LOCALHOST_ONLY=1 keeps it on
    /// this machine.
    Ros2,
}

/// Where the simulated arm starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum SimStart {
    /// At the trajectory's first point.
    First,
    /// At the robot's home pose (use --approach to get to the first point).
    Home,
}

/// The arm and the recorder file a command reads (`check`, `fk`, `ik`,
/// `play`).
#[derive(clap::Args, Debug)]
struct RecordingArgs {
    #[command(flatten)]
    model: ArmArgs,
    /// Which arm of the file (0-based) when its joint names do not say.
    #[arg(long)]
    arm: Option<usize>,
    /// Recorder CSV to read (`Time` in ms, joint columns by name).
    #[arg(long)]
    traj: PathBuf,
}

impl RecordingArgs {
    /// The arm, the recording and the index of the arm's columns in it.
    fn load(&self) -> CliResult<(Arm, Recording, usize)> {
        let arm = self.model.arm()?;
        let rec = Recording::read(&self.traj).map_err(robot_err(&self.traj))?;
        let index = arm_index(&rec, &arm, self.arm, &self.traj)?;
        Ok((arm, rec, index))
    }

    /// [`RecordingArgs::load`] and the arm's joint trajectory in the
    /// recording, its joints checked against the arm's.
    fn trajectory(&self) -> CliResult<(Arm, Recording, JointTrajectory)> {
        let (arm, rec, index) = self.load()?;
        let path = &self.traj;
        let traj = rec.joint_trajectory(index).map_err(robot_err(path))?;
        if let Some(m) = arm.joints_mismatch(&traj.joint_names) {
            return Err(CliError::input(format!("{}: {m}", path.display())));
        }
        Ok((arm, rec, traj))
    }
}

/// A trajectory to play, loaded and checked: what each backend takes.
struct ToPlay<'a> {
    args: &'a PlayArgs,
    arm: Arm,
    check: SafetyCheck,
    traj: JointTrajectory,
    rec: Recording,
}

impl ToPlay<'_> {
    /// Executes the trajectory on `robot`: from where the arm stands, at
    /// the `--approach` fraction of its limits, when that is given, else
    /// from its first point.
    fn execute_on(&self, robot: &mut impl Robot) -> CliResult {
        match self.args.approach {
            Some(f) => robot.execute_from_here(&self.check, &self.traj, f),
            None => robot.execute(&self.traj),
        }
        .map_err(traj_err(&self.args.input.traj, &self.rec))
    }
}

/// The seconds that `flag` gave, refused unless positive and finite.
#[cfg(any(feature = "ros1", feature = "ros2"))]
fn positive_seconds(flag: &str, seconds: f64) -> CliResult<std::time::Duration> {
    match std::time::Duration::try_from_secs_f64(seconds) {
        Ok(d) if seconds > 0.0 => Ok(d),
        _ => Err(CliError::input(format!(
            "{flag}: must be positive, got {seconds}"
        ))),
    }
}

/// Writes `rec` to `out` (an error there names `out`) and gives its rows.
fn write_recording(rec: &Recording, out: &Path) -> CliResult<usize> {
    rec.write(out).map_err(robot_err(out))?;
    Ok(rec.samples.len())
}

/// A robots error as a CLI error: an unsafe trajectory or a backend failure
/// is a failure (exit 1), anything else bad input (exit 2).
pub(crate) fn robot_err(context: &Path) -> impl Fn(robots::Error) -> CliError + '_ {
    move |e| robot_error(context, None, e)
}

/// [`robot_err`] for the trajectory of `rec`, read from `context`: an
/// unsafe point is also named by its line in the file.
fn traj_err<'a>(context: &'a Path, rec: &'a Recording) -> impl Fn(robots::Error) -> CliError + 'a {
    move |e| robot_error(context, Some(rec), e)
}

fn robot_error(context: &Path, rec: Option<&Recording>, e: robots::Error) -> CliError {
    match e {
        robots::Error::Unsafe { point, .. } => CliError::failure(match rec {
            Some(rec) => format!("{}: {e} (CSV line {})", context.display(), rec.line(point)),
            None => format!("{}: {e}", context.display()),
        }),
        robots::Error::Backend { .. } | robots::Error::IkFailed { .. } => {
            CliError::failure(format!("{}: {e}", context.display()))
        }
        robots::Error::Csv { .. } | robots::Error::Io { .. } => CliError::input(e),
        robots::Error::Core(e) => CliError::from(e),
        // A refused setting names its flag, not the file.
        e @ robots::Error::InvalidSetting { .. } => CliError::input(crate::error::worded(&e)),
        e => CliError::input(format!("{}: {e}", context.display())),
    }
}

/// The refusal of a backend this cnmp was built without: `name` (ROS,
/// ROS 2) comes with the cargo feature `feature` that builds it in.
/// Compiled in every build, so that its test runs in CI's (which has both
/// features and never calls it).
#[cfg_attr(all(feature = "ros1", feature = "ros2"), allow(dead_code))]
fn not_built(path: &Path, name: &str, feature: &str) -> CliError {
    CliError::input(format!(
        "{}: this cnmp was built without {name}; rebuild with `cargo build -p cnmp-cli --features {feature}`",
        path.display()
    ))
}

/// The index of `arm`'s columns in `rec`: by joint names, else `--arm`,
/// else the only arm.
fn arm_index(rec: &Recording, arm: &Arm, explicit: Option<usize>, path: &Path) -> CliResult<usize> {
    if let Some(i) = explicit {
        if i >= rec.arms.len() {
            return Err(CliError::input(format!(
                "{}: --arm {i}, but the file has {} arm(s)",
                path.display(),
                rec.arms.len()
            )));
        }
        return Ok(i);
    }
    if let Some(i) = rec.find_arm(arm) {
        return Ok(i);
    }
    if rec.arms.len() == 1 {
        return Ok(0);
    }
    Err(CliError::input(format!(
        "{}: no arm with the joints of {} ({}); pick one with --arm",
        path.display(),
        arm,
        arm.joint_names().join(", ")
    )))
}

fn joints_of(s: &str, arm: &Arm, what: &str) -> CliResult<Vec<f64>> {
    let v = parse_f64_list(s, what)?;
    if v.len() != arm.dof() {
        return Err(CliError::input(format!(
            "{what}: {} values, {} has {} joints",
            v.len(),
            arm,
            arm.dof()
        )));
    }
    Ok(v)
}

/// Runs `cnmp robot ...`.
pub(crate) fn run(args: Args) -> CliResult {
    match args.command {
        RobotCommand::Check(a) => check::check(a),
        RobotCommand::Fk(a) => check::fk(a),
        RobotCommand::Ik(a) => ik::ik(a),
        RobotCommand::Play(a) => play::play(a),
        RobotCommand::Record(a) => record::record(a),
        RobotCommand::Run(a) => run::run(a),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_backend_built_without_says_how_to_rebuild_in_one_line() {
        let e = not_built(Path::new("t.csv"), "ROS 2", "ros2");
        assert_eq!(e.code, 2);
        let e = e.message;
        assert!(
            e.contains("t.csv: this cnmp was built without ROS 2"),
            "{e}"
        );
        assert!(e.contains("--features ros2"), "{e}");
        assert_eq!(e.lines().count(), 1, "{e}");
    }
}
