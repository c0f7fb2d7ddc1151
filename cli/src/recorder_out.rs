//! `--format recorder --robot R`: writing a predicted, blended or planned
//! joint-space (or pose-space) trajectory in the robot recorder layout.

use std::path::Path;

use robots::{IkConfig, Recording, RobotKind};

use crate::error::{CliError, CliResult};

/// Output layout flags shared by `predict`, `blend` and `plan`.
#[derive(clap::Args, Debug, Clone)]
pub(crate) struct OutputFormat {
    /// Layout of --out: `csv` (this command's columns) or `recorder` (the
    /// robot recorder layout: `Time` in ms, poses by FK or joints by IK,
    /// joint columns by name).
    #[arg(long, default_value = "csv", value_parser = ["csv", "recorder"])]
    format: String,
    /// Robot for `--format recorder`: ur10, baxter-left or baxter-right. The
    /// model's value names must be that robot's joints or the seven pose
    /// columns.
    #[arg(long)]
    robot: Option<String>,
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
            CliError::input("--format recorder needs --robot ur10|baxter-left|baxter-right")
        })?;
        let kind: RobotKind = robot.parse().map_err(CliError::input)?;
        if !(self.seconds_per_phase > 0.0 && self.seconds_per_phase.is_finite()) {
            return Err(CliError::input("--seconds-per-phase must be positive"));
        }
        let d = names.len();
        let rows: Vec<Vec<f64>> = mean.chunks(d.max(1)).map(<[f64]>::to_vec).collect();
        let times: Vec<f64> = t.iter().map(|t| t * self.seconds_per_phase).collect();
        let rec =
            Recording::from_named_rows(&kind.arm(), &times, names, &rows, &IkConfig::default())
                .map_err(CliError::input)?;
        rec.write(path).map_err(CliError::failure)
    }
}
