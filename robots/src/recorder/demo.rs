//! Recordings as training demonstrations and back.

use cnmp_train::{phase_of, Dataset, Demo};

use super::*;

/// Which values a demo is made of.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Space {
    /// Joint positions.
    Joint,
    /// End-effector pose (the seven pose columns).
    Cartesian,
}

/// How to turn recordings into demos.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DemoSpec {
    /// Joint or Cartesian values.
    pub space: Space,
    /// Which arm of the recording (0 = the first).
    pub arm: usize,
    /// Append `gripper_position` as a last value dimension.
    pub gripper: bool,
}

impl Default for DemoSpec {
    fn default() -> Self {
        DemoSpec {
            space: Space::Joint,
            arm: 0,
            gripper: false,
        }
    }
}

impl Recording {
    /// The names of the value dimensions of a demo made with `spec`.
    pub fn value_names(&self, spec: &DemoSpec) -> Result<Vec<String>> {
        let cols = self.arm_columns(spec.arm)?;
        let mut names: Vec<String> = match spec.space {
            Space::Joint => cols.joint_names.clone(),
            Space::Cartesian => {
                if !cols.has_pose {
                    return Err(Error::InvalidTrajectory {
                        reason: format!("arm {} has no pose columns", spec.arm),
                    });
                }
                POSE_COLUMNS.iter().map(|s| s.to_string()).collect()
            }
        };
        if spec.gripper {
            if !cols.has_gripper {
                return Err(Error::InvalidTrajectory {
                    reason: format!("arm {} has no gripper columns", spec.arm),
                });
            }
            names.push(GRIPPER_POSITION_COLUMN.into());
        }
        Ok(names)
    }

    /// A training demo from this recording: phase from `Time`, values as
    /// `spec` says, no task parameters (set `tp`/`skill` on the result).
    pub fn to_demo(&self, spec: &DemoSpec, name: impl Into<String>) -> Result<Demo> {
        let _ = self.value_names(spec)?;
        let times: Vec<f64> = self.samples.iter().map(|s| s.time_ms).collect();
        let phase = phase_of(&times)?;
        let mut values = Vec::new();
        for s in &self.samples {
            let a = &s.arms[spec.arm];
            match spec.space {
                Space::Joint => values.extend_from_slice(&a.joints),
                Space::Cartesian => values.extend_from_slice(&a.pose),
            }
            if spec.gripper {
                values.push(a.gripper_position);
            }
        }
        Ok(Demo {
            name: name.into(),
            phase,
            values,
            tp: Vec::new(),
            skill: None,
            validation: false,
        })
    }

    /// A dataset from recordings with their task parameters: every
    /// recording must have the same value names under `spec`.
    pub fn to_dataset(
        recordings: &[(PathBuf, Recording, Vec<f64>)],
        spec: &DemoSpec,
        tp_names: Vec<String>,
    ) -> Result<Dataset> {
        let mut ds = Dataset {
            value_names: Vec::new(),
            tp_names,
            demos: Vec::new(),
            ..Default::default()
        };
        for (i, (path, rec, tp)) in recordings.iter().enumerate() {
            let names = rec.value_names(spec)?;
            if i == 0 {
                ds.value_names = names;
            } else if names != ds.value_names {
                return Err(Error::InvalidTrajectory {
                    reason: format!(
                        "{}: columns [{}] differ from the first recording's [{}]",
                        path.display(),
                        names.join(", "),
                        ds.value_names.join(", ")
                    ),
                });
            }
            if tp.len() != ds.tp_names.len() {
                return Err(Error::DimensionMismatch {
                    expected: ds.tp_names.len(),
                    found: tp.len(),
                    what: "task parameters of a recording",
                });
            }
            let mut d = rec.to_demo(spec, path.display().to_string())?;
            d.tp.clone_from(tp);
            ds.demos.push(d);
        }
        ds.check()?;
        Ok(ds)
    }

    /// A recording of `arm` from rows of named columns at `times_s` (s):
    /// the columns are `arm`'s joints (poses by FK) or the seven pose
    /// columns (joints by IK from home), optionally `gripper_position`;
    /// `<name>_mean` columns of a `cnmp predict` output count as `<name>`.
    /// This is what a command writing `--format recorder` needs.
    pub fn from_named_rows(
        arm: &Arm,
        times_s: &[f64],
        names: &[String],
        rows: &[Vec<f64>],
        ik: &IkConfig,
    ) -> Result<Recording> {
        if times_s.len() != rows.len() {
            return Err(Error::DimensionMismatch {
                expected: times_s.len(),
                found: rows.len(),
                what: "rows (one per time)",
            });
        }
        if let Some(r) = rows.iter().find(|r| r.len() != names.len()) {
            return Err(Error::DimensionMismatch {
                expected: names.len(),
                found: r.len(),
                what: "values in a row (one per name)",
            });
        }
        let phase = phase_of(times_s)?;
        let demo = Demo {
            name: String::new(),
            phase,
            values: rows.concat(),
            tp: Vec::new(),
            skill: None,
            validation: false,
        };
        let span = times_s[times_s.len() - 1] - times_s[0];
        Recording::from_demo(arm, &demo, names, span, ik)
    }

    /// A recording of `arm` from a demo (or a prediction) whose values are
    /// named `value_names`: joint names (pose by FK) or the seven pose
    /// columns (joints by IK seeded from home), optionally with
    /// `gripper_position`. Phase is stretched to `duration_s` seconds.
    pub fn from_demo(
        arm: &Arm,
        demo: &Demo,
        value_names: &[String],
        duration_s: f64,
        ik: &IkConfig,
    ) -> Result<Recording> {
        if !(duration_s > 0.0 && duration_s.is_finite()) {
            return Err(Error::InvalidSetting {
                name: "duration",
                reason: format!("must be positive, got {duration_s}"),
            });
        }
        let d = value_names.len();
        if demo.values.len() != demo.len() * d {
            return Err(Error::DimensionMismatch {
                expected: demo.len() * d,
                found: demo.values.len(),
                what: "demo values (rows x named dimensions)",
            });
        }
        // A name matches itself, its padded or unpadded form, or the
        // `<name>_mean` column of a `cnmp predict` output.
        let find = |n: &str| {
            value_names.iter().position(|v| {
                v == n
                    || strip(v) == strip(n)
                    || v.strip_suffix("_mean")
                        .is_some_and(|m| strip(m) == strip(n))
            })
        };
        let gripper = find(GRIPPER_POSITION_COLUMN);
        let joint_idx: Option<Vec<usize>> = arm.joint_names().iter().map(|n| find(n)).collect();
        let pose_idx: Option<Vec<usize>> = POSE_COLUMNS.iter().map(|n| find(n)).collect();
        let times: Vec<f64> = demo.phase.iter().map(|p| p * duration_s).collect();
        let positions: Vec<Vec<f64>> = if let Some(idx) = joint_idx {
            (0..demo.len())
                .map(|i| idx.iter().map(|&k| demo.row(i)[k]).collect())
                .collect()
        } else if let Some(idx) = pose_idx {
            let poses: Vec<Pose> = (0..demo.len())
                .map(|i| {
                    let r = demo.row(i);
                    Pose::from_array([
                        r[idx[0]], r[idx[1]], r[idx[2]], r[idx[3]], r[idx[4]], r[idx[5]], r[idx[6]],
                    ])
                })
                .collect();
            arm.ik_path(&poses, arm.home(), ik)?
        } else {
            return Err(Error::InvalidTrajectory {
                reason: format!(
                    "values [{}] are neither the joints of {} nor the seven pose columns",
                    value_names.join(", "),
                    arm.kind()
                ),
            });
        };
        let mut traj = JointTrajectory::new(arm.joint_names().to_vec(), &times, positions)?;
        if let Some(g) = gripper {
            for (i, p) in traj.points.iter_mut().enumerate() {
                p.gripper = Some(demo.row(i)[g]);
            }
        }
        Recording::from_trajectory(arm, &traj)
    }
}
