use serde::{Deserialize, Serialize};

use crate::activation::Activation;
use crate::error::{Error, Result};

/// Where the task parameters enter the network.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Variant {
    /// The original CNMP: encoder sees (t, tp, y), decoder query (t, tp).
    #[default]
    Both,
    /// Encoder sees (t, tp, y), decoder query (t).
    ConditionOnly,
    /// Encoder sees (t, y), decoder query (t, tp).
    QueryOnly,
}

impl Variant {
    /// All variants, in documentation order.
    pub const ALL: [Variant; 3] = [Variant::Both, Variant::ConditionOnly, Variant::QueryOnly];

    /// The name used on the command line and in model files.
    pub fn name(self) -> &'static str {
        match self {
            Variant::Both => "both",
            Variant::ConditionOnly => "condition-only",
            Variant::QueryOnly => "query-only",
        }
    }

    /// Whether the encoder sees the task parameters.
    pub fn tp_in_encoder(self) -> bool {
        matches!(self, Variant::Both | Variant::ConditionOnly)
    }

    /// Whether the decoder query holds the task parameters.
    pub fn tp_in_query(self) -> bool {
        matches!(self, Variant::Both | Variant::QueryOnly)
    }
}

display_and_parse_by_name!(Variant, "variant", "both, condition-only or query-only");

/// Largest width of a hidden layer or of the representation.
pub const MAX_WIDTH: usize = 16_384;
/// Largest number of hidden layers in the encoder or in the decoder.
pub const MAX_LAYERS: usize = 64;
/// Largest number of task parameters or of output dimensions.
pub const MAX_DIMS: usize = 4096;
/// Largest number of weights of a network (2^27, 1 GiB of f64): training
/// holds about five copies (weights, gradient, two Adam moments, the best).
pub const MAX_PARAMS: usize = 1 << 27;

/// Settings of a CNMP network. `Default` gives the thesis architecture.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CnmpConfig {
    /// Task-parameter placement.
    pub variant: Variant,
    /// Number of task parameters.
    pub d_tp: usize,
    /// Number of sensorimotor (output) dimensions.
    pub d_y: usize,
    /// Widths of the encoder's hidden layers (thesis: 128, 128).
    pub encoder_hidden: Vec<usize>,
    /// Width of the representation, the encoder's output (thesis: 128).
    pub representation: usize,
    /// Widths of the decoder's hidden layers (thesis: 128, 128).
    pub decoder_hidden: Vec<usize>,
    /// Lower bound added to the softplus standard deviation, in normalised
    /// units (thesis: 0).
    pub std_floor: f64,
    /// The activation of every hidden layer (thesis: ReLU; model files
    /// that record none were written with ReLU).
    #[serde(default)]
    pub activation: Activation,
    /// Spread of the phase input's weights in the first encoder and
    /// decoder layers at initialisation: uniform in `±phase_scale` (per
    /// unit phase), so that each first-layer unit's pre-activation sweeps
    /// up to `phase_scale` over the motion; `None` (the thesis and
    /// PyTorch) keeps `±1/sqrt(fan_in)` like every other weight. A smooth
    /// activation needs a large one to bend where the demos bend: at
    /// `±1/sqrt(129)` a decoder unit's input moves by 0.09 over the whole
    /// motion, where SiLU and tanh are nearly linear. Only the start of
    /// training depends on it (a loaded model ignores it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phase_scale: Option<f64>,
}

/// Largest [`CnmpConfig::phase_scale`].
pub const MAX_PHASE_SCALE: f64 = 1e4;

impl Default for CnmpConfig {
    fn default() -> Self {
        CnmpConfig {
            variant: Variant::Both,
            d_tp: 1,
            d_y: 1,
            encoder_hidden: vec![128, 128],
            representation: 128,
            decoder_hidden: vec![128, 128],
            std_floor: 0.0,
            activation: Activation::Relu,
            phase_scale: None,
        }
    }
}

impl CnmpConfig {
    /// Checks every setting; a bad one is an error here, not a panic later.
    pub fn validate(&self) -> Result<()> {
        let bad = |name, reason: &str| {
            Err(Error::InvalidConfig {
                name,
                reason: reason.to_string(),
            })
        };
        if self.d_y == 0 {
            return bad("d_y", "a model needs at least one output dimension");
        }
        if self.d_tp == 0 && self.variant != Variant::Both {
            return bad(
                "variant",
                "condition-only and query-only need at least one task parameter",
            );
        }
        if self.representation == 0 {
            return bad("representation", "must be at least 1");
        }
        if self
            .encoder_hidden
            .iter()
            .chain(&self.decoder_hidden)
            .any(|&w| w == 0)
        {
            return bad("hidden", "every hidden layer needs at least one unit");
        }
        if let Some(p) = self.phase_scale {
            if !(p > 0.0 && p <= MAX_PHASE_SCALE) {
                return Err(Error::InvalidConfig {
                    name: "phase_scale",
                    reason: format!(
                        "{} is outside (0, {MAX_PHASE_SCALE}]",
                        crate::number::short_number(p)
                    ),
                });
            }
        }
        if !(self.std_floor >= 0.0 && self.std_floor.is_finite()) {
            return bad("std_floor", "must be finite and at least 0");
        }
        if self.d_y > MAX_DIMS || self.d_tp > MAX_DIMS {
            return Err(Error::InvalidConfig {
                name: "dimensions",
                reason: format!(
                    "{} task parameters and {} values: at most {MAX_DIMS} each",
                    self.d_tp, self.d_y
                ),
            });
        }
        if self.encoder_hidden.len() > MAX_LAYERS || self.decoder_hidden.len() > MAX_LAYERS {
            return Err(Error::InvalidConfig {
                name: "hidden",
                reason: format!("at most {MAX_LAYERS} hidden layers in the encoder and decoder"),
            });
        }
        if let Some(&w) = self
            .encoder_hidden
            .iter()
            .chain(&self.decoder_hidden)
            .chain(std::iter::once(&self.representation))
            .find(|&&w| w > MAX_WIDTH)
        {
            return Err(Error::InvalidConfig {
                name: "width",
                reason: format!(
                    "a layer of {w} units: widths are 1..={MAX_WIDTH} (larger networks do not fit in memory)"
                ),
            });
        }
        let n = self.n_params();
        if n > MAX_PARAMS as u128 {
            return Err(Error::InvalidConfig {
                name: "width",
                reason: format!(
                    "the network would have {n} weights, more than the {MAX_PARAMS} that fit (1 GiB)"
                ),
            });
        }
        Ok(())
    }

    /// The number of weights and biases, without overflow for any setting.
    pub fn n_params(&self) -> u128 {
        let layers = |sizes: Vec<usize>| -> u128 {
            sizes
                .windows(2)
                .map(|w| w[0] as u128 * w[1] as u128 + w[1] as u128)
                .sum()
        };
        let enc = [
            vec![self.encoder_input_u128() as usize],
            self.encoder_hidden.clone(),
            vec![self.representation],
        ]
        .concat();
        let dec = [
            vec![self
                .representation
                .saturating_add(self.query_input_u128() as usize)],
            self.decoder_hidden.clone(),
            vec![self.d_y.saturating_mul(2)],
        ]
        .concat();
        layers(enc) + layers(dec)
    }

    fn encoder_input_u128(&self) -> u128 {
        1 + if self.variant.tp_in_encoder() {
            self.d_tp as u128
        } else {
            0
        } + self.d_y as u128
    }

    fn query_input_u128(&self) -> u128 {
        1 + if self.variant.tp_in_query() {
            self.d_tp as u128
        } else {
            0
        }
    }

    /// Width of one encoder input row: t, then the task parameters when the
    /// variant puts them there, then the values.
    pub fn encoder_input(&self) -> usize {
        1 + if self.variant.tp_in_encoder() {
            self.d_tp
        } else {
            0
        } + self.d_y
    }

    /// Width of one decoder query: t, then the task parameters when the
    /// variant puts them there.
    pub fn query_input(&self) -> usize {
        1 + if self.variant.tp_in_query() {
            self.d_tp
        } else {
            0
        }
    }
}
