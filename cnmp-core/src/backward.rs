//! The loss and its gradient: the Gaussian negative log-likelihood of a
//! batch's targets, back through decoder, mean and encoder.

use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, Par};

use crate::batch::Batch;
use crate::error::{Error, Result};
use crate::net::Cnmp;
use crate::ops::{col_sums, relu_mask, sigmoid, softplus, view, view_mut, HALF_LN_2PI};
use crate::workspace::Workspace;

/// One target's weighted Gaussian NLL and its derivatives with respect to
/// the decoder's mean output and raw (pre-softplus) std output.
struct Nll {
    loss: f64,
    d_mean: f64,
    d_raw_std: f64,
}

/// The NLL of target `y` (normalised units) under mean `mu` and std
/// `softplus(raw) + floor`, weighted by `w`: the one formula of the loss and
/// of its gradient.
fn nll(w: f64, y: f64, mu: f64, raw: f64, floor: f64) -> Nll {
    let sigma = softplus(raw) + floor;
    let diff = y - mu;
    let inv2 = 1.0 / (sigma * sigma);
    Nll {
        loss: w * (HALF_LN_2PI + sigma.ln() + 0.5 * diff * diff * inv2),
        d_mean: -w * diff * inv2,
        d_raw_std: w * (1.0 / sigma - diff * diff * inv2 / sigma) * sigmoid(raw),
    }
}

impl Cnmp {
    /// Target `k` of query `i` of `batch`, normalised.
    fn normalised_target(&self, batch: &Batch, i: usize, k: usize) -> f64 {
        let d_y = self.config.d_y;
        (batch.q_y[i * d_y + k] - self.norm.shift[k]) / self.norm.scale[k]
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
                    let y = self.normalised_target(batch, i, k);
                    let g = nll(w, y, o[(i, k)], o[(i, d_y + k)], c.std_floor);
                    loss += g.loss;
                    d[(i, k)] = g.d_mean;
                    d[(i, d_y + k)] = g.d_raw_std;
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
                let y = self.normalised_target(batch, i, k);
                loss += nll(w, y, o[(i, k)], o[(i, d_y + k)], c.std_floor).loss;
            }
        }
        Ok(loss)
    }
}
