//! Which folds a benchmark runs and how ([`FoldConfig`]), and running
//! them on a few threads.

use std::fmt;
use std::str::FromStr;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use cnmp_core::{AsChecked, Checked, Settings};
use cnmp_train::TrainConfig;

use crate::error::{Error, Result};
use crate::shapes::Shape;

/// Largest number of folds trained at once ([`FoldConfig::jobs`]).
pub const MAX_JOBS: usize = 1024;

/// The demos a benchmark holds out, one fold each: the value of `--folds`.
///
/// ```
/// use cnmp_bench::Folds;
/// assert_eq!("all".parse::<Folds>()?, Folds::All);
/// assert_eq!("0, 3".parse::<Folds>()?, Folds::Only(vec![0, 3]));
/// assert!("first".parse::<Folds>().is_err());
/// # Ok::<(), cnmp_bench::Error>(())
/// ```
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum Folds {
    /// Every demo of every shape.
    #[default]
    All,
    /// These demo indices (0, 1, ...) of every shape.
    Only(Vec<usize>),
}

impl FromStr for Folds {
    type Err = Error;

    /// `all`, or comma-separated demo indices.
    fn from_str(s: &str) -> Result<Self> {
        if s.trim() == "all" {
            return Ok(Folds::All);
        }
        s.split(',')
            .map(|p| {
                p.trim()
                    .parse::<usize>()
                    .map_err(|_| Error::InvalidSetting {
                        name: "folds",
                        reason: format!(
                            "`{p}` is not a demo index (give `all` or indices such as 0,3)"
                        ),
                    })
            })
            .collect::<Result<Vec<_>>>()
            .map(Folds::Only)
    }
}

impl fmt::Display for Folds {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Folds::All => f.write_str("all"),
            Folds::Only(v) => {
                let parts: Vec<String> = v.iter().map(usize::to_string).collect();
                f.write_str(&parts.join(","))
            }
        }
    }
}

/// Which folds a benchmark runs and how, shared by
/// [`BenchConfig`](crate::lasa::BenchConfig) and
/// [`FewConfig`](crate::few_demos::FewConfig):
///
/// | setting | default | range |
/// |---|---|---|
/// | `folds` | `all` | `all`, demo indices that every shape has |
/// | `time_budget_per_fold` | 10 s | seconds > 0, finite; none: the step count alone |
/// | `jobs` | 1 | 1..=1024 (folds trained at once, one thread each) |
#[derive(Clone, Debug, PartialEq)]
pub struct FoldConfig {
    /// The held-out demos.
    pub folds: Folds,
    /// Largest training time of each fold, in seconds (each fold's
    /// [`TrainConfig::time_budget`]); `None` leaves the folds to the step
    /// count.
    pub time_budget_per_fold: Option<f64>,
    /// Folds trained at once, one thread each.
    pub jobs: usize,
}

impl Default for FoldConfig {
    fn default() -> Self {
        FoldConfig {
            folds: Folds::All,
            time_budget_per_fold: Some(10.0),
            jobs: 1,
        }
    }
}

impl FoldConfig {
    /// Checks the time budget and the number of jobs.
    pub fn validate(&self) -> Result<()> {
        if self
            .time_budget_per_fold
            .is_some_and(|b| !(b > 0.0 && b.is_finite()))
        {
            return Err(Error::InvalidSetting {
                name: "time_budget_per_fold",
                reason: "must be positive seconds".into(),
            });
        }
        if !(1..=MAX_JOBS).contains(&self.jobs) {
            return Err(Error::InvalidSetting {
                name: "jobs",
                reason: format!("must be 1..={MAX_JOBS} (one thread each)"),
            });
        }
        Ok(())
    }

    /// `train` with this per-fold time budget.
    pub(crate) fn train(&self, train: &TrainConfig) -> TrainConfig {
        TrainConfig {
            time_budget: self.time_budget_per_fold,
            ..train.clone()
        }
    }

    /// The folds to run, in the order of the results: (index of the shape
    /// in `shapes`, held-out demo), shape by shape. A front end that hands
    /// the folds to an executor of its own (Python's, a Ray cluster) runs
    /// these, each with the benchmark's `run_fold`.
    pub fn work(&self, shapes: &[Shape]) -> Vec<(usize, usize)> {
        let mut work = Vec::new();
        for (s, shape) in shapes.iter().enumerate() {
            match &self.folds {
                Folds::Only(h) => work.extend(h.iter().map(|&h| (s, h))),
                Folds::All => work.extend((0..shape.data.demos.len()).map(|h| (s, h))),
            }
        }
        work
    }

    /// Checks that every fold asked for names a demo of every shape (or
    /// set, as `kind` says); the benchmarks check it before their first
    /// fold, a front end may check it before it reports the run.
    pub fn check_shapes(&self, shapes: &[Shape], kind: &str) -> Result<()> {
        let Folds::Only(folds) = &self.folds else {
            return Ok(());
        };
        for s in shapes {
            if let Some(h) = folds.iter().find(|&&h| h >= s.data.demos.len()) {
                return Err(Error::InvalidSetting {
                    name: "folds",
                    reason: format!(
                        "{kind} `{}` has {} demos, there is no demo {h}",
                        s.name,
                        s.data.demos.len()
                    ),
                });
            }
        }
        Ok(())
    }
}

/// A benchmark of held-out folds over shapes, by its settings
/// ([`BenchConfig`](crate::lasa::BenchConfig),
/// [`FewConfig`](crate::few_demos::FewConfig)): which folds it runs and
/// how one fold runs. [`run`] runs them all.
pub trait FoldBench: Settings<Error = Error> + Sync {
    /// One fold's result.
    type Fold: Send;
    /// What the benchmark calls one of its shapes in an error (`shape`,
    /// `set`).
    const SHAPE: &'static str;
    /// Which folds run, with what time budget, on how many threads.
    fn folds(&self) -> &FoldConfig;
    /// Runs the fold of `shape` that holds out demo `held_out` (the
    /// benchmark's `run_fold`, without its model).
    fn fold(config: &Checked<Self>, shape: &Shape, held_out: usize) -> Result<Self::Fold>;
}

/// Runs the folds of `config` of every shape on its `jobs` threads,
/// calling `done` after each fold (from the worker threads, one at a
/// time) with its result, the number finished so far and the number in
/// all. A fold that some shape does not have is refused before any
/// training. The first error stops the handing out of folds and is
/// returned; otherwise the results are in shape, then fold order.
pub fn run<C: FoldBench>(
    shapes: &[Shape],
    config: &impl AsChecked<C>,
    done: &(dyn Fn(&C::Fold, usize, usize) + Sync),
) -> Result<Vec<C::Fold>> {
    let config = config.as_checked()?;
    let config: &Checked<C> = &config;
    let folds = config.folds();
    folds.check_shapes(shapes, C::SHAPE)?;
    let work = folds.work(shapes);
    run_parallel(
        &work,
        folds.jobs,
        &|&(s, h)| C::fold(config, &shapes[s], h),
        done,
    )
}

/// Runs `f` on every item of `work` on `jobs` threads, calling `done` after
/// each success (from the worker threads, one at a time) with the result,
/// the number finished so far and the number in all. The first error stops
/// the handing out of work and is returned; otherwise the results are in
/// `work`'s order.
fn run_parallel<W: Sync, R: Send>(
    work: &[W],
    jobs: usize,
    f: &(dyn Fn(&W) -> Result<R> + Sync),
    done: &(dyn Fn(&R, usize, usize) + Sync),
) -> Result<Vec<R>> {
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Result<R>>>> =
        Mutex::new((0..work.len()).map(|_| None).collect());
    let finished = AtomicUsize::new(0);
    std::thread::scope(|scope| {
        for _ in 0..jobs.clamp(1, work.len().max(1)) {
            scope.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(w) = work.get(k) else { break };
                let r = f(w);
                let mut all = results.lock().unwrap_or_else(|e| e.into_inner());
                if let Ok(r) = &r {
                    done(r, finished.fetch_add(1, Ordering::Relaxed) + 1, work.len());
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
