//! Making a prediction pass through its observations: [`PassThrough`]
//! around any [`Predictor`].

use crate::batch::Batch;
use crate::error::{Error, Result};
use crate::meta::ModelInfo;
use crate::predict::{Prediction, Predictor};

/// How closely (relative to the largest miss of the set) an adaptive
/// [`PassThrough`] meets its observations.
pub const MEET_TOLERANCE: f64 = 1e-7;

/// Observation phases closer than this count as one phase: their values
/// are met in the least-squares sense, and an adaptive [`PassThrough`]
/// does not shorten its kernel for them.
pub const SAME_PHASE: f64 = 1e-3;

/// A [`Predictor`] whose means pass through the observations of each
/// condition set: a via-point given is a via-point honoured.
///
/// A trained CNMP reproduces its observations only as well as it fits its
/// data, which on a few real demonstrations is often millimetres off. This
/// wrapper predicts the inner model at the observations' phases as well,
/// and adds to the mean of every query the smooth interpolation of the
/// misses: a Gaussian-kernel (squared-exponential, `length` in phase
/// units) interpolant through the residual of each observation, per output
/// dimension, which is the posterior mean of a Gaussian process on the
/// residual with exact observations. Far from the observations (several
/// `length`s) the prediction is the inner model's; the standard deviations
/// are the inner model's everywhere.
///
/// Observations at (nearly) the same phase with different values cannot
/// both be met; a small jitter on the kernel's diagonal then meets them in
/// the least-squares sense instead of failing. A kernel much longer than
/// the spacing of the observations makes the interpolant ill-conditioned
/// and the observations are then met only roughly; [`PassThrough::adaptive`]
/// shortens the kernel for such condition sets.
///
/// ```
/// use cnmp_core::{Batch, Cnmp, CnmpConfig, PassThrough, Predictor};
///
/// let model = Cnmp::new(CnmpConfig { d_tp: 0, d_y: 1, ..Default::default() }, 3)?;
/// let via = PassThrough::new(&model, 0.1)?;
/// let mut batch = Batch::new(0, 1);
/// batch.begin_set();
/// batch.observe(0.5, &[], &[2.0])?;
/// batch.query(0.5, &[])?;
/// batch.query(1.0, &[])?;
/// let pred = via.predict(&batch)?;
/// assert!((pred.mean(0)[0] - 2.0).abs() < 1e-6);
/// # Ok::<(), cnmp_core::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct PassThrough<P> {
    inner: P,
    length: f64,
    adaptive: bool,
}

fn kernel(length: f64, a: f64, b: f64) -> f64 {
    let d = (a - b) / length;
    (-0.5 * d * d).exp()
}

impl<P: Predictor> PassThrough<P> {
    /// Wraps `inner`; `length` is the kernel's length scale in phase
    /// units (positive and finite), used for every condition set.
    pub fn new(inner: P, length: f64) -> Result<Self> {
        if !(length > 0.0 && length.is_finite()) {
            return Err(Error::InvalidConfig {
                name: "pass_through",
                reason: format!("{length} is not a positive finite phase span"),
            });
        }
        Ok(PassThrough {
            inner,
            length,
            adaptive: false,
        })
    }

    /// Wraps `inner` with a kernel of at most `length`: per condition set,
    /// the longest of `length`, `0.7 length`, `0.7^2 length`, ... (but not
    /// below the smallest gap between its observations' distinct phases,
    /// [`SAME_PHASE`] apart or more) whose interpolant meets every
    /// observation within [`MEET_TOLERANCE`] of the set's largest miss. A
    /// set with one observation, or observations far apart, keeps
    /// `length`. At a kernel no longer than the spacing the kernel matrix
    /// stays well conditioned (its smallest eigenvalue above 0.03 however
    /// many evenly spaced observations), so the observations are met.
    /// [`PassThroughSetting::Auto`](crate::PassThroughSetting::Auto)
    /// predicts through this.
    pub fn adaptive(inner: P, length: f64) -> Result<Self> {
        let mut p = Self::new(inner, length)?;
        p.adaptive = true;
        Ok(p)
    }

    /// The wrapped predictor.
    pub fn inner(&self) -> &P {
        &self.inner
    }

    /// The kernel's length scale (the longest, when adaptive).
    pub fn length(&self) -> f64 {
        self.length
    }

    /// Whether the kernel is shortened for dense observations
    /// ([`PassThrough::adaptive`]).
    pub fn is_adaptive(&self) -> bool {
        self.adaptive
    }

    /// The kernel length for one set of observation phases `ts` and
    /// misses `resid` (`ts.len() x d_y`).
    fn set_length(&self, ts: &[f64], resid: &[f64], d_y: usize) -> f64 {
        if !self.adaptive {
            return self.length;
        }
        let mut sorted = ts.to_vec();
        sorted.sort_by(f64::total_cmp);
        let gap = sorted
            .windows(2)
            .map(|w| w[1] - w[0])
            .filter(|g| *g >= SAME_PHASE)
            .fold(f64::INFINITY, f64::min);
        let scale = resid.iter().fold(0.0f64, |m, r| m.max(r.abs()));
        let mut length = self.length;
        while length > gap && !meets(ts, resid, d_y, length, scale) {
            length = (0.7 * length).max(gap);
        }
        length
    }
}

/// The Gram matrix of `ts` for `length` with its jitter, factored.
fn factored_gram(ts: &[f64], length: f64, gram: &mut Vec<f64>) {
    let n = ts.len();
    gram.clear();
    for &a in ts {
        gram.extend(ts.iter().map(|&b| kernel(length, a, b)));
    }
    for i in 0..n {
        gram[i * n + i] += 1e-9;
    }
    cholesky(gram, n);
}

/// Whether the interpolant of `length` through `resid` (`ts.len() x d_y`)
/// meets every observation within [`MEET_TOLERANCE`] of `scale`.
fn meets(ts: &[f64], resid: &[f64], d_y: usize, length: f64, scale: f64) -> bool {
    let n = ts.len();
    let mut gram = Vec::new();
    factored_gram(ts, length, &mut gram);
    let mut a = vec![0.0; n];
    for k in 0..d_y {
        for (i, x) in a.iter_mut().enumerate() {
            *x = resid[i * d_y + k];
        }
        cholesky_solve(&gram, n, &mut a);
        for (i, &ti) in ts.iter().enumerate() {
            let fit: f64 = ts
                .iter()
                .zip(&a)
                .map(|(&tj, aj)| aj * kernel(length, ti, tj))
                .sum();
            // A NaN miss fails too.
            let met = (fit - resid[i * d_y + k]).abs() <= MEET_TOLERANCE * scale;
            if !met {
                return false;
            }
        }
    }
    true
}

impl<P: Predictor> Predictor for PassThrough<P> {
    fn d_tp(&self) -> usize {
        self.inner.d_tp()
    }

    fn d_y(&self) -> usize {
        self.inner.d_y()
    }

    fn info(&self) -> Option<&ModelInfo> {
        self.inner.info()
    }

    fn predict_into(&self, batch: &Batch, out: &mut Prediction) -> Result<()> {
        let (d_tp, d_y) = (self.d_tp(), self.d_y());
        // The same sets, each with its observations' phases queried after
        // the caller's queries.
        let mut ext = Batch::new(d_tp, d_y);
        for s in 0..batch.n_sets() {
            ext.begin_set();
            for o in batch.observation_range(s) {
                ext.observe(
                    batch.observation_t(o),
                    batch.observation_tp(o),
                    batch.observation_y(o),
                )?;
            }
            for q in batch.query_range(s) {
                ext.query(batch.query_t(q), batch.query_tp(q))?;
            }
            for o in batch.observation_range(s) {
                ext.query(batch.observation_t(o), batch.observation_tp(o))?;
            }
        }
        let full = self.inner.predict(&ext)?;
        out.reset(d_y, batch);
        let (mut gram, mut resid, mut ts, mut alpha) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for s in 0..batch.n_sets() {
            let (obs, qs, fr) = (
                batch.observation_range(s),
                batch.query_range(s),
                full.set_range(s),
            );
            let n = obs.len();
            ts.clear();
            ts.extend(obs.clone().map(|o| batch.observation_t(o)));
            // The misses of every observation, n x d_y.
            resid.clear();
            for (i, o) in obs.clone().enumerate() {
                let at = full.mean(fr.start + qs.len() + i);
                resid.extend(batch.observation_y(o).iter().zip(at).map(|(y, m)| y - m));
            }
            let length = self.set_length(&ts, &resid, d_y);
            factored_gram(&ts, length, &mut gram);
            for k in 0..d_y {
                alpha.clear();
                alpha.extend((0..n).map(|i| resid[i * d_y + k]));
                cholesky_solve(&gram, n, &mut alpha);
                for (j, q) in qs.clone().enumerate() {
                    let tq = batch.query_t(q);
                    let bend: f64 = ts
                        .iter()
                        .zip(&alpha)
                        .map(|(&t, a)| a * kernel(length, tq, t))
                        .sum();
                    out.mean[q * d_y + k] = full.mean(fr.start + j)[k] + bend;
                    out.std[q * d_y + k] = full.std(fr.start + j)[k];
                }
            }
        }
        Ok(())
    }
}

/// In-place Cholesky factor (lower triangle) of a symmetric positive
/// definite `n x n` row-major matrix.
fn cholesky(a: &mut [f64], n: usize) {
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        let d = d.max(1e-300).sqrt();
        a[j * n + j] = d;
        for i in j + 1..n {
            let mut v = a[i * n + j];
            for k in 0..j {
                v -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = v / d;
        }
    }
}

/// Solves `L L^T x = b` in place with the factor of [`cholesky`].
fn cholesky_solve(l: &[f64], n: usize, b: &mut [f64]) {
    for i in 0..n {
        let mut v = b[i];
        for k in 0..i {
            v -= l[i * n + k] * b[k];
        }
        b[i] = v / l[i * n + i];
    }
    for i in (0..n).rev() {
        let mut v = b[i];
        for k in i + 1..n {
            v -= l[k * n + i] * b[k];
        }
        b[i] = v / l[i * n + i];
    }
}
