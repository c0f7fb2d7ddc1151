//! The choices training makes from its data, in one place: the
//! pass-through length predictions use ([`Dataset::pass_through_length`]),
//! the observation noise it trains with ([`ObsNoise::resolve`]) and how
//! often a task observes its demo's start. [`Dataset::profile`] makes them
//! all; training records the result in the model file
//! ([`cnmp_core::ModelInfo`]) and in its report
//! ([`TrainReport::profile`](crate::TrainReport::profile)).
//!
//! The constants here are the candidates and levels these choices pick
//! from; docs/RESULTS.md records how each was measured.

mod obs_noise;
mod pass_length;

use cnmp_core::ModelInfo;
use serde::Serialize;

use crate::config::TrainConfig;
use crate::dataset::Dataset;

pub use obs_noise::{
    obs_noise_candidates, ObsNoise, AUTO_OBS_NOISE, FEW_DEMOS_OBS_NOISE, MAX_OBS_NOISE,
    START_EXPLAINS,
};
pub use pass_length::{
    pass_through_candidates, LOO_PHASES, PASS_THROUGH_CANDIDATES, PASS_THROUGH_MAX,
    PASS_THROUGH_MIN,
};

/// What a training run chose from its data and settings ([`Dataset::profile`]).
///
/// ```
/// use cnmp_train::{Dataset, TrainConfig};
///
/// let data = Dataset::builtin("updown")?;
/// let profile = data.profile(&TrainConfig::default());
/// // The demos of a skill differ by a constant offset: a miss at the start
/// // carries to the end, and the start tells the whole motion (no noise).
/// assert_eq!(profile.pass_through, data.pass_through_length());
/// assert_eq!(profile.obs_noise, 0.0);
/// assert_eq!(profile.start_obs, TrainConfig::default().start_obs);
/// # Ok::<(), cnmp_train::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Profile {
    /// The pass-through kernel length (phase) predictions use by default
    /// ([`Dataset::pass_through_length`]); `None` when the demos cannot
    /// tell, and predictions use [`cnmp_core::DEFAULT_PASS_THROUGH`].
    pub pass_through: Option<f64>,
    /// The observation noise training adds, as a fraction of each value
    /// dimension's standard deviation ([`TrainConfig::obs_noise`] resolved
    /// on the data: [`ObsNoise::resolve`]).
    pub obs_noise: f64,
    /// The probability that a training task observes its demo's start
    /// first ([`TrainConfig::start_obs`]).
    pub start_obs: f64,
}

impl Profile {
    /// `info` with these choices recorded ([`ModelInfo::pass_through`],
    /// [`ModelInfo::obs_noise`], [`ModelInfo::start_obs`]).
    pub fn record(&self, info: ModelInfo) -> ModelInfo {
        ModelInfo {
            pass_through: self.pass_through,
            obs_noise: Some(self.obs_noise),
            start_obs: Some(self.start_obs),
            ..info
        }
    }
}

impl Dataset {
    /// The choices a training run with `config` makes from this dataset.
    pub fn profile(&self, config: &TrainConfig) -> Profile {
        Profile {
            pass_through: self.pass_through_length(),
            obs_noise: config.obs_noise.resolve(self),
            start_obs: config.start_obs,
        }
    }
}
