//! Reading the recorder CSV: the layout's columns, by the rules of
//! `csv-table` (lines counted as in the file, every cell a finite number).

use std::io::Read;
use std::path::Path;

use csv_table::{CsvText, Header, Row};

use super::*;

impl Recording {
    /// Reads a recorder CSV file.
    pub fn read(path: impl AsRef<Path>) -> Result<Recording> {
        Recording::from_text(&CsvText::read(path)?)
    }

    /// Reads the recorder layout from `r`; `path` names it in errors.
    pub fn from_reader<R: Read>(r: R, path: impl AsRef<Path>) -> Result<Recording> {
        let path = path.as_ref();
        let mut bytes = Vec::new();
        let io = |source| Error::Io {
            path: path.to_path_buf(),
            source,
        };
        let cap = cnmp_core::MAX_DATA_BYTES;
        r.take(cap + 1).read_to_end(&mut bytes).map_err(io)?;
        if bytes.len() as u64 > cap {
            return Err(io(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!("larger than the {} GiB read for a recording", cap >> 30),
            )));
        }
        Recording::from_text(&CsvText::from_bytes(bytes, path))
    }

    fn from_text(text: &CsvText) -> Result<Recording> {
        let mut records = text.records();
        let header = records.header()?;
        let columns = Columns::of(text, &header)?;
        let (mut samples, mut lines) = (Vec::new(), Vec::new());
        while let Some(row) = records.next_row()? {
            row.check_len(&header)?;
            samples.push(columns.sample(&row, &header)?);
            lines.push(row.line());
        }
        let arms = columns
            .arms
            .into_iter()
            .map(|a| ArmColumns {
                joint_names: a.joints.into_iter().map(|(n, _)| n).collect(),
                has_pose: a.pose.is_some(),
                has_gripper: a.gripper_position.is_some() || a.gripper_force.is_some(),
            })
            .collect();
        Ok(Recording {
            arms,
            samples,
            lines,
        })
    }
}

/// Where the layout's columns stand in a header.
struct Columns {
    time: usize,
    secs: Option<usize>,
    nsecs: Option<usize>,
    arms: Vec<ArmIdx>,
}

impl Columns {
    fn of(text: &CsvText, header: &Header) -> Result<Columns> {
        let line = header.line;
        let mut time = None;
        let (mut secs, mut nsecs) = (None, None);
        let mut arms: Vec<ArmIdx> = vec![ArmIdx::default()];
        let mut k = 0;
        let names = &header.names;
        while k < names.len() {
            let raw = names[k].as_str();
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
                                return Err(text
                                    .error(
                                        line,
                                        k + i + 1,
                                        format!("pose columns must be p_x, p_y, p_z, q_x, q_y, q_z, q_w in order; expected `{w}`"),
                                    )
                                    .into())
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
                "" => return Err(text.error(line, k + 1, "empty column name").into()),
                _ => arms[cur].joints.push((raw.to_string(), k)),
            }
            k += 1;
        }
        let Some(time) = time else {
            return Err(text.error(line, 0, "no `Time` column").into());
        };
        if arms.iter().all(|a| a.joints.is_empty() && a.pose.is_none()) {
            return Err(text.error(line, 0, "no joint or pose column").into());
        }
        Ok(Columns {
            time,
            secs,
            nsecs,
            arms,
        })
    }

    fn sample(&self, row: &Row<'_>, header: &Header) -> Result<Sample> {
        let num = |c: usize| -> Result<f64> { Ok(row.number(c, header)?) };
        // ROS time: an integer, or a number written with a fraction.
        let int = |c: Option<usize>| -> Result<i64> {
            match c {
                None => Ok(0),
                Some(c) => match row.text(c).parse::<i64>() {
                    Ok(v) => Ok(v),
                    Err(_) => Ok(num(c)? as i64),
                },
            }
        };
        let opt = |c: Option<usize>| -> Result<f64> { c.map_or(Ok(f64::NAN), num) };
        let mut arms = Vec::with_capacity(self.arms.len());
        for a in &self.arms {
            let mut pose = [f64::NAN; 7];
            if let Some(idx) = a.pose {
                for (p, c) in pose.iter_mut().zip(idx) {
                    *p = num(c)?;
                }
            }
            arms.push(ArmSample {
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
        Ok(Sample {
            time_ms: num(self.time)?,
            ros_secs: int(self.secs)?,
            ros_nsecs: int(self.nsecs)?,
            arms,
        })
    }
}
