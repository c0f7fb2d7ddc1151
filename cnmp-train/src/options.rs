//! Training settings as a front end names them: a flag or keyword per
//! setting, applied on top of the defaults (or the thesis's settings), and
//! the text form of the learning-rate schedule.

use std::path::PathBuf;
use std::str::FromStr;

use cnmp_core::{Activation, Precision, Variant};

use crate::config::{LrSchedule, TrainConfig};
use crate::error::{Error, Result};
use crate::noise_choice::ObsNoise;
use crate::sampler::Augment;

impl FromStr for LrSchedule {
    type Err = Error;

    /// `constant`, `cosine` (decay to 0.01 x the base rate) or
    /// `cosine:FINAL`.
    ///
    /// ```
    /// use cnmp_train::LrSchedule;
    /// assert_eq!("cosine:0.1".parse::<LrSchedule>().unwrap(), LrSchedule::Cosine { final_fraction: 0.1 });
    /// assert!("linear".parse::<LrSchedule>().is_err());
    /// ```
    fn from_str(s: &str) -> Result<Self> {
        let bad = |reason: String| Error::InvalidSetting {
            name: "schedule",
            reason,
        };
        match s.split_once(':') {
            None if s == "constant" => Ok(LrSchedule::Constant),
            None if s == "cosine" => Ok(LrSchedule::Cosine {
                final_fraction: 0.01,
            }),
            Some(("cosine", f)) => {
                let final_fraction: f64 = f
                    .parse()
                    .map_err(|_| bad(format!("`{f}` is not a number")))?;
                Ok(LrSchedule::Cosine { final_fraction })
            }
            _ => Err(bad(format!("`{s}` is not constant or cosine[:FINAL]"))),
        }
    }
}

/// The training settings a user sets by name (`cnmp train`'s flags, the
/// Python package's keywords): each `Some` replaces the value of the base
/// settings, [`TrainConfig::default`] or, with `thesis`,
/// [`TrainConfig::thesis`].
///
/// ```
/// use cnmp_train::TrainOverrides;
/// let config = TrainOverrides { width: Some(32), steps: Some(100), ..Default::default() }.config()?;
/// assert_eq!((config.net.representation, config.steps), (32, 100));
/// # Ok::<(), cnmp_train::Error>(())
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TrainOverrides {
    /// Start from the thesis's settings instead of the defaults.
    pub thesis: bool,
    /// Task-parameter placement.
    pub variant: Option<Variant>,
    /// The hidden layers' activation.
    pub activation: Option<Activation>,
    /// Largest number of optimisation steps.
    pub steps: Option<u64>,
    /// Largest training time in seconds.
    pub time_budget: Option<f64>,
    /// Width of every hidden layer and of the representation.
    pub width: Option<usize>,
    /// Seed of initialisation and sampling.
    pub seed: Option<u64>,
    /// Tasks per step.
    pub batch: Option<usize>,
    /// Target points per task.
    pub targets: Option<usize>,
    /// Largest number of observations per task.
    pub obs_max: Option<usize>,
    /// Base learning rate.
    pub lr: Option<f64>,
    /// Learning-rate schedule.
    pub schedule: Option<LrSchedule>,
    /// Normalise each value dimension.
    pub normalise: Option<bool>,
    /// Synthetic demos.
    pub augment: Option<Augment>,
    /// Observation noise, as a fraction of each dimension's std.
    pub obs_noise: Option<ObsNoise>,
    /// Probability that a task observes its demo's start.
    pub start_obs: Option<f64>,
    /// Validate every this many steps.
    pub validate_every: Option<u64>,
    /// Stop after this many validations without improvement.
    pub patience: Option<u32>,
    /// Checkpoint file.
    pub checkpoint: Option<PathBuf>,
    /// Precision of the training steps.
    pub precision: Option<Precision>,
    /// Seconds between checkpoints.
    pub checkpoint_every: Option<f64>,
}

impl TrainOverrides {
    /// The base settings with every option given applied, validated.
    pub fn config(&self) -> Result<TrainConfig> {
        let mut c = if self.thesis {
            TrainConfig::thesis()
        } else {
            TrainConfig::default()
        };
        if let Some(v) = self.variant {
            c.net.variant = v;
        }
        if let Some(a) = self.activation {
            c.net.activation = a;
        }
        if let Some(w) = self.width {
            c.net.encoder_hidden.iter_mut().for_each(|h| *h = w);
            c.net.decoder_hidden.iter_mut().for_each(|h| *h = w);
            c.net.representation = w;
        }
        set(&mut c.steps, self.steps);
        set(&mut c.seed, self.seed);
        set(&mut c.batch_size, self.batch);
        set(&mut c.targets, self.targets);
        set(&mut c.obs_max, self.obs_max);
        set(&mut c.validate_every, self.validate_every);
        set(&mut c.adam.lr, self.lr);
        set(&mut c.obs_noise, self.obs_noise);
        set(&mut c.start_obs, self.start_obs);
        set(&mut c.checkpoint_every, self.checkpoint_every);
        if let Some(s) = self.schedule {
            c.lr_schedule = s;
        }
        set(&mut c.precision, self.precision);
        if let Some(n) = self.normalise {
            c.normalise = n;
        }
        if let Some(a) = self.augment {
            c.augment = a;
        }
        if self.patience.is_some() {
            c.patience = self.patience;
        }
        if self.time_budget.is_some() {
            c.time_budget = self.time_budget;
        }
        if self.checkpoint.is_some() {
            c.checkpoint.clone_from(&self.checkpoint);
        }
        c.validate()?;
        Ok(c)
    }
}

/// `slot = v` where `v` is given.
fn set<T>(slot: &mut T, v: Option<T>) {
    if let Some(v) = v {
        *slot = v;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedules_parse() {
        assert_eq!(
            "constant".parse::<LrSchedule>().unwrap(),
            LrSchedule::Constant
        );
        assert_eq!(
            "cosine".parse::<LrSchedule>().unwrap(),
            LrSchedule::Cosine {
                final_fraction: 0.01
            }
        );
        for bad in ["", "cosine:x", "const", "cosine:"] {
            assert!(bad.parse::<LrSchedule>().is_err(), "{bad}");
        }
    }

    #[test]
    fn options_apply_on_their_base() {
        assert_eq!(
            TrainOverrides::default().config().unwrap(),
            TrainConfig::default()
        );
        let t = TrainOverrides {
            thesis: true,
            ..Default::default()
        };
        assert_eq!(t.config().unwrap(), TrainConfig::thesis());
        let o = TrainOverrides {
            variant: Some(Variant::QueryOnly),
            width: Some(16),
            lr: Some(0.01),
            patience: Some(3),
            ..Default::default()
        }
        .config()
        .unwrap();
        assert_eq!(o.net.variant, Variant::QueryOnly);
        assert_eq!(o.net.encoder_hidden, [16, 16]);
        assert_eq!((o.adam.lr, o.patience), (0.01, Some(3)));
        let bad = TrainOverrides {
            batch: Some(0),
            ..Default::default()
        };
        assert!(bad.config().is_err());
    }
}
