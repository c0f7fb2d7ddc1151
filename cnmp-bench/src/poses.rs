//! The pose benchmark: held-out orientation (and position) error of a
//! CNMP on demonstrations with orientation groups, against the rotation
//! baselines, and the sign-flip experiment.
//!
//! Per held-out demo (leave one out over a set's demos):
//!
//! 1. A CNMP is trained on the other demos ([`PoseConfig::train`], a fixed
//!    step count by default so that runs compare on a loaded machine),
//!    conditioned on the held-out demo's first row (its start pose, phase
//!    0) and predicted at the held-out demo's phases through the
//!    pass-through ([`PoseConfig::pass_through`]). A set of several skills
//!    (demos with task parameters) trains one network on all of them, as
//!    the planner uses it, and predicts with the held-out demo's task
//!    parameters.
//! 2. Baselines, from the other demos of the held-out demo's skill (its
//!    task parameters): **Markley's mean** of their orientations at
//!    each phase (the rotation average, [`cnmp_core::markley_mean`]; the other
//!    dimensions: the mean demo), and a **ProMP**
//!    ([`PROMP_WEIGHTS`](crate::lasa::PROMP_WEIGHTS) basis functions per
//!    dimension) fitted to the same columns (the four quaternion numbers as
//!    plain values), conditioned on the same start, its quaternions normalised
//!    to score them.
//! 3. Scores: per orientation group the mean geodesic angle (radians) over
//!    the held-out demo's rows; the other dimensions' RMSE (Euclidean over
//!    the dimensions, data units).
//!
//! The sign-flip experiment ([`flip_signs`]) negates random runs of rows of
//! each demo's quaternions (as real recordings flip) before the groups are
//! set; a model without groups ([`PoseConfig::plain`]) learns the four
//! numbers as they are.
//!
//! [`lasa_poses`] builds the LASA-like orientation set: the heading of a
//! LASA shape's path as a rotation about z, tilted about x and y by the
//! position (as a hand that turns as it moves), from the human demos'
//! own variation.

use cnmp_core::{markley_mean, Batch, Chart, PassThroughSetting, Predictor, Quat};
use cnmp_train::{train, Dataset, TrainConfig};
use promp::Trajectory;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::{Error, Result};
use crate::lasa::promp_from_start;

/// Settings of the pose benchmark.
#[derive(Clone, Debug)]
pub struct PoseConfig {
    /// Training settings of every fold (default: 3000 steps, no time
    /// budget, validation every 1000 steps).
    pub train: TrainConfig,
    /// Pass-through of the CNMP's prediction (default: the model's own).
    pub pass_through: PassThroughSetting,
    /// Train a model without orientation groups (the four numbers as
    /// plain values) on the data as given.
    pub plain: bool,
}

impl Default for PoseConfig {
    fn default() -> Self {
        PoseConfig {
            train: TrainConfig {
                steps: 3000,
                validate_every: 1000,
                ..TrainConfig::default()
            },
            pass_through: PassThroughSetting::Auto,
            plain: false,
        }
    }
}

/// One predictor's scores on a held-out demo.
#[derive(Clone, Debug, PartialEq)]
pub struct Scores {
    /// Per group: the mean geodesic angle over the demo's rows (rad).
    pub angle: Vec<f64>,
    /// The RMSE over the other dimensions (0 without any).
    pub rmse: f64,
}

/// One held-out demo's scores.
#[derive(Clone, Debug)]
pub struct PoseFold {
    /// The held-out demo.
    pub held_out: String,
    /// Its skill (the demo's skill name, or its task parameters written
    /// out); `None` for a set of one skill without names.
    pub skill: Option<String>,
    /// The CNMP's.
    pub cnmp: Scores,
    /// Markley's mean's (the mean demo's for the other dimensions).
    pub markley: Scores,
    /// The ProMP's.
    pub promp: Scores,
    /// Per group: the CNMP's angle at the start (rad).
    pub cnmp_start_angle: Vec<f64>,
}

/// The groups of `data` as a chart with identity references (to read
/// quaternions out of rows).
fn chart_of(data: &Dataset, groups: &[[usize; 4]]) -> Result<Chart> {
    let g: Vec<cnmp_core::OrientationGroup> = groups
        .iter()
        .map(|&columns| cnmp_core::OrientationGroup {
            columns,
            reference: Quat::IDENTITY.xyzw(),
            path: Vec::new(),
        })
        .collect();
    Ok(Chart::new(data.d_y(), &g)?)
}

/// A quaternion from four numbers of any non-zero norm (a ProMP's or a
/// plain model's prediction), normalised; the identity for 0.
fn unit(v: [f64; 4]) -> Quat {
    let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    if n > 0.0 && n.is_finite() {
        Quat::new(v.map(|x| x / n)).unwrap_or(Quat::IDENTITY)
    } else {
        Quat::IDENTITY
    }
}

/// Mean geodesic angle per group and RMSE of the other dimensions between
/// predicted rows `pred` and the demo's rows `truth` (both `n x d_y`).
fn score(chart: &Chart, pred: &[f64], truth: &[f64], d_y: usize) -> Scores {
    let n = truth.len() / d_y;
    let mut angles = vec![0.0; chart.groups().len()];
    let mut sq = 0.0;
    for i in 0..n {
        let (p, y) = (
            &pred[i * d_y..(i + 1) * d_y],
            &truth[i * d_y..(i + 1) * d_y],
        );
        for &k in chart.plain() {
            sq += (p[k] - y[k]) * (p[k] - y[k]);
        }
        for (g, (cols, _)) in chart.groups().iter().enumerate() {
            let a = unit(cols.map(|c| p[c]));
            let b = unit(cols.map(|c| y[c]));
            angles[g] += a.angle(b) / n as f64;
        }
    }
    Scores {
        angle: angles,
        rmse: (sq / n.max(1) as f64).sqrt(),
    }
}

/// Leaves demo `held_out` of `data` out: trains on the others, predicts
/// it from its start pose, and scores the CNMP and both baselines.
/// `groups` are the orientation groups to score (those of `data`, or for
/// a plain run those the data would have).
pub fn run_fold(
    data: &Dataset,
    groups: &[[usize; 4]],
    held_out: usize,
    config: &PoseConfig,
) -> Result<PoseFold> {
    let n = data.demos.len();
    if n < 2 || held_out >= n {
        return Err(Error::Dataset(format!(
            "{n} demos: cannot hold out demo {held_out} (leaving one out needs at least 2)"
        )));
    }
    let chart = chart_of(data, groups)?;
    let d_y = data.d_y();
    let held = &data.demos[held_out];
    let truth = &held.values;
    let phases = &held.phase;
    let start = held.row(0).to_vec();
    let mut rest = data.clone();
    rest.demos.remove(held_out);
    for d in &mut rest.demos {
        d.validation = false;
    }
    // The baselines know the skill: they see its other demos only.
    let mut of_skill = rest.clone();
    of_skill.demos.retain(|d| d.tp == held.tp);
    let same = &of_skill.demos;
    let skill = held
        .skill
        .clone()
        .or_else(|| (!held.tp.is_empty()).then(|| format!("{:?}", held.tp)));
    if same.is_empty() {
        return Err(Error::Dataset(format!(
            "demo `{}` is the only one of its skill{}: leaving it out leaves none to learn it from",
            held.name,
            skill
                .as_deref()
                .map_or(String::new(), |s| format!(" `{s}`"))
        )));
    }

    // Markley's mean per phase, the mean demo for the other dimensions.
    let mut mean = vec![0.0; phases.len() * d_y];
    for (i, &t) in phases.iter().enumerate() {
        let rows: Vec<Vec<f64>> = same.iter().map(|d| d.at(t)).collect();
        let row = &mut mean[i * d_y..(i + 1) * d_y];
        for &k in chart.plain() {
            row[k] = rows.iter().map(|r| r[k]).sum::<f64>() / rows.len() as f64;
        }
        for (cols, _) in chart.groups() {
            let qs: Vec<Quat> = rows.iter().map(|r| unit(cols.map(|c| r[c]))).collect();
            let m = markley_mean(&qs, None).map_err(cnmp_core::Error::from)?;
            for (k, &c) in cols.iter().enumerate() {
                row[c] = m.xyzw()[k];
            }
        }
    }

    // The ProMP on the same columns, conditioned on the start.
    let grid: Vec<Vec<f64>> = same.iter().map(|d| d.resample(200)).collect();
    let grid_t: Vec<f64> = (0..200).map(|i| i as f64 / 199.0).collect();
    let trajs: Vec<Trajectory> = grid.iter().map(|y| Trajectory::new(&grid_t, y)).collect();
    let ranges = of_skill.value_ranges();
    let promp = promp_from_start(&trajs, d_y, &ranges, &start, phases)?;

    // The CNMP.
    let mut train_data = rest;
    if config.plain {
        train_data.orientations.clear();
    }
    let report = train(&train_data, &config.train, &mut |_| {})?;
    let model = report.model;
    let mut batch = Batch::new(model.d_tp(), model.d_y());
    batch.push_trajectory([(0.0, start.as_slice())], &held.tp, phases)?;
    let pred = config.pass_through.predict(&model, &batch)?;

    let cnmp = score(&chart, &pred.mean, truth, d_y);
    let markley = score(&chart, &mean, truth, d_y);
    let promp = score(&chart, &promp, truth, d_y);
    let cnmp_start_angle = score(&chart, pred.mean(0), &truth[..d_y], d_y).angle;
    Ok(PoseFold {
        held_out: held.name.clone(),
        skill,
        cnmp,
        markley,
        promp,
        cnmp_start_angle,
    })
}

/// Every fold of `data` (each demo held out once).
pub fn run(data: &Dataset, groups: &[[usize; 4]], config: &PoseConfig) -> Result<Vec<PoseFold>> {
    (0..data.demos.len())
        .map(|k| run_fold(data, groups, k, config))
        .collect()
}

/// The mean over folds of each score: (cnmp, markley, promp) angle of
/// group `g`.
pub fn mean_angles(folds: &[PoseFold], g: usize) -> (f64, f64, f64) {
    let n = folds.len().max(1) as f64;
    (
        folds.iter().map(|f| f.cnmp.angle[g]).sum::<f64>() / n,
        folds.iter().map(|f| f.markley.angle[g]).sum::<f64>() / n,
        folds.iter().map(|f| f.promp.angle[g]).sum::<f64>() / n,
    )
}

/// One skill's share of the folds ([`by_skill`]).
#[derive(Clone, Debug, PartialEq)]
pub struct SkillScores {
    /// The skill ([`PoseFold::skill`]).
    pub skill: Option<String>,
    /// Its folds (held-out demos).
    pub folds: usize,
    /// Per group: the mean angle (rad) of the CNMP, Markley's mean and
    /// the ProMP over its folds.
    pub angles: Vec<(f64, f64, f64)>,
    /// Per group: on how many of its folds the CNMP's angle is below
    /// Markley's mean's and below the ProMP's.
    pub below: Vec<(usize, usize)>,
    /// The mean RMSE of the other dimensions: CNMP, mean demo, ProMP.
    pub rmse: (f64, f64, f64),
}

/// The folds' scores per skill, in the order the skills first appear.
pub fn by_skill(folds: &[PoseFold]) -> Vec<SkillScores> {
    let mut skills: Vec<Option<String>> = Vec::new();
    for f in folds {
        if !skills.contains(&f.skill) {
            skills.push(f.skill.clone());
        }
    }
    skills
        .into_iter()
        .map(|skill| {
            let of: Vec<PoseFold> = folds.iter().filter(|f| f.skill == skill).cloned().collect();
            let n = of.len().max(1) as f64;
            let groups = of.first().map_or(0, |f| f.cnmp.angle.len());
            let mean = |x: fn(&PoseFold) -> f64| of.iter().map(x).sum::<f64>() / n;
            SkillScores {
                skill,
                folds: of.len(),
                angles: (0..groups).map(|g| mean_angles(&of, g)).collect(),
                below: (0..groups)
                    .map(|g| {
                        let count = |base: fn(&PoseFold) -> &Scores| {
                            of.iter()
                                .filter(|f| f.cnmp.angle[g] < base(f).angle[g])
                                .count()
                        };
                        (count(|f| &f.markley), count(|f| &f.promp))
                    })
                    .collect(),
                rmse: (
                    mean(|f| f.cnmp.rmse),
                    mean(|f| f.markley.rmse),
                    mean(|f| f.promp.rmse),
                ),
            }
        })
        .collect()
}

/// `data` with each demo's quaternions of `groups` negated over random
/// runs of rows (one to three sign changes per demo, as real recordings
/// flip), seeded; the groups are left unset (the caller sets them, or
/// trains a plain model on the flipped numbers). Returns the data and the
/// number of rows negated.
pub fn flip_signs(data: &Dataset, groups: &[[usize; 4]], seed: u64) -> (Dataset, usize) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = data.clone();
    out.orientations.clear();
    out.flipped = 0;
    let d_y = out.d_y();
    let mut negated = 0;
    for d in &mut out.demos {
        let rows = d.len();
        let changes = rng.random_range(1..=3usize);
        let mut at: Vec<usize> = (0..changes).map(|_| rng.random_range(1..rows)).collect();
        at.sort_unstable();
        for i in 0..rows {
            let sign_changes = at.iter().filter(|&&a| a <= i).count();
            if sign_changes % 2 == 1 {
                negated += 1;
                for g in groups {
                    for &c in g {
                        d.values[i * d_y + c] = -d.values[i * d_y + c];
                    }
                }
            }
        }
    }
    (out, negated)
}

/// The LASA-like orientation set from a LASA shape's demos (values `x`,
/// `y`): each row gets the orientation `Rz(heading) * Rx(a x) * Ry(a y)`
/// with the heading of the path (the direction of its velocity, from the
/// neighbouring rows) and tilts of `a = 0.6` rad per unit of the shape's
/// normalised position (x and y over their range across the demos, centred),
/// as columns `qx`, `qy`, `qz`, `qw`, one orientation group. The heading
/// is unwrapped along each demo, so a shape that turns past a half turn
/// keeps turning (and its quaternions flip sign when it passes a full
/// turn: loading makes them continuous again).
pub fn lasa_poses(shape: &Dataset) -> Result<Dataset> {
    if shape.d_y() != 2 {
        return Err(Error::Dataset(format!(
            "a LASA shape has 2 value dimensions, this one {}",
            shape.d_y()
        )));
    }
    let ranges = shape.value_ranges();
    let mut lo = [f64::INFINITY; 2];
    for d in shape.training() {
        for i in 0..d.len() {
            for (l, v) in lo.iter_mut().zip(d.row(i)) {
                *l = l.min(*v);
            }
        }
    }
    let mut out = shape.clone();
    out.value_names = ["x", "y", "qx", "qy", "qz", "qw"]
        .map(String::from)
        .to_vec();
    out.orientations.clear();
    for d in &mut out.demos {
        let n = d.len();
        let rows: Vec<[f64; 2]> = (0..n)
            .map(|i| [d.values[2 * i], d.values[2 * i + 1]])
            .collect();
        let mut values = Vec::with_capacity(n * 6);
        let mut last = None::<f64>;
        for i in 0..n {
            let (a, b) = (rows[i.saturating_sub(1)], rows[(i + 1).min(n - 1)]);
            let raw = (b[1] - a[1]).atan2(b[0] - a[0]);
            // Unwrap against the previous heading.
            let heading = match last {
                None => raw,
                Some(p) => {
                    let mut h = raw;
                    while h - p > std::f64::consts::PI {
                        h -= std::f64::consts::TAU;
                    }
                    while h - p < -std::f64::consts::PI {
                        h += std::f64::consts::TAU;
                    }
                    h
                }
            };
            last = Some(heading);
            let u = |k: usize| (rows[i][k] - lo[k]) / ranges[k].max(1e-9) - 0.5;
            let turn =
                |axis, angle| Quat::from_axis_angle(axis, angle).map_err(cnmp_core::Error::from);
            let q = turn([0.0, 0.0, 1.0], heading)?
                * turn([1.0, 0.0, 0.0], 0.6 * u(0))?
                * turn([0.0, 1.0, 0.0], 0.6 * u(1))?;
            values.extend_from_slice(&rows[i]);
            values.extend(q.xyzw());
        }
        d.values = values;
    }
    out.set_orientations(vec![[2, 3, 4, 5]])?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn set() -> Dataset {
        cnmp_bench_test_shape()
    }

    /// Three noisy arcs in the plane, 60 rows each.
    fn cnmp_bench_test_shape() -> Dataset {
        let demos = (0..3)
            .map(|k| {
                let n = 60;
                let values = (0..n)
                    .flat_map(|i| {
                        let s = i as f64 / (n - 1) as f64;
                        let r = 1.0 + 0.1 * k as f64;
                        let a = 2.5 * s;
                        [r * a.cos(), r * a.sin()]
                    })
                    .collect();
                let phase = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
                cnmp_train::Demo::new(format!("d{k}"), phase, values)
            })
            .collect();
        Dataset {
            value_names: vec!["x".into(), "y".into()],
            demos,
            ..Default::default()
        }
    }

    #[test]
    fn the_lasa_like_set_has_one_continuous_group() {
        let p = lasa_poses(&set()).unwrap();
        assert_eq!(p.orientations, vec![[2, 3, 4, 5]]);
        p.check().unwrap();
        for d in &p.demos {
            for i in 1..d.len() {
                let (a, b) = (d.row(i - 1), d.row(i));
                let dot: f64 = (2..6).map(|k| a[k] * b[k]).sum();
                assert!(dot > 0.0);
            }
        }
    }

    #[test]
    fn flips_are_undone_by_setting_the_groups() {
        let p = lasa_poses(&set()).unwrap();
        let (mut f, negated) = flip_signs(&p, &p.orientations, 7);
        assert!(negated > 0);
        assert_ne!(f.demos, p.demos);
        f.set_orientations(p.orientations.clone()).unwrap();
        assert_eq!(f.demos, p.demos);
        assert_eq!(f.flipped, negated);
    }
}
