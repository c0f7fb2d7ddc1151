//! The recorder CSV layout used on the UR10 and Baxter, and conversion of
//! recordings to and from training demos.
//!
//! Columns: `Time` (ms from the start), `ROS secs`, `ROS nsecs`, then per
//! arm the pose `________p_x________` ... `________q_w________`,
//! `gripper_position`, `gripper_force` and the joint columns by name. With
//! both Baxter arms the second arm's columns follow the first's.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use cnmp_train::{phase_of, Dataset, Demo};

use crate::arm::{Arm, Pose};
use crate::error::{Error, Result};
use crate::ik::IkConfig;
use crate::trajectory::{JointTrajectory, TrajPoint};

/// The seven pose columns, underscore-padded as the recorder writes them.
pub const POSE_COLUMNS: [&str; 7] = [
    "________p_x________",
    "________p_y________",
    "________p_z________",
    "________q_x________",
    "________q_y________",
    "________q_z________",
    "________q_w________",
];
/// The time column (ms).
pub const TIME_COLUMN: &str = "Time";
/// ROS time, whole seconds.
pub const ROS_SECS_COLUMN: &str = "ROS secs";
/// ROS time, nanoseconds within the second.
pub const ROS_NSECS_COLUMN: &str = "ROS nsecs";
/// Gripper aperture.
pub const GRIPPER_POSITION_COLUMN: &str = "gripper_position";
/// Gripper force.
pub const GRIPPER_FORCE_COLUMN: &str = "gripper_force";

/// The columns of one arm in a recording.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ArmColumns {
    /// Joint names, in column order.
    pub joint_names: Vec<String>,
    /// Whether the pose columns are present.
    pub has_pose: bool,
    /// Whether the gripper columns are present.
    pub has_gripper: bool,
}

/// One arm's values in one row.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmSample {
    /// `p_x, p_y, p_z, q_x, q_y, q_z, q_w` (NaN when the file has no pose).
    pub pose: [f64; 7],
    /// Gripper aperture (NaN when absent).
    pub gripper_position: f64,
    /// Gripper force (NaN when absent).
    pub gripper_force: f64,
    /// Joint positions (rad), in [`ArmColumns::joint_names`] order.
    pub joints: Vec<f64>,
}

/// One row of a recording.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// Time from the start (ms).
    pub time_ms: f64,
    /// ROS time, whole seconds.
    pub ros_secs: i64,
    /// ROS time, nanoseconds.
    pub ros_nsecs: i64,
    /// One entry per arm.
    pub arms: Vec<ArmSample>,
}

/// Rows of named columns, ready for a CSV writer or a plot.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Table {
    /// Column names.
    pub names: Vec<String>,
    /// Rows, each with one value per name.
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// The values of the column called `name`.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let k = self.names.iter().position(|n| n == name)?;
        Some(self.rows.iter().map(|r| r[k]).collect())
    }

    /// Writes the table as CSV (header row, then the rows; numbers in
    /// shortest round-trip form).
    pub fn write_csv<W: Write>(&self, w: W) -> std::io::Result<()> {
        let mut wr = csv::Writer::from_writer(w);
        wr.write_record(&self.names)?;
        for r in &self.rows {
            wr.write_record(r.iter().map(|v| format!("{v}")))?;
        }
        wr.flush()
    }
}

/// A recording: the columns of each arm and the rows.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Recording {
    /// Columns of each arm, in file order.
    pub arms: Vec<ArmColumns>,
    /// The rows.
    pub samples: Vec<Sample>,
}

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

fn strip(name: &str) -> &str {
    name.trim().trim_matches('_')
}

fn csv_err(path: &Path, line: usize, column: usize, reason: impl Into<String>) -> Error {
    Error::Csv {
        path: path.to_path_buf(),
        line,
        column,
        reason: reason.into(),
    }
}

#[derive(Default)]
struct ArmIdx {
    pose: Option<[usize; 7]>,
    gripper_position: Option<usize>,
    gripper_force: Option<usize>,
    joints: Vec<(String, usize)>,
}

impl ArmIdx {
    fn is_empty(&self) -> bool {
        self.pose.is_none()
            && self.gripper_position.is_none()
            && self.gripper_force.is_none()
            && self.joints.is_empty()
    }
}

impl Recording {
    /// Reads a recorder CSV file.
    pub fn read(path: impl AsRef<Path>) -> Result<Recording> {
        let path = path.as_ref();
        let f = std::fs::File::open(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Recording::from_reader(f, path)
    }

    /// Reads the recorder layout from `r`; `path` names it in errors.
    pub fn from_reader<R: Read>(r: R, path: impl AsRef<Path>) -> Result<Recording> {
        let path = path.as_ref();
        let mut rd = csv::ReaderBuilder::new()
            .has_headers(true)
            .trim(csv::Trim::All)
            .from_reader(r);
        let header = rd
            .headers()
            .map_err(|e| csv_err(path, 1, 0, e.to_string()))?
            .clone();
        let mut time = None;
        let (mut secs, mut nsecs) = (None, None);
        let mut arms: Vec<ArmIdx> = vec![ArmIdx::default()];
        let mut k = 0;
        let names: Vec<&str> = header.iter().collect();
        while k < names.len() {
            let raw = names[k];
            let s = strip(raw);
            let cur = arms.len() - 1;
            match s {
                "Time" | "time" | "t" if time.is_none() => time = Some(k),
                "ROS secs" => secs = Some(k),
                "ROS nsecs" => nsecs = Some(k),
                "p_x" => {
                    if !arms[cur].is_empty() {
                        arms.push(ArmIdx::default());
                    }
                    let want = ["p_x", "p_y", "p_z", "q_x", "q_y", "q_z", "q_w"];
                    let mut idx = [0; 7];
                    for (i, w) in want.iter().enumerate() {
                        match names.get(k + i) {
                            Some(n) if strip(n) == *w => idx[i] = k + i,
                            _ => {
                                return Err(csv_err(
                                    path,
                                    1,
                                    k + i + 1,
                                    format!("pose columns must be p_x, p_y, p_z, q_x, q_y, q_z, q_w in order; expected `{w}`"),
                                ))
                            }
                        }
                    }
                    let last = arms.len() - 1;
                    arms[last].pose = Some(idx);
                    k += 7;
                    continue;
                }
                "gripper_position" => {
                    if arms[cur].gripper_position.is_some() || !arms[cur].joints.is_empty() {
                        arms.push(ArmIdx::default());
                    }
                    let last = arms.len() - 1;
                    arms[last].gripper_position = Some(k);
                }
                "gripper_force" => {
                    if arms[cur].gripper_force.is_some() || !arms[cur].joints.is_empty() {
                        arms.push(ArmIdx::default());
                    }
                    let last = arms.len() - 1;
                    arms[last].gripper_force = Some(k);
                }
                "" => return Err(csv_err(path, 1, k + 1, "empty column name")),
                _ => arms[cur].joints.push((raw.trim().to_string(), k)),
            }
            k += 1;
        }
        let Some(time) = time else {
            return Err(csv_err(path, 1, 0, "no `Time` column"));
        };
        if arms.iter().all(|a| a.joints.is_empty() && a.pose.is_none()) {
            return Err(csv_err(path, 1, 0, "no joint or pose column"));
        }
        let mut samples = Vec::new();
        for (row, rec) in rd.records().enumerate() {
            let line = row + 2;
            let rec = rec.map_err(|e| csv_err(path, line, 0, e.to_string()))?;
            if rec.len() != names.len() {
                return Err(csv_err(
                    path,
                    line,
                    rec.len().min(names.len()) + 1,
                    format!("{} fields, the header has {}", rec.len(), names.len()),
                ));
            }
            let num = |c: usize| -> Result<f64> {
                let s = &rec[c];
                s.parse::<f64>().map_err(|_| {
                    csv_err(
                        path,
                        line,
                        c + 1,
                        format!("`{s}` is not a number (column `{}`)", names[c]),
                    )
                })
            };
            let int = |c: Option<usize>| -> Result<i64> {
                match c {
                    None => Ok(0),
                    Some(c) => {
                        let s = &rec[c];
                        s.parse::<i64>()
                            .or_else(|_| s.parse::<f64>().map(|v| v as i64))
                            .map_err(|_| {
                                csv_err(
                                    path,
                                    line,
                                    c + 1,
                                    format!("`{s}` is not an integer (column `{}`)", names[c]),
                                )
                            })
                    }
                }
            };
            let opt = |c: Option<usize>| -> Result<f64> { c.map_or(Ok(f64::NAN), num) };
            let mut arm_samples = Vec::with_capacity(arms.len());
            for a in &arms {
                let mut pose = [f64::NAN; 7];
                if let Some(idx) = a.pose {
                    for (p, c) in pose.iter_mut().zip(idx) {
                        *p = num(c)?;
                    }
                }
                arm_samples.push(ArmSample {
                    pose,
                    gripper_position: opt(a.gripper_position)?,
                    gripper_force: opt(a.gripper_force)?,
                    joints: a
                        .joints
                        .iter()
                        .map(|(_, c)| num(*c))
                        .collect::<Result<_>>()?,
                });
            }
            samples.push(Sample {
                time_ms: num(time)?,
                ros_secs: int(secs)?,
                ros_nsecs: int(nsecs)?,
                arms: arm_samples,
            });
        }
        let arms = arms
            .into_iter()
            .map(|a| ArmColumns {
                joint_names: a.joints.into_iter().map(|(n, _)| n).collect(),
                has_pose: a.pose.is_some(),
                has_gripper: a.gripper_position.is_some() || a.gripper_force.is_some(),
            })
            .collect();
        Ok(Recording { arms, samples })
    }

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

    fn arm_columns(&self, arm: usize) -> Result<&ArmColumns> {
        self.arms.get(arm).ok_or_else(|| Error::InvalidSetting {
            name: "arm",
            reason: format!(
                "recording has {} arm(s), asked for arm {arm}",
                self.arms.len()
            ),
        })
    }

    /// The joint trajectory of arm `arm` (time in s from the first row,
    /// gripper from `gripper_position` when present). A file with
    /// `gripper_force` but no `gripper_position` (every position NaN) has no
    /// gripper trajectory, rather than a NaN one.
    pub fn joint_trajectory(&self, arm: usize) -> Result<JointTrajectory> {
        let cols = self.arm_columns(arm)?;
        let has_position = cols.has_gripper
            && self
                .samples
                .iter()
                .any(|s| !s.arms[arm].gripper_position.is_nan());
        let t0 = self.samples.first().map_or(0.0, |s| s.time_ms);
        let points = self
            .samples
            .iter()
            .map(|s| TrajPoint {
                time: (s.time_ms - t0) / 1000.0,
                positions: s.arms[arm].joints.clone(),
                gripper: has_position.then_some(s.arms[arm].gripper_position),
            })
            .collect();
        Ok(JointTrajectory {
            joint_names: cols.joint_names.clone(),
            points,
        })
    }

    /// The poses of arm `arm`, one per row.
    pub fn poses(&self, arm: usize) -> Result<Vec<Pose>> {
        let cols = self.arm_columns(arm)?;
        if !cols.has_pose {
            return Err(Error::InvalidTrajectory {
                reason: format!("arm {arm} has no pose columns"),
            });
        }
        Ok(self
            .samples
            .iter()
            .map(|s| Pose::from_array(s.arms[arm].pose))
            .collect())
    }

    /// A recording of one arm executing `traj`: pose columns from FK, the
    /// gripper from the points (0 when absent), force 0, ROS time from 0.
    pub fn from_trajectory(arm: &Arm, traj: &JointTrajectory) -> Result<Recording> {
        Recording::from_trajectories(&[(arm, traj)])
    }

    /// A recording of several arms (both Baxter arms) executing
    /// trajectories with the same times.
    pub fn from_trajectories(arms: &[(&Arm, &JointTrajectory)]) -> Result<Recording> {
        let Some((_, first)) = arms.first() else {
            return Err(Error::InvalidTrajectory {
                reason: "no arm".into(),
            });
        };
        let n = first.points.len();
        let mut cols = Vec::new();
        for (arm, tr) in arms {
            if tr.points.len() != n
                || tr
                    .points
                    .iter()
                    .zip(&first.points)
                    .any(|(a, b)| a.time != b.time)
            {
                return Err(Error::InvalidTrajectory {
                    reason: "the arms' trajectories have different times".into(),
                });
            }
            cols.push(ArmColumns {
                joint_names: arm.joint_names().to_vec(),
                has_pose: true,
                has_gripper: true,
            });
        }
        let t0 = first.points.first().map_or(0.0, |p| p.time);
        let mut samples = Vec::with_capacity(n);
        for i in 0..n {
            let t = first.points[i].time - t0;
            let mut arm_samples = Vec::with_capacity(arms.len());
            for (arm, tr) in arms {
                let p = &tr.points[i];
                let pose = arm.fk(&p.positions)?;
                arm_samples.push(ArmSample {
                    pose: pose.to_array(),
                    gripper_position: p.gripper.unwrap_or(0.0),
                    gripper_force: 0.0,
                    joints: p.positions.clone(),
                });
            }
            let ns = (t * 1e9).round() as i64;
            samples.push(Sample {
                time_ms: t * 1000.0,
                ros_secs: ns.div_euclid(1_000_000_000),
                ros_nsecs: ns.rem_euclid(1_000_000_000),
                arms: arm_samples,
            });
        }
        Ok(Recording {
            arms: cols,
            samples,
        })
    }

    /// The index of the recording's arm whose joint columns are those of
    /// `arm`, if any.
    pub fn find_arm(&self, arm: &Arm) -> Option<usize> {
        self.arms
            .iter()
            .position(|c| c.joint_names == arm.joint_names())
    }

    /// Fills the pose columns of arm `index` from its joints by FK with the
    /// model `arm` (whose joints the columns must be).
    pub fn compute_arm_poses(&mut self, index: usize, arm: &Arm) -> Result<()> {
        let cols = self.arm_columns(index)?;
        if cols.joint_names != arm.joint_names() {
            return Err(Error::InvalidTrajectory {
                reason: format!(
                    "arm {index} has joints [{}], not those of {} [{}]",
                    cols.joint_names.join(", "),
                    arm.kind(),
                    arm.joint_names().join(", ")
                ),
            });
        }
        for (row, s) in self.samples.iter_mut().enumerate() {
            let q = &s.arms[index].joints;
            if q.iter().any(|v| !v.is_finite()) {
                return Err(Error::InvalidTrajectory {
                    reason: format!("row {} of arm {index}: joint value not finite", row + 1),
                });
            }
            s.arms[index].pose = arm.fk(q)?.to_array();
        }
        self.arms[index].has_pose = true;
        Ok(())
    }

    /// Fills the joint columns of arm `index` from its pose columns by IK
    /// with the model `arm`, the first row seeded from `seed`, each later
    /// row from the previous solution. The joint columns become `arm`'s.
    pub fn compute_arm_joints(
        &mut self,
        index: usize,
        arm: &Arm,
        seed: &[f64],
        settings: &IkConfig,
    ) -> Result<()> {
        let poses = self.poses(index)?;
        let qs = arm.ik_path(&poses, seed, settings)?;
        for (s, q) in self.samples.iter_mut().zip(qs) {
            s.arms[index].joints = q;
        }
        self.arms[index].joint_names = arm.joint_names().to_vec();
        Ok(())
    }

    /// Fills the pose columns of every arm from its joints by FK (`arms`:
    /// the model of each arm, in order).
    pub fn compute_poses(&mut self, arms: &[&Arm]) -> Result<()> {
        self.check_models(arms)?;
        for s in &mut self.samples {
            for (v, arm) in s.arms.iter_mut().zip(arms) {
                v.pose = arm.fk(&v.joints)?.to_array();
            }
        }
        for c in &mut self.arms {
            c.has_pose = true;
        }
        Ok(())
    }

    /// Fills the joint columns of every arm from its pose columns by IK,
    /// each row seeded from the previous one (the first from the arm's home).
    pub fn compute_joints(&mut self, arms: &[&Arm], settings: &IkConfig) -> Result<()> {
        if arms.len() != self.arms.len() {
            return Err(Error::DimensionMismatch {
                expected: self.arms.len(),
                found: arms.len(),
                what: "arm models for the recording's arms",
            });
        }
        for (k, arm) in arms.iter().enumerate() {
            let poses = self.poses(k)?;
            let qs = arm.ik_path(&poses, arm.home(), settings)?;
            for (s, q) in self.samples.iter_mut().zip(qs) {
                s.arms[k].joints = q;
            }
            self.arms[k].joint_names = arm.joint_names().to_vec();
        }
        Ok(())
    }

    fn check_models(&self, arms: &[&Arm]) -> Result<()> {
        if arms.len() != self.arms.len() {
            return Err(Error::DimensionMismatch {
                expected: self.arms.len(),
                found: arms.len(),
                what: "arm models for the recording's arms",
            });
        }
        for (c, a) in self.arms.iter().zip(arms) {
            if c.joint_names != a.joint_names() {
                return Err(Error::InvalidTrajectory {
                    reason: format!(
                        "joints [{}] are not those of {} [{}]",
                        c.joint_names.join(", "),
                        a.kind(),
                        a.joint_names().join(", ")
                    ),
                });
            }
        }
        Ok(())
    }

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
