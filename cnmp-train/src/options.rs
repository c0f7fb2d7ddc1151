//! Training settings as a front end names them: a flag or keyword per
//! setting, applied on top of the defaults (or the thesis's settings), and
//! the text form of the learning-rate schedule.

use std::path::{Path, PathBuf};
use std::str::FromStr;

use cnmp_core::{Activation, Checked, Precision, Settings, Variant};

use crate::checkpoint::Checkpoint;
use crate::config::{LrSchedule, TrainConfig};
use crate::error::{Error, Result};
use crate::profile::ObsNoise;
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

/// [`CnmpConfig::phase_scale`](cnmp_core::CnmpConfig::phase_scale) as a
/// front end writes it: a number in (0, 10000], or `torch` (PyTorch's
/// `±1/sqrt(fan_in)`, the thesis's).
///
/// ```
/// use cnmp_train::PhaseScale;
/// assert_eq!("20".parse::<PhaseScale>().unwrap(), PhaseScale(Some(20.0)));
/// assert_eq!("torch".parse::<PhaseScale>().unwrap(), PhaseScale(None));
/// assert!("0".parse::<PhaseScale>().is_err() && "nan".parse::<PhaseScale>().is_err());
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhaseScale(pub Option<f64>);

impl FromStr for PhaseScale {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        let s = s.trim();
        if s == "torch" {
            return Ok(PhaseScale(None));
        }
        let max = cnmp_core::MAX_PHASE_SCALE;
        match s.parse::<f64>() {
            Ok(v) if v > 0.0 && v <= max => Ok(PhaseScale(Some(v))),
            _ => Err(Error::InvalidSetting {
                name: "phase_scale",
                reason: format!("`{s}` is not a number in (0, {max}] or torch"),
            }),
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
    /// Initial spread of the first layers' phase weights.
    pub phase_scale: Option<PhaseScale>,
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
    /// The names of the settings [`TrainOverrides::set`] takes: the fields
    /// of this type, as `cnmp train`'s flags (`--obs-max`) and Python's
    /// keywords (`obs_max`) name them.
    pub const NAMES: [&'static str; 22] = [
        "variant",
        "steps",
        "time_budget",
        "width",
        "seed",
        "batch",
        "targets",
        "obs_max",
        "lr",
        "schedule",
        "normalise",
        "augment",
        "obs_noise",
        "start_obs",
        "validate_every",
        "patience",
        "thesis",
        "checkpoint",
        "checkpoint_every",
        "precision",
        "activation",
        "phase_scale",
    ];

    /// Sets the setting `name` ([`TrainOverrides::NAMES`]) from its text
    /// form, by the value type's [`FromStr`]: the one place where a name
    /// becomes a field, for front ends that take settings by name. An
    /// unknown name is [`Error::UnknownSetting`]; a value that does not
    /// parse, an error naming the setting.
    ///
    /// ```
    /// let mut o = cnmp_train::TrainOverrides::default();
    /// o.set("obs_max", "3")?;
    /// o.set("schedule", "cosine:0.1")?;
    /// o.set("normalise", "false")?;
    /// assert_eq!((o.obs_max, o.normalise), (Some(3), Some(false)));
    /// assert!(o.set("batch", "-1").is_err());
    /// assert!(o.set("bogus", "1").is_err());
    /// # Ok::<(), cnmp_train::Error>(())
    /// ```
    pub fn set(&mut self, name: &str, text: &str) -> Result<()> {
        let Some(&name) = Self::NAMES.iter().find(|n| **n == name) else {
            return Err(Error::UnknownSetting {
                name: name.to_string(),
                known: Self::NAMES.join(", "),
            });
        };
        match name {
            "variant" => self.variant = Some(typed(text)?),
            "steps" => self.steps = Some(number(name, text, "a whole number")?),
            "time_budget" => self.time_budget = Some(number(name, text, "a number of seconds")?),
            "width" => self.width = Some(number(name, text, "a whole number >= 1")?),
            "seed" => self.seed = Some(number(name, text, "a whole number")?),
            "batch" => self.batch = Some(number(name, text, "a whole number >= 1")?),
            "targets" => self.targets = Some(number(name, text, "a whole number >= 1")?),
            "obs_max" => self.obs_max = Some(number(name, text, "a whole number >= 1")?),
            "lr" => self.lr = Some(number(name, text, "a number")?),
            "schedule" => self.schedule = Some(typed(text)?),
            "normalise" => self.normalise = Some(flag(name, text)?),
            "augment" => self.augment = Some(typed(text)?),
            "obs_noise" => self.obs_noise = Some(typed(text)?),
            "start_obs" => self.start_obs = Some(number(name, text, "a number in [0, 1]")?),
            "validate_every" => {
                self.validate_every = Some(number(name, text, "a whole number >= 1")?)
            }
            "patience" => self.patience = Some(number(name, text, "a whole number")?),
            "thesis" => self.thesis = flag(name, text)?,
            "checkpoint" => self.checkpoint = Some(PathBuf::from(text)),
            "checkpoint_every" => {
                self.checkpoint_every = Some(number(name, text, "a number of seconds")?)
            }
            "precision" => self.precision = Some(typed(text)?),
            "activation" => self.activation = Some(typed(text)?),
            "phase_scale" => self.phase_scale = Some(typed(text)?),
            _ => unreachable!("every name of NAMES has its field"),
        }
        Ok(())
    }

    /// The base settings with every option given applied, checked.
    pub fn config(&self) -> Result<Checked<TrainConfig>> {
        self.unchecked().check()
    }

    /// The settings of a run resuming from `checkpoint`: these with the
    /// checkpoint's network (variant, widths, std floor) wherever
    /// `variant`, `width`, `activation` and `phase_scale` do not name one, so that a checkpoint of any
    /// network resumes without repeating it; a `variant` or `width` given
    /// that contradicts it is refused by [`resume`](crate::resume), naming
    /// both. (Resuming keeps the checkpoint's other training settings and
    /// takes only `steps`, `time_budget`, `checkpoint` and
    /// `checkpoint_every` from these.)
    pub fn config_resuming(&self, checkpoint: &Path) -> Result<Checked<TrainConfig>> {
        let ck = Checkpoint::read(checkpoint)?;
        let saved = &ck.config().net;
        let mut c = self.unchecked();
        if self.variant.is_none() {
            c.net.variant = saved.variant;
        }
        if self.width.is_none() {
            c.net.encoder_hidden.clone_from(&saved.encoder_hidden);
            c.net.decoder_hidden.clone_from(&saved.decoder_hidden);
            c.net.representation = saved.representation;
        }
        c.net.std_floor = saved.std_floor;
        if self.activation.is_none() {
            c.net.activation = saved.activation;
        }
        if self.phase_scale.is_none() {
            c.net.phase_scale = saved.phase_scale;
        }
        c.check()
    }

    /// The base settings with every option given applied, not yet checked
    /// (for settings that hold training settings and check them with
    /// theirs, such as a benchmark's).
    pub fn unchecked(&self) -> TrainConfig {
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
        if let Some(PhaseScale(p)) = self.phase_scale {
            c.net.phase_scale = p;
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
        c
    }
}

/// A number of setting `name` from `text`: "`text` is not `what`" when it
/// does not parse.
fn number<T: FromStr>(name: &'static str, text: &str, what: &str) -> Result<T> {
    text.trim().parse::<T>().map_err(|_| Error::InvalidSetting {
        name,
        reason: format!("`{text}` is not {what}"),
    })
}

/// A setting of a library type from `text` by its [`FromStr`], whose
/// error names the setting.
fn typed<T>(text: &str) -> Result<T>
where
    T: FromStr,
    T::Err: Into<Error>,
{
    text.trim().parse::<T>().map_err(Into::into)
}

/// A yes/no setting: `true` or `false` (Python's `True` and `False` too).
fn flag(name: &'static str, text: &str) -> Result<bool> {
    match text.trim() {
        "true" | "True" => Ok(true),
        "false" | "False" => Ok(false),
        t => Err(Error::InvalidSetting {
            name,
            reason: format!("`{t}` is not true or false"),
        }),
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
            *TrainOverrides::default().config().unwrap(),
            TrainConfig::default()
        );
        let t = TrainOverrides {
            thesis: true,
            ..Default::default()
        };
        assert_eq!(*t.config().unwrap(), TrainConfig::thesis());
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
