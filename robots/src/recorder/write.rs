//! Writing the recorder CSV, atomically, with the one table writer of
//! `csv-table`.

use std::io::Write;
use std::path::Path;

use super::*;

impl Recording {
    /// The recording as rows of named columns, in the recorder layout.
    pub fn table(&self) -> Table {
        let mut names: Vec<String> = vec![
            TIME_COLUMN.into(),
            ROS_SECS_COLUMN.into(),
            ROS_NSECS_COLUMN.into(),
        ];
        for a in &self.arms {
            if a.has_pose {
                names.extend(POSE_COLUMNS.iter().map(|s| s.to_string()));
            }
            if a.has_gripper {
                names.push(GRIPPER_POSITION_COLUMN.into());
                names.push(GRIPPER_FORCE_COLUMN.into());
            }
            names.extend(a.joint_names.iter().cloned());
        }
        let rows = self
            .samples
            .iter()
            .map(|s| {
                let mut r = vec![s.time_ms, s.ros_secs as f64, s.ros_nsecs as f64];
                for (a, v) in self.arms.iter().zip(&s.arms) {
                    if a.has_pose {
                        r.extend_from_slice(&v.pose);
                    }
                    if a.has_gripper {
                        r.push(v.gripper_position);
                        r.push(v.gripper_force);
                    }
                    r.extend_from_slice(&v.joints);
                }
                r
            })
            .collect();
        Table { names, rows }
    }

    /// Writes the recording as CSV to `w` (ROS time as integers: an
    /// integral `f64` prints without a fraction).
    pub fn to_writer<W: Write>(&self, w: W) -> std::io::Result<()> {
        self.table().write_csv(w)
    }

    /// Writes the recording to a CSV file, atomically, after
    /// [`Recording::check_times`]: a file this writes is one the toolkit's
    /// own reader and safety check accept in time.
    pub fn write(&self, path: impl AsRef<Path>) -> Result<()> {
        self.check_times()?;
        Ok(self.table().write(path.as_ref())?)
    }

    /// Refuses a recording whose times are not finite or do not increase
    /// from row to row (what the safety check refuses in a file), naming
    /// the row's line as it would be written.
    pub fn check_times(&self) -> Result<()> {
        let mut previous: Option<f64> = None;
        for (i, s) in self.samples.iter().enumerate() {
            let t = s.time_ms;
            let fault = if !t.is_finite() {
                Some(format!("time {t} ms is not finite"))
            } else {
                previous
                    .filter(|p| t <= *p)
                    .map(|p| format!("time {t} ms is not after the previous row's {p} ms"))
            };
            if let Some(reason) = fault {
                return Err(Error::InvalidTrajectory {
                    reason: format!("row at line {}: {reason}", self.line(i)),
                });
            }
            previous = Some(t);
        }
        Ok(())
    }
}
