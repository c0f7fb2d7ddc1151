//! Orientation groups of a dataset: four value dimensions that form one
//! unit quaternion, normalised, made sign-continuous within each demo and
//! put in one hemisphere across demos; their references and the pose
//! distance weight a model records; the dataset in the network's chart.

use cnmp_core::{make_continuous, markley_mean, Chart, OrientationGroup, Quat};

use crate::dataset::{Dataset, Demo};
use crate::error::{Error, Result};

/// How many points the reference path of an orientation group has
/// ([`Dataset::orientation_groups`]): one every 0.02 of phase, so that
/// between two points a skill turns the tool by a fiftieth of its motion.
pub const REFERENCE_PATH_POINTS: usize = 51;

/// How much faster (rad between two points of the path) than the fastest
/// demo the mean orientation may turn before the path is dropped for the
/// fixed reference ([`Dataset::orientation_groups`]).
const REFERENCE_PATH_SLACK: f64 = 0.01;

/// The quaternion columns of the robot recorder layout, by bare name
/// (the files pad them with underscores, `________q_x________`): one
/// orientation group when a dataset has all four and says nothing else.
pub const RECORDER_ORIENTATION: [&str; 4] = ["q_x", "q_y", "q_z", "q_w"];

/// The recorder layout's orientation group among `names` (matched by
/// bare name, underscores trimmed), if all four columns are there.
pub fn recorder_orientation(names: &[String]) -> Option<[usize; 4]> {
    let find = |bare: &str| names.iter().position(|n| n.trim_matches('_') == bare);
    Some([
        find(RECORDER_ORIENTATION[0])?,
        find(RECORDER_ORIENTATION[1])?,
        find(RECORDER_ORIENTATION[2])?,
        find(RECORDER_ORIENTATION[3])?,
    ])
}

impl Dataset {
    /// The value dimensions of each group of names `[x, y, z, w]`, matched
    /// exactly or by bare name (an underscore-padded column
    /// `________q_x________` matches `q_x`).
    pub fn orientation_columns(&self, groups: &[[String; 4]]) -> Result<Vec<[usize; 4]>> {
        groups
            .iter()
            .map(|g| {
                let mut out = [0; 4];
                for (k, name) in g.iter().enumerate() {
                    let found = self.value_names.iter().position(|n| n == name).or_else(|| {
                        self.value_names
                            .iter()
                            .position(|n| n.starts_with('_') && n.trim_matches('_') == name)
                    });
                    out[k] = found.ok_or_else(|| {
                        Error::Dataset(format!(
                            "orientation `{name}` is not a value column (values: {})",
                            self.value_names.join(", ")
                        ))
                    })?;
                }
                Ok(out)
            })
            .collect()
    }

    /// Makes `groups` (each the value dimensions of `x`, `y`, `z`, `w`) the
    /// orientation groups: every row's quaternion is normalised (a norm
    /// far from 1, or 0, is an error naming the demo, row and column:
    /// [`cnmp_core::QUAT_NORM_TOLERANCE`]), each demo is made
    /// sign-continuous ([`make_continuous`]), and each whole demo is
    /// negated where that puts it in the hemisphere of the groups' Markley
    /// mean over all demos (the sign of the sum of its rows' dot products).
    /// [`Dataset::flipped`] counts the rows that end up negated.
    pub fn set_orientations(&mut self, groups: Vec<[usize; 4]>) -> Result<()> {
        let d_y = self.d_y();
        // The same rules as a model's chart: distinct columns in range.
        let as_groups: Vec<OrientationGroup> = groups
            .iter()
            .map(|&columns| OrientationGroup {
                columns,
                reference: Quat::IDENTITY.xyzw(),
                path: Vec::new(),
            })
            .collect();
        Chart::new(d_y, &as_groups).map_err(|e| Error::Dataset(e.to_string()))?;
        let mut flipped = 0;
        for cols in &groups {
            let mut all: Vec<Vec<Quat>> = Vec::with_capacity(self.demos.len());
            for d in &self.demos {
                let mut qs = Vec::with_capacity(d.len());
                for i in 0..d.len() {
                    let r = d.row(i);
                    let q = Quat::new(cols.map(|c| r[c])).map_err(|e| {
                        Error::Dataset(format!(
                            "demo `{}`, row {}, column `{}`: {e}",
                            d.name,
                            i + 1,
                            self.value_names[cols[0]]
                        ))
                    })?;
                    qs.push(q);
                }
                make_continuous(&mut qs);
                all.push(qs);
            }
            let flat: Vec<Quat> = all.iter().flatten().copied().collect();
            let reference = markley_mean(&flat, None).map_err(cnmp_core::Error::from)?;
            for (d, qs) in self.demos.iter_mut().zip(&mut all) {
                let side: f64 = qs.iter().map(|q| q.dot(reference)).sum();
                if side < 0.0 {
                    for q in qs.iter_mut() {
                        *q = -*q;
                    }
                }
                write_group(d, *cols, qs, d_y, &mut flipped);
            }
        }
        self.orientations = groups;
        self.flipped = flipped;
        Ok(())
    }

    /// Checks the orientation groups: distinct columns in range, every
    /// row's quaternion of unit norm (within 1e-9, as
    /// [`Dataset::set_orientations`] leaves them).
    pub(crate) fn check_orientations(&self) -> Result<()> {
        if self.orientations.is_empty() {
            return Ok(());
        }
        Chart::new(self.d_y(), &self.orientation_groups())
            .map_err(|e| Error::Dataset(e.to_string()))?;
        for d in &self.demos {
            for i in 0..d.len() {
                let r = d.row(i);
                for cols in &self.orientations {
                    let n = cols.iter().map(|&c| r[c] * r[c]).sum::<f64>().sqrt();
                    if (n - 1.0).abs() > 1e-9 || n.is_nan() {
                        return Err(Error::Dataset(format!(
                            "demo `{}`, row {}: the quaternion in `{}` has norm {n}, not 1 (set orientations with Dataset::set_orientations)",
                            d.name,
                            i + 1,
                            self.value_names[cols[0]]
                        )));
                    }
                }
            }
        }
        Ok(())
    }

    /// The groups with their references: each group's Markley mean over
    /// the training demos' rows ([`markley_mean`]), in the hemisphere the
    /// data was aligned to, and its path along the phase: the Markley mean
    /// of the training demos' orientations at [`REFERENCE_PATH_POINTS`]
    /// evenly spaced phases, each in the hemisphere of the one before (the
    /// first in the fixed reference's); what a model trained on the data
    /// records.
    pub fn orientation_groups(&self) -> Vec<OrientationGroup> {
        self.orientations
            .iter()
            .map(|&columns| {
                let qs: Vec<Quat> = self
                    .training()
                    .flat_map(|d| (0..d.len()).map(move |i| d.row(i)))
                    .filter_map(|r| Quat::new(columns.map(|c| r[c])).ok())
                    .collect();
                let mean = markley_mean(&qs, None).unwrap_or(Quat::IDENTITY);
                // The hemisphere of the data, not only w >= 0.
                let side: f64 = qs.iter().map(|q| q.dot(mean)).sum();
                let mean = if side < 0.0 { -mean } else { mean };
                OrientationGroup {
                    columns,
                    reference: mean.xyzw(),
                    path: self.reference_path(columns, mean),
                }
            })
            .collect()
    }

    /// The reference path of the group in `columns` (see
    /// [`Dataset::orientation_groups`]); empty (the fixed reference at
    /// every phase) when some phase has no orientation to average, or
    /// when the mean turns faster than every demo between two points of
    /// the path: demos that turn different ways (two modes) have a mean
    /// that jumps from one to the other, and a chart that jumps with it
    /// is harder to learn than a fixed one.
    fn reference_path(&self, columns: [usize; 4], fixed: Quat) -> Vec<[f64; 4]> {
        let n = REFERENCE_PATH_POINTS;
        let demos: Vec<&Demo> = self.training().filter(|d| d.len() >= 2).collect();
        // Each demo's orientation at phase `t` (one interpolated row).
        let at = |t: f64| -> Vec<Option<Quat>> {
            demos
                .iter()
                .map(|d| {
                    let row = d.at(t);
                    Quat::new(columns.map(|c| row[c])).ok()
                })
                .collect()
        };
        let mut path: Vec<Quat> = Vec::with_capacity(n);
        let mut before: Vec<Option<Quat>> = Vec::new();
        for k in 0..n {
            let now = at(k as f64 / (n - 1) as f64);
            let qs: Vec<Quat> = now.iter().flatten().copied().collect();
            let Ok(m) = markley_mean(&qs, None) else {
                return Vec::new();
            };
            let last = path.last().copied();
            let m = if m.dot(last.unwrap_or(fixed)) < 0.0 {
                -m
            } else {
                m
            };
            if let Some(last) = last {
                let fastest = before
                    .iter()
                    .zip(&now)
                    .filter_map(|(a, b)| Some(a.as_ref()?.angle(*b.as_ref()?)))
                    .fold(0.0f64, f64::max);
                if last.angle(m) > fastest + REFERENCE_PATH_SLACK {
                    return Vec::new();
                }
            }
            path.push(m);
            before = now;
        }
        path.into_iter().map(Quat::xyzw).collect()
    }

    /// The pose distance weight `rho` (value units per radian) of
    /// `|dp| + rho * angle(dq)`, from the training data's ranges: the
    /// length of the vector of spreads (largest minus smallest value) of
    /// the value dimensions outside every group and outside the world
    /// dimensions, divided by the mean angular spread of the groups (twice
    /// the largest geodesic angle of a training row from its group's
    /// reference). So a sweep across the demos' range of orientations
    /// weighs as much as a sweep across their range of positions. 1 when
    /// either spread is 0 (no positions, or a constant orientation).
    pub fn pose_weight(&self) -> f64 {
        let groups = self.orientation_groups();
        if groups.is_empty() {
            return 1.0;
        }
        let ranges = self.value_ranges();
        let in_group = |k: usize| self.orientations.iter().any(|g| g.contains(&k));
        let length = (0..self.d_y())
            .filter(|&k| !in_group(k) && !self.world.contains(&self.value_names[k]))
            .map(|k| ranges[k] * ranges[k])
            .sum::<f64>()
            .sqrt();
        let mut spread = 0.0;
        for g in &groups {
            let reference = Quat::new(g.reference).unwrap_or(Quat::IDENTITY);
            let mut far = 0.0f64;
            for d in self.training() {
                for i in 0..d.len() {
                    let r = d.row(i);
                    if let Ok(q) = Quat::new(g.columns.map(|c| r[c])) {
                        far = far.max(q.angle(reference));
                    }
                }
            }
            spread += 2.0 * far / groups.len() as f64;
        }
        if length > 0.0 && spread > 0.0 && (length / spread).is_finite() {
            length / spread
        } else {
            1.0
        }
    }

    /// The dataset in the network's columns of `chart` (the dimensions
    /// outside every group, then three rotation-vector coordinates per
    /// group, named `<x name>.rx`, `.ry`, `.rz`): what training samples
    /// from. Without groups, a copy.
    pub fn in_chart(&self, chart: &Chart) -> Result<Dataset> {
        let mut names: Vec<String> = chart
            .plain()
            .iter()
            .map(|&c| self.value_names[c].clone())
            .collect();
        for (cols, _) in chart.groups() {
            let base = &self.value_names[cols[0]];
            names.extend(["rx", "ry", "rz"].map(|a| format!("{base}.{a}")));
        }
        let mut demos = Vec::with_capacity(self.demos.len());
        for d in &self.demos {
            let mut values = Vec::with_capacity(d.len() * chart.d_network());
            for i in 0..d.len() {
                chart.encode(d.phase[i], d.row(i), &mut values)?;
            }
            demos.push(Demo {
                values,
                ..d.clone()
            });
        }
        let in_names = |v: &[String]| -> Vec<String> {
            v.iter().filter(|n| names.contains(n)).cloned().collect()
        };
        Ok(Dataset {
            world: in_names(&self.world),
            levels: self
                .levels
                .iter()
                .filter(|(n, _)| names.contains(n))
                .map(|(n, l)| (n.clone(), l.clone()))
                .collect(),
            value_names: names,
            tp_names: self.tp_names.clone(),
            demos,
            orientations: Vec::new(),
            flipped: 0,
        })
    }
}

/// Writes a demo's quaternions of one group back, counting the rows whose
/// sign changed.
fn write_group(d: &mut Demo, cols: [usize; 4], qs: &[Quat], d_y: usize, flipped: &mut usize) {
    for (i, q) in qs.iter().enumerate() {
        let row = &mut d.values[i * d_y..(i + 1) * d_y];
        let before: f64 = cols.iter().zip(q.xyzw()).map(|(&c, v)| row[c] * v).sum();
        if before < 0.0 {
            *flipped += 1;
        }
        for (k, &c) in cols.iter().enumerate() {
            row[c] = q.xyzw()[k];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn demo(name: &str, qs: &[Quat]) -> Demo {
        let n = qs.len();
        let values = qs
            .iter()
            .enumerate()
            .flat_map(|(i, q)| {
                let x = q.xyzw();
                [i as f64, x[0], x[1], x[2], x[3] * 1.01]
            })
            .collect();
        Demo::new(
            name,
            (0..n).map(|i| i as f64 / (n - 1) as f64).collect(),
            values,
        )
    }

    fn data(flip: impl Fn(usize, usize) -> bool) -> Dataset {
        let demos = (0..3)
            .map(|k| {
                let qs: Vec<Quat> = (0..10)
                    .map(|i| {
                        let q = Quat::from_axis_angle(
                            [0.0, 0.0, 1.0],
                            0.1 * i as f64 + 0.05 * k as f64,
                        )
                        .unwrap();
                        if flip(k, i) {
                            -q
                        } else {
                            q
                        }
                    })
                    .collect();
                demo(&format!("d{k}"), &qs)
            })
            .collect();
        Dataset {
            value_names: ["p", "qx", "qy", "qz", "qw"].map(String::from).to_vec(),
            demos,
            ..Default::default()
        }
    }

    #[test]
    fn flips_are_undone_and_counted() {
        let mut clean = data(|_, _| false);
        clean.set_orientations(vec![[1, 2, 3, 4]]).unwrap();
        assert_eq!(clean.flipped, 0);
        clean.check().unwrap();
        // Demo 1 flips in the middle, demo 2 is negated whole.
        let mut flipped = data(|k, i| (k == 1 && (3..6).contains(&i)) || k == 2);
        flipped.set_orientations(vec![[1, 2, 3, 4]]).unwrap();
        assert_eq!(flipped.flipped, 3 + 10);
        for (a, b) in clean.demos.iter().zip(&flipped.demos) {
            for (x, y) in a.values.iter().zip(&b.values) {
                assert!((x - y).abs() < 1e-15);
            }
        }
        assert_eq!(flipped.orientation_groups(), clean.orientation_groups());
        let rho = clean.pose_weight();
        // Positions span 9, orientations twice the largest angle from the mean.
        assert!(rho > 0.0 && rho.is_finite());
    }

    #[test]
    fn bad_norms_and_groups_are_errors() {
        let mut d = data(|_, _| false);
        d.demos[1].values[5 * 3 + 4] = 0.2;
        let e = d
            .set_orientations(vec![[1, 2, 3, 4]])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("demo `d1`, row 4, column `qx`") && e.contains("norm"),
            "{e}"
        );
        let mut d = data(|_, _| false);
        assert!(d.set_orientations(vec![[1, 2, 3, 5]]).is_err());
        assert!(d.set_orientations(vec![[1, 2, 3, 3]]).is_err());
        // A dataset whose groups were set by hand without normalising fails check.
        d.orientations = vec![[1, 2, 3, 4]];
        assert!(d.check().is_err());
    }

    #[test]
    fn the_chart_dataset_has_three_columns_per_group() {
        let mut d = data(|_, _| false);
        d.set_orientations(vec![[1, 2, 3, 4]]).unwrap();
        let chart = Chart::new(5, &d.orientation_groups()).unwrap();
        let c = d.in_chart(&chart).unwrap();
        assert_eq!(c.value_names, ["p", "qx.rx", "qx.ry", "qx.rz"]);
        assert_eq!(c.d_y(), 4);
        c.check().unwrap();
        // Rotations about z only: x and y of the rotation vector are 0.
        assert!(c.demos[0].row(3)[1].abs() < 1e-15);
    }

    #[test]
    fn recorder_columns_form_one_group() {
        let names: Vec<String> = [
            "________p_x________",
            "________q_x________",
            "________q_y________",
            "________q_z________",
            "________q_w________",
        ]
        .map(String::from)
        .to_vec();
        assert_eq!(recorder_orientation(&names), Some([1, 2, 3, 4]));
        assert_eq!(recorder_orientation(&names[..4]), None);
    }
}
