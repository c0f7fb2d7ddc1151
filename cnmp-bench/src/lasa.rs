//! The via-point generalisation benchmark on real demonstrations (the LASA
//! handwriting set, or any folder of shape folders laid out like it).
//!
//! Per shape, leave one demo out, train on the others, condition on
//! via-points of the held-out demo at phases {0}, {0, 0.5} and
//! {0, 0.33, 0.66}, predict [`PHASES`] evenly spaced phases and take the
//! RMSE (Euclidean over the value dimensions, in data units) of the
//! predicted mean against the held-out demo resampled to the same phases.
//! The mean of the training demos is scored too, as the baseline that
//! knows nothing of the via-points, and a ProMP ([`promp::ProMp`], the
//! settings of `../shared/reference/lasa_promp.py`: [`PROMP_WEIGHTS`]
//! basis functions per dimension, via-point variance [`PROMP_Y_COV`]) fitted
//! to the same training demos and conditioned on the same via-points, as
//! the linear-Gaussian baseline ([`promp_fold`]).
//!
//! Besides the RMSE each prediction reports its 2-std coverage: the
//! fraction of the held-out demo's values (every dimension at every one of
//! the [`PHASES`] phases, via-points included) with `|y - mean| <= 2 std`,
//! `std` being the one the scored prediction reports. A calibrated model
//! covers about 95 %.
//!
//! And its smoothness ([`cnmp_train::smoothness`]): the scored mean of each
//! protocol at [`SMOOTHNESS_PHASES`] evenly spaced phases against the
//! held-out demo through a cubic spline of its samples, the largest
//! velocity jump and the integrated squared jerk as ratios to the demo's.

use cnmp_core::{AsChecked, Batch, Checked, Cnmp, PassThroughSetting, Predictor, Settings};
use cnmp_train::{train, Demo, TrainConfig};
use promp::{ProMp, ProMpConfig, Trajectory};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::folds::{FoldBench, FoldConfig};
use cnmp_train::smoothness::{
    even_phases, smoothness, spline_resample, Smoothness, SMOOTHNESS_PHASES,
};

/// Phases predicted and scored per held-out demo.
pub const PHASES: usize = 200;

/// A via-point protocol: its name and the phases conditioned on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Protocol {
    /// Name as reported (`start`, `start_mid`, `three`).
    pub name: &'static str,
    /// Phases of the via-points.
    pub phases: &'static [f64],
}

/// The three protocols of the benchmark.
pub const PROTOCOLS: [Protocol; 3] = [
    Protocol {
        name: "start",
        phases: &[0.0],
    },
    Protocol {
        name: "start_mid",
        phases: &[0.0, 0.5],
    },
    Protocol {
        name: "three",
        phases: &[0.0, 0.33, 0.66],
    },
];

pub use crate::shapes::{load_shapes, Shape};

/// Root mean square of the Euclidean distance between two `n x d_y`
/// trajectories.
pub fn rmse(a: &[f64], b: &[f64], d_y: usize) -> f64 {
    let n = a.len() / d_y;
    let sum: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
    (sum / n.max(1) as f64).sqrt()
}

/// The row index of phase `p` on the grid of [`PHASES`] points.
pub fn phase_index(p: f64) -> usize {
    (p * (PHASES - 1) as f64).round() as usize
}

/// The phase of row `i` of the grid of [`PHASES`] points.
fn grid_phase(i: usize) -> f64 {
    i as f64 * (1.0 / (PHASES - 1) as f64)
}

/// Fraction of the entries of `held` with `|held - mean| <= 2 std`
/// (all three the same length: values of every dimension at every phase).
pub fn coverage_2std(mean: &[f64], std: &[f64], held: &[f64]) -> f64 {
    let inside = held
        .iter()
        .zip(mean)
        .zip(std)
        .filter(|((y, m), s)| (*y - *m).abs() <= 2.0 * *s)
        .count();
    inside as f64 / held.len().max(1) as f64
}

/// How one protocol went on one held-out demo.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProtocolScore {
    /// RMSE of the conditioned mean against the held-out demo.
    pub rmse: f64,
    /// Largest distance between the conditioned mean and a via-point, at
    /// the via-point's phase.
    pub via_error: f64,
    /// Fraction of the held-out demo's values inside the prediction's
    /// 2-std band ([`coverage_2std`]).
    pub coverage_2std: f64,
}

/// Basis functions per value dimension of the ProMP baseline (the
/// reference script's `--weights` default).
pub const PROMP_WEIGHTS: usize = 20;

/// Via-point variance of the ProMP baseline, in squared data units (the
/// reference script's `--ycov` default: 1 mm^2 on LASA).
pub const PROMP_Y_COV: f64 = 1.0;

/// Via-point standard deviation of the start-conditioned ProMP baseline
/// of the few-demos and pose benchmarks, as a fraction of each
/// dimension's range over the training demos.
pub const PROMP_VIA_STD: f64 = 1e-3;

/// The start-conditioned ProMP baseline of the few-demos and pose
/// benchmarks: a [`ProMp`] of [`PROMP_WEIGHTS`] basis functions per
/// dimension fitted to `demos` (`d_y` values per row), conditioned at
/// phase 0 on `start` with a standard deviation of [`PROMP_VIA_STD`] times
/// each dimension's range (`ranges`, at least 1e-9), its mean read at
/// `phases` (`phases.len() x d_y`, row-major).
pub(crate) fn promp_from_start(
    demos: &[Trajectory],
    d_y: usize,
    ranges: &[f64],
    start: &[f64],
    phases: &[f64],
) -> Result<Vec<f64>> {
    let fitted = ProMp::fit(
        d_y,
        demos,
        &ProMpConfig {
            weights_per_dim: PROMP_WEIGHTS,
            ..ProMpConfig::default()
        },
    )?;
    let mut y_cov = vec![0.0; d_y * d_y];
    for k in 0..d_y {
        let sd = PROMP_VIA_STD * ranges[k].max(1e-9);
        y_cov[k * d_y + k] = sd * sd;
    }
    Ok(fitted
        .condition_position(start, &y_cov, 0.0, 1.0)?
        .mean_trajectory(phases)?)
}

/// Scores the ProMP baseline on one held-out demo: a [`ProMp`] of
/// [`PROMP_WEIGHTS`] basis functions per dimension (EM with the
/// package's defaults) fitted to `training` (each `PHASES x d_y` on the
/// evenly spaced grid, as [`cnmp_train::Demo::resample`] gives), conditioned for each
/// protocol on the held-out demo's rows at the via-point phases (one
/// after another, variance [`PROMP_Y_COV`] per dimension), its mean and
/// variance read at the [`PHASES`] phases (its coverage uses the std of
/// the trajectory distribution, without observation noise). The RMSEs are
/// what `../shared/reference/lasa_promp.py` computes with
/// `movement_primitives` (`cnmp-bench/ci/promp-vs-python.sh` checks it
/// fold by fold).
pub fn score_promp(training: &[Vec<f64>], held: &[f64], d_y: usize) -> Result<Vec<ProtocolScore>> {
    let grid: Vec<f64> = (0..PHASES).map(grid_phase).collect();
    let demos: Vec<Trajectory> = training.iter().map(|y| Trajectory::new(&grid, y)).collect();
    let config = ProMpConfig {
        weights_per_dim: PROMP_WEIGHTS,
        ..ProMpConfig::default()
    };
    let fitted = ProMp::fit(d_y, &demos, &config)?;
    let mut y_cov = vec![0.0; d_y * d_y];
    for k in 0..d_y {
        y_cov[k * d_y + k] = PROMP_Y_COV;
    }
    let mut out = Vec::with_capacity(PROTOCOLS.len());
    for p in &PROTOCOLS {
        let mut q = fitted.clone();
        for &ph in p.phases {
            let i = phase_index(ph);
            q = q.condition_position(&held[i * d_y..(i + 1) * d_y], &y_cov, grid[i], 1.0)?;
        }
        let mean = q.mean_trajectory(&grid)?;
        let std: Vec<f64> = q.var_trajectory(&grid)?.iter().map(|v| v.sqrt()).collect();
        out.push(protocol_score(p, &mean, &std, held, d_y));
    }
    Ok(out)
}

/// The ProMP baseline ([`score_promp`]) on the fold of `shape` that holds
/// out demo `held_out`; no network is trained.
pub fn promp_fold(shape: &Shape, held_out: usize) -> Result<Vec<ProtocolScore>> {
    let (training, held) = split(shape, held_out)?;
    score_promp(&training, &held, shape.data.d_y())
}

/// The training demos and the held-out one of a fold, resampled to the
/// [`PHASES`] grid.
fn split(shape: &Shape, held_out: usize) -> Result<(Vec<Vec<f64>>, Vec<f64>)> {
    let n = shape.data.demos.len();
    if held_out >= n {
        return Err(Error::Dataset(format!(
            "shape `{}` has {n} demos; there is no demo {held_out} to hold out",
            shape.name
        )));
    }
    let training = (0..n)
        .filter(|&k| k != held_out)
        .map(|k| shape.data.demos[k].resample(PHASES))
        .collect();
    Ok((training, shape.data.demos[held_out].resample(PHASES)))
}

fn protocol_score(
    p: &Protocol,
    mean: &[f64],
    std: &[f64],
    held: &[f64],
    d_y: usize,
) -> ProtocolScore {
    let via_error = p
        .phases
        .iter()
        .map(|&ph| {
            let i = phase_index(ph);
            let row = i * d_y..(i + 1) * d_y;
            rmse(&mean[row.clone()], &held[row], d_y)
        })
        .fold(0.0, f64::max);
    ProtocolScore {
        rmse: rmse(mean, held, d_y),
        via_error,
        coverage_2std: coverage_2std(mean, std, held),
    }
}

/// The outcome of one fold (serialisable, to cross processes: its JSON
/// round trip is exact).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FoldResult {
    /// Shape name.
    pub shape: String,
    /// Index of the held-out demo.
    pub held_out: usize,
    /// One score per entry of [`PROTOCOLS`], of the model made to pass
    /// through its via-points when the settings ask for it.
    pub scores: Vec<ProtocolScore>,
    /// The same for the trained model alone.
    pub raw: Vec<ProtocolScore>,
    /// The same for the ProMP baseline ([`score_promp`]).
    pub promp: Vec<ProtocolScore>,
    /// The smoothness of the scored mean per protocol ([`smoothness_of`]).
    pub smoothness: Vec<Smoothness>,
    /// RMSE of the mean training demo.
    pub mean_demo: f64,
    /// Training steps done.
    pub steps: u64,
    /// Training seconds.
    pub seconds: f64,
}

/// The conditioned prediction of one protocol, `PHASES x d_y` each.
#[derive(Clone, Debug, PartialEq)]
pub struct Conditioned {
    /// Predicted means.
    pub mean: Vec<f64>,
    /// Predicted standard deviations.
    pub std: Vec<f64>,
}

/// Scores `model` against one held-out demo (`PHASES x d_y`, on the
/// evenly spaced grid): for each protocol the prediction and its score.
pub fn score(model: &dyn Predictor, held: &[f64]) -> Result<Vec<(Conditioned, ProtocolScore)>> {
    let d_y = model.d_y();
    let grid: Vec<f64> = (0..PHASES).map(grid_phase).collect();
    let out = conditioned(model, held, &grid)?
        .into_iter()
        .zip(&PROTOCOLS)
        .map(|(one, p)| {
            let s = protocol_score(p, &one.mean, &one.std, held, d_y);
            (one, s)
        })
        .collect();
    Ok(out)
}

/// `model` conditioned per protocol on the via-points of `held` (`PHASES x
/// d_y`, on the evenly spaced grid) and queried at `phases`.
fn conditioned(model: &dyn Predictor, held: &[f64], phases: &[f64]) -> Result<Vec<Conditioned>> {
    let d_y = model.d_y();
    let tp: Vec<f64> = vec![0.0; model.d_tp()];
    let mut batch = Batch::new(model.d_tp(), d_y);
    for p in &PROTOCOLS {
        batch.begin_set();
        for &ph in p.phases {
            let i = phase_index(ph);
            batch.observe(grid_phase(i), &tp, &held[i * d_y..(i + 1) * d_y])?;
        }
        for &t in phases {
            batch.query(t, &tp)?;
        }
    }
    let pred = model.predict(&batch)?;
    Ok((0..PROTOCOLS.len())
        .map(|s| {
            let r = pred.set_range(s);
            Conditioned {
                mean: pred.mean[r.start * d_y..r.end * d_y].to_vec(),
                std: pred.std[r.start * d_y..r.end * d_y].to_vec(),
            }
        })
        .collect())
}

/// The smoothness of `model`'s mean per protocol, conditioned as
/// [`score`] conditions it (`held` is `demo` on the [`PHASES`] grid),
/// at [`SMOOTHNESS_PHASES`] evenly spaced phases, against `demo` resampled
/// there by a natural cubic spline through its samples.
pub fn smoothness_of(model: &dyn Predictor, held: &[f64], demo: &Demo) -> Result<Vec<Smoothness>> {
    let d_y = model.d_y();
    let t = even_phases(0.0, 1.0, SMOOTHNESS_PHASES);
    let reference = spline_resample(&demo.phase, &demo.values, d_y, &t);
    Ok(conditioned(model, held, &t)?
        .iter()
        .map(|c| smoothness(&t, &c.mean, &reference, d_y))
        .collect())
}

/// The pass-through length the benchmark uses unless told otherwise (the
/// core's one default).
pub use cnmp_core::DEFAULT_PASS_THROUGH;

/// Settings of a run of the benchmark, checked once ([`Settings::check`]):
///
/// | setting | default | range |
/// |---|---|---|
/// | `train` | the training defaults | as [`TrainConfig`] (its `time_budget` is the fold's) |
/// | `pass_through` | [`DEFAULT_PASS_THROUGH`] | `auto`, `off`, a kernel length > 0 ([`PassThroughSetting`]) |
/// | `folds`, `time_budget_per_fold`, `jobs` | all, 10 s, 1 | as [`FoldConfig`] |
#[derive(Clone, Debug, PartialEq)]
pub struct BenchConfig {
    /// Training settings of each fold.
    pub train: TrainConfig,
    /// How the conditioned mean meets the via-points ([`cnmp_core::PassThrough`]);
    /// [`PassThroughSetting::Off`] scores the model alone.
    pub pass_through: PassThroughSetting,
    /// The folds, their time budget and the threads.
    pub folds: FoldConfig,
}

impl Default for BenchConfig {
    fn default() -> Self {
        BenchConfig {
            train: TrainConfig::default(),
            pass_through: PassThroughSetting::Length(DEFAULT_PASS_THROUGH),
            folds: FoldConfig::default(),
        }
    }
}

impl Settings for BenchConfig {
    type Error = Error;

    fn validate(&self) -> Result<()> {
        self.pass_through.validate()?;
        self.folds.validate()?;
        let train = self.folds.train(&self.train);
        train.validate()?;
        Ok(train.check_memory(self.folds.jobs, "jobs")?)
    }
}

/// Trains on every demo of `shape` but `held_out` and scores the model.
/// Returns the fold's result and the model.
pub fn run_fold(
    shape: &Shape,
    held_out: usize,
    config: &impl AsChecked<BenchConfig>,
) -> Result<(FoldResult, Cnmp)> {
    let config = config.as_checked()?;
    let (training, held) = split(shape, held_out)?;
    let d_y = shape.data.d_y();
    let mut data = shape.data.clone();
    data.demos.remove(held_out);
    // Every remaining demo is trained on: none is the held-out one.
    for d in &mut data.demos {
        d.validation = false;
    }
    let mut mean = vec![0.0; PHASES * d_y];
    for d in &training {
        for (m, v) in mean.iter_mut().zip(d) {
            *m += v / training.len() as f64;
        }
    }
    let promp = score_promp(&training, &held, d_y)?;
    let report = train(&data, &config.folds.train(&config.train), &mut |_| {})?;
    let only = |v: Vec<(Conditioned, ProtocolScore)>| v.into_iter().map(|(_, s)| s).collect();
    let raw: Vec<ProtocolScore> = only(score(&report.model, &held)?);
    let demo = &shape.data.demos[held_out];
    let (scores, smoothness) = match config.pass_through.wrap(&report.model)? {
        Some(through) => (
            only(score(&through, &held)?),
            smoothness_of(&through, &held, demo)?,
        ),
        None => (raw.clone(), smoothness_of(&report.model, &held, demo)?),
    };
    Ok((
        FoldResult {
            shape: shape.name.clone(),
            held_out,
            scores,
            raw,
            promp,
            smoothness,
            mean_demo: rmse(&mean, &held, d_y),
            steps: report.steps,
            seconds: report.seconds,
        },
        report.model,
    ))
}

/// The benchmark's folds, run by [`crate::run`]: [`run_fold`] of every
/// shape.
impl FoldBench for BenchConfig {
    type Fold = FoldResult;
    const SHAPE: &'static str = "shape";

    fn folds(&self) -> &FoldConfig {
        &self.folds
    }

    fn fold(config: &Checked<Self>, shape: &Shape, held_out: usize) -> Result<FoldResult> {
        run_fold(shape, held_out, config).map(|(r, _)| r)
    }
}

/// Mean scores over a set of folds.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// Mean RMSE per protocol, in [`PROTOCOLS`] order.
    pub rmse: Vec<f64>,
    /// The same for the trained model alone (no pass-through).
    pub raw_rmse: Vec<f64>,
    /// Largest via-point error of the trained model alone.
    pub raw_via_error_max: f64,
    /// Mean RMSE of the ProMP baseline per protocol ([`score_promp`]).
    pub promp: Vec<f64>,
    /// Mean over the folds of the 2-std coverage of the scored prediction
    /// per protocol ([`coverage_2std`]; the pooled fraction when every
    /// shape has the same number of value dimensions).
    pub coverage_2std: Vec<f64>,
    /// [`Summary::rmse`] divided by [`Summary::promp`], per protocol (the
    /// ratio of the means; below 1: better than ProMP).
    pub ratio_to_promp: Vec<f64>,
    /// Mean RMSE of the mean training demo.
    pub mean_demo: f64,
    /// Largest via-point error of any fold and protocol.
    pub via_error_max: f64,
    /// Mean via-point error (per fold and protocol, the largest of its
    /// via-points).
    pub via_error_mean: f64,
    /// The largest smoothness ratios of any fold, per protocol.
    pub smoothness_max: Vec<Smoothness>,
    /// Number of folds.
    pub folds: usize,
}

/// Means of `folds` (all, or one shape's).
pub fn summarise<'a>(folds: impl IntoIterator<Item = &'a FoldResult>) -> Summary {
    let mut rmse = vec![0.0; PROTOCOLS.len()];
    let mut raw_rmse = vec![0.0; PROTOCOLS.len()];
    let mut promp = vec![0.0; PROTOCOLS.len()];
    let mut coverage = vec![0.0; PROTOCOLS.len()];
    let (mut mean_demo, mut via_max, mut via_sum, mut n) = (0.0, 0.0f64, 0.0, 0usize);
    let mut raw_via_max = 0.0f64;
    let mut smooth = vec![Smoothness::default(); PROTOCOLS.len()];
    for f in folds {
        for (m, s) in smooth.iter_mut().zip(&f.smoothness) {
            *m = m.max(*s);
        }
        for (r, s) in raw_rmse.iter_mut().zip(&f.raw) {
            *r += s.rmse;
            raw_via_max = raw_via_max.max(s.via_error);
        }
        for ((r, c), s) in rmse.iter_mut().zip(&mut coverage).zip(&f.scores) {
            *r += s.rmse;
            *c += s.coverage_2std;
            via_max = via_max.max(s.via_error);
            via_sum += s.via_error;
        }
        for (r, s) in promp.iter_mut().zip(&f.promp) {
            *r += s.rmse;
        }
        mean_demo += f.mean_demo;
        n += 1;
    }
    let d = n.max(1) as f64;
    let rmse: Vec<f64> = rmse.into_iter().map(|r| r / d).collect();
    let promp: Vec<f64> = promp.into_iter().map(|r| r / d).collect();
    Summary {
        ratio_to_promp: rmse.iter().zip(&promp).map(|(r, p)| r / p).collect(),
        rmse,
        promp,
        coverage_2std: coverage.into_iter().map(|c| c / d).collect(),
        raw_rmse: raw_rmse.into_iter().map(|r| r / d).collect(),
        raw_via_error_max: raw_via_max,
        mean_demo: mean_demo / d,
        via_error_max: via_max,
        via_error_mean: via_sum / (d * PROTOCOLS.len() as f64),
        smoothness_max: smooth,
        folds: n,
    }
}
