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

    /// Writes the recording to a CSV file, atomically.
    pub fn write(&self, path: impl AsRef<Path>) -> Result<()> {
        Ok(self.table().write(path.as_ref())?)
    }
}
