//! # cnmp-train
//!
//! Training for [`cnmp_core::Cnmp`]: datasets, sampling, Adam, validation
//! and checkpoints.

mod dataset;
mod error;

pub use dataset::{phase_of, Dataset, Demo};
pub use error::{Error, Result};
