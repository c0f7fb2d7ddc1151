//! The forward pass in either precision: encoder, mean over each set's
//! observations, decoder, and prediction in cache-sized chunks.

use faer::linalg::matmul::matmul;
use faer::{Accum, Par};

use crate::batch::Batch;
use crate::config::CnmpConfig;
use crate::layer::{add_bias, linear_fwd, softplus, Post};
use crate::layout::Layout;
use crate::meta::Normaliser;
use crate::predict::Prediction;
use crate::scalar::{at_least, view, view_mut, Scalar};
use crate::small::{mul, simd, transpose, Cols, Job, SMALL_ROWS};
use crate::workspace::Workspace;

/// What the forward pass reads of a network, in precision `T`.
pub(crate) struct Net<'a, T> {
    pub(crate) config: &'a CnmpConfig,
    pub(crate) layout: &'a Layout,
    pub(crate) params: &'a [T],
    pub(crate) norm: &'a Normaliser,
}

/// The encoder row of each observation of `batch` (`obs_row`) and the
/// observation of each row (`row_obs`): one row per distinct observation
/// (the same phase, task parameters and values, to the bit) for a
/// prediction (not `grad`) of at most [`SMALL_ROWS`] observations, whose
/// rows all go through the same few-row kernels; one per observation
/// otherwise (a training step's backward pass reads a row per
/// observation).
fn distinct_observations(
    batch: &Batch,
    grad: bool,
    obs_row: &mut Vec<usize>,
    row_obs: &mut Vec<usize>,
) {
    let n = batch.n_observations();
    obs_row.clear();
    row_obs.clear();
    if grad || n > SMALL_ROWS {
        obs_row.extend(0..n);
        row_obs.extend(0..n);
        return;
    }
    let same_bits = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
    let same = |a: usize, b: usize| {
        batch.observation_t(a).to_bits() == batch.observation_t(b).to_bits()
            && same_bits(batch.observation_tp(a), batch.observation_tp(b))
            && same_bits(batch.observation_y(a), batch.observation_y(b))
    };
    for i in 0..n {
        match row_obs.iter().position(|&j| same(i, j)) {
            Some(u) => obs_row.push(u),
            None => {
                obs_row.push(row_obs.len());
                row_obs.push(i);
            }
        }
    }
}

/// Runs encoder, mean and decoder; leaves every activation in `ws`.
/// The decoder output (M x 2 d_y) is the last entry of `ws.dec`.
pub(crate) fn forward<T: Scalar>(net: &Net<'_, T>, batch: &Batch, ws: &mut Workspace<T>) {
    simd(Forward { net, batch, ws })
}

struct Forward<'a, 'n, T> {
    net: &'a Net<'n, T>,
    batch: &'a Batch,
    ws: &'a mut Workspace<T>,
}

impl<T: Scalar> Job for Forward<'_, '_, T> {
    type Out = ();
    #[inline(always)]
    fn run(self) {
        forward_inline(self.net, self.batch, self.ws, false)
    }
}

/// [`forward`], to be inlined into a caller compiled for wider vectors;
/// with `grad`, the derivative of a smooth activation at every hidden
/// layer is kept too (in `ws.enc_d`, `ws.dec_d`) for the backward pass.
#[inline(always)]
pub(crate) fn forward_inline<T: Scalar>(
    net: &Net<'_, T>,
    batch: &Batch,
    ws: &mut Workspace<T>,
    grad: bool,
) {
    let act = net.config.activation;
    let c = net.config;
    let p = net.params;
    let (m, s) = (batch.n_queries(), batch.n_sets());
    let (d_tp, d_y) = (c.d_tp, c.d_y);

    // The encoder's rows: one per observation, or, for a prediction of a
    // few, one per distinct observation (sets that share observations, as
    // the executor's do, encode them once; a row's encoding is the same to
    // the bit alone or among others, so the result is too).
    distinct_observations(batch, grad, &mut ws.obs_row, &mut ws.row_obs);
    let rows = ws.row_obs.len();

    // Encoder input: t, [tp], normalised y.
    let d_in = c.encoder_input();
    {
        let mut x = view_mut(&mut ws.enc_in, rows, d_in);
        for (u, &i) in ws.row_obs.iter().enumerate() {
            x[(u, 0)] = T::of(batch.obs_t[i]);
        }
        let mut col = 1;
        if c.variant.tp_in_encoder() {
            for k in 0..d_tp {
                for (u, &i) in ws.row_obs.iter().enumerate() {
                    x[(u, col)] = T::of(batch.obs_tp[i * d_tp + k]);
                }
                col += 1;
            }
        }
        for k in 0..d_y {
            let (sh, sc) = (net.norm.shift[k], net.norm.scale[k]);
            for (u, &i) in ws.row_obs.iter().enumerate() {
                x[(u, col)] = T::of((batch.obs_y[i * d_y + k] - sh) / sc);
            }
            col += 1;
        }
    }
    let n_enc = net.layout.encoder.len();
    ws.enc.resize_with(n_enc, Vec::new);
    ws.enc_d.resize_with(n_enc, Vec::new);
    for (li, l) in net.layout.encoder.iter().enumerate() {
        let (prev, rest) = ws.enc.split_at_mut(li);
        let x = if li == 0 {
            &ws.enc_in[..rows * d_in]
        } else {
            &prev[li - 1][..rows * l.fan_in]
        };
        let post = Post::new(li + 1 < n_enc, act, grad, &mut ws.enc_d[li]);
        linear_fwd(p, l, x, rows, &mut rest[0], post, &mut ws.xt);
    }

    // Mean over each set's observations.
    let r = c.representation;
    {
        let e = &ws.enc[n_enc - 1][..rows * r];
        let rep = at_least(&mut ws.rep, s * r);
        let row = &ws.obs_row;
        // Column by column over the raw column-major buffers (every set
        // has an observation, so rows > 0 where s > 0).
        for (e_col, rep_col) in e.chunks(rows.max(1)).zip(rep.chunks_mut(s.max(1))) {
            for (si, out) in rep_col.iter_mut().enumerate() {
                let range = batch.observation_range(si);
                *out = match &row[range] {
                    [one] => e_col[*one],
                    many => {
                        let mut acc = T::ZERO;
                        for &u in many {
                            acc += e_col[u];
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
    ws.dec_d.resize_with(n_dec, Vec::new);
    let l0 = net.layout.decoder[0];
    let b0 = &p[l0.b..l0.b + l0.fan_out];
    let part = |off: usize, k: usize| Cols {
        w: p,
        off: l0.w + off,
        ld: l0.fan_in,
        k,
    };
    if s <= SMALL_ROWS {
        transpose(&ws.rep, s, r, &mut ws.xt);
        let proj = at_least(&mut ws.rep_proj, s * l0.fan_out);
        mul(&ws.xt, s, part(0, r), l0.fan_out, Some(b0), false, proj);
    } else {
        let w0 = view(&p[l0.w..], l0.fan_in, l0.fan_out);
        let mut proj = view_mut(&mut ws.rep_proj, s, l0.fan_out);
        matmul(
            proj.as_mut(),
            Accum::Replace,
            view(&ws.rep, s, r),
            w0.subrows(0, r),
            T::of(1.0),
            Par::Seq,
        );
        add_bias(&mut ws.rep_proj[..s * l0.fan_out], s, b0, false);
    }
    if m <= SMALL_ROWS {
        transpose(&ws.q_in, m, d_q, &mut ws.xt);
        let z = at_least(&mut ws.dec[0], m * l0.fan_out);
        mul(&ws.xt, m, part(r, d_q), l0.fan_out, None, false, z);
    } else {
        let w0 = view(&p[l0.w..], l0.fan_in, l0.fan_out);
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
        // The ReLU in the same pass, unless this is the output layer; a
        // smooth activation after it.
        let post = Post::new(n_dec > 1, act, grad, &mut ws.dec_d[0]);
        let relu = post.fused_relu();
        for (z_col, p_col) in z.chunks_mut(m.max(1)).zip(proj.chunks(s.max(1))) {
            for (si, &p) in p_col.iter().enumerate() {
                for v in &mut z_col[batch.query_range(si)] {
                    *v = if relu { (*v + p).relu() } else { *v + p };
                }
            }
        }
        post.finish(z);
    }
    for li in 1..n_dec {
        let l = net.layout.decoder[li];
        let (prev, rest) = ws.dec.split_at_mut(li);
        let post = Post::new(li + 1 < n_dec, act, grad, &mut ws.dec_d[li]);
        linear_fwd(
            p,
            &l,
            &prev[li - 1][..m * l.fan_in],
            m,
            &mut rest[0],
            post,
            &mut ws.xt,
        );
    }
}

/// Rows (queries, and observations) above which a prediction runs in
/// chunks of whole sets: the activations of a chunk (rows x 128 values per
/// layer) then stay in the L2 cache (measured in docs/RESULTS.md).
const CHUNK_ROWS: usize = 256;

/// The forward pass and the decoding of its output into data units, in
/// chunks of sets of at most [`CHUNK_ROWS`] queries and observations (one
/// set at least).
pub(crate) fn predict<T: Scalar>(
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
pub(crate) fn decode<T: Scalar>(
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
