//! The network: parameter layout, forward and backward passes.

use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::batch::Batch;
use crate::config::CnmpConfig;
use crate::error::{Error, Result};
use crate::meta::{ModelInfo, Normaliser};
use crate::predict::{Prediction, Predictor};

const HALF_LN_2PI: f64 = 0.918_938_533_204_672_8;

/// Shape and place of one linear layer in the flat parameter vector.
///
/// The weight is stored column-major as `fan_in x fan_out`, which is the same
/// memory as PyTorch's row-major `fan_out x fan_in` `Linear.weight`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct LinearShape {
    pub(crate) fan_in: usize,
    pub(crate) fan_out: usize,
    pub(crate) w: usize,
    pub(crate) b: usize,
}

impl LinearShape {
    fn w_len(&self) -> usize {
        self.fan_in * self.fan_out
    }
}

#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Layout {
    pub(crate) encoder: Vec<LinearShape>,
    pub(crate) decoder: Vec<LinearShape>,
    pub(crate) total: usize,
}

impl Layout {
    pub(crate) fn total_for(c: &CnmpConfig) -> usize {
        Self::new(c).total
    }

    fn new(c: &CnmpConfig) -> Self {
        let mut off = 0;
        let mut stack = |sizes: Vec<usize>| {
            sizes
                .windows(2)
                .map(|w| {
                    let s = LinearShape {
                        fan_in: w[0],
                        fan_out: w[1],
                        w: off,
                        b: off + w[0] * w[1],
                    };
                    off += w[0] * w[1] + w[1];
                    s
                })
                .collect::<Vec<_>>()
        };
        let enc = [
            vec![c.encoder_input()],
            c.encoder_hidden.clone(),
            vec![c.representation],
        ]
        .concat();
        let dec = [
            vec![c.representation + c.query_input()],
            c.decoder_hidden.clone(),
            vec![2 * c.d_y],
        ]
        .concat();
        let encoder = stack(enc);
        let decoder = stack(dec);
        Layout {
            encoder,
            decoder,
            total: off,
        }
    }
}

/// Buffers reused between calls so that prediction and training allocate
/// nothing once warm. One per thread; `Default` makes an empty one.
/// `T` is the precision: `f64` for [`Cnmp`], `f32` for [`CnmpF32`].
#[derive(Debug, Clone)]
pub struct Workspace<T = f64> {
    enc_in: Vec<T>,
    enc: Vec<Vec<T>>,
    rep: Vec<T>,
    q_in: Vec<T>,
    rep_proj: Vec<T>,
    dec: Vec<Vec<T>>,
    set_of_query: Vec<usize>,
    d_a: Vec<T>,
    d_b: Vec<T>,
    d_rep: Vec<T>,
}

impl<T> Default for Workspace<T> {
    fn default() -> Self {
        Workspace {
            enc_in: Vec::new(),
            enc: Vec::new(),
            rep: Vec::new(),
            q_in: Vec::new(),
            rep_proj: Vec::new(),
            dec: Vec::new(),
            set_of_query: Vec::new(),
            d_a: Vec::new(),
            d_b: Vec::new(),
            d_rep: Vec::new(),
        }
    }
}

/// The floating-point types the forward pass runs in.
pub(crate) trait Scalar:
    faer::traits::ComplexField
    + Copy
    + PartialOrd
    + std::ops::AddAssign
    + std::ops::Add<Output = Self>
    + std::ops::Mul<Output = Self>
    + Send
    + Sync
    + 'static
{
    const ZERO: Self;
    fn of(x: f64) -> Self;
    /// `max(self, 0)`, NaN to 0.
    fn relu(self) -> Self;
    fn get(self) -> f64;
}

impl Scalar for f64 {
    const ZERO: f64 = 0.0;
    fn of(x: f64) -> f64 {
        x
    }
    fn relu(self) -> f64 {
        self.max(0.0)
    }
    fn get(self) -> f64 {
        self
    }
}

impl Scalar for f32 {
    const ZERO: f32 = 0.0;
    fn of(x: f64) -> f32 {
        x as f32
    }
    fn relu(self) -> f32 {
        self.max(0.0)
    }
    fn get(self) -> f64 {
        f64::from(self)
    }
}

fn view<T>(buf: &[T], rows: usize, cols: usize) -> MatRef<'_, T> {
    MatRef::from_column_major_slice(&buf[..rows * cols], rows, cols)
}

fn view_mut<T: Scalar>(buf: &mut Vec<T>, rows: usize, cols: usize) -> MatMut<'_, T> {
    MatMut::from_column_major_slice_mut(at_least(buf, rows * cols), rows, cols)
}

/// The first `len` entries of `buf`, grown with zeros if shorter.
fn at_least<T: Scalar>(buf: &mut Vec<T>, len: usize) -> &mut [T] {
    if buf.len() < len {
        buf.resize(len, T::ZERO);
    }
    &mut buf[..len]
}

/// `out = x w + b` for `x` of `n` rows, and the ReLU of it if `relu`.
fn linear_fwd<T: Scalar>(
    params: &[T],
    l: &LinearShape,
    x: MatRef<'_, T>,
    out: &mut Vec<T>,
    relu: bool,
) {
    let n = x.nrows();
    let w = view(&params[l.w..], l.fan_in, l.fan_out);
    let b = &params[l.b..l.b + l.fan_out];
    let mut o = view_mut(out, n, l.fan_out);
    matmul(o.as_mut(), Accum::Replace, x, w, T::of(1.0), Par::Seq);
    add_bias(&mut out[..n * l.fan_out], n, b, relu);
}

/// Adds `b[j]` to column `j` of the column-major `rows x b.len()` matrix in
/// `o`, and takes the ReLU in the same pass if `relu`.
fn add_bias<T: Scalar>(o: &mut [T], rows: usize, b: &[T], relu: bool) {
    for (col, &bj) in o.chunks_mut(rows.max(1)).zip(b) {
        if relu {
            for v in col {
                *v = (*v + bj).relu();
            }
        } else {
            for v in col {
                *v += bj;
            }
        }
    }
}

/// Zeroes the gradient where the ReLU output was zero.
fn relu_mask(d: &mut [f64], a: &[f64]) {
    for (g, &a) in d.iter_mut().zip(a) {
        if a <= 0.0 {
            *g = 0.0;
        }
    }
}

/// Writes the column sums of `d` (the bias gradient) into `out`.
fn col_sums(d: MatRef<'_, f64>, out: &mut [f64]) {
    for (j, o) in out.iter_mut().enumerate() {
        *o = d.col(j).iter().sum::<f64>();
    }
}

pub(crate) fn softplus(x: f64) -> f64 {
    x.max(0.0) + (-x.abs()).exp().ln_1p()
}

fn sigmoid(x: f64) -> f64 {
    if x >= 0.0 {
        1.0 / (1.0 + (-x).exp())
    } else {
        let e = x.exp();
        e / (1.0 + e)
    }
}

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
        Ok(Cnmp {
            config,
            layout,
            params,
            info,
            norm,
        })
    }

    pub(crate) fn from_parts(
        config: CnmpConfig,
        params: Vec<f64>,
        info: ModelInfo,
        norm: Normaliser,
    ) -> Result<Self> {
        config.validate()?;
        let layout = Layout::new(&config);
        if params.len() != layout.total {
            return Err(Error::DimensionMismatch {
                what: "parameters",
                expected: layout.total,
                found: params.len(),
            });
        }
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

    fn check_batch(&self, batch: &Batch) -> Result<()> {
        let c = &self.config;
        if batch.d_tp() != c.d_tp {
            return Err(Error::DimensionMismatch {
                what: "batch task parameters",
                expected: c.d_tp,
                found: batch.d_tp(),
            });
        }
        if batch.d_y() != c.d_y {
            return Err(Error::DimensionMismatch {
                what: "batch values",
                expected: c.d_y,
                found: batch.d_y(),
            });
        }
        for s in 0..batch.n_sets() {
            if batch.observation_range(s).is_empty() {
                return Err(Error::EmptyConditions { set: s });
            }
        }
        Ok(())
    }

    /// Runs encoder, mean and decoder; leaves every activation in `ws`.
    /// The decoder output (M x 2 d_y) is the last entry of `ws.dec`.
    fn forward(&self, batch: &Batch, ws: &mut Workspace) {
        forward(&self.net(), batch, ws);
    }

    /// The parts the forward pass needs, in double precision.
    fn net(&self) -> Net<'_, f64> {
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

    /// Gaussian negative log-likelihood of the batch's targets (in
    /// normalised units), averaged over each set's targets and then over the
    /// sets, and its gradient with respect to [`Cnmp::params`], written
    /// into `grad` (overwritten).
    pub fn loss_grad(&self, batch: &Batch, ws: &mut Workspace, grad: &mut [f64]) -> Result<f64> {
        self.check_batch(batch)?;
        if let Some(index) = batch.first_missing_target() {
            return Err(Error::MissingTargets { index });
        }
        if grad.len() != self.params.len() {
            return Err(Error::DimensionMismatch {
                what: "gradient buffer",
                expected: self.params.len(),
                found: grad.len(),
            });
        }
        self.forward(batch, ws);
        // Every entry of `grad` is written below (weights by the products,
        // biases by the column sums), so it needs no clearing.
        let c = &self.config;
        let p = &self.params;
        let (n, m, s, d_y) = (
            batch.n_observations(),
            batch.n_queries(),
            batch.n_sets(),
            c.d_y,
        );
        let sets_with_targets = (0..s)
            .filter(|&si| !batch.query_range(si).is_empty())
            .count();
        if sets_with_targets == 0 {
            return Ok(0.0);
        }
        let n_dec = self.layout.decoder.len();

        // Loss and its gradient at the decoder output.
        let mut loss = 0.0;
        {
            let o = view(&ws.dec[n_dec - 1], m, 2 * d_y);
            let mut d = view_mut(&mut ws.d_a, m, 2 * d_y);
            for i in 0..m {
                let si = ws.set_of_query[i];
                let w = 1.0 / (sets_with_targets * batch.query_range(si).len()) as f64;
                for k in 0..d_y {
                    let (sh, sc) = (self.norm.shift[k], self.norm.scale[k]);
                    let y = (batch.q_y[i * d_y + k] - sh) / sc;
                    let mu = o[(i, k)];
                    let raw = o[(i, d_y + k)];
                    let sigma = softplus(raw) + c.std_floor;
                    let diff = y - mu;
                    let inv2 = 1.0 / (sigma * sigma);
                    loss += w * (HALF_LN_2PI + sigma.ln() + 0.5 * diff * diff * inv2);
                    d[(i, k)] = -w * diff * inv2;
                    d[(i, d_y + k)] = w * (1.0 / sigma - diff * diff * inv2 / sigma) * sigmoid(raw);
                }
            }
        }

        // Decoder layers above the first.
        for li in (1..n_dec).rev() {
            let l = self.layout.decoder[li];
            if li + 1 < n_dec {
                relu_mask(&mut ws.d_a[..m * l.fan_out], &ws.dec[li][..m * l.fan_out]);
            }
            let dz = view(&ws.d_a, m, l.fan_out);
            let x = view(&ws.dec[li - 1], m, l.fan_in);
            let (gw, gb) = grad[l.w..l.b + l.fan_out].split_at_mut(l.w_len());
            let gw = MatMut::from_column_major_slice_mut(gw, l.fan_in, l.fan_out);
            matmul(gw, Accum::Replace, x.transpose(), dz, 1.0, Par::Seq);
            col_sums(dz, gb);
            let w = view(&p[l.w..], l.fan_in, l.fan_out);
            let dx = view_mut(&mut ws.d_b, m, l.fan_in);
            matmul(dx, Accum::Replace, dz, w.transpose(), 1.0, Par::Seq);
            std::mem::swap(&mut ws.d_a, &mut ws.d_b);
        }

        // Decoder first layer, split as in the forward pass.
        let r = c.representation;
        let d_q = c.query_input();
        let l0 = self.layout.decoder[0];
        if n_dec > 1 {
            relu_mask(&mut ws.d_a[..m * l0.fan_out], &ws.dec[0][..m * l0.fan_out]);
        }
        {
            let dz = view(&ws.d_a, m, l0.fan_out);
            let (gw, gb) = grad[l0.w..l0.b + l0.fan_out].split_at_mut(l0.w_len());
            let mut gw = MatMut::from_column_major_slice_mut(gw, l0.fan_in, l0.fan_out);
            matmul(
                gw.as_mut().subrows_mut(r, d_q),
                Accum::Replace,
                view(&ws.q_in, m, d_q).transpose(),
                dz,
                1.0,
                Par::Seq,
            );
            col_sums(dz, gb);
            // Sum of the query gradients of each set.
            let mut dp = view_mut(&mut ws.d_b, s, l0.fan_out);
            for j in 0..l0.fan_out {
                let dzc = dz.col(j);
                let mut dpc = dp.as_mut().col_mut(j);
                for si in 0..s {
                    dpc[si] = 0.0;
                }
                for i in 0..m {
                    dpc[ws.set_of_query[i]] += dzc[i];
                }
            }
            let dp = view(&ws.d_b, s, l0.fan_out);
            matmul(
                gw.subrows_mut(0, r),
                Accum::Replace,
                view(&ws.rep, s, r).transpose(),
                dp,
                1.0,
                Par::Seq,
            );
            let w0 = view(&p[l0.w..], l0.fan_in, l0.fan_out);
            let drep = view_mut(&mut ws.d_rep, s, r);
            matmul(
                drep,
                Accum::Replace,
                dp,
                w0.subrows(0, r).transpose(),
                1.0,
                Par::Seq,
            );
        }

        // The mean spreads each set's gradient evenly over its observations.
        {
            let drep = view(&ws.d_rep, s, r);
            let mut d = view_mut(&mut ws.d_a, n, r);
            for si in 0..s {
                let range = batch.observation_range(si);
                let inv = 1.0 / range.len() as f64;
                for j in 0..r {
                    let g = drep[(si, j)] * inv;
                    let mut col = d.as_mut().col_mut(j);
                    for i in range.clone() {
                        col[i] = g;
                    }
                }
            }
        }

        // Encoder layers.
        let n_enc = self.layout.encoder.len();
        let d_in = c.encoder_input();
        for li in (0..n_enc).rev() {
            let l = self.layout.encoder[li];
            if li + 1 < n_enc {
                relu_mask(&mut ws.d_a[..n * l.fan_out], &ws.enc[li][..n * l.fan_out]);
            }
            let dz = view(&ws.d_a, n, l.fan_out);
            let x = if li == 0 {
                view(&ws.enc_in, n, d_in)
            } else {
                view(&ws.enc[li - 1], n, l.fan_in)
            };
            let (gw, gb) = grad[l.w..l.b + l.fan_out].split_at_mut(l.w_len());
            let gw = MatMut::from_column_major_slice_mut(gw, l.fan_in, l.fan_out);
            matmul(gw, Accum::Replace, x.transpose(), dz, 1.0, Par::Seq);
            col_sums(dz, gb);
            if li > 0 {
                let w = view(&p[l.w..], l.fan_in, l.fan_out);
                let dx = view_mut(&mut ws.d_b, n, l.fan_in);
                matmul(dx, Accum::Replace, dz, w.transpose(), 1.0, Par::Seq);
                std::mem::swap(&mut ws.d_a, &mut ws.d_b);
            }
        }
        Ok(loss)
    }

    /// The loss alone (no gradient), for validation and gradient checks.
    pub fn loss(&self, batch: &Batch, ws: &mut Workspace) -> Result<f64> {
        self.check_batch(batch)?;
        if let Some(index) = batch.first_missing_target() {
            return Err(Error::MissingTargets { index });
        }
        self.forward(batch, ws);
        let c = &self.config;
        let (m, s, d_y) = (batch.n_queries(), batch.n_sets(), c.d_y);
        let sets_with_targets = (0..s)
            .filter(|&si| !batch.query_range(si).is_empty())
            .count();
        if sets_with_targets == 0 {
            return Ok(0.0);
        }
        let o = view(ws.dec.last().expect("decoder has a layer"), m, 2 * d_y);
        let mut loss = 0.0;
        for i in 0..m {
            let si = ws.set_of_query[i];
            let w = 1.0 / (sets_with_targets * batch.query_range(si).len()) as f64;
            for k in 0..d_y {
                let y = (batch.q_y[i * d_y + k] - self.norm.shift[k]) / self.norm.scale[k];
                let sigma = softplus(o[(i, d_y + k)]) + c.std_floor;
                let diff = y - o[(i, k)];
                loss += w * (HALF_LN_2PI + sigma.ln() + 0.5 * diff * diff / (sigma * sigma));
            }
        }
        Ok(loss)
    }
}

/// What the forward pass reads of a network, in precision `T`.
struct Net<'a, T> {
    config: &'a CnmpConfig,
    layout: &'a Layout,
    params: &'a [T],
    norm: &'a Normaliser,
}

/// Runs encoder, mean and decoder; leaves every activation in `ws`.
/// The decoder output (M x 2 d_y) is the last entry of `ws.dec`.
fn forward<T: Scalar>(net: &Net<'_, T>, batch: &Batch, ws: &mut Workspace<T>) {
    let c = net.config;
    let p = net.params;
    let (n, m, s) = (batch.n_observations(), batch.n_queries(), batch.n_sets());
    let (d_tp, d_y) = (c.d_tp, c.d_y);

    // Encoder input: t, [tp], normalised y.
    let d_in = c.encoder_input();
    {
        let mut x = view_mut(&mut ws.enc_in, n, d_in);
        for i in 0..n {
            x[(i, 0)] = T::of(batch.obs_t[i]);
        }
        let mut col = 1;
        if c.variant.tp_in_encoder() {
            for k in 0..d_tp {
                for i in 0..n {
                    x[(i, col)] = T::of(batch.obs_tp[i * d_tp + k]);
                }
                col += 1;
            }
        }
        for k in 0..d_y {
            let (sh, sc) = (net.norm.shift[k], net.norm.scale[k]);
            for i in 0..n {
                x[(i, col)] = T::of((batch.obs_y[i * d_y + k] - sh) / sc);
            }
            col += 1;
        }
    }
    let n_enc = net.layout.encoder.len();
    ws.enc.resize_with(n_enc, Vec::new);
    for (li, l) in net.layout.encoder.iter().enumerate() {
        let (prev, rest) = ws.enc.split_at_mut(li);
        let x = if li == 0 {
            view(&ws.enc_in, n, d_in)
        } else {
            view(&prev[li - 1], n, l.fan_in)
        };
        linear_fwd(p, l, x, &mut rest[0], li + 1 < n_enc);
    }

    // Mean over each set's observations.
    let r = c.representation;
    {
        let e = &ws.enc[n_enc - 1][..n * r];
        let rep = at_least(&mut ws.rep, s * r);
        // Column by column over the raw column-major buffers (every set
        // has an observation, so n > 0 where s > 0).
        for (e_col, rep_col) in e.chunks(n.max(1)).zip(rep.chunks_mut(s.max(1))) {
            for (si, out) in rep_col.iter_mut().enumerate() {
                let range = batch.observation_range(si);
                *out = match &e_col[range] {
                    [one] => *one,
                    many => {
                        let mut acc = T::ZERO;
                        for &v in many {
                            acc += v;
                        }
                        acc * T::of(1.0 / many.len() as f64)
                    }
                };
            }
        }
    }

    // Query input: t, [tp].
    let d_q = c.query_input();
    {
        let mut q = view_mut(&mut ws.q_in, m, d_q);
        for i in 0..m {
            q[(i, 0)] = T::of(batch.q_t[i]);
        }
        if c.variant.tp_in_query() {
            for k in 0..d_tp {
                for i in 0..m {
                    q[(i, 1 + k)] = T::of(batch.q_tp[i * d_tp + k]);
                }
            }
        }
    }
    ws.set_of_query.clear();
    for si in 0..s {
        ws.set_of_query
            .extend(std::iter::repeat_n(si, batch.query_range(si).len()));
    }

    // Decoder first layer, split: representation part once per set,
    // query part per query.
    let n_dec = net.layout.decoder.len();
    ws.dec.resize_with(n_dec, Vec::new);
    let l0 = net.layout.decoder[0];
    let w0 = view(&p[l0.w..], l0.fan_in, l0.fan_out);
    {
        let mut proj = view_mut(&mut ws.rep_proj, s, l0.fan_out);
        matmul(
            proj.as_mut(),
            Accum::Replace,
            view(&ws.rep, s, r),
            w0.subrows(0, r),
            T::of(1.0),
            Par::Seq,
        );
    }
    add_bias(
        &mut ws.rep_proj[..s * l0.fan_out],
        s,
        &p[l0.b..l0.b + l0.fan_out],
        false,
    );
    {
        let mut z = view_mut(&mut ws.dec[0], m, l0.fan_out);
        matmul(
            z.as_mut(),
            Accum::Replace,
            view(&ws.q_in, m, d_q),
            w0.subrows(r, d_q),
            T::of(1.0),
            Par::Seq,
        );
    }
    {
        // Each set's projection added to its queries' rows, column by
        // column over the raw column-major buffers.
        let proj = &ws.rep_proj[..s * l0.fan_out];
        let z = &mut ws.dec[0][..m * l0.fan_out];
        // The ReLU in the same pass, unless this is the output layer.
        let hidden = n_dec > 1;
        for (z_col, p_col) in z.chunks_mut(m.max(1)).zip(proj.chunks(s.max(1))) {
            for (si, &p) in p_col.iter().enumerate() {
                for v in &mut z_col[batch.query_range(si)] {
                    *v = if hidden { (*v + p).relu() } else { *v + p };
                }
            }
        }
    }
    for li in 1..n_dec {
        let l = net.layout.decoder[li];
        let (prev, rest) = ws.dec.split_at_mut(li);
        linear_fwd(
            p,
            &l,
            view(&prev[li - 1], m, l.fan_in),
            &mut rest[0],
            li + 1 < n_dec,
        );
    }
}

/// Rows (queries, and observations) above which a prediction runs in
/// chunks of whole sets: the activations of a chunk (rows x 128 values per
/// layer) then stay in the L2 cache, which on this project's machine makes
/// large batches about 15 % faster per set.
const CHUNK_ROWS: usize = 256;

/// The forward pass and the decoding of its output into data units, in
/// chunks of sets of at most [`CHUNK_ROWS`] queries and observations (one
/// set at least).
fn predict<T: Scalar>(
    net: &Net<'_, T>,
    batch: &Batch,
    ws: &mut Workspace<T>,
    out: &mut Prediction,
) {
    out.reset(net.config.d_y, batch);
    let n_sets = batch.n_sets();
    if batch.n_queries() <= CHUNK_ROWS && batch.n_observations() <= CHUNK_ROWS {
        forward(net, batch, ws);
        decode(net, ws, batch.n_queries(), 0, out);
        return;
    }
    let mut chunk = Batch::new(batch.d_tp(), batch.d_y());
    let mut s0 = 0;
    while s0 < n_sets {
        let (q0, o0) = (batch.q_start[s0], batch.obs_start[s0]);
        let mut s1 = s0 + 1;
        while s1 < n_sets
            && batch.q_start[s1 + 1] - q0 <= CHUNK_ROWS
            && batch.obs_start[s1 + 1] - o0 <= CHUNK_ROWS
        {
            s1 += 1;
        }
        batch.copy_sets(s0..s1, &mut chunk);
        forward(net, &chunk, ws);
        decode(net, ws, chunk.n_queries(), q0, out);
        s0 = s1;
    }
}

/// Writes the decoder output of `m` queries (in `ws`) into `out` as means
/// and standard deviations in data units, from query `first` on.
fn decode<T: Scalar>(
    net: &Net<'_, T>,
    ws: &Workspace<T>,
    m: usize,
    first: usize,
    out: &mut Prediction,
) {
    let d_y = net.config.d_y;
    let o = view(ws.dec.last().expect("decoder has a layer"), m, 2 * d_y);
    for k in 0..d_y {
        let (sh, sc) = (net.norm.shift[k], net.norm.scale[k]);
        for i in 0..m {
            let q = first + i;
            out.mean[q * d_y + k] = o[(i, k)].get() * sc + sh;
            out.std[q * d_y + k] = (softplus(o[(i, d_y + k)].get()) + net.config.std_floor) * sc;
        }
    }
}

/// A single-precision, prediction-only copy of a [`Cnmp`]
/// ([`Cnmp::to_f32`]): the same network with its weights rounded to `f32`,
/// computed in `f32` (twice the SIMD width, half the memory traffic of the
/// `f64` model), inputs and outputs in `f64` data units. Means differ from
/// the `f64` model's by about `1e-6` of the data's scale; for searches
/// that predict many sets, such as the planner's.
///
/// ```
/// use cnmp_core::{Batch, Cnmp, CnmpConfig, Predictor};
///
/// let model = Cnmp::new(CnmpConfig { d_tp: 1, d_y: 1, ..Default::default() }, 3)?;
/// let fast = model.to_f32();
/// let mut batch = Batch::new(1, 1);
/// batch.begin_set();
/// batch.observe(0.0, &[1.0], &[0.2])?;
/// batch.query(1.0, &[1.0])?;
/// let (a, b) = (model.predict(&batch)?, fast.predict(&batch)?);
/// assert!((a.mean(0)[0] - b.mean(0)[0]).abs() < 1e-5);
/// # Ok::<(), cnmp_core::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct CnmpF32 {
    model: Cnmp,
    params: Vec<f32>,
}

impl Cnmp {
    /// The single-precision prediction-only copy of this model.
    pub fn to_f32(&self) -> CnmpF32 {
        CnmpF32 {
            model: self.clone(),
            params: self.params.iter().map(|&p| p as f32).collect(),
        }
    }
}

impl CnmpF32 {
    /// The `f64` model this copy was made from (its names, skills and
    /// settings).
    pub fn model(&self) -> &Cnmp {
        &self.model
    }

    /// Predicts with caller-owned buffers (see [`Cnmp::predict_with`]).
    pub fn predict_with(
        &self,
        batch: &Batch,
        ws: &mut Workspace<f32>,
        out: &mut Prediction,
    ) -> Result<()> {
        self.model.check_batch(batch)?;
        let m = &self.model;
        let net = Net {
            config: &m.config,
            layout: &m.layout,
            params: &self.params,
            norm: &m.norm,
        };
        predict(&net, batch, ws, out);
        Ok(())
    }
}

thread_local! {
    static WORKSPACE_F32: std::cell::RefCell<Workspace<f32>> =
        std::cell::RefCell::new(Workspace::default());
}

impl Predictor for CnmpF32 {
    fn d_tp(&self) -> usize {
        self.model.config.d_tp
    }

    fn d_y(&self) -> usize {
        self.model.config.d_y
    }

    fn predict_into(&self, batch: &Batch, out: &mut Prediction) -> Result<()> {
        WORKSPACE_F32.with(|ws| match ws.try_borrow_mut() {
            Ok(mut ws) => self.predict_with(batch, &mut ws, out),
            Err(_) => self.predict_with(batch, &mut Workspace::default(), out),
        })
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
