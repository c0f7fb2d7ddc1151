//! # cnmp-core
//!
//! Conditional Neural Movement Primitives (CNMP): an encoder MLP maps each
//! observation (phase `t`, task parameters, sensorimotor values) to a
//! representation, the representations of a condition set are averaged, and
//! a decoder MLP maps (representation, query) to a mean and a softplus
//! standard deviation per output dimension. Forward and backward passes are
//! written by hand on [`faer`], generic over the precision ([`Scalar`]:
//! `f64`, `f32`), for prediction and training alike.
//!
//! Main types:
//! - [`Cnmp<T>`](Cnmp): the network in precision `T` (`f64` by default),
//!   with its [`Variant`] (where the task parameters enter), names, skills
//!   and value normalisation; [`CnmpConfig::init`] makes one,
//!   [`Cnmp::cast`] gives it in another precision, [`Cnmp::save`] /
//!   [`Cnmp::load`] use a safetensors file Python can read, and
//!   [`AnyCnmp`] holds one in the [`Precision`] a front end chose at run
//!   time.
//! - [`Batch`]: many condition sets, each with its observations and queries,
//!   in data units. [`Predictor`] answers a batch; [`Cnmp`] implements it,
//!   and so can any analytic stand-in.
//! - [`Cnmp::loss_grad`]: the Gaussian negative log-likelihood and its
//!   gradient over the flat parameter vector, for optimisers.
//! - [`PassThrough`]: wraps any [`Predictor`] so that its means pass
//!   through the observations (via-points honoured exactly);
//!   [`PassThroughSetting::predict`] is the prediction the front ends
//!   make, through the observations by default
//!   with the kernel length the model recorded at training.
//! - [`Quat`]: a unit quaternion `[x, y, z, w]` (scalar last, as in ROS)
//!   for orientations, with the geodesic angle, log/exp maps, slerp,
//!   [`markley_mean`], [`make_continuous`] and [`align_hemisphere`].
//!
//! ```
//! use cnmp_core::{Batch, Cnmp, CnmpConfig, Predictor, Variant};
//!
//! let config = CnmpConfig { variant: Variant::Both, d_tp: 1, d_y: 2, ..Default::default() };
//! let model = Cnmp::new(config, 7)?;
//! let mut batch = Batch::new(1, 2);
//! batch.begin_set();
//! batch.observe(0.0, &[1.0], &[0.1, -0.2])?;
//! for i in 0..5 {
//!     batch.query(i as f64 / 4.0, &[1.0])?;
//! }
//! let pred = model.predict(&batch)?;
//! assert_eq!(pred.len(), 5);
//! assert!(pred.std(0).iter().all(|s| *s > 0.0));
//! # Ok::<(), cnmp_core::Error>(())
//! ```
//!
//! Example program: `cargo run -p cnmp-core --example fit_sine`.

/// `Display` by `name()` and `FromStr` by the names of `ALL` for the enum
/// of a setting: an unknown name is [`Error::InvalidConfig`] for the
/// setting `$setting`, listing the names `$expected`.
macro_rules! display_and_parse_by_name {
    ($ty:ident, $setting:literal, $expected:literal) => {
        impl std::fmt::Display for $ty {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.name())
            }
        }

        impl std::str::FromStr for $ty {
            type Err = $crate::Error;
            fn from_str(s: &str) -> $crate::Result<Self> {
                $ty::ALL.into_iter().find(|v| v.name() == s).ok_or_else(|| {
                    $crate::Error::InvalidConfig {
                        name: $setting,
                        reason: format!(
                            concat!("unknown ", $setting, " `{}` (expected ", $expected, ")"),
                            s
                        ),
                    }
                })
            }
        }
    };
}

mod activation;
mod atomic;
mod backward;
mod batch;
mod checked;
mod condition;
mod config;
mod container;
mod dots;
mod error;
mod forward;
mod layer;
mod layout;
mod math;
mod memory;
mod meta;
mod model;
mod number;
mod orientation;
mod parse;
mod pass_through;
mod phases;
mod pose_distance;
mod precision;
mod predict;
mod read;
mod rotation;
mod scalar;
mod settings;
mod small;
mod workspace;

pub use activation::Activation;
pub use atomic::{check_distinct, check_writable, same_file, write_atomic};
pub use batch::{check_phase, Batch, Observation, Query};
pub use checked::{worded_with, AsChecked, Checked, SettingError, Settings};
pub use condition::{resolve_tp, ConditionSpec};
pub use config::{
    CnmpConfig, Variant, MAX_DIMS, MAX_LAYERS, MAX_PARAMS, MAX_PHASE_SCALE, MAX_WIDTH,
};
pub use container::{read_file, Container, FORMAT_VERSION};
pub use error::{Error, Result};
pub use memory::available_memory;
pub use meta::{ModelInfo, Normaliser, Skill, DEFAULT_PASS_THROUGH};
pub use model::{AnyCnmp, BlockUpdate, Cnmp};
pub use number::{short_number, MAX_MAGNITUDE};
pub use orientation::{Chart, OrientationGroup};
pub use parse::{count_mismatch, parse_numbers};
pub use pass_through::{
    check_speeds, PassThrough, MAX_SPEED_FACTOR, MEET_TOLERANCE, OVERSHOOT, SAME_PHASE,
};
pub use phases::{phases, MAX_PHASES};
pub use pose_distance::PoseDistance;
pub use precision::Precision;
pub use predict::{euclidean, Prediction, Predictor};
pub use read::{read_capped, MAX_DATA_BYTES, MAX_MODEL_BYTES};
pub use rotation::{
    align_hemisphere, make_continuous, markley_mean, Quat, RotationError, QUAT_NORM_TOLERANCE,
};
pub use scalar::Scalar;
pub use settings::{PassThroughSetting, PredictConfig};
pub use workspace::Workspace;
