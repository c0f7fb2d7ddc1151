//! # cnmp-train
//!
//! Training for [`cnmp_core::Cnmp`]: datasets, sampling, Adam, validation
//! and checkpoints.

mod adam;
mod builtin;
mod dataset;
mod error;
mod eval;
mod load;
mod trainer;

pub use adam::{Adam, AdamConfig};
pub use builtin::BUILTIN_DATASETS;
pub use dataset::{phase_of, Dataset, Demo};
pub use error::{Error, Result};
pub use eval::{demo_metrics, evaluate, tp_label, EvalReport, GroupMetrics, Metrics};
pub use trainer::{
    resume, train, LrSchedule, Progress, Sampler, StopReason, TrainConfig, TrainReport,
};
