//! Reading the recorder CSV: line-accurate, with the layout's columns.

use std::io::Read;
use std::path::Path;

use super::*;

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
}
