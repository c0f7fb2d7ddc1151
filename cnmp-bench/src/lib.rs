//! # cnmp-bench
//!
//! The benchmarks that measure the toolkit on real demonstrations, and the
//! research programs that chose its defaults; the library crates only use
//! the numbers they produced (docs/RESULTS.md).
//!
//! - [`lasa`]: the leave-one-demo-out via-point benchmark on real
//!   demonstrations (the LASA handwriting set), against the mean demo and a
//!   ProMP (crate `promp`), with the 2-std coverage of each prediction.
//! - [`few_demos`]: three demos of a task, leave one out, the held-out
//!   start outside the others' range (LASA shapes and a synthetic 7-joint
//!   set), against the mean demo and a ProMP.
//! - [`poses`]: held-out orientation error on demos with orientation
//!   groups against Markley's mean and a ProMP, the sign-flip experiment,
//!   and the LASA-like orientation set.
//! - [`FoldConfig`], [`FoldBench`] and [`run`]: which folds either runs,
//!   with what time budget, on how many threads ([`FoldConfig::work`]: the
//!   folds, for a front end that hands them to an executor of its own).
//! - [`lasa_json`] and [`few_demos_json`]: a run's results as the JSON
//!   summary every front end returns; a fold's `Display` is its progress
//!   line, and a fold crosses processes through serde.
//!
//! ```
//! use cnmp_bench::few_demos::{self, FewConfig};
//! use cnmp_train::TrainConfig;
//!
//! let set = few_demos::synthetic(0);
//! let config = FewConfig {
//!     train: TrainConfig { steps: 50, validate_every: 50, ..TrainConfig::default() },
//!     ..FewConfig::default()
//! };
//! let (fold, _model) = few_demos::run_fold(&set, 0, &config)?;
//! assert!(fold.start_error < 1e-6); // the prediction meets the start
//! # Ok::<(), cnmp_bench::Error>(())
//! ```
//!
//! Example programs (research, over `../shared/data/lasa`):
//! `cargo run -p cnmp-bench --example lasa_promp -- ../shared/data/lasa`
//! (the benchmark's ProMP baseline fold by fold, which
//! `cnmp-bench/ci/promp-vs-python.sh` compares with the Python package);
//! `cargo run -p cnmp-bench --example pass_through_lengths --
//! ../shared/data/lasa` (the pass-through length training records for each
//! built-in set, the synthetic few-demos set and each shape);
//! `cargo run --release -p cnmp-bench --example lasa_explore -- ...` (the
//! screen of training settings on LASA folds); `cargo run --release -p
//! cnmp-bench --example adam_rounding` (how far Adam's rounding moves
//! training).

mod error;
pub mod few_demos;
mod folds;
pub mod lasa;
pub mod poses;
mod report;
mod shapes;

pub use error::{Error, Result};
pub use folds::{run, FoldBench, FoldConfig, Folds, MAX_JOBS};
pub use report::{few_demos_json, lasa_json, length_words};
