//! # cnmp-train
//!
//! Training for [`cnmp_core::Cnmp`]: datasets, sampling, Adam, validation
//! and checkpoints.

mod builtin;
mod dataset;
mod error;
mod load;

pub use builtin::BUILTIN_DATASETS;
pub use dataset::{phase_of, Dataset, Demo};
pub use error::{Error, Result};
