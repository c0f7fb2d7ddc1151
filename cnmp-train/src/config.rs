//! Training settings: the learning-rate schedule, the sizes that fit, and
//! `TrainConfig` with its defaults and checks.

use crate::adam::AdamConfig;
use crate::error::{Error, Result};
use crate::profile::ObsNoise;
use crate::sampler::Augment;
use cnmp_core::{Activation, CnmpConfig, Precision, Settings, Variant};

use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// How the learning rate changes over training.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LrSchedule {
    /// The base rate throughout (the thesis).
    Constant,
    /// Cosine decay from the base rate to `final_fraction` of it, over the
    /// step count or the time budget, whichever ends first.
    Cosine {
        /// Rate at the end, as a fraction of the base rate.
        final_fraction: f64,
    },
}

/// The default [`CnmpConfig::phase_scale`] of training (with SiLU, the
/// default activation), chosen by leave-shapes-out cross-validation on
/// LASA (docs/RESULTS.md, "Smooth predictions by default").
pub const DEFAULT_PHASE_SCALE: f64 = 20.0;

/// Largest number of tasks (condition sets) per step.
pub const MAX_BATCH: usize = 1024;
/// Largest number of observations or of targets per task.
pub const MAX_SET: usize = 1024;
/// Largest number of activations of one layer in one step (2^28, 2 GiB).
pub const MAX_ACTIVATIONS: usize = 1 << 28;

/// Training settings. `Default` gives this toolkit's defaults;
/// [`TrainConfig::thesis`] the thesis's. Checked once
/// ([`Settings::check`], [`TrainConfig::validate`]); [`train`](crate::train)
/// takes them checked or checks them first. The settings a front end names
/// ([`TrainOverrides`](crate::TrainOverrides), `cnmp train`'s flags and
/// Python's keywords, the same names):
///
/// | setting | field | default | range |
/// |---|---|---|---|
/// | `variant` | `net.variant` | `both` | `both`, `condition-only`, `query-only` |
/// | `activation` | `net.activation` | `silu` | `relu`, `silu`, `gelu-tanh`, `softplus`, `tanh` |
/// | `phase_scale` | `net.phase_scale` | 20 | (0, 10000], or `torch` (±1/sqrt(fan_in)) |
/// | `width` | `net.encoder_hidden`, `net.representation`, `net.decoder_hidden` | 128 | 1..=16384, at most 2^27 weights in all |
/// | `steps` | `steps` | 1,000,000 | any |
/// | `time_budget` | `time_budget` | none | seconds > 0 |
/// | `seed` | `seed` | 0 | any |
/// | `batch` | `batch_size` | 4 | 1..=1024 |
/// | `targets` | `targets` | 16 | 1..=1024 |
/// | `obs_max` | `obs_max` | 5 | 1..=1024 (batch x (obs_max + targets) x width at most 2^28) |
/// | `lr` | `adam.lr` | 1e-3 | > 0, finite |
/// | `schedule` | `lr_schedule` | `cosine:0.01` | `constant`, `cosine[:FINAL]` with FINAL in [0, 1] |
/// | `normalise` | `normalise` | true | true, false |
/// | `augment` | `augment` | `gaussian:0.8:1.5` | `none`, `convex[:F]`, `gaussian[:F[:SCALE]]`, F in [0, 1], SCALE >= 0 |
/// | `obs_noise` | `obs_noise` | `auto` | `auto`, a fraction in [0, 10] |
/// | `start_obs` | `start_obs` | 0.9 | [0, 1] |
/// | `validate_every` | `validate_every` | 5000 | >= 1 |
/// | `patience` | `patience` | none | any |
/// | `checkpoint` | `checkpoint` | none | a file path |
/// | `checkpoint_every` | `checkpoint_every` | 10 s | seconds >= 0 (0: every step) |
/// | `precision` | `precision` | `f64` | `f64`, `f32` |
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainConfig {
    /// Network settings; `d_tp` and `d_y` are taken from the data.
    pub net: CnmpConfig,
    /// Largest number of optimisation steps.
    pub steps: u64,
    /// Largest training time in seconds, if any.
    pub time_budget: Option<f64>,
    /// Seed of the initialisation and of the sampling.
    pub seed: u64,
    /// Optimiser settings (the base learning rate is `adam.lr`).
    pub adam: AdamConfig,
    /// Learning-rate schedule.
    pub lr_schedule: LrSchedule,
    /// Tasks (condition sets) per step.
    pub batch_size: usize,
    /// Each task takes n ~ U{1..obs_max} observations.
    pub obs_max: usize,
    /// Target points per task.
    pub targets: usize,
    /// Normalise each value dimension to zero mean and unit variance.
    pub normalise: bool,
    /// Synthetic demos mixed from the demos of each skill.
    #[serde(default)]
    pub augment: Augment,
    /// Standard deviation of the Gaussian noise added to every observation
    /// value while training (never to targets), as a fraction of each value
    /// dimension's standard deviation over the training demos, or chosen
    /// from the demos ([`ObsNoise::Auto`], the default). Checkpoints
    /// without it had none.
    #[serde(default = "ObsNoise::none")]
    pub obs_noise: ObsNoise,
    /// Probability that a training task observes its demo's start (phase
    /// 0) as its first observation; the other observations and the
    /// targets stay a uniform sample. Users condition on a start (the
    /// arm's current state) far more often than on any other single phase,
    /// and a uniform sample shows the network a task observed at phase 0
    /// alone in fewer than one in a thousand tasks. Checkpoints without it
    /// had 0.
    #[serde(default)]
    pub start_obs: f64,
    /// Validate every this many steps.
    pub validate_every: u64,
    /// Stop after this many validations without improvement (None: never).
    pub patience: Option<u32>,
    /// Where to write checkpoints (atomically), if anywhere.
    pub checkpoint: Option<PathBuf>,
    /// Seconds between checkpoints, checked at every step (0: every step);
    /// a checkpoint is also written when training ends.
    pub checkpoint_every: f64,
    /// The precision of the training steps (the model file stores `f64`
    /// weights either way; an `f32` run's are exactly its `f32` values).
    #[serde(default)]
    pub precision: Precision,
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            net: CnmpConfig {
                activation: Activation::Silu,
                phase_scale: Some(DEFAULT_PHASE_SCALE),
                ..CnmpConfig::default()
            },
            steps: 1_000_000,
            time_budget: None,
            seed: 0,
            adam: AdamConfig {
                lr: 1e-3,
                ..AdamConfig::default()
            },
            lr_schedule: LrSchedule::Cosine {
                final_fraction: 0.01,
            },
            batch_size: 4,
            obs_max: 5,
            targets: 16,
            normalise: true,
            augment: Augment::Gaussian {
                fraction: 0.8,
                scale: 1.5,
            },
            obs_noise: ObsNoise::Auto,
            start_obs: 0.9,
            validate_every: 5000,
            patience: None,
            checkpoint: None,
            checkpoint_every: 10.0,
            precision: Precision::F64,
        }
    }
}

impl TrainConfig {
    /// The thesis's settings: one task of up to 5 observations and one
    /// target per step, Adam at 1e-4, 1e6 steps, no normalisation.
    pub fn thesis() -> Self {
        TrainConfig {
            net: CnmpConfig::default(),
            steps: 1_000_000,
            adam: AdamConfig::default(),
            lr_schedule: LrSchedule::Constant,
            batch_size: 1,
            obs_max: 5,
            targets: 1,
            normalise: false,
            augment: Augment::None,
            obs_noise: ObsNoise::none(),
            start_obs: 0.0,
            ..Default::default()
        }
    }

    /// Sets the variant.
    pub fn with_variant(mut self, v: Variant) -> Self {
        self.net.variant = v;
        self
    }

    /// Checks every setting ([`Settings::check`] through it): the flags, the
    /// keywords and a checkpoint's stored settings go through this same
    /// check, with the same messages; an error names the setting as the
    /// table above does.
    pub fn validate(&self) -> Result<()> {
        let bad = |name, reason: &str| {
            Err(Error::InvalidSetting {
                name,
                reason: reason.into(),
            })
        };
        let range = |name, v: usize, max: usize| {
            if (1..=max).contains(&v) {
                Ok(())
            } else {
                Err(Error::InvalidSetting {
                    name,
                    reason: format!("{v} is outside 1..={max}"),
                })
            }
        };
        range("batch", self.batch_size, MAX_BATCH)?;
        range("obs_max", self.obs_max, MAX_SET)?;
        range("targets", self.targets, MAX_SET)?;
        self.net.validate()?;
        let (rows, widest) = self.rows_and_widest();
        if rows * widest > MAX_ACTIVATIONS as u128 {
            return Err(Error::InvalidSetting {
                name: "batch",
                reason: format!(
                    "{} tasks x ({} observations + {} targets) x {widest} units is more than the {MAX_ACTIVATIONS} activations per layer that fit (2 GiB): lower the batch, targets, obs_max or width",
                    self.batch_size, self.obs_max, self.targets
                ),
            });
        }
        self.adam.validate()?;
        self.check_memory(1, "width")?;
        if !(self.checkpoint_every >= 0.0 && self.checkpoint_every.is_finite()) {
            return bad(
                "checkpoint_every",
                "must be finite seconds >= 0 (0: every step)",
            );
        }
        if let Some(b) = self.time_budget {
            if !(b > 0.0 && b.is_finite()) {
                return bad("time_budget", "must be positive seconds");
            }
        }
        if let Err(reason) = self.augment.check() {
            return Err(Error::InvalidSetting {
                name: "augment",
                reason,
            });
        }
        if let Err(reason) = self.obs_noise.check() {
            return Err(Error::InvalidSetting {
                name: "obs_noise",
                reason,
            });
        }
        if !(0.0..=1.0).contains(&self.start_obs) {
            return Err(Error::InvalidSetting {
                name: "start_obs",
                reason: format!("`{}` is not a probability in [0, 1]", self.start_obs),
            });
        }
        if self.validate_every == 0 {
            return bad("validate_every", "must be at least 1");
        }
        if let LrSchedule::Cosine { final_fraction } = self.lr_schedule {
            if !(0.0..=1.0).contains(&final_fraction) {
                return bad("schedule", "final fraction must be in [0, 1]");
            }
        }
        Ok(())
    }

    /// Rows of one step (tasks x (observations + targets)) and the widest
    /// layer, the two factors of a layer's activations.
    fn rows_and_widest(&self) -> (u128, u128) {
        let widest = self
            .net
            .encoder_hidden
            .iter()
            .chain(&self.net.decoder_hidden)
            .chain(std::iter::once(&self.net.representation))
            .copied()
            .max()
            .unwrap_or(1) as u128;
        let rows = self.batch_size as u128 * (self.obs_max + self.targets) as u128;
        (rows, widest)
    }

    /// About how many bytes one training run with these settings holds:
    /// the network, the best model, Adam's two moments and the gradient
    /// (five copies of the weights), and every layer's activations with
    /// their gradients for one step.
    pub fn memory_estimate(&self) -> u128 {
        let (rows, widest) = self.rows_and_widest();
        let layers = (self.net.encoder_hidden.len() + self.net.decoder_hidden.len() + 2) as u128;
        8 * (5 * self.net.n_params() + 2 * layers * rows * widest)
    }

    /// Refuses settings of which `copies` runs at once (threads of a
    /// benchmark) would not fit in the memory the machine has available
    /// (where it says): the product of the flags is checked, not each
    /// alone. `name` is the setting the refusal names.
    pub fn check_memory(&self, copies: usize, name: &'static str) -> Result<()> {
        let Some(free) = cnmp_core::available_memory() else {
            return Ok(());
        };
        let need = self.memory_estimate() * copies as u128;
        if need > free as u128 {
            let mib = |b: u128| b >> 20;
            return Err(Error::InvalidSetting {
                name,
                reason: format!(
                    "{copies} training run{} at once of about {} MiB each (width {}, batch {}) need more than the {} MiB of memory available: lower the jobs or the width",
                    if copies == 1 { "" } else { "s" },
                    mib(self.memory_estimate()),
                    self.net.representation,
                    self.batch_size,
                    mib(free as u128)
                ),
            });
        }
        Ok(())
    }

    pub(crate) fn lr_at(&self, progress: f64) -> f64 {
        match self.lr_schedule {
            LrSchedule::Constant => self.adam.lr,
            LrSchedule::Cosine { final_fraction } => {
                let c = 0.5 * (1.0 + (std::f64::consts::PI * progress.clamp(0.0, 1.0)).cos());
                self.adam.lr * (final_fraction + (1.0 - final_fraction) * c)
            }
        }
    }
}

impl Settings for TrainConfig {
    type Error = Error;

    fn validate(&self) -> Result<()> {
        TrainConfig::validate(self)
    }
}
