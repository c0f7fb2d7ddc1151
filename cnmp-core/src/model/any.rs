//! A model in the precision a front end chose at run time.

use std::borrow::Cow;

use crate::batch::Batch;
use crate::config::CnmpConfig;
use crate::error::Result;
use crate::meta::ModelInfo;
use crate::model::Cnmp;
use crate::precision::Precision;
use crate::predict::{Prediction, Predictor};

/// A [`Cnmp`] in the [`Precision`] chosen at run time (a `--precision`
/// flag, a `precision=` keyword): front ends hold this instead of matching
/// on the precision themselves. It is a [`Predictor`] like the model it
/// holds, and its names, settings and normalisation are that model's.
///
/// ```
/// use cnmp_core::{AnyCnmp, Batch, Cnmp, CnmpConfig, Precision, Predictor};
///
/// let model = Cnmp::new(CnmpConfig { d_tp: 1, d_y: 1, ..Default::default() }, 3)?;
/// let fast = AnyCnmp::new(model.clone(), "f32".parse()?);
/// assert_eq!(fast.precision(), Precision::F32);
/// let mut batch = Batch::new(1, 1);
/// batch.push_trajectory([(0.0, &[0.2][..])], &[1.0], &[0.0, 1.0])?;
/// let (a, b) = (model.predict(&batch)?, fast.predict(&batch)?);
/// assert!((a.mean(1)[0] - b.mean(1)[0]).abs() < 1e-5);
/// # Ok::<(), cnmp_core::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub enum AnyCnmp {
    /// In double precision, as trained.
    F64(Cnmp<f64>),
    /// In single precision ([`Cnmp::cast`]).
    F32(Cnmp<f32>),
}

impl AnyCnmp {
    /// `model` in `precision` (moved as it is for `f64`, cast otherwise).
    pub fn new(model: Cnmp, precision: Precision) -> Self {
        match precision {
            Precision::F64 => AnyCnmp::F64(model),
            Precision::F32 => AnyCnmp::F32(model.cast()),
        }
    }

    /// The precision the model computes in.
    pub fn precision(&self) -> Precision {
        match self {
            AnyCnmp::F64(m) => m.precision(),
            AnyCnmp::F32(m) => m.precision(),
        }
    }

    /// The network's settings.
    pub fn config(&self) -> &CnmpConfig {
        match self {
            AnyCnmp::F64(m) => m.config(),
            AnyCnmp::F32(m) => m.config(),
        }
    }

    /// Names and skills.
    pub fn info(&self) -> &ModelInfo {
        match self {
            AnyCnmp::F64(m) => m.info(),
            AnyCnmp::F32(m) => m.info(),
        }
    }

    /// The model in `f64` ([`Cnmp::as_f64`]).
    pub fn as_f64(&self) -> Cow<'_, Cnmp> {
        match self {
            AnyCnmp::F64(m) => m.as_f64(),
            AnyCnmp::F32(m) => m.as_f64(),
        }
    }
}

impl From<Cnmp> for AnyCnmp {
    fn from(model: Cnmp) -> Self {
        AnyCnmp::F64(model)
    }
}

impl From<Cnmp<f32>> for AnyCnmp {
    fn from(model: Cnmp<f32>) -> Self {
        AnyCnmp::F32(model)
    }
}

impl Predictor for AnyCnmp {
    fn d_tp(&self) -> usize {
        self.config().d_tp
    }

    fn d_y(&self) -> usize {
        match self {
            AnyCnmp::F64(m) => m.d_data(),
            AnyCnmp::F32(m) => m.d_data(),
        }
    }

    fn info(&self) -> Option<&ModelInfo> {
        Some(AnyCnmp::info(self))
    }

    fn predict_into(&self, batch: &Batch, out: &mut Prediction) -> Result<()> {
        match self {
            AnyCnmp::F64(m) => m.predict_into(batch, out),
            AnyCnmp::F32(m) => m.predict_into(batch, out),
        }
    }
}
