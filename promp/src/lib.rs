//! # promp
//!
//! Probabilistic movement primitives (Paraschos et al. 2013), computed as
//! the `movement_primitives` Python package (0.9.1,
//! `movement_primitives.promp.ProMP`) computes them, so that the CNMP
//! toolkit can compare itself with that widely used baseline without
//! Python. The crate knows nothing of the CNMP network.
//!
//! Main types:
//! - [`ProMp`]: a Gaussian over the weights of normalised radial basis
//!   functions (one set per value dimension). [`ProMp::fit`] learns it from
//!   demonstrations by the package's EM (`imitate`, pseudo-inverse
//!   regularised); [`ProMp::condition_position`] conditions it on a
//!   via-point (chain calls for several); [`ProMp::mean_trajectory`] and
//!   [`ProMp::var_trajectory`] read it out at given phases.
//! - [`ProMpConfig`]: weights per dimension, EM iterations and stopping
//!   threshold, basis overlap; `Default` is the package's.
//! - [`Trajectory`]: one demonstration (times and row-major values).
//!
//! Fit three demonstrations of a 1-D motion, condition on a start point,
//! read the mean:
//!
//! ```
//! use promp::{ProMp, ProMpConfig, Trajectory};
//!
//! let times: Vec<f64> = (0..50).map(|i| i as f64 / 49.0).collect();
//! let demos: Vec<Vec<f64>> = [0.8, 1.0, 1.2]
//!     .iter()
//!     .map(|a| times.iter().map(|t| a * (3.0 * t).sin()).collect())
//!     .collect();
//! let demos: Vec<Trajectory> = demos.iter().map(|y| Trajectory::new(&times, y)).collect();
//! let config = ProMpConfig { weights_per_dim: 8, ..ProMpConfig::default() };
//! let promp = ProMp::fit(1, &demos, &config)?;
//! // Pass through 0.5 at t = 0.3, with a via-point variance of 1e-6.
//! let cond = promp.condition_position(&[0.5], &[1e-6], 0.3, 1.0)?;
//! let mean = cond.mean_trajectory(&times)?;
//! let at = cond.mean_trajectory(&[0.3, 1.0])?;
//! assert!((at[0] - 0.5).abs() < 0.01);
//! assert_eq!(mean.len(), times.len());
//! # Ok::<(), promp::Error>(())
//! ```
//!
//! Example program: `cargo run -p promp --example via_points`.

mod basis;
mod error;
mod model;

pub use error::{Error, Result};
pub use model::{ProMp, ProMpConfig, Trajectory};
