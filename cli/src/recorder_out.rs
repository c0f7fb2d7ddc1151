//! `--format recorder --robot R`: writing a predicted, blended or planned
//! joint-space (or pose-space) trajectory in the robot recorder layout.

use std::path::Path;

use robots::{IkConfig, Recording};

use crate::error::{CliError, CliResult};

/// Output layout flags shared by `predict`, `blend` and `plan`.
#[derive(clap::Args, Debug, Clone)]
pub(crate) struct OutputFormat {
    /// Layout of --out: `csv` (this command's columns) or `recorder` (the
    /// robot recorder layout: `Time` in ms, poses by FK or joints by IK,
    /// joint columns by name).
    #[arg(long, default_value = "csv", value_parser = ["csv", "recorder"])]
    format: String,
    /// Robot for `--format recorder`: ur10, baxter-left, baxter-right or a
    /// URDF file. The model's value names must be that robot's joints or
    /// the seven pose columns.
    #[arg(long)]
    robot: Option<String>,
    /// URDF robot of `--format recorder`: the chain's base link (default:
    /// the root).
    #[arg(long, requires = "robot")]
    base: Option<String>,
    /// URDF robot of `--format recorder`: the chain's tip link (default:
    /// the leaf reached through the most movable joints).
    #[arg(long, requires = "robot")]
    tip: Option<String>,
    /// Seconds per unit of phase in `--format recorder`.
    #[arg(long, default_value_t = 10.0)]
    seconds_per_phase: f64,
}

impl OutputFormat {
    /// Whether the recorder layout was asked for.
    pub(crate) fn is_recorder(&self) -> bool {
        self.format == "recorder"
    }

    /// Writes phases `t` and row-major `mean` (`names.len()` values per row)
    /// in the recorder layout of the chosen robot.
    pub(crate) fn write_recorder(
        &self,
        path: &Path,
        t: &[f64],
        names: &[String],
        mean: &[f64],
    ) -> CliResult {
        let robot = self.robot.as_deref().ok_or_else(|| {
            CliError::input(
                "--format recorder needs --robot ur10|baxter-left|baxter-right|FILE.urdf",
            )
        })?;
        let arm = crate::robot::load_arm(robot, self.base.as_deref(), self.tip.as_deref(), None)?;
        robots::check_duration(self.seconds_per_phase)
            .map_err(|reason| CliError::input(format!("--seconds-per-phase: {reason}")))?;
        let d = names.len();
        // A row at the time of the one before it (the junction of two
        // planned skills: one ends where the next starts) is written once,
        // as the end of the earlier part: the recorder layout has one
        // state per time, as the safety check demands.
        let (mut rows, mut times): (Vec<Vec<f64>>, Vec<f64>) = (Vec::new(), Vec::new());
        for (row, t) in mean.chunks(d.max(1)).zip(t) {
            if times
                .last()
                .is_some_and(|last| *t * self.seconds_per_phase <= *last)
            {
                continue;
            }
            rows.push(row.to_vec());
            times.push(t * self.seconds_per_phase);
        }
        let rec = Recording::from_named_rows(&arm, &times, names, &rows, &IkConfig::default())
            .map_err(CliError::input)?;
        rec.write(path).map_err(CliError::failure)
    }
}
