//! The network, [`Cnmp`]: its settings, names, normalisation and
//! parameters in one precision, their initialisation, and the conversion
//! between precisions. Prediction is in `predict.rs`, the loss and the
//! training step in `train.rs`, the model file in `file.rs`, and the
//! runtime choice of a precision in `any.rs`.

use std::any::Any;
use std::borrow::Cow;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::config::CnmpConfig;
use crate::error::{same_len, Result};
use crate::forward::Net;
use crate::layout::Layout;
use crate::meta::{ModelInfo, Normaliser};
use crate::orientation::Chart;
use crate::precision::Precision;
use crate::scalar::Scalar;

mod any;
mod file;
mod predict;
mod train;

pub use any::AnyCnmp;
pub use train::BlockUpdate;

/// A Conditional Neural Movement Primitive, computing in precision `T`
/// (`f64` by default, or `f32`: [`Scalar`]).
///
/// The encoder maps each observation to a representation; the
/// representations of a condition set are averaged; the decoder maps
/// (representation, query) to a mean and a standard deviation per output
/// dimension. The model carries its names and the data normalisation, so
/// callers speak data units, in `f64`, whatever `T` is.
///
/// A model comes from its settings ([`CnmpConfig::init`], or
/// [`Cnmp::new`] for `f64`), from a file ([`Cnmp::load`]) or from another
/// precision ([`Cnmp::cast`]); the same settings, names and normalisation
/// serve every precision, and only the weights are rounded.
///
/// ```
/// use cnmp_core::{Batch, Cnmp, CnmpConfig, Predictor};
///
/// let model: Cnmp = CnmpConfig { d_tp: 1, d_y: 1, ..Default::default() }.init(3)?;
/// let fast = model.cast::<f32>();
/// let mut batch = Batch::new(1, 1);
/// batch.begin_set();
/// batch.observe(0.0, &[1.0], &[0.2])?;
/// batch.query(1.0, &[1.0])?;
/// let (a, b) = (model.predict(&batch)?, fast.predict(&batch)?);
/// assert!((a.mean(0)[0] - b.mean(0)[0]).abs() < 1e-5);
/// assert_eq!(fast.cast::<f32>(), fast);
/// # Ok::<(), cnmp_core::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Cnmp<T: Scalar = f64> {
    pub(crate) config: CnmpConfig,
    pub(crate) layout: Layout,
    pub(crate) params: Vec<T>,
    pub(crate) info: ModelInfo,
    pub(crate) norm: Normaliser,
    /// The chart of `info`'s orientation groups (the identity without).
    pub(crate) chart: Chart,
}

impl CnmpConfig {
    /// A new network of these settings in precision `T`, with PyTorch's
    /// default initialisation (uniform in ±1/sqrt(fan_in) for weights and
    /// biases, drawn in `f64` and rounded to `T`), seeded; unnamed
    /// dimensions and no normalisation until [`Cnmp::with_info`] and
    /// [`Cnmp::with_normaliser`].
    pub fn init<T: Scalar>(self, seed: u64) -> Result<Cnmp<T>> {
        self.validate()?;
        let layout = Layout::new(&self);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut params = vec![T::ZERO; layout.total];
        for l in layout.encoder.iter().chain(&layout.decoder) {
            let bound = 1.0 / (l.fan_in as f64).sqrt();
            for p in &mut params[l.w..l.b + l.fan_out] {
                *p = T::of(rng.random_range(-bound..bound));
            }
        }
        if let Some(scale) = self.phase_scale {
            // The phase is the encoder's first input and the decoder's
            // first query input, after the representation; each weight is
            // redrawn from the same stream, so the other weights keep the
            // values they have without the setting.
            let (e, d) = (layout.encoder[0], layout.decoder[0]);
            let rows = (0..e.fan_out)
                .map(|j| e.w + j * e.fan_in)
                .chain((0..d.fan_out).map(|j| d.w + j * d.fan_in + self.representation));
            for i in rows {
                params[i] = T::of(rng.random_range(-scale..scale));
            }
        }
        let info = ModelInfo::unnamed(self.d_tp, self.d_y);
        let norm = Normaliser::identity(self.d_y);
        Cnmp::from_parts(self, params, info, norm)
    }
}

impl Cnmp {
    /// A new `f64` network ([`CnmpConfig::init`]).
    pub fn new(config: CnmpConfig, seed: u64) -> Result<Self> {
        config.init(seed)
    }
}

impl<T: Scalar> Cnmp<T> {
    pub(crate) fn from_parts(
        config: CnmpConfig,
        params: Vec<T>,
        info: ModelInfo,
        norm: Normaliser,
    ) -> Result<Self> {
        config.validate()?;
        let layout = Layout::new(&config);
        same_len("parameters", layout.total, params.len())?;
        info.check(config.d_tp, config.d_y)?;
        norm.check(config.d_y)?;
        let chart = info.chart()?;
        Ok(Cnmp {
            config,
            layout,
            params,
            info,
            norm,
            chart,
        })
    }

    /// The same model in precision `U`: the same settings, names and
    /// normalisation, each weight rounded to `U` (exact when widening, and
    /// a copy when `U` is `T`).
    pub fn cast<U: Scalar>(&self) -> Cnmp<U> {
        Cnmp {
            config: self.config.clone(),
            layout: self.layout.clone(),
            params: self.params.iter().map(|&p| U::of(p.get())).collect(),
            info: self.info.clone(),
            norm: self.norm.clone(),
            chart: self.chart.clone(),
        }
    }

    /// The model in `f64`: borrowed when `T` is `f64`, else widened
    /// ([`Cnmp::cast`], exact).
    pub fn as_f64(&self) -> Cow<'_, Cnmp> {
        match (self as &dyn Any).downcast_ref::<Cnmp>() {
            Some(m) => Cow::Borrowed(m),
            None => Cow::Owned(self.cast()),
        }
    }

    /// The precision this model computes in.
    pub fn precision(&self) -> Precision {
        T::PRECISION
    }

    /// Replaces the names and skills.
    pub fn with_info(mut self, info: ModelInfo) -> Result<Self> {
        info.check(self.config.d_tp, self.config.d_y)?;
        self.chart = info.chart()?;
        self.info = info;
        Ok(self)
    }

    /// Replaces the value normalisation.
    pub fn with_normaliser(mut self, norm: Normaliser) -> Result<Self> {
        norm.check(self.config.d_y)?;
        self.norm = norm;
        Ok(self)
    }

    /// The chart between the value dimensions and the network's columns
    /// ([`ModelInfo::chart`]).
    pub fn chart(&self) -> &Chart {
        &self.chart
    }

    /// Number of value dimensions (four per orientation group; the
    /// network's `config().d_y` counts three): what predictions and
    /// observations hold.
    pub fn d_data(&self) -> usize {
        self.chart.d_data()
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
    pub fn params(&self) -> &[T] {
        &self.params
    }

    /// The flat parameter vector, for optimisers.
    pub fn params_mut(&mut self) -> &mut [T] {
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

    /// The parts the forward pass needs.
    pub(crate) fn net(&self) -> Net<'_, T> {
        Net {
            config: &self.config,
            layout: &self.layout,
            params: &self.params,
            norm: &self.norm,
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::{Activation, CnmpConfig};

    #[test]
    fn a_phase_scale_spreads_only_the_first_layers_phase_weights() {
        let base = CnmpConfig {
            d_tp: 1,
            d_y: 2,
            activation: Activation::Silu,
            ..CnmpConfig::default()
        };
        let torch = base.clone().init::<f64>(3).unwrap();
        let scaled = CnmpConfig {
            phase_scale: Some(10.0),
            ..base
        }
        .init::<f64>(3)
        .unwrap();
        let (e, d) = (torch.layout.encoder[0], torch.layout.decoder[0]);
        let phase: Vec<usize> = (0..e.fan_out)
            .map(|j| e.w + j * e.fan_in)
            .chain((0..d.fan_out).map(|j| d.w + j * d.fan_in + torch.config.representation))
            .collect();
        for (i, (a, b)) in torch.params.iter().zip(&scaled.params).enumerate() {
            if !phase.contains(&i) {
                assert_eq!(a, b, "weight {i} changed");
            }
        }
        let spread =
            |p: &[f64], rows: &[usize]| rows.iter().map(|&i| p[i].abs()).fold(0.0, f64::max);
        let dec: Vec<usize> = phase[e.fan_out..].to_vec();
        // PyTorch's bound for the decoder's 129 inputs is 0.088; the
        // scaled weights fill +-10.
        assert!(spread(&torch.params, &dec) < 1.0 / 129f64.sqrt());
        let s = spread(&scaled.params, &phase);
        assert!(s > 9.0 && s < 10.0, "{s}");
    }
}
