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
//! - [`Profile`] ([`Dataset::profile`], module [`profile`]): the one place
//!   where training chooses from its data: the kernel length with which a
//!   model's predictions pass through their observations
//!   ([`Dataset::pass_through_length`]), whether it adds noise to its
//!   observations ([`ObsNoise::Auto`], the default), and how often a task
//!   observes its start; recorded in the model file and the report.
//!
//! The benchmarks and research programs that chose these defaults live in
//! the crate `cnmp-bench`.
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
//! Example program: `cargo run --release -p cnmp-train --example
//! train_updown`.

mod adam;
mod builtin;
mod checkpoint;
mod config;
mod dataset;
mod error;
mod eval;
mod load;
mod options;
mod orientation;
pub mod profile;
mod rescue;
mod sampler;
pub mod smoothness;
mod trainer;

pub use adam::{Adam, AdamConfig, AdamFloat, AdamStep};
pub use builtin::{BUILTIN_DATASETS, TWO_ARMS_SKILLS};
pub use checkpoint::Checkpoint;
pub use config::{
    LrSchedule, TrainConfig, DEFAULT_PHASE_SCALE, MAX_ACTIVATIONS, MAX_BATCH, MAX_SET,
};
pub use dataset::{phase_of, Dataset, Demo, MAX_MAGNITUDE};
pub use error::{Error, Result};
pub use eval::{
    demo_metrics, evaluate, tp_label, AngleMetrics, EvalReport, GroupMetrics, Metrics, EVAL_CHUNK,
};
pub use load::LoadConfig;
pub use options::{PhaseScale, TrainOverrides};
pub use orientation::{recorder_orientation, RECORDER_ORIENTATION, REFERENCE_PATH_POINTS};
pub use profile::{ObsNoise, Profile, MAX_OBS_NOISE};
pub use rescue::{rescue, rescued_words};
pub use sampler::{Augment, Sampler};
pub use trainer::{
    resume, train, train_with, Progress, StopReason, TrainReport, INTERRUPT_CHECK_S,
};
