//! The runtime name of a precision, for front ends that choose one from a
//! flag or keyword.

use serde::{Deserialize, Serialize};

/// The floating-point precision a network computes in, chosen at run time
/// (`--precision`, `precision=`): the runtime name of a
/// [`Scalar`](crate::Scalar) type, which [`AnyCnmp`](crate::AnyCnmp) holds
/// a model in. Model files store weights in `f64` either way.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Precision {
    /// Double precision.
    #[default]
    F64,
    /// Single precision: twice the SIMD width, half the memory traffic.
    F32,
}

impl Precision {
    /// Both precisions, the default first.
    pub const ALL: [Precision; 2] = [Precision::F64, Precision::F32];

    /// The name used on the command line (`f64`, `f32`).
    pub fn name(self) -> &'static str {
        match self {
            Precision::F64 => "f64",
            Precision::F32 => "f32",
        }
    }
}

display_and_parse_by_name!(Precision, "precision", "f32 or f64");
