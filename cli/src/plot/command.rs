//! `cnmp plot FILE`: the figure of any CSV the toolkit writes, recognised
//! by its header: a prediction, a blend or its conditioning path, a plan or
//! the planning demo's sequences and tree, the demo's predictions, or a
//! robot recording.

use std::path::{Path, PathBuf};

use robots::{POSE_COLUMNS, ROS_SECS_COLUMN, TIME_COLUMN};

use crate::error::{CliError, CliResult};
pub(crate) use crate::plot::recorder::Dims;
use crate::plot::recorder::{draw_recording, RecorderArgs};
use crate::plot::sheet::Sheet;
use crate::plot::{plan, tables};

/// Draw the figure of a CSV the toolkit wrote.
#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// The CSV: a prediction (`cnmp predict`: mean with its 2-std band), a
    /// blend (`cnmp blend`: with its task parameters and conditions) or its
    /// `--path-out`, a plan (`cnmp plan`: with its skill boundaries), the
    /// demo's sequences, tree and predictions, or a robot recording
    /// (recorder layout: the end-effector path and the joints or pose).
    file: PathBuf,
    /// PNG to write [default: FILE with the extension .png].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Recordings only: the robot (a built-in name or a URDF file) whose FK
    /// gives the end-effector path when the file has joints but no pose
    /// columns (default: recognised from the joint names; without one only
    /// the joints are drawn).
    #[arg(long)]
    robot: Option<String>,
    /// Recordings only: which arm of the file (0-based).
    #[arg(long, default_value_t = 0)]
    arm: usize,
    /// Recordings only: which dimensions get a subplot.
    #[arg(long, value_enum, default_value_t = Dims::Auto)]
    dims: Dims,
}

/// What a CSV is, by its header.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    /// A robot recording.
    Recording,
    /// The planning demo's tree table.
    Tree,
    /// A blend's conditioning path.
    Path,
    /// A prediction, blend, plan, sequences or the demo's predictions.
    Trajectory,
}

/// Recognises the CSV kind of `names`, `None` for a file the toolkit does
/// not write.
pub(crate) fn kind(names: &[String]) -> Option<Kind> {
    let has = |c: &str| names.iter().any(|n| n == c);
    if (names.first().is_some_and(|n| n == TIME_COLUMN) && has(ROS_SECS_COLUMN))
        || POSE_COLUMNS.iter().any(|c| has(c))
    {
        Some(Kind::Recording)
    } else if plan::is_tree_table(names) {
        Some(Kind::Tree)
    } else if tables::is_path(names) {
        Some(Kind::Path)
    } else if tables::is_trajectory(names) {
        Some(Kind::Trajectory)
    } else {
        None
    }
}

/// Runs `cnmp plot FILE`.
pub(crate) fn run(a: Args) -> CliResult {
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| a.file.with_extension("png"));
    if out == a.file {
        return Err(CliError::input(format!(
            "{}: --out names the CSV itself",
            out.display()
        )));
    }
    draw(&a.file, &out, a.robot.as_deref(), a.arm, a.dims)?;
    println!("wrote {}", out.display());
    Ok(())
}

/// Draws the figure of `file` into `out`.
pub(crate) fn draw(
    file: &Path,
    out: &Path,
    robot: Option<&str>,
    arm: usize,
    dims: Dims,
) -> CliResult {
    let sheet = Sheet::read(file)?;
    let recorder_only = robot.is_some() || arm != 0 || dims != Dims::Auto;
    let kind = kind(&sheet.names).ok_or_else(|| {
        CliError::input(format!(
            "{}: not a CSV the toolkit writes (columns {}): expected a prediction (t, <dim>_mean, <dim>_std), a blend, a plan (t, skill, ...), a conditioning path (t, obs_t, ...), a plan tree (node, parent, depth, skill, ...) or a robot recording (Time, ROS secs, ...)",
            file.display(),
            csv_table::fragment(&sheet.names.join(","))
        ))
    })?;
    if recorder_only && kind != Kind::Recording {
        return Err(CliError::input(format!(
            "{}: --robot, --arm and --dims are for robot recordings; this file is not one",
            file.display()
        )));
    }
    match kind {
        Kind::Recording => draw_recording(RecorderArgs {
            file,
            out,
            robot,
            arm,
            dims,
        }),
        Kind::Tree => plan::tree_of_table(&sheet, out),
        Kind::Path => tables::path(&sheet, out),
        Kind::Trajectory => tables::trajectory(&sheet, out),
    }
}
