//! # cnmp-train
//!
//! Training for [`cnmp_core::Cnmp`]: datasets, sampling, Adam, validation
//! and checkpoints.
//!
//! Main types:
//! - [`Dataset`]: demonstrations with their task parameters and skills, from
//!   a folder of CSV files ([`Dataset::from_dir`], with an optional
//!   `dataset.toml` manifest) or a built-in set ([`Dataset::builtin`]).
//! - [`TrainConfig`] and [`train`] / [`resume`]: the training loop (sampling
//!   of condition sets and targets, Adam, learning-rate schedule, validation,
//!   best-model keeping, early stop, time budget, atomic checkpoints).
//! - [`Sampler`] and [`Augment`]: training batches, with synthetic demos
//!   mixed from the demos of each skill so that a few real demonstrations
//!   generalise (the default: Gaussian mixes with the demos' own spread).
//! - [`evaluate`]: the thesis table (MSE, MAE, RMSE by demonstrated /
//!   interpolated demos and task parameter).
//! - [`lasa`]: the leave-one-demo-out via-point benchmark on real
//!   demonstrations (the LASA handwriting set), against the mean demo and a
//!   ProMP (crate `promp`), with the 2-std coverage of each prediction.
//! - [`few_demos`]: three demos of a task, leave one out, the held-out
//!   start outside the others' range (LASA shapes and a synthetic 7-joint
//!   set), against the mean demo and a ProMP.
//! - [`Dataset::pass_through_length`]: the kernel length with which a
//!   model's predictions pass through their observations, chosen from the
//!   training demos by leave-one-demo-out and recorded in the model.
//! - [`Dataset::obs_noise_choice`] and [`ObsNoise`]: whether training adds
//!   noise to its observations ([`ObsNoise::Auto`], the default), decided
//!   from the training demos by leave-one-demo-out.
//!
//! ```
//! use cnmp_train::{evaluate, train, Dataset, TrainConfig};
//!
//! let data = Dataset::builtin("updown")?;
//! let config = TrainConfig { steps: 300, validate_every: 100, ..TrainConfig::default() };
//! let report = train(&data, &config, &mut |p| eprintln!("step {}", p.step))?;
//! let table = evaluate(&report.model, &data)?;
//! assert_eq!(table.interpolated.len(), 2); // tp 1 and tp 2
//! assert!(report.best_valid_mse.is_finite());
//! # Ok::<(), cnmp_train::Error>(())
//! ```
//!
//! Example programs: `cargo run --release -p cnmp-train --example
//! train_updown`; `cargo run -p cnmp-train --example lasa_promp --
//! ../shared/data/lasa` (the benchmark's ProMP baseline fold by fold);
//! `cargo run -p cnmp-train --example pass_through_lengths --
//! ../shared/data/lasa` (the pass-through length training records for
//! each built-in set, the synthetic few-demos set and each shape).

mod adam;
mod builtin;
mod checkpoint;
mod config;
mod dataset;
mod error;
mod eval;
pub mod few_demos;
pub mod lasa;
mod load;
mod noise_choice;
mod options;
mod pass_length;
mod sampler;
pub mod smoothness;
mod trainer;

pub use adam::{Adam, AdamConfig, AdamFloat, AdamStep};
pub use builtin::{BUILTIN_DATASETS, TWO_ARMS_SKILLS};
pub use checkpoint::Checkpoint;
pub use config::{LrSchedule, TrainConfig, MAX_ACTIVATIONS, MAX_BATCH, MAX_SET};
pub use dataset::{phase_of, Dataset, Demo, MAX_MAGNITUDE};
pub use error::{Error, Result};
pub use eval::{demo_metrics, evaluate, tp_label, EvalReport, GroupMetrics, Metrics, EVAL_CHUNK};
pub use load::LoadConfig;
pub use noise_choice::{
    obs_noise_candidates, ObsNoise, AUTO_OBS_NOISE, FEW_DEMOS_OBS_NOISE, START_EXPLAINS,
};
pub use options::TrainOverrides;
pub use pass_length::{
    pass_through_candidates, LOO_PHASES, PASS_THROUGH_CANDIDATES, PASS_THROUGH_MAX,
    PASS_THROUGH_MIN,
};
pub use sampler::{Augment, Sampler};
pub use trainer::{
    resume, train, train_with, Progress, StopReason, TrainReport, INTERRUPT_CHECK_S,
};
