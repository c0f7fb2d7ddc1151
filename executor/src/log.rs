//! What a run commanded and measured, tick by tick.

use std::path::Path;

use csv_table::Table;

use crate::error::Result;

/// The log of a run: per tick, the time, the phase, the setpoint due at
/// that time (sent the tick before), the measured joint state, the tracking
/// error (the largest joint distance between the two) and whether the arm
/// was falling behind (the phase creeping).
///
/// Row 0 is the start (the setpoint is the measured start). Its CSV form
/// ([`ExecLog::table`]) has the columns `time` (s), `phase`, the joints by
/// name (measured, the recorder's column names), the same names with `_cmd`
/// (the setpoints), `tracking_error` (rad) and `behind` (0 or 1).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ExecLog {
    names: Vec<String>,
    time: Vec<f64>,
    phase: Vec<f64>,
    command: Vec<f64>,
    measured: Vec<f64>,
    error: Vec<f64>,
    behind: Vec<bool>,
}

impl ExecLog {
    /// An empty log of joints `names`, with room for `rows`.
    pub(crate) fn new(names: Vec<String>, rows: usize) -> ExecLog {
        let n = names.len();
        ExecLog {
            names,
            time: Vec::with_capacity(rows),
            phase: Vec::with_capacity(rows),
            command: Vec::with_capacity(rows * n),
            measured: Vec::with_capacity(rows * n),
            error: Vec::with_capacity(rows),
            behind: Vec::with_capacity(rows),
        }
    }

    pub(crate) fn push(
        &mut self,
        time: f64,
        phase: f64,
        command: &[f64],
        measured: &[f64],
        behind: bool,
    ) {
        let error = command
            .iter()
            .zip(measured)
            .map(|(c, m)| (c - m).abs())
            .fold(0.0, f64::max);
        self.time.push(time);
        self.phase.push(phase);
        self.command.extend_from_slice(command);
        self.measured.extend_from_slice(measured);
        self.error.push(error);
        self.behind.push(behind);
    }

    /// The joint names.
    pub fn joint_names(&self) -> &[String] {
        &self.names
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// Whether there is no row.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// Time of row `i` (s).
    pub fn time(&self, i: usize) -> f64 {
        self.time[i]
    }

    /// Phase of row `i`.
    pub fn phase(&self, i: usize) -> f64 {
        self.phase[i]
    }

    /// The setpoint due at row `i`'s time.
    pub fn command(&self, i: usize) -> &[f64] {
        let n = self.names.len();
        &self.command[i * n..(i + 1) * n]
    }

    /// The measured joint state of row `i` (the last one read when none
    /// arrived at that tick).
    pub fn measured(&self, i: usize) -> &[f64] {
        let n = self.names.len();
        &self.measured[i * n..(i + 1) * n]
    }

    /// The tracking error of row `i`: the largest joint distance between
    /// the setpoint and the measured state (rad).
    pub fn tracking_error(&self, i: usize) -> f64 {
        self.error[i]
    }

    /// Rows at which the arm was falling behind.
    pub fn behind_count(&self) -> usize {
        self.behind.iter().filter(|b| **b).count()
    }

    /// Whether the arm was falling behind at row `i`.
    pub fn behind(&self, i: usize) -> bool {
        self.behind[i]
    }

    /// The log as a table (the columns of [`ExecLog`]).
    pub fn table(&self) -> Table {
        let mut names = vec!["time".to_string(), "phase".to_string()];
        names.extend(self.names.iter().cloned());
        names.extend(self.names.iter().map(|n| format!("{n}_cmd")));
        names.push("tracking_error".into());
        names.push("behind".into());
        let mut table = Table::new(names);
        for i in 0..self.len() {
            let mut row = vec![self.time[i], self.phase[i]];
            row.extend_from_slice(self.measured(i));
            row.extend_from_slice(self.command(i));
            row.push(self.error[i]);
            row.push(if self.behind[i] { 1.0 } else { 0.0 });
            table.push(row);
        }
        table
    }

    /// Writes [`ExecLog::table`] as a CSV file (atomically).
    pub fn write(&self, path: &Path) -> Result<()> {
        Ok(self.table().write(path)?)
    }
}
