//! How a prediction is made, as a front end names it.

use std::fmt;
use std::str::FromStr;

use crate::batch::Batch;
use crate::error::{Error, Result};
use crate::meta::ModelInfo;
use crate::pass_through::{check_speeds, PassThrough};
use crate::predict::{Prediction, Predictor};

/// How a prediction meets its observations: the value of `cnmp predict
/// --pass-through` and of `pass_through=` in Python, the same words in
/// both.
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
/// assert_eq!(auto.length(&info), Some(0.35));
/// assert_eq!("0".parse::<PassThroughSetting>()?.length(&info), None);
/// assert_eq!("0.2".parse::<PassThroughSetting>()?.length(&info), Some(0.2));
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
                name: "pass-through",
                reason: format!("{length} is not a kernel length >= 0 (0: off)"),
            })
        }
    }

    /// The kernel length this setting asks for with a model of `info`
    /// (for [`PassThroughSetting::Auto`] the longest: a condition set with
    /// dense observations may get a shorter one, [`PassThrough`]);
    /// `None` for no pass-through.
    pub fn length(&self, info: &ModelInfo) -> Option<f64> {
        match *self {
            PassThroughSetting::Auto => Some(info.pass_through_length()),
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
                    name: "pass-through",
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
    /// `model`'s prediction of `batch` under this setting: the model alone
    /// for [`PassThroughSetting::Off`], else [`PassThrough`] with the length
    /// given or, for [`PassThroughSetting::Auto`], the length of `info`.
    /// With a pass-through, observations that ask for a speed no motion
    /// has ([`check_speeds`](crate::check_speeds) against `info`'s value
    /// ranges) are refused first.
    pub fn predict<P: Predictor>(
        &self,
        model: P,
        info: &ModelInfo,
        batch: &Batch,
    ) -> Result<Prediction> {
        if *self != PassThroughSetting::Off {
            check_speeds(batch, &info.ranges, &info.value_names)?;
        }
        match *self {
            PassThroughSetting::Off => model.predict(batch),
            PassThroughSetting::Length(l) => PassThrough::new(model, l)?.predict(batch),
            PassThroughSetting::Auto => {
                PassThrough::new(model, info.pass_through_length())?.predict(batch)
            }
        }
    }
}
