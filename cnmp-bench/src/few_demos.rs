//! The few-demonstrations benchmark: three demos of a task, leave one out,
//! the held-out demo's start outside the range of the other two, and a
//! prediction conditioned on that start alone, the case of a robot user
//! who records a handful of demos and then starts the arm wherever it is.
//!
//! Per set (a LASA shape folder's first [`DEMOS`] demos, [`lasa_sets`], or
//! the synthetic 7-joint set [`synthetic`]) and held-out demo:
//!
//! 1. The held-out demo, resampled to the [`PHASES`] grid, is shifted as a
//!    whole by [`outside_shift`]: in every dimension its start is moved, if
//!    it is not there already, to `margin` times that dimension's range
//!    (over every row of the training demos) beyond the bounding box of the
//!    training demos' starts, on the side of the box's centre where it lies.
//!    A rigid shift keeps the held-out demo a real motion (for LASA, a human
//!    one) whose start no training demo shares.
//! 2. A CNMP is trained on the other demos ([`FewConfig::train`], with its
//!    time budget), conditioned on the shifted start at phase 0, and its
//!    mean predicted at the [`PHASES`] phases through the pass-through of
//!    [`FewConfig::pass_through`] (by default the model's own length,
//!    [`cnmp_core::ModelInfo::pass_through_length`]).
//! 3. Scores (RMSE over the grid, Euclidean over the dimensions, in data
//!    units, as [`crate::lasa`]): the CNMP, the CNMP alone (no pass-through),
//!    the mean of the training demos, and a ProMP
//!    ([`PROMP_WEIGHTS`](lasa::PROMP_WEIGHTS) basis functions per dimension,
//!    fitted to the training demos) conditioned on the same start with a
//!    via-point standard deviation of [`PROMP_VIA_STD`](lasa::PROMP_VIA_STD)
//!    times each dimension's range (a start known almost exactly, in the data's
//!    own units whatever they are), and the distance of each prediction from
//!    the start at phase 0.
//!
//! The target ([`FewSummary::target_met`]): every start met within
//! [`START_TOLERANCE`] and, on every fold, the CNMP's RMSE below both the
//! mean demo's and the ProMP's.

use std::path::Path;

use cnmp_core::{
    euclidean, AsChecked, Batch, Checked, Cnmp, PassThroughSetting, Predictor, Settings,
};
use cnmp_train::{phase_of, train, Dataset, Demo, TrainConfig};
use promp::Trajectory;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::folds::{FoldBench, FoldConfig};
use crate::lasa::{self, rmse, Shape, PHASES};

/// Demos per set: the first three of each LASA shape, three synthetic ones.
pub const DEMOS: usize = 3;

/// The default margin of [`outside_shift`], as a fraction of each
/// dimension's range over the training demos.
pub const MARGIN: f64 = 0.25;

/// The largest margin of [`outside_shift`]: the held-out start 10 ranges
/// outside the training starts is far past any generalisation question,
/// and larger margins overflow the errors to infinity.
pub const MAX_MARGIN: f64 = 10.0;

/// Value dimensions of the synthetic set (the joints of a 7-joint arm).
pub const SYNTHETIC_DIMS: usize = 7;

/// The synthetic set's name in results.
pub const SYNTHETIC_NAME: &str = "synthetic-7d";

/// How close (Euclidean, data units) a prediction must come to the start
/// to meet it.
pub const START_TOLERANCE: f64 = 1e-6;

/// The sets of a folder of LASA-style shape folders ([`lasa::load_shapes`]):
/// the first [`DEMOS`] demos (by file name) of each.
pub fn lasa_sets(dir: &Path) -> Result<Vec<Shape>> {
    let mut shapes = lasa::load_shapes(dir)?;
    for s in &mut shapes {
        s.data.demos.truncate(DEMOS);
    }
    Ok(shapes)
}

/// Minimum-jerk progress: 0 at 0, 1 at 1, no speed or acceleration at
/// either end.
fn min_jerk(p: f64) -> f64 {
    p * p * p * (10.0 - 15.0 * p + 6.0 * p * p)
}

/// The synthetic set: [`DEMOS`] demos of one reaching motion of a
/// [`SYNTHETIC_DIMS`]-joint arm (values `q1`..`q7`, radians), generated
/// from `seed` alone.
///
/// The task draws per joint a start in [-1, 1], a travel in [-1.2, 1.2], a
/// bump in [-0.4, 0.4] (the joint swings out and back on the way) and a
/// persistence in [0, 1]. Each demo starts off the task's start by up to
/// ±0.25 per joint and keeps that fraction of its offset to the end (a
/// redundant arm's posture persists, its hand meets the goal), reaches the
/// goal within ±0.05, scales the bump by 0.8 to 1.2, adds a small wiggle
/// (up to 0.03) and moves along a minimum-jerk profile at its own pace
/// (phase warped by a power in [0.8, 1.25]), over 120, 150 and 180 rows of
/// 2 to 4 seconds.
///
/// ```
/// let set = cnmp_bench::few_demos::synthetic(0);
/// assert_eq!(set.data.demos.len(), 3);
/// assert_eq!(set.data.d_y(), 7);
/// assert_eq!(set.data, cnmp_bench::few_demos::synthetic(0).data);
/// ```
pub fn synthetic(seed: u64) -> Shape {
    let d = SYNTHETIC_DIMS;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut draw = |lo: f64, hi: f64, n: usize| -> Vec<f64> {
        (0..n).map(|_| rng.random_range(lo..hi)).collect()
    };
    let start = draw(-1.0, 1.0, d);
    let travel = draw(-1.2, 1.2, d);
    let bump = draw(-0.4, 0.4, d);
    let persist = draw(0.0, 1.0, d);
    let mut demos = Vec::with_capacity(DEMOS);
    for k in 0..DEMOS {
        let offset = draw(-0.25, 0.25, d);
        let goal = draw(-0.05, 0.05, d);
        let wiggle = draw(0.0, 0.03, d);
        let wiggle_phase = draw(0.0, std::f64::consts::TAU, d);
        let gain = draw(0.8, 1.2, 1)[0];
        let warp = draw(0.8, 1.25, 1)[0];
        let duration = draw(2.0, 4.0, 1)[0];
        let rows = 120 + 30 * k;
        let times: Vec<f64> = (0..rows)
            .map(|i| duration * i as f64 / (rows - 1) as f64)
            .collect();
        let mut values = Vec::with_capacity(rows * d);
        for i in 0..rows {
            let s = min_jerk((i as f64 / (rows - 1) as f64).powf(warp));
            let swing = (std::f64::consts::PI * s).sin();
            for j in 0..d {
                values.push(
                    start[j]
                        + offset[j]
                        + (travel[j] + goal[j] - (1.0 - persist[j]) * offset[j]) * s
                        + bump[j] * gain * swing
                        + wiggle[j]
                            * swing
                            * (3.0 * std::f64::consts::TAU * s + wiggle_phase[j]).sin(),
                );
            }
        }
        // The times increase by construction.
        let phase = phase_of(&times).unwrap_or_default();
        demos.push(Demo::new(format!("demo_{k}"), phase, values));
    }
    Shape {
        name: SYNTHETIC_NAME.to_string(),
        data: Dataset {
            value_names: (1..=d).map(|j| format!("q{j}")).collect(),
            demos,
            ..Dataset::default()
        },
    }
}

/// Per dimension, the smallest and largest value of row 0 (the starts) and
/// of every row of `training` (each `n x d_y` row-major).
fn bounds(training: &[Vec<f64>], d_y: usize) -> (Vec<(f64, f64)>, Vec<f64>) {
    let mut starts = vec![(f64::INFINITY, f64::NEG_INFINITY); d_y];
    let mut all = vec![(f64::INFINITY, f64::NEG_INFINITY); d_y];
    for y in training {
        for (k, b) in starts.iter_mut().enumerate() {
            *b = (b.0.min(y[k]), b.1.max(y[k]));
        }
        for (j, v) in y.iter().enumerate() {
            let b = &mut all[j % d_y];
            *b = (b.0.min(*v), b.1.max(*v));
        }
    }
    let ranges = all.iter().map(|(lo, hi)| (hi - lo).max(0.0)).collect();
    (starts, ranges)
}

/// The shift (one value per dimension) that moves `start` outside the
/// bounding box of the starts of `training` (each `n x d_y` row-major, as
/// [`Demo::resample`] gives): in each dimension `k`, to `margin * range_k`
/// beyond the box's side nearer to `start` (the upper side when `start`
/// is at or above the box's centre), `range_k` being the spread of
/// dimension `k` over every row of `training`; 0 where `start` is that far
/// out already.
///
/// ```
/// use cnmp_bench::few_demos::outside_shift;
///
/// // Two 1-D demos from 0 and 1 to 4: the box of starts is [0, 1], the range 4.
/// let training = vec![vec![0.0, 4.0], vec![1.0, 4.0]];
/// assert_eq!(outside_shift(&training, &[0.75], 0.25, 1), vec![1.25]); // to 1 + 1
/// assert_eq!(outside_shift(&training, &[0.25], 0.25, 1), vec![-1.25]); // to 0 - 1
/// assert_eq!(outside_shift(&training, &[3.0], 0.25, 1), vec![0.0]); // already out
/// ```
pub fn outside_shift(training: &[Vec<f64>], start: &[f64], margin: f64, d_y: usize) -> Vec<f64> {
    let (starts, ranges) = bounds(training, d_y);
    (0..d_y)
        .map(|k| {
            let (lo, hi) = starts[k];
            let m = margin * ranges[k];
            if start[k] >= 0.5 * (lo + hi) {
                (hi + m - start[k]).max(0.0)
            } else {
                (lo - m - start[k]).min(0.0)
            }
        })
        .collect()
}

/// Settings of a run of the benchmark, checked once ([`Settings::check`]):
///
/// | setting | default | range |
/// |---|---|---|
/// | `train` | the training defaults | as [`TrainConfig`] (its `time_budget` is the fold's) |
/// | `margin` | [`MARGIN`] | a fraction in [0, [`MAX_MARGIN`]] |
/// | `pass_through` | `auto` (the model's own length) | `auto`, `off`, a kernel length > 0 ([`PassThroughSetting`]) |
/// | `folds`, `time_budget_per_fold`, `jobs` | all, 10 s, 1 | as [`FoldConfig`] |
#[derive(Clone, Debug, PartialEq)]
pub struct FewConfig {
    /// Training settings of each fold.
    pub train: TrainConfig,
    /// Margin of [`outside_shift`].
    pub margin: f64,
    /// How the CNMP's prediction meets the start.
    pub pass_through: PassThroughSetting,
    /// The folds, their time budget and the threads.
    pub folds: FoldConfig,
}

impl Default for FewConfig {
    fn default() -> Self {
        FewConfig {
            train: TrainConfig::default(),
            margin: MARGIN,
            pass_through: PassThroughSetting::default(),
            folds: FoldConfig::default(),
        }
    }
}

impl Settings for FewConfig {
    type Error = Error;

    fn validate(&self) -> Result<()> {
        if !(0.0..=MAX_MARGIN).contains(&self.margin) {
            return Err(Error::InvalidSetting {
                name: "margin",
                reason: format!(
                    "must be a fraction in [0, {MAX_MARGIN}], got {}",
                    cnmp_core::short_number(self.margin)
                ),
            });
        }
        self.pass_through.validate()?;
        self.folds.validate()?;
        let train = self.folds.train(&self.train);
        train.validate()?;
        Ok(train.check_memory(self.folds.jobs, "jobs")?)
    }
}

/// The outcome of one fold (serialisable, to cross processes: its JSON
/// round trip is exact).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FewFold {
    /// The set's name (the shape folder's, or [`SYNTHETIC_NAME`]).
    pub set: String,
    /// Index of the held-out demo.
    pub held_out: usize,
    /// What [`outside_shift`] added to every row of the held-out demo.
    pub shift: Vec<f64>,
    /// The pass-through kernel length the CNMP's prediction used, if any.
    pub length: Option<f64>,
    /// RMSE of the CNMP's prediction (through the pass-through).
    pub rmse: f64,
    /// Its distance from the start at phase 0.
    pub start_error: f64,
    /// RMSE of the CNMP alone (no pass-through).
    pub raw_rmse: f64,
    /// Its distance from the start at phase 0.
    pub raw_start_error: f64,
    /// RMSE of the mean of the training demos.
    pub mean_demo: f64,
    /// RMSE of the conditioned ProMP.
    pub promp: f64,
    /// Its distance from the start at phase 0.
    pub promp_start_error: f64,
    /// Training steps done.
    pub steps: u64,
    /// Training seconds.
    pub seconds: f64,
}

impl FewFold {
    /// Whether this fold meets the target: the start within
    /// [`START_TOLERANCE`], the RMSE below the mean demo's and the ProMP's.
    pub fn target_met(&self) -> bool {
        self.start_error <= START_TOLERANCE && self.rmse < self.mean_demo && self.rmse < self.promp
    }
}

/// Trains on every demo of `set` but `held_out`, shifts the held-out demo
/// ([`outside_shift`]) and scores the CNMP, the mean demo and the ProMP
/// conditioned on its start. Returns the fold's result and the model.
pub fn run_fold(
    set: &Shape,
    held_out: usize,
    config: &impl AsChecked<FewConfig>,
) -> Result<(FewFold, Cnmp)> {
    let config = config.as_checked()?;
    let n = set.data.demos.len();
    if n < 2 {
        return Err(Error::Dataset(format!(
            "set `{}` has {n} demo(s); leaving one out needs at least 2",
            set.name
        )));
    }
    if held_out >= n {
        return Err(Error::Dataset(format!(
            "set `{}` has {n} demos; there is no demo {held_out} to hold out",
            set.name
        )));
    }
    if set.data.d_tp() > 0 {
        return Err(Error::Dataset(format!(
            "set `{}`: the benchmark takes demos without task parameters",
            set.name
        )));
    }
    let d_y = set.data.d_y();
    let training: Vec<Vec<f64>> = (0..n)
        .filter(|&k| k != held_out)
        .map(|k| set.data.demos[k].resample(PHASES))
        .collect();
    let mut held = set.data.demos[held_out].resample(PHASES);
    let shift = outside_shift(&training, &held[..d_y], config.margin, d_y);
    for (j, v) in held.iter_mut().enumerate() {
        *v += shift[j % d_y];
    }
    let start = held[..d_y].to_vec();

    let mut mean = vec![0.0; PHASES * d_y];
    for y in &training {
        for (m, v) in mean.iter_mut().zip(y) {
            *m += v / training.len() as f64;
        }
    }

    let grid: Vec<f64> = (0..PHASES)
        .map(|i| i as f64 / (PHASES - 1) as f64)
        .collect();
    let (_, ranges) = bounds(&training, d_y);
    let demos: Vec<Trajectory> = training.iter().map(|y| Trajectory::new(&grid, y)).collect();
    let promp = lasa::promp_from_start(&demos, d_y, &ranges, &start, &grid)?;

    let mut data = set.data.clone();
    data.demos.remove(held_out);
    for d in &mut data.demos {
        d.validation = false;
    }
    let report = train(&data, &config.folds.train(&config.train), &mut |_| {})?;
    let model = report.model;
    let mut batch = Batch::new(0, d_y);
    batch.push_trajectory([(0.0, start.as_slice())], &[], &grid)?;
    let raw = model.predict(&batch)?;
    let bent = config.pass_through.predict(&model, &batch)?;
    Ok((
        FewFold {
            set: set.name.clone(),
            held_out,
            shift,
            length: config.pass_through.length(Some(model.info())),
            rmse: rmse(&bent.mean, &held, d_y),
            start_error: euclidean(bent.mean(0), &start),
            raw_rmse: rmse(&raw.mean, &held, d_y),
            raw_start_error: euclidean(raw.mean(0), &start),
            mean_demo: rmse(&mean, &held, d_y),
            promp: rmse(&promp, &held, d_y),
            promp_start_error: euclidean(&promp[..d_y], &start),
            steps: report.steps,
            seconds: report.seconds,
        },
        model,
    ))
}

/// The benchmark's folds, run by [`crate::run`]: [`run_fold`] of every
/// set.
impl FoldBench for FewConfig {
    type Fold = FewFold;
    const SHAPE: &'static str = "set";

    fn folds(&self) -> &FoldConfig {
        &self.folds
    }

    fn fold(config: &Checked<Self>, set: &Shape, held_out: usize) -> Result<FewFold> {
        run_fold(set, held_out, config).map(|(r, _)| r)
    }
}

/// Means and extremes over a set of folds.
#[derive(Clone, Debug, PartialEq)]
pub struct FewSummary {
    /// Number of folds.
    pub folds: usize,
    /// Mean RMSE of the CNMP (through the pass-through).
    pub rmse: f64,
    /// Mean RMSE of the CNMP alone.
    pub raw_rmse: f64,
    /// Mean RMSE of the mean demo.
    pub mean_demo: f64,
    /// Mean RMSE of the ProMP.
    pub promp: f64,
    /// Largest start error of the CNMP.
    pub start_error_max: f64,
    /// Largest start error of the CNMP alone.
    pub raw_start_error_max: f64,
    /// Largest start error of the ProMP.
    pub promp_start_error_max: f64,
    /// Largest ratio over the folds of the CNMP's RMSE to the mean demo's
    /// (below 1: better on every fold).
    pub worst_ratio_to_mean_demo: f64,
    /// Largest ratio over the folds of the CNMP's RMSE to the ProMP's.
    pub worst_ratio_to_promp: f64,
    /// Folds on which the CNMP beats both the mean demo and the ProMP.
    pub folds_beating_both: usize,
    /// Whether every fold meets the target ([`FewFold::target_met`]).
    pub target_met: bool,
}

/// The larger ratio, NaN when either is (a fold whose errors are not
/// finite has no ratio, and then neither has the worst: `f64::max` would
/// drop the NaN and report a fine-looking 0).
fn worse(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// The summary of `folds` (all, or one set's).
pub fn summarise<'a>(folds: impl IntoIterator<Item = &'a FewFold>) -> FewSummary {
    let mut s = FewSummary {
        folds: 0,
        rmse: 0.0,
        raw_rmse: 0.0,
        mean_demo: 0.0,
        promp: 0.0,
        start_error_max: 0.0,
        raw_start_error_max: 0.0,
        promp_start_error_max: 0.0,
        worst_ratio_to_mean_demo: 0.0,
        worst_ratio_to_promp: 0.0,
        folds_beating_both: 0,
        target_met: true,
    };
    for f in folds {
        s.folds += 1;
        s.rmse += f.rmse;
        s.raw_rmse += f.raw_rmse;
        s.mean_demo += f.mean_demo;
        s.promp += f.promp;
        s.start_error_max = s.start_error_max.max(f.start_error);
        s.raw_start_error_max = s.raw_start_error_max.max(f.raw_start_error);
        s.promp_start_error_max = s.promp_start_error_max.max(f.promp_start_error);
        s.worst_ratio_to_mean_demo = worse(s.worst_ratio_to_mean_demo, f.rmse / f.mean_demo);
        s.worst_ratio_to_promp = worse(s.worst_ratio_to_promp, f.rmse / f.promp);
        s.folds_beating_both += usize::from(f.rmse < f.mean_demo && f.rmse < f.promp);
        s.target_met &= f.target_met();
    }
    let d = s.folds.max(1) as f64;
    s.rmse /= d;
    s.raw_rmse /= d;
    s.mean_demo /= d;
    s.promp /= d;
    s.target_met &= s.folds > 0;
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_synthetic_set_depends_on_its_seed_only() {
        let a = synthetic(3);
        assert_eq!(a.data, synthetic(3).data);
        assert_ne!(a.data, synthetic(4).data);
        a.data.check().unwrap();
        assert_eq!(a.data.d_y(), SYNTHETIC_DIMS);
        assert!(a
            .data
            .demos
            .iter()
            .all(|d| d.phase[0] == 0.0 && *d.phase.last().unwrap() == 1.0));
    }

    #[test]
    fn the_shifted_start_is_outside_the_training_starts_in_every_dimension() {
        let set = synthetic(1);
        let d = SYNTHETIC_DIMS;
        for held in 0..DEMOS {
            let training: Vec<Vec<f64>> = (0..DEMOS)
                .filter(|&k| k != held)
                .map(|k| set.data.demos[k].resample(PHASES))
                .collect();
            let start = set.data.demos[held].resample(PHASES)[..d].to_vec();
            let shift = outside_shift(&training, &start, MARGIN, d);
            let (box_, ranges) = bounds(&training, d);
            for k in 0..d {
                let s = start[k] + shift[k];
                let (lo, hi) = box_[k];
                let m = MARGIN * ranges[k];
                assert!(
                    s >= hi + m - 1e-12 || s <= lo - m + 1e-12,
                    "held {held} dim {k}: {s} vs [{lo}, {hi}] margin {m}"
                );
            }
        }
    }

    #[test]
    fn summaries_count_the_folds_that_meet_the_target() {
        let fold = |rmse: f64, start_error: f64| FewFold {
            set: "s".into(),
            held_out: 0,
            shift: vec![0.0],
            length: Some(0.1),
            rmse,
            start_error,
            raw_rmse: 3.0,
            raw_start_error: 1.0,
            mean_demo: 2.0,
            promp: 1.5,
            promp_start_error: 1e-3,
            steps: 1,
            seconds: 0.0,
        };
        let good = [fold(1.0, 0.0), fold(1.2, 1e-7)];
        let s = summarise(&good);
        assert!(s.target_met);
        assert_eq!((s.folds, s.folds_beating_both), (2, 2));
        assert!((s.rmse - 1.1).abs() < 1e-12);
        assert!((s.worst_ratio_to_promp - 0.8).abs() < 1e-12);
        let bad = [fold(1.0, 0.0), fold(1.6, 0.0)];
        let s = summarise(&bad);
        assert!(!s.target_met);
        assert_eq!(s.folds_beating_both, 1);
        assert!(!summarise(&[fold(1.0, 1e-5)]).target_met);
        assert!(!summarise(&[] as &[FewFold]).target_met);
    }

    #[test]
    fn a_bad_margin_is_named() {
        let config = FewConfig {
            margin: -1.0,
            ..FewConfig::default()
        };
        let e = run_fold(&synthetic(0), 0, &config).unwrap_err().to_string();
        assert!(e.contains("margin"), "{e}");
    }
}
