//! Writing the recorder CSV, atomically.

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

    /// Writes the recording as CSV to `w` (ROS time as integers).
    pub fn to_writer<W: Write>(&self, w: W) -> std::io::Result<()> {
        let t = self.table();
        let mut wr = csv::Writer::from_writer(w);
        wr.write_record(&t.names)?;
        for r in &t.rows {
            wr.write_record(r.iter().enumerate().map(|(i, v)| {
                if i == 1 || i == 2 {
                    format!("{}", *v as i64)
                } else {
                    format!("{v}")
                }
            }))?;
        }
        wr.flush()
    }

    /// Writes the recording to a CSV file.
    pub fn write(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let io = |source| Error::Io {
            path: path.to_path_buf(),
            source,
        };
        let mut bytes = Vec::new();
        self.to_writer(&mut bytes).map_err(io)?;
        cnmp_core::write_atomic(path, &bytes).map_err(|e| Error::Train(cnmp_train::Error::Core(e)))
    }
}
