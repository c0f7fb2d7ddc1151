//! The settings of a prediction: how it meets its observations
//! ([`PassThroughSetting`]) and its precision, as [`PredictConfig`].

use std::fmt;
use std::str::FromStr;

use crate::batch::Batch;
use crate::checked::Settings;
use crate::error::{Error, Result};
use crate::meta::{ModelInfo, DEFAULT_PASS_THROUGH};
use crate::pass_through::PassThrough;
use crate::precision::Precision;
use crate::predict::{Prediction, Predictor};

/// The settings of a prediction (`cnmp predict`, Python's
/// `Model.predict`), checked once ([`Settings::check`]).
///
/// | setting | default | range |
/// |---|---|---|
/// | `pass_through` | `auto` (the model's own length) | `auto`, `off` (or `0`), a kernel length > 0 (phase units, finite) |
/// | `precision` | `f64` | `f64`, `f32` |
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PredictConfig {
    /// How the predicted mean meets the observations.
    pub pass_through: PassThroughSetting,
    /// The precision the model computes in.
    pub precision: Precision,
}

impl Settings for PredictConfig {
    type Error = Error;

    fn validate(&self) -> Result<()> {
        self.pass_through.validate()
    }
}

/// How a prediction meets its observations: the value of `--pass-through`
/// (`cnmp predict`, `blend`, `bench`) and of `pass_through=` in Python, the
/// same words everywhere.
///
/// The text forms ([`FromStr`]) are `auto` (the default: the model's own
/// length, [`ModelInfo::pass_through_length`]), `off` or `0` (the model as
/// it is), and a kernel length in phase units (`0.3`).
///
/// ```
/// use cnmp_core::{ModelInfo, PassThroughSetting};
///
/// let info = ModelInfo { pass_through: Some(0.35), ..ModelInfo::unnamed(0, 1) };
/// let auto: PassThroughSetting = "auto".parse()?;
/// assert_eq!(auto, PassThroughSetting::default());
/// assert_eq!(auto.length(Some(&info)), Some(0.35));
/// assert_eq!("0".parse::<PassThroughSetting>()?.length(Some(&info)), None);
/// assert_eq!("0.2".parse::<PassThroughSetting>()?.length(Some(&info)), Some(0.2));
/// assert!("-1".parse::<PassThroughSetting>().is_err());
/// # Ok::<(), cnmp_core::Error>(())
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum PassThroughSetting {
    /// The model's own length: the one training chose from the demos, or
    /// [`DEFAULT_PASS_THROUGH`](crate::DEFAULT_PASS_THROUGH) for a model that records none, shortened
    /// for condition sets whose observations lie too close together for it
    /// ([`PassThrough`]).
    #[default]
    Auto,
    /// No pass-through: the model's prediction as it is.
    Off,
    /// This kernel length (positive, finite).
    Length(f64),
}

impl PassThroughSetting {
    /// A setting from a number: 0 is [`PassThroughSetting::Off`], a positive
    /// finite length is that length; anything else is an error.
    pub fn from_length(length: f64) -> Result<Self> {
        if length == 0.0 {
            Ok(PassThroughSetting::Off)
        } else if length > 0.0 && length.is_finite() {
            Ok(PassThroughSetting::Length(length))
        } else {
            Err(Error::InvalidConfig {
                name: "pass_through",
                reason: format!("{length} is not a kernel length >= 0 (0: off)"),
            })
        }
    }

    /// Checks a [`PassThroughSetting::Length`] (positive and finite; the
    /// text forms give no other).
    pub fn validate(&self) -> Result<()> {
        match *self {
            PassThroughSetting::Length(l) if !(l > 0.0 && l.is_finite()) => {
                Err(Error::InvalidConfig {
                    name: "pass_through",
                    reason: format!("{l} is not a kernel length > 0"),
                })
            }
            _ => Ok(()),
        }
    }

    /// The kernel length this setting asks for with a model of `info`
    /// (for [`PassThroughSetting::Auto`] the longest: a condition set with
    /// dense observations may get a shorter one, [`PassThrough`];
    /// [`DEFAULT_PASS_THROUGH`] without a model's `info`); `None` for no
    /// pass-through.
    pub fn length(&self, info: Option<&ModelInfo>) -> Option<f64> {
        match *self {
            PassThroughSetting::Auto => {
                Some(info.map_or(DEFAULT_PASS_THROUGH, |i| i.pass_through_length()))
            }
            PassThroughSetting::Off => None,
            PassThroughSetting::Length(l) => Some(l),
        }
    }
}

impl FromStr for PassThroughSetting {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self> {
        match s.trim() {
            "auto" => Ok(PassThroughSetting::Auto),
            "off" => Ok(PassThroughSetting::Off),
            t => match t.parse::<f64>() {
                Ok(l) => Self::from_length(l),
                Err(_) => Err(Error::InvalidConfig {
                    name: "pass_through",
                    reason: format!("`{t}` is not auto, off or a kernel length >= 0"),
                }),
            },
        }
    }
}

impl fmt::Display for PassThroughSetting {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PassThroughSetting::Auto => f.write_str("auto"),
            PassThroughSetting::Off => f.write_str("off"),
            PassThroughSetting::Length(l) => write!(f, "{l}"),
        }
    }
}

impl PassThroughSetting {
    /// `model`'s prediction of `batch` under this setting, the prediction
    /// front ends make (of a [`Cnmp`](crate::Cnmp) or an
    /// [`AnyCnmp`](crate::AnyCnmp)): the model alone for
    /// [`PassThroughSetting::Off`], [`PassThrough::new`] with a length
    /// given, and [`PassThrough`] with the model's own length
    /// ([`Predictor::info`], [`ModelInfo::pass_through_length`]) for
    /// [`PassThroughSetting::Auto`], the default.
    ///
    /// ```
    /// use cnmp_core::{Batch, Cnmp, CnmpConfig, PassThroughSetting};
    ///
    /// let model = Cnmp::new(CnmpConfig { d_tp: 0, d_y: 1, ..Default::default() }, 3)?;
    /// let mut batch = Batch::new(0, 1);
    /// batch.push_trajectory([(0.0, &[2.0][..])], &[], &[0.0, 0.5, 1.0])?;
    /// let pred = PassThroughSetting::default().predict(&model, &batch)?;
    /// assert!((pred.mean(0)[0] - 2.0).abs() < 1e-6);
    /// # Ok::<(), cnmp_core::Error>(())
    /// ```
    pub fn predict<P: Predictor>(&self, model: P, batch: &Batch) -> Result<Prediction> {
        match self.wrap(&model)? {
            Some(through) => through.predict(batch),
            None => model.predict(batch),
        }
    }

    /// `model` made to pass through its observations as this setting asks
    /// ([`PassThrough::new`] with a length given, [`PassThrough`]
    /// with the model's own length for [`PassThroughSetting::Auto`]);
    /// `None` for [`PassThroughSetting::Off`], the model as it is.
    pub fn wrap<P: Predictor>(&self, model: P) -> Result<Option<PassThrough<P>>> {
        match *self {
            PassThroughSetting::Off => Ok(None),
            PassThroughSetting::Length(l) => PassThrough::new(model, l).map(Some),
            PassThroughSetting::Auto => {
                let length = self.length(model.info()).unwrap_or(DEFAULT_PASS_THROUGH);
                PassThrough::new(model, length).map(Some)
            }
        }
    }
}
