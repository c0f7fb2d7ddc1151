//! The loss and its gradient: the Gaussian negative log-likelihood of a
//! batch's targets, back through decoder, mean and encoder, in either
//! precision. Each layer's gradient goes to a [`Sink`] as soon as it is
//! known and the layer's weights are no longer read, so that an optimiser
//! can update the layer in the same pass ([`crate::BlockUpdate`]).

use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, Par};

use crate::activation;
use crate::batch::Batch;
use crate::config::CnmpConfig;
use crate::forward::{forward_inline, Net};
use crate::layer::{col_sums, sigmoid, softplus, HALF_LN_2PI};
use crate::layout::{Layout, LinearShape};
use crate::meta::Normaliser;
use crate::scalar::{at_least, view, view_mut, Scalar};
use crate::small::{col_grad, mul_t, simd, transpose, untranspose, Cols, Job, SMALL_ROWS};
use crate::workspace::Workspace;

/// One target's weighted Gaussian NLL and its derivatives with respect to
/// the decoder's mean output and raw (pre-softplus) std output.
pub(crate) struct Nll {
    pub(crate) loss: f64,
    d_mean: f64,
    d_raw_std: f64,
}

/// The NLL of target `y` (normalised units) under mean `mu` and std
/// `softplus(raw) + floor`, weighted by `w`: the one formula of the loss and
/// of its gradient.
pub(crate) fn nll(w: f64, y: f64, mu: f64, raw: f64, floor: f64) -> Nll {
    let sigma = softplus(raw) + floor;
    let diff = y - mu;
    let inv2 = 1.0 / (sigma * sigma);
    Nll {
        loss: w * (HALF_LN_2PI + sigma.ln() + 0.5 * diff * diff * inv2),
        d_mean: -w * diff * inv2,
        d_raw_std: w * (1.0 / sigma - diff * diff * inv2 / sigma) * sigmoid(raw),
    }
}

/// Target `k` of query `i` of `batch`, normalised.
pub(crate) fn normalised_target(norm: &Normaliser, batch: &Batch, i: usize, k: usize) -> f64 {
    let d_y = batch.d_y();
    (batch.q_y[i * d_y + k] - norm.shift[k]) / norm.scale[k]
}

/// The number of sets with at least one target (the loss averages over
/// them).
pub(crate) fn sets_with_targets(batch: &Batch) -> usize {
    (0..batch.n_sets())
        .filter(|&si| !batch.query_range(si).is_empty())
        .count()
}

/// Where the backward pass reads the parameters and sends each block's
/// gradient: `take` is called once per block (a layer's weight matrix or
/// its bias), after the last read of that block's values.
pub(crate) trait Sink<T> {
    fn params(&self) -> &[T];
    fn take(&mut self, offset: usize, grad: &[T]);
}

/// The parts of a network the backward pass needs besides its parameters.
pub(crate) struct Shape<'a> {
    pub(crate) config: &'a CnmpConfig,
    pub(crate) layout: &'a Layout,
    pub(crate) norm: &'a Normaliser,
}

/// Runs the forward pass, then the backward pass, handing every gradient
/// block to `sink`; returns the loss. The batch is checked by the caller
/// (targets present, sizes match).
pub(crate) fn loss_grad<T: Scalar>(
    net: &Shape<'_>,
    batch: &Batch,
    ws: &mut Workspace<T>,
    sink: &mut impl Sink<T>,
) -> f64 {
    simd(Backward {
        net,
        batch,
        ws,
        sink,
    })
}

struct Backward<'a, 's, T, S> {
    net: &'a Shape<'s>,
    batch: &'a Batch,
    ws: &'a mut Workspace<T>,
    sink: &'a mut S,
}

impl<T: Scalar, S: Sink<T>> Job for Backward<'_, '_, T, S> {
    type Out = f64;
    #[inline(always)]
    fn run(self) -> f64 {
        backward(self.net, self.batch, self.ws, self.sink)
    }
}

#[inline(always)]
fn backward<T: Scalar>(
    net: &Shape<'_>,
    batch: &Batch,
    ws: &mut Workspace<T>,
    sink: &mut impl Sink<T>,
) -> f64 {
    let c = net.config;
    forward_inline(
        &Net {
            config: c,
            layout: net.layout,
            params: sink.params(),
            norm: net.norm,
        },
        batch,
        ws,
        true,
    );
    let act = c.activation;
    let (n, m, s, d_y) = (
        batch.n_observations(),
        batch.n_queries(),
        batch.n_sets(),
        c.d_y,
    );
    let with_targets = sets_with_targets(batch);
    if with_targets == 0 {
        return 0.0;
    }
    let n_dec = net.layout.decoder.len();

    // Loss and its gradient at the decoder output.
    let mut loss = 0.0;
    {
        let o = &ws.dec[n_dec - 1];
        let d = at_least(&mut ws.d_a, m * 2 * d_y);
        for i in 0..m {
            let si = ws.set_of_query[i];
            let w = 1.0 / (with_targets * batch.query_range(si).len()) as f64;
            for k in 0..d_y {
                let y = normalised_target(net.norm, batch, i, k);
                let (mu, raw) = (o[k * m + i].get(), o[(d_y + k) * m + i].get());
                let g = nll(w, y, mu, raw, c.std_floor);
                loss += g.loss;
                d[k * m + i] = T::of(g.d_mean);
                d[(d_y + k) * m + i] = T::of(g.d_raw_std);
            }
        }
    }

    // Decoder layers above the first.
    for li in (1..n_dec).rev() {
        let l = net.layout.decoder[li];
        if li + 1 < n_dec {
            let f = m * l.fan_out;
            activation::backward(act, &mut ws.d_a[..f], &ws.dec[li][..f], &ws.dec_d[li]);
        }
        let Split { dec, grads, .. } = split(ws);
        layer(&l, &dec[li - 1], m, true, grads, sink);
    }

    // Decoder first layer, split as in the forward pass: the
    // representation part once per set, the query part per query.
    let r = c.representation;
    let d_q = c.query_input();
    let l0 = net.layout.decoder[0];
    if n_dec > 1 {
        let f = m * l0.fan_out;
        activation::backward(act, &mut ws.d_a[..f], &ws.dec[0][..f], &ws.dec_d[0]);
    }
    {
        let f = l0.fan_out;
        let dz = &ws.d_a[..m * f];
        col_sums(dz, m, at_least(&mut ws.gb, f));
        sink.take(l0.b, &ws.gb[..f]);
        // Sum of the query gradients of each set.
        let dp = at_least(&mut ws.d_b, s * f);
        for j in 0..f {
            let (dzc, dpc) = (&dz[j * m..(j + 1) * m], &mut dp[j * s..(j + 1) * s]);
            dpc.fill(T::ZERO);
            for (i, &g) in dzc.iter().enumerate() {
                dpc[ws.set_of_query[i]] += g;
            }
        }
        let dp = &ws.d_b[..s * f];
        // The representation's gradient, before the weights change.
        let rep_part = Cols {
            w: sink.params(),
            off: l0.w,
            ld: l0.fan_in,
            k: r,
        };
        if s <= SMALL_ROWS {
            let dxt = at_least(&mut ws.dxt, s * r);
            mul_t(dp, s, rep_part, f, dxt);
            untranspose(dxt, s, r, at_least(&mut ws.d_rep, s * r));
        } else {
            let w0 = view(&sink.params()[l0.w..], l0.fan_in, f);
            let drep = view_mut(&mut ws.d_rep, s, r);
            let dpv = view(dp, s, f);
            matmul(
                drep,
                Accum::Replace,
                dpv,
                w0.subrows(0, r).transpose(),
                T::of(1.0),
                Par::Seq,
            );
        }
        if s <= SMALL_ROWS && m <= SMALL_ROWS {
            // Column by column: rep^T dp over the first r rows, q^T dz over
            // the rest.
            let mut xt = std::mem::take(&mut ws.xt);
            let mut qt = std::mem::take(&mut ws.dxt);
            transpose(&ws.rep, s, r, &mut xt);
            transpose(&ws.q_in, m, d_q, &mut qt);
            let g = at_least(&mut ws.gw, l0.w_len());
            for (j, gj) in g[..l0.w_len()].chunks_exact_mut(l0.fan_in).enumerate() {
                let (gr, gq) = gj.split_at_mut(r);
                col_grad(|si| dp[j * s + si], &xt, s, gr);
                col_grad(|i| dz[j * m + i], &qt, m, gq);
            }
            sink.take(l0.w, &g[..l0.w_len()]);
            ws.xt = xt;
            ws.dxt = qt;
        } else {
            let gw = at_least(&mut ws.gw, l0.w_len());
            let mut gw = MatMut::from_column_major_slice_mut(gw, l0.fan_in, f);
            matmul(
                gw.as_mut().subrows_mut(r, d_q),
                Accum::Replace,
                view(&ws.q_in, m, d_q).transpose(),
                view(dz, m, f),
                T::of(1.0),
                Par::Seq,
            );
            matmul(
                gw.subrows_mut(0, r),
                Accum::Replace,
                view(&ws.rep, s, r).transpose(),
                view(dp, s, f),
                T::of(1.0),
                Par::Seq,
            );
            sink.take(l0.w, &ws.gw[..l0.w_len()]);
        }
    }

    // The mean spreads each set's gradient evenly over its observations.
    {
        let drep = &ws.d_rep[..s * r];
        let d = at_least(&mut ws.d_a, n * r);
        for si in 0..s {
            let range = batch.observation_range(si);
            let inv = T::of(1.0 / range.len() as f64);
            for j in 0..r {
                let g = drep[j * s + si] * inv;
                d[j * n + range.start..j * n + range.end].fill(g);
            }
        }
    }

    // Encoder layers.
    let n_enc = net.layout.encoder.len();
    let d_in = c.encoder_input();
    for li in (0..n_enc).rev() {
        let l = net.layout.encoder[li];
        if li + 1 < n_enc {
            let f = n * l.fan_out;
            activation::backward(act, &mut ws.d_a[..f], &ws.enc[li][..f], &ws.enc_d[li]);
        }
        let Split {
            enc_in, enc, grads, ..
        } = split(ws);
        let x = if li == 0 {
            &enc_in[..n * d_in]
        } else {
            &enc[li - 1][..n * l.fan_in]
        };
        layer(&l, x, n, li > 0, grads, sink);
    }
    loss
}

/// The gradient buffers of a workspace, apart from its activations.
struct Grads<'a, T> {
    d_a: &'a mut Vec<T>,
    d_b: &'a mut Vec<T>,
    xt: &'a mut Vec<T>,
    dxt: &'a mut Vec<T>,
    gw: &'a mut Vec<T>,
    gb: &'a mut Vec<T>,
}

/// The activations a layer's backward pass reads, apart from the gradient
/// buffers it writes.
struct Split<'a, T> {
    enc_in: &'a [T],
    enc: &'a [Vec<T>],
    dec: &'a [Vec<T>],
    grads: Grads<'a, T>,
}

fn split<T>(ws: &mut Workspace<T>) -> Split<'_, T> {
    Split {
        enc_in: &ws.enc_in,
        enc: &ws.enc,
        dec: &ws.dec,
        grads: Grads {
            d_a: &mut ws.d_a,
            d_b: &mut ws.d_b,
            xt: &mut ws.xt,
            dxt: &mut ws.dxt,
            gw: &mut ws.gw,
            gb: &mut ws.gb,
        },
    }
}

/// One linear layer backwards: `d_a` holds the gradient at its output
/// (`rows x fan_out`, ReLU already applied), `x` its input. Hands the bias
/// and weight gradients to `sink` and, if `input_grad`, leaves the input's
/// gradient in `d_a` (computed before the weights are handed over).
#[inline(always)]
fn layer<T: Scalar>(
    l: &LinearShape,
    x: &[T],
    rows: usize,
    input_grad: bool,
    ws: Grads<'_, T>,
    sink: &mut impl Sink<T>,
) {
    let (k, f) = (l.fan_in, l.fan_out);
    col_sums(&ws.d_a[..rows * f], rows, at_least(ws.gb, f));
    sink.take(l.b, &ws.gb[..f]);
    let cols = Cols {
        w: sink.params(),
        off: l.w,
        ld: k,
        k,
    };
    if rows <= SMALL_ROWS {
        if input_grad {
            let dxt = at_least(ws.dxt, rows * k);
            mul_t(&ws.d_a[..rows * f], rows, cols, f, dxt);
            untranspose(dxt, rows, k, at_least(ws.d_b, rows * k));
        }
        transpose(x, rows, k, ws.xt);
        let dz = &ws.d_a[..rows * f];
        // Column by column into the layer's gradient, handed over in one
        // block: one optimiser call per layer, not one per column (fewer
        // instructions per step).
        let g = at_least(ws.gw, k * f);
        for (j, gj) in g[..k * f].chunks_exact_mut(k).enumerate() {
            col_grad(|r| dz[j * rows + r], ws.xt, rows, gj);
        }
        sink.take(l.w, &g[..k * f]);
    } else {
        let dz = view(ws.d_a, rows, f);
        if input_grad {
            let w = view(&sink.params()[l.w..], k, f);
            let dx = view_mut(ws.d_b, rows, k);
            matmul(dx, Accum::Replace, dz, w.transpose(), T::of(1.0), Par::Seq);
        }
        let gw = MatMut::from_column_major_slice_mut(at_least(ws.gw, l.w_len()), k, f);
        matmul(
            gw,
            Accum::Replace,
            view(x, rows, k).transpose(),
            dz,
            T::of(1.0),
            Par::Seq,
        );
        sink.take(l.w, &ws.gw[..l.w_len()]);
    }
    if input_grad {
        std::mem::swap(ws.d_a, ws.d_b);
    }
}
