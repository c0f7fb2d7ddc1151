//! The network: its settings, names, normalisation and parameters, their
//! initialisation, and prediction through the forward pass.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::batch::Batch;
use crate::config::CnmpConfig;
use crate::error::{same_len, Result};
use crate::forward::{forward, predict, Net};
pub(crate) use crate::layout::Layout;
use crate::meta::{ModelInfo, Normaliser};
use crate::predict::{Prediction, Predictor};
use crate::workspace::Workspace;

/// A Conditional Neural Movement Primitive.
///
/// The encoder maps each observation to a representation; the
/// representations of a condition set are averaged; the decoder maps
/// (representation, query) to a mean and a standard deviation per output
/// dimension. The model carries its names and the data normalisation, so
/// callers speak data units.
#[derive(Clone, Debug, PartialEq)]
pub struct Cnmp {
    pub(crate) config: CnmpConfig,
    pub(crate) layout: Layout,
    pub(crate) params: Vec<f64>,
    pub(crate) info: ModelInfo,
    pub(crate) norm: Normaliser,
}

impl Cnmp {
    /// A new network with PyTorch's default initialisation
    /// (uniform in ±1/sqrt(fan_in) for weights and biases), seeded.
    pub fn new(config: CnmpConfig, seed: u64) -> Result<Self> {
        config.validate()?;
        let layout = Layout::new(&config);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut params = vec![0.0; layout.total];
        for l in layout.encoder.iter().chain(&layout.decoder) {
            let bound = 1.0 / (l.fan_in as f64).sqrt();
            for p in &mut params[l.w..l.b + l.fan_out] {
                *p = rng.random_range(-bound..bound);
            }
        }
        let info = ModelInfo::unnamed(config.d_tp, config.d_y);
        let norm = Normaliser::identity(config.d_y);
        Self::from_parts(config, params, info, norm)
    }

    pub(crate) fn from_parts(
        config: CnmpConfig,
        params: Vec<f64>,
        info: ModelInfo,
        norm: Normaliser,
    ) -> Result<Self> {
        config.validate()?;
        let layout = Layout::new(&config);
        same_len("parameters", layout.total, params.len())?;
        info.check(config.d_tp, config.d_y)?;
        norm.check(config.d_y)?;
        Ok(Cnmp {
            config,
            layout,
            params,
            info,
            norm,
        })
    }

    /// Replaces the names and skills.
    pub fn with_info(mut self, info: ModelInfo) -> Result<Self> {
        info.check(self.config.d_tp, self.config.d_y)?;
        self.info = info;
        Ok(self)
    }

    /// Replaces the value normalisation.
    pub fn with_normaliser(mut self, norm: Normaliser) -> Result<Self> {
        norm.check(self.config.d_y)?;
        self.norm = norm;
        Ok(self)
    }

    /// The network's settings.
    pub fn config(&self) -> &CnmpConfig {
        &self.config
    }

    /// Names and skills.
    pub fn info(&self) -> &ModelInfo {
        &self.info
    }

    /// The value normalisation.
    pub fn normaliser(&self) -> &Normaliser {
        &self.norm
    }

    /// The flat parameter vector (the gradient API's order).
    pub fn params(&self) -> &[f64] {
        &self.params
    }

    /// The flat parameter vector, for optimisers.
    pub fn params_mut(&mut self) -> &mut [f64] {
        &mut self.params
    }

    /// Number of parameters.
    pub fn n_params(&self) -> usize {
        self.params.len()
    }

    /// Named tensors of the parameters: (name, shape in PyTorch order
    /// `[out, in]` or `[out]`, range in `params`).
    pub fn tensors(&self) -> Vec<(String, Vec<usize>, std::ops::Range<usize>)> {
        let mut out = Vec::new();
        for (part, layers) in [
            ("encoder", &self.layout.encoder),
            ("decoder", &self.layout.decoder),
        ] {
            for (i, l) in layers.iter().enumerate() {
                // nn.Sequential numbering: Linear, ReLU, Linear, ...
                let k = 2 * i;
                out.push((
                    format!("{part}.{k}.weight"),
                    vec![l.fan_out, l.fan_in],
                    l.w..l.b,
                ));
                out.push((
                    format!("{part}.{k}.bias"),
                    vec![l.fan_out],
                    l.b..l.b + l.fan_out,
                ));
            }
        }
        out
    }

    pub(crate) fn check_batch(&self, batch: &Batch) -> Result<()> {
        batch.check_for(self.config.d_tp, self.config.d_y)
    }

    /// Runs encoder, mean and decoder; leaves every activation in `ws`.
    /// The decoder output (M x 2 d_y) is the last entry of `ws.dec`.
    pub(crate) fn forward(&self, batch: &Batch, ws: &mut Workspace) {
        forward(&self.net(), batch, ws);
    }

    /// The parts the forward pass needs, in double precision.
    pub(crate) fn net(&self) -> Net<'_, f64> {
        Net {
            config: &self.config,
            layout: &self.layout,
            params: &self.params,
            norm: &self.norm,
        }
    }

    /// Predicts with caller-owned buffers: means and standard deviations in
    /// data units for every query of every set.
    pub fn predict_with(
        &self,
        batch: &Batch,
        ws: &mut Workspace,
        out: &mut Prediction,
    ) -> Result<()> {
        self.check_batch(batch)?;
        predict(&self.net(), batch, ws, out);
        Ok(())
    }
}

thread_local! {
    static WORKSPACE: std::cell::RefCell<Workspace> = std::cell::RefCell::new(Workspace::default());
}

impl Predictor for Cnmp {
    fn d_tp(&self) -> usize {
        self.config.d_tp
    }

    fn d_y(&self) -> usize {
        self.config.d_y
    }

    fn predict_into(&self, batch: &Batch, out: &mut Prediction) -> Result<()> {
        WORKSPACE.with(|ws| match ws.try_borrow_mut() {
            Ok(mut ws) => self.predict_with(batch, &mut ws, out),
            Err(_) => self.predict_with(batch, &mut Workspace::default(), out),
        })
    }
}
