//! The via-point generalisation benchmark on real demonstrations (the LASA
//! handwriting set, or any folder of shape folders laid out like it).
//!
//! Per shape, leave one demo out, train on the others, condition on
//! via-points of the held-out demo at phases {0}, {0, 0.5} and
//! {0, 0.33, 0.66}, predict [`PHASES`] evenly spaced phases and take the
//! RMSE (Euclidean over the value dimensions, in data units) of the
//! predicted mean against the held-out demo resampled to the same phases.
//! The mean of the training demos is scored too, as the baseline that
//! knows nothing of the via-points.

use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use cnmp_core::{Batch, Cnmp, PassThrough, Predictor};

use crate::config::TrainConfig;
use crate::dataset::{Dataset, Demo};
use crate::error::{Error, Result};
use crate::sampler::interpolate;
use crate::trainer::train;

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

/// One shape: its name (the folder's) and its demos.
#[derive(Clone, Debug)]
pub struct Shape {
    /// Folder name.
    pub name: String,
    /// The demos, all training.
    pub data: Dataset,
}

/// Loads every sub-folder of `dir` that holds CSV files as a shape, sorted
/// by name. Errors name the folder or file that is wrong.
pub fn load_shapes(dir: &Path) -> Result<Vec<Shape>> {
    let entries = std::fs::read_dir(dir).map_err(|source| Error::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut dirs = Vec::new();
    for e in entries {
        let e = e.map_err(|source| Error::Io {
            path: dir.to_path_buf(),
            source,
        })?;
        let p = e.path();
        if p.is_dir() && has_csv(&p) {
            dirs.push(p);
        }
    }
    dirs.sort();
    if dirs.is_empty() {
        return Err(Error::Dataset(format!(
            "{}: no shape folders (sub-folders with CSV demos)",
            dir.display()
        )));
    }
    dirs.into_iter()
        .map(|p| {
            let data = Dataset::from_dir(&p, None)?;
            let name = p
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            if data.demos.len() < 3 {
                return Err(Error::Dataset(format!(
                    "{}: {} demos; leaving one out needs at least 3",
                    p.display(),
                    data.demos.len()
                )));
            }
            if data.d_tp() > 0 {
                return Err(Error::Dataset(format!(
                    "{}: the benchmark takes demos without task parameters",
                    p.display()
                )));
            }
            Ok(Shape { name, data })
        })
        .collect()
}

fn has_csv(dir: &Path) -> bool {
    std::fs::read_dir(dir).is_ok_and(|mut it| {
        it.any(|e| {
            e.is_ok_and(|e| {
                e.path()
                    .extension()
                    .is_some_and(|x| x.eq_ignore_ascii_case("csv"))
            })
        })
    })
}

/// `demo` resampled to `n` evenly spaced phases, `n x d_y` row-major.
pub fn resample(demo: &Demo, n: usize, d_y: usize) -> Vec<f64> {
    (0..n)
        .flat_map(|i| interpolate(demo, i as f64 / (n - 1).max(1) as f64, d_y))
        .collect()
}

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

/// How one protocol went on one held-out demo.
#[derive(Clone, Debug, PartialEq)]
pub struct ProtocolScore {
    /// RMSE of the conditioned mean against the held-out demo.
    pub rmse: f64,
    /// Largest distance between the conditioned mean and a via-point, at
    /// the via-point's phase.
    pub via_error: f64,
}

/// The outcome of one fold.
#[derive(Clone, Debug)]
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
    let tp: Vec<f64> = vec![0.0; model.d_tp()];
    let step = 1.0 / (PHASES - 1) as f64;
    let mut batch = Batch::new(model.d_tp(), d_y);
    for p in &PROTOCOLS {
        batch.begin_set();
        for &ph in p.phases {
            let i = phase_index(ph);
            batch.observe(i as f64 * step, &tp, &held[i * d_y..(i + 1) * d_y])?;
        }
        for i in 0..PHASES {
            batch.query(i as f64 * step, &tp)?;
        }
    }
    let pred = model.predict(&batch)?;
    let mut out = Vec::with_capacity(PROTOCOLS.len());
    for (s, p) in PROTOCOLS.iter().enumerate() {
        let r = pred.set_range(s);
        let one = Conditioned {
            mean: pred.mean[r.start * d_y..r.end * d_y].to_vec(),
            std: pred.std[r.start * d_y..r.end * d_y].to_vec(),
        };
        let via_error = p
            .phases
            .iter()
            .map(|&ph| {
                let i = phase_index(ph);
                let row = i * d_y..(i + 1) * d_y;
                rmse(&one.mean[row.clone()], &held[row], d_y)
            })
            .fold(0.0, f64::max);
        let rmse = rmse(&one.mean, held, d_y);
        out.push((one, ProtocolScore { rmse, via_error }));
    }
    Ok(out)
}

/// The pass-through length the benchmark uses unless told otherwise (the
/// core's one default).
pub use cnmp_core::DEFAULT_PASS_THROUGH;

/// Settings of a benchmark run.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchConfig {
    /// Training settings of each fold (with its time budget).
    pub train: TrainConfig,
    /// Length scale (phase) of [`PassThrough`], which bends the conditioned
    /// mean through the via-points; `None` scores the model alone.
    pub pass_through: Option<f64>,
}

/// Trains on every demo of `shape` but `held_out` and scores the model.
/// Returns the fold's result and the model.
pub fn run_fold(
    shape: &Shape,
    held_out: usize,
    config: &BenchConfig,
) -> Result<(FoldResult, Cnmp)> {
    let n = shape.data.demos.len();
    if held_out >= n {
        return Err(Error::Dataset(format!(
            "shape `{}` has {n} demos; there is no demo {held_out} to hold out",
            shape.name
        )));
    }
    let d_y = shape.data.d_y();
    let mut data = shape.data.clone();
    let held_demo = data.demos.remove(held_out);
    // Every remaining demo is trained on: none is the held-out one.
    for d in &mut data.demos {
        d.validation = false;
    }
    let held = resample(&held_demo, PHASES, d_y);
    let mut mean = vec![0.0; PHASES * d_y];
    for d in &data.demos {
        for (m, v) in mean.iter_mut().zip(resample(d, PHASES, d_y)) {
            *m += v / data.demos.len() as f64;
        }
    }
    let report = train(&data, &config.train, &mut |_| {})?;
    let only = |v: Vec<(Conditioned, ProtocolScore)>| v.into_iter().map(|(_, s)| s).collect();
    let raw: Vec<ProtocolScore> = only(score(&report.model, &held)?);
    let scores = match config.pass_through {
        Some(length) => only(score(&PassThrough::new(&report.model, length)?, &held)?),
        None => raw.clone(),
    };
    Ok((
        FoldResult {
            shape: shape.name.clone(),
            held_out,
            scores,
            raw,
            mean_demo: rmse(&mean, &held, d_y),
            steps: report.steps,
            seconds: report.seconds,
        },
        report.model,
    ))
}

/// Runs the folds `held_out` (every demo when `None`) of every shape, on
/// `jobs` threads, calling `done` after each fold (from the worker
/// threads, one at a time). Results are in shape, then fold order.
pub fn run(
    shapes: &[Shape],
    held_out: Option<&[usize]>,
    config: &BenchConfig,
    jobs: usize,
    done: &(dyn Fn(&FoldResult, usize, usize) + Sync),
) -> Result<Vec<FoldResult>> {
    let mut work = Vec::new();
    for (s, shape) in shapes.iter().enumerate() {
        match held_out {
            Some(h) => work.extend(h.iter().map(|&h| (s, h))),
            None => work.extend((0..shape.data.demos.len()).map(|h| (s, h))),
        }
    }
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Result<FoldResult>>>> =
        Mutex::new((0..work.len()).map(|_| None).collect());
    let finished = AtomicUsize::new(0);
    std::thread::scope(|scope| {
        for _ in 0..jobs.clamp(1, work.len().max(1)) {
            scope.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(&(s, h)) = work.get(k) else { break };
                let r = run_fold(&shapes[s], h, config).map(|(r, _)| r);
                let mut all = results.lock().unwrap_or_else(|e| e.into_inner());
                if let Ok(fold) = &r {
                    done(
                        fold,
                        finished.fetch_add(1, Ordering::Relaxed) + 1,
                        work.len(),
                    );
                }
                let failed = r.is_err();
                all[k] = Some(r);
                if failed {
                    // Stop handing out work: the first error is reported.
                    next.store(work.len(), Ordering::Relaxed);
                }
            });
        }
    });
    let all = results.into_inner().unwrap_or_else(|e| e.into_inner());
    all.into_iter().flatten().collect()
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
    /// Mean RMSE of the mean training demo.
    pub mean_demo: f64,
    /// Largest via-point error of any fold and protocol.
    pub via_error_max: f64,
    /// Mean via-point error (per fold and protocol, the largest of its
    /// via-points).
    pub via_error_mean: f64,
    /// Number of folds.
    pub folds: usize,
}

/// Means of `folds` (all, or one shape's).
pub fn summarise<'a>(folds: impl IntoIterator<Item = &'a FoldResult>) -> Summary {
    let mut rmse = vec![0.0; PROTOCOLS.len()];
    let mut raw_rmse = vec![0.0; PROTOCOLS.len()];
    let (mut mean_demo, mut via_max, mut via_sum, mut n) = (0.0, 0.0f64, 0.0, 0usize);
    let mut raw_via_max = 0.0f64;
    for f in folds {
        for (r, s) in raw_rmse.iter_mut().zip(&f.raw) {
            *r += s.rmse;
            raw_via_max = raw_via_max.max(s.via_error);
        }
        for (r, s) in rmse.iter_mut().zip(&f.scores) {
            *r += s.rmse;
            via_max = via_max.max(s.via_error);
            via_sum += s.via_error;
        }
        mean_demo += f.mean_demo;
        n += 1;
    }
    let d = n.max(1) as f64;
    Summary {
        rmse: rmse.into_iter().map(|r| r / d).collect(),
        raw_rmse: raw_rmse.into_iter().map(|r| r / d).collect(),
        raw_via_error_max: raw_via_max,
        mean_demo: mean_demo / d,
        via_error_max: via_max,
        via_error_mean: via_sum / (d * PROTOCOLS.len() as f64),
        folds: n,
    }
}
