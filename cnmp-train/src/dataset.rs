//! Demonstrations and datasets.

use cnmp_core::{ModelInfo, Normaliser, Skill};

use crate::error::{Error, Result};

/// One demonstration: a trajectory of values over phase, with its task
/// parameters.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Demo {
    /// Where it came from (file name, or a label for built-in data).
    pub name: String,
    /// Phase of each row, mapped from the demo's time to [0, 1].
    pub phase: Vec<f64>,
    /// Values, `phase.len() x d_y`, row-major.
    pub values: Vec<f64>,
    /// Task parameters (`d_tp` of them).
    pub tp: Vec<f64>,
    /// The skill this demo shows, if the data named it.
    pub skill: Option<String>,
    /// A validation ("interpolated") demo, not trained on.
    pub validation: bool,
}

impl Demo {
    /// A demo of `values` (`phase.len() x d_y`, row-major) at `phase`, with
    /// no task parameters and no skill, trained on (not a validation demo).
    pub fn new(name: impl Into<String>, phase: Vec<f64>, values: Vec<f64>) -> Demo {
        Demo {
            name: name.into(),
            phase,
            values,
            tp: Vec::new(),
            skill: None,
            validation: false,
        }
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.phase.len()
    }

    /// Whether the demo has no rows.
    pub fn is_empty(&self) -> bool {
        self.phase.is_empty()
    }

    /// Values of row `i`.
    pub fn row(&self, i: usize) -> &[f64] {
        let d = self.values.len() / self.phase.len().max(1);
        &self.values[i * d..(i + 1) * d]
    }

    /// The values at phase `s`, linearly interpolated between the rows
    /// around it (the first or last row outside the demo's phases). The
    /// demo has at least two rows.
    pub fn at(&self, s: f64) -> Vec<f64> {
        let d_y = self.values.len() / self.phase.len().max(1);
        let p = &self.phase;
        let j = p.partition_point(|&x| x <= s).clamp(1, p.len() - 1);
        let (a, b) = (j - 1, j);
        let span = p[b] - p[a];
        let w = if span > 0.0 {
            ((s - p[a]) / span).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let (ra, rb) = (
            &self.values[a * d_y..(a + 1) * d_y],
            &self.values[b * d_y..(b + 1) * d_y],
        );
        ra.iter().zip(rb).map(|(x, y)| x + w * (y - x)).collect()
    }

    /// The demo resampled to `n` evenly spaced phases from 0 to 1
    /// ([`Demo::at`]), `n x d_y` row-major.
    pub fn resample(&self, n: usize) -> Vec<f64> {
        (0..n)
            .flat_map(|i| self.at(i as f64 / (n - 1).max(1) as f64))
            .collect()
    }
}

/// The largest magnitude of a value or task parameter a dataset may hold.
pub const MAX_MAGNITUDE: f64 = cnmp_core::MAX_MAGNITUDE;

/// A set of demonstrations sharing their dimensions and names
/// (serialisable, so that it crosses processes whole: a deserialised
/// dataset is hostile input, [`Dataset::check`] it before use).
#[derive(Clone, Debug, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Dataset {
    /// Names of the value dimensions.
    pub value_names: Vec<String>,
    /// Names of the task parameters.
    pub tp_names: Vec<String>,
    /// The demonstrations, training and validation.
    pub demos: Vec<Demo>,
    /// Value dimensions that describe the world (env-state), by name.
    pub world: Vec<String>,
    /// Discrete value dimensions and their levels, by name.
    pub levels: std::collections::BTreeMap<String, Vec<f64>>,
    /// Orientation groups: the value dimensions of `x`, `y`, `z`, `w` of
    /// each unit quaternion (scalar last, as in ROS), set by
    /// [`Dataset::set_orientations`] (which normalises and aligns them).
    pub orientations: Vec<[usize; 4]>,
    /// How many rows' quaternions [`Dataset::set_orientations`] negated
    /// (to make each demo sign-continuous and all demos share one
    /// hemisphere), over every group.
    pub flipped: usize,
}

/// Maps times to phase in [0, 1] (first time to 0, last to 1).
pub fn phase_of(times: &[f64]) -> Result<Vec<f64>> {
    let (Some(&first), Some(&last)) = (times.first(), times.last()) else {
        return Err(Error::Dataset("a demo has no rows".into()));
    };
    let span = last - first;
    if !(span > 0.0 && span.is_finite()) {
        return Err(Error::Dataset(format!(
            "time does not increase (from {first} to {last})"
        )));
    }
    Ok(times.iter().map(|t| (t - first) / span).collect())
}

impl Dataset {
    /// Number of value dimensions.
    pub fn d_y(&self) -> usize {
        self.value_names.len()
    }

    /// Number of task parameters.
    pub fn d_tp(&self) -> usize {
        self.tp_names.len()
    }

    /// Demos trained on.
    pub fn training(&self) -> impl Iterator<Item = &Demo> {
        self.demos.iter().filter(|d| !d.validation)
    }

    /// Validation ("interpolated") demos.
    pub fn validation(&self) -> impl Iterator<Item = &Demo> {
        self.demos.iter().filter(|d| d.validation)
    }

    /// Checks that every demo has the dataset's dimensions, finite values
    /// and at least two rows, and that there is something to train on.
    pub fn check(&self) -> Result<()> {
        if self.d_y() == 0 {
            return Err(Error::Dataset("no value dimension".into()));
        }
        if self.training().next().is_none() {
            return Err(Error::Dataset("no training demo".into()));
        }
        // A name is one dimension: a model, a CSV it writes and a goal
        // on a dimension find it by name.
        let names: Vec<&String> = self.value_names.iter().chain(&self.tp_names).collect();
        if let Some((i, n)) = names
            .iter()
            .enumerate()
            .find(|(i, n)| names[..*i].contains(n))
        {
            let first = names.iter().position(|m| m == n).unwrap_or(0);
            let label = |k: usize| match k.checked_sub(self.d_y()) {
                None => format!("value {k}"),
                Some(j) => format!("task parameter {j}"),
            };
            return Err(Error::Dataset(format!(
                "the name `{n}` is given to two dimensions ({} and {}): names must differ",
                label(first),
                label(i)
            )));
        }
        for d in &self.demos {
            let fail = |reason: String| Err(Error::Dataset(format!("demo `{}`: {reason}", d.name)));
            if d.len() < 2 {
                return fail(format!("{} rows; at least 2 are needed", d.len()));
            }
            if let Some(k) = d
                .phase
                .windows(2)
                .position(|p| p[1].partial_cmp(&p[0]) != Some(std::cmp::Ordering::Greater))
            {
                return fail(format!(
                    "the phase does not increase from row {k} to row {} ({} then {}): each row needs its own, later time",
                    k + 1,
                    d.phase[k],
                    d.phase[k + 1]
                ));
            }
            if d.values.len() != d.len() * self.d_y() {
                return fail(format!(
                    "{} values for {} rows of {} dimensions",
                    d.values.len(),
                    d.len(),
                    self.d_y()
                ));
            }
            if d.tp.len() != self.d_tp() {
                return fail(format!(
                    "{} task parameters, the dataset has {}",
                    d.tp.len(),
                    self.d_tp()
                ));
            }
            if let Some(i) = d
                .values
                .iter()
                .chain(&d.phase)
                .chain(&d.tp)
                .position(|v| !v.is_finite())
            {
                return fail(format!("non-finite number (entry {i})"));
            }
            if let Some(v) = d
                .values
                .iter()
                .chain(&d.tp)
                .find(|v| v.abs() > MAX_MAGNITUDE)
            {
                return fail(format!(
                    "value {v:e} is beyond +-{MAX_MAGNITUDE:e} (squared in training and normalisation, it overflows)"
                ));
            }
        }
        self.check_orientations()?;
        // One task-parameter vector names at most one skill.
        let mut seen: Vec<(&str, &[f64], &str)> = Vec::new();
        for d in &self.demos {
            let Some(name) = d.skill.as_deref() else {
                continue;
            };
            for &(n, tp, demo) in &seen {
                if n != name && tp == d.tp.as_slice() {
                    return Err(Error::Dataset(format!(
                        "skills `{n}` (demo `{demo}`) and `{name}` (demo `{}`) have the same task parameters {tp:?}",
                        d.name
                    )));
                }
            }
            seen.push((name, d.tp.as_slice(), d.name.as_str()));
        }
        Ok(())
    }

    /// What a front end should tell the user about this data without
    /// refusing it: a skill shown with several task-parameter vectors is
    /// stored with the model under the first one.
    pub fn warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        for s in self.skills() {
            let others: Vec<&Demo> = self
                .demos
                .iter()
                .filter(|d| d.skill.as_deref() == Some(s.name.as_str()) && d.tp != s.tp)
                .collect();
            if let Some(d) = others.first() {
                out.push(format!(
                    "skill `{}` is shown with task parameters {:?} and {:?} (demo `{}`){}; the model stores it with {:?}",
                    s.name,
                    s.tp,
                    d.tp,
                    d.name,
                    if others.len() > 1 {
                        format!(" and {} more", others.len() - 1)
                    } else {
                        String::new()
                    },
                    s.tp
                ));
            }
        }
        out
    }

    /// The skills the data names, in order of first appearance, each with
    /// the task parameters of its first demo.
    pub fn skills(&self) -> Vec<Skill> {
        let mut out: Vec<Skill> = Vec::new();
        for d in &self.demos {
            if let Some(name) = &d.skill {
                if !out.iter().any(|s| &s.name == name) {
                    out.push(Skill {
                        name: name.clone(),
                        tp: d.tp.clone(),
                    });
                }
            }
        }
        out
    }

    /// Names, skills, speeds and ranges for a model trained on this
    /// dataset (what training chooses from it is [`Dataset::profile`]'s,
    /// recorded by [`Profile::record`](crate::Profile::record)).
    pub fn model_info(&self) -> ModelInfo {
        ModelInfo {
            value_names: self.value_names.clone(),
            tp_names: self.tp_names.clone(),
            skills: self.skills(),
            world: self.world.clone(),
            levels: self.levels.clone(),
            speeds: self.skill_speeds(),
            turn_speeds: self.skill_turn_speeds(),
            starts: self.skill_starts(),
            ranges: self.value_ranges(),
            orientations: self.orientation_groups(),
            rho: (!self.orientations.is_empty()).then(|| self.pose_weight()),
            ..ModelInfo::default()
        }
    }

    /// The spread (largest minus smallest value) of each value dimension
    /// over the training demos.
    pub fn value_ranges(&self) -> Vec<f64> {
        let d = self.d_y();
        let mut lo = vec![f64::INFINITY; d];
        let mut hi = vec![f64::NEG_INFINITY; d];
        for demo in self.training() {
            for i in 0..demo.len() {
                for (j, v) in demo.row(i).iter().enumerate() {
                    lo[j] = lo[j].min(*v);
                    hi[j] = hi[j].max(*v);
                }
            }
        }
        lo.iter()
            .zip(&hi)
            .map(|(a, b)| if b >= a { b - a } else { 0.0 })
            .collect()
    }

    /// The fastest change per unit phase of each named skill's training
    /// demos, per value dimension.
    pub fn skill_speeds(&self) -> std::collections::BTreeMap<String, Vec<f64>> {
        self.skill_rates(self.d_y(), |speed, prev, row, dt| {
            for (j, s) in speed.iter_mut().enumerate() {
                *s = s.max((row[j] - prev[j]).abs() / dt);
            }
        })
    }

    /// Per named skill of the training demos, `n` rates from 0, each step
    /// between consecutive rows a positive phase `dt` apart folded in by
    /// `fold(rates, previous row, row, dt)`.
    fn skill_rates(
        &self,
        n: usize,
        mut fold: impl FnMut(&mut [f64], &[f64], &[f64], f64),
    ) -> std::collections::BTreeMap<String, Vec<f64>> {
        let mut out = std::collections::BTreeMap::new();
        for demo in self.training() {
            let Some(name) = &demo.skill else { continue };
            let rates: &mut Vec<f64> = out.entry(name.clone()).or_insert_with(|| vec![0.0; n]);
            for i in 1..demo.len() {
                let dt = demo.phase[i] - demo.phase[i - 1];
                if dt <= 0.0 {
                    continue;
                }
                fold(rates, demo.row(i - 1), demo.row(i), dt);
            }
        }
        out
    }

    /// Where each named skill's training demos start: per value dimension
    /// the lowest and the highest value of their first rows.
    pub fn skill_starts(&self) -> std::collections::BTreeMap<String, Vec<[f64; 2]>> {
        let mut out: std::collections::BTreeMap<String, Vec<[f64; 2]>> =
            std::collections::BTreeMap::new();
        for demo in self.training() {
            let (Some(name), Some(first)) = (&demo.skill, demo.values.get(..self.d_y())) else {
                continue;
            };
            let range = out
                .entry(name.clone())
                .or_insert_with(|| first.iter().map(|&v| [v, v]).collect());
            for (r, &v) in range.iter_mut().zip(first) {
                *r = [r[0].min(v), r[1].max(v)];
            }
        }
        out
    }

    /// The fastest turn per unit phase of each named skill's training
    /// demos, per orientation group: the geodesic angle between the
    /// rotations of consecutive rows (q and -q are one) over their phase
    /// step. Empty without orientation groups.
    pub fn skill_turn_speeds(&self) -> std::collections::BTreeMap<String, Vec<f64>> {
        if self.orientations.is_empty() {
            return std::collections::BTreeMap::new();
        }
        let Ok(metric) = cnmp_core::PoseDistance::new(self.d_y(), self.orientations.clone(), 1.0)
        else {
            return std::collections::BTreeMap::new();
        };
        self.skill_rates(self.orientations.len(), |speed, prev, row, dt| {
            for (g, s) in speed.iter_mut().enumerate() {
                let turn = metric.angle(g, prev, row);
                if turn.is_finite() {
                    *s = s.max(turn / dt);
                }
            }
        })
    }

    /// A short fingerprint of the whole dataset (names, demos, values, task
    /// parameters, skills): a checkpoint records it so that a resumed run
    /// can tell whether it is given the same data.
    pub fn fingerprint(&self) -> String {
        // FNV-1a, 64 bits.
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut eat = |bytes: &[u8]| {
            for &b in bytes {
                h ^= b as u64;
                h = h.wrapping_mul(0x0100_0000_01b3);
            }
        };
        for n in self.value_names.iter().chain(&self.tp_names) {
            eat(n.as_bytes());
            eat(&[0]);
        }
        for d in &self.demos {
            eat(&(d.len() as u64).to_le_bytes());
            for v in d.phase.iter().chain(&d.values).chain(&d.tp) {
                eat(&v.to_le_bytes());
            }
            eat(d.skill.as_deref().unwrap_or("").as_bytes());
            eat(&[d.validation as u8]);
        }
        for g in &self.orientations {
            for c in g {
                eat(&(*c as u64).to_le_bytes());
            }
        }
        format!("{} demos, {h:016x}", self.demos.len())
    }

    /// Per-dimension mean and standard deviation over the training demos.
    pub fn fit_normaliser(&self) -> Normaliser {
        Normaliser::fit(
            self.d_y(),
            self.training()
                .flat_map(|d| (0..d.len()).map(move |i| d.row(i))),
        )
    }
}
