//! Making a prediction pass through its observations: [`PassThrough`]
//! around any [`Predictor`].

use crate::batch::Batch;
use crate::error::{Error, Result};
use crate::meta::ModelInfo;
use crate::predict::{Prediction, Predictor};

/// How closely (relative to the largest miss of the set) a
/// [`PassThrough`] meets its observations.
pub const MEET_TOLERANCE: f64 = 1e-7;

/// Observation phases closer than this count as one phase: their values
/// are met in the least-squares sense, and [`PassThrough`]
/// does not shorten its kernel for them.
pub const SAME_PHASE: f64 = 1e-3;

/// How far (relative to the largest miss of a condition set, per output
/// dimension) the bend may reach beyond the range of the misses it
/// interpolates before [`PassThrough`] shortens its kernel: a Gaussian
/// interpolant through misses of one sign overshoots them by at most about
/// a tenth, which is left alone; misses of opposite signs close together
/// make it swing far beyond both, which is not.
pub const OVERSHOOT: f64 = 0.25;

/// How fast (data units per unit of phase, as a multiple of a dimension's
/// spread in the training demos, [`ModelInfo::ranges`](crate::ModelInfo::ranges))
/// two observations of one condition set may ask the motion to move before
/// [`check_speeds`] refuses them: 1000 crosses the demos' whole range a
/// thousand times over the motion, ten times in a hundredth of it.
pub const MAX_SPEED_FACTOR: f64 = 1000.0;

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
/// are the inner model's everywhere. The bend is infinitely differentiable
/// in the phase, so a smooth model stays smooth.
///
/// Per condition set, the kernel is the longest of `length`, `0.7 length`,
/// `0.7^2 length`, ... (not below a quarter of the smallest gap between
/// distinct observation phases) whose interpolant
/// - meets every observation within [`MEET_TOLERANCE`] of the set's largest
///   miss (a kernel much longer than the spacing of the observations makes
///   the interpolant ill-conditioned), and
/// - stays, per dimension, within the range of the misses (and zero)
///   widened by [`OVERSHOOT`] times the largest miss, checked on a grid
///   of the motion's phases (eight in every gap between observations and
///   eight within three kernel lengths of each on either side), so that
///   close observations asking for different corrections do not make the
///   mean swing beyond both.
///
/// At a kernel of a quarter of the spacing neighbouring bumps overlap by
/// e^-8, so both hold: close observations asking for opposite corrections
/// get narrow bumps, each meeting its own observation. A set with one observation, or observations far apart, keeps
/// `length`. Observations within [`SAME_PHASE`] of each other count as one
/// at their mean phase: their mean value is met (the least-squares
/// answer). Observations that ask for a speed no motion has are refused
/// first: [`check_speeds`] against the inner model's value ranges
/// ([`Predictor::info`]; a predictor with no model info is not checked).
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
}

fn kernel(length: f64, a: f64, b: f64) -> f64 {
    let d = (a - b) / length;
    (-0.5 * d * d).exp()
}

impl<P: Predictor> PassThrough<P> {
    /// Wraps `inner`; `length` is the kernel's longest length scale in
    /// phase units (positive and finite).
    pub fn new(inner: P, length: f64) -> Result<Self> {
        if !(length > 0.0 && length.is_finite()) {
            return Err(Error::InvalidConfig {
                name: "pass_through",
                reason: format!("{length} is not a positive finite phase span"),
            });
        }
        Ok(PassThrough { inner, length })
    }

    /// The wrapped predictor.
    pub fn inner(&self) -> &P {
        &self.inner
    }

    /// The kernel's longest length scale.
    pub fn length(&self) -> f64 {
        self.length
    }

    /// The kernel length for one set's distinct observation phases `ts`
    /// (at least [`SAME_PHASE`] apart) and misses `resid` (`ts.len() x d_y`).
    fn set_length(&self, ts: &[f64], resid: &[f64], d_y: usize) -> f64 {
        let mut sorted = ts.to_vec();
        sorted.sort_by(f64::total_cmp);
        let gap = sorted
            .windows(2)
            .map(|w| w[1] - w[0])
            .fold(f64::INFINITY, f64::min);
        let scale = resid.iter().fold(0.0f64, |m, r| m.max(r.abs()));
        // At a quarter of the smallest gap neighbouring bumps overlap by
        // e^-8: each observation's correction is its own, which meets and
        // stays within the misses' range (checked all the same).
        let floor = gap / 4.0;
        let mut length = self.length;
        while length > floor && !fits(ts, &sorted, resid, d_y, length, scale) {
            length = (0.7 * length).max(floor);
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

/// The phases at which [`fits`] checks the bend's range (`ts` sorted):
/// eight evenly in every gap between neighbouring observations, eight
/// within three kernel lengths of each observation on either side (where
/// a swing would be), of those the ones on the motion's phases (0 to 1,
/// widened to the observations), and the motion's ends.
fn check_phases(ts: &[f64], length: f64) -> Vec<f64> {
    let (Some(&first), Some(&last)) = (ts.first(), ts.last()) else {
        return Vec::new();
    };
    let (lo, hi) = (first.min(0.0), last.max(1.0));
    let mut out = Vec::with_capacity(24 * (ts.len() + 1));
    out.extend([lo, hi].into_iter().filter(|t| !ts.contains(t)));
    for w in ts.windows(2) {
        out.extend((1..=8).map(|i| w[0] + (w[1] - w[0]) * i as f64 / 9.0));
    }
    for (i, &t) in ts.iter().enumerate() {
        let left = if i == 0 { lo } else { ts[i - 1] };
        let right = ts.get(i + 1).copied().unwrap_or(hi);
        for j in 1..=8 {
            let d = 3.0 * length * j as f64 / 8.0;
            if t - d > left {
                out.push(t - d);
            }
            if t + d < right {
                out.push(t + d);
            }
        }
    }
    out
}

/// Whether the interpolant of `length` through `resid` (`ts.len() x d_y`;
/// `sorted` is `ts` in order) meets every observation within
/// [`MEET_TOLERANCE`] of `scale` and stays within the misses' range widened
/// by [`OVERSHOOT`] (see [`PassThrough`]).
fn fits(ts: &[f64], sorted: &[f64], resid: &[f64], d_y: usize, length: f64, scale: f64) -> bool {
    let n = ts.len();
    let mut gram = Vec::new();
    factored_gram(ts, length, &mut gram);
    let grid = check_phases(sorted, length);
    let mut a = vec![0.0; n];
    for k in 0..d_y {
        for (i, x) in a.iter_mut().enumerate() {
            *x = resid[i * d_y + k];
        }
        cholesky_solve(&gram, n, &mut a);
        let bend = |t: f64| -> f64 {
            ts.iter()
                .zip(&a)
                .map(|(&tj, aj)| aj * kernel(length, t, tj))
                .sum()
        };
        let (mut lo, mut hi, mut big) = (0.0f64, 0.0f64, 0.0f64);
        for (i, &ti) in ts.iter().enumerate() {
            let r = resid[i * d_y + k];
            let off = (bend(ti) - r).abs();
            if off.is_nan() || off > MEET_TOLERANCE * scale {
                return false;
            }
            lo = lo.min(r);
            hi = hi.max(r);
            big = big.max(r.abs());
        }
        let margin = OVERSHOOT * big;
        if grid.iter().any(|&t| {
            let b = bend(t);
            !(b >= lo - margin && b <= hi + margin)
        }) {
            return false;
        }
    }
    true
}

/// Refuses observations of a condition set that ask the motion to move
/// faster than [`MAX_SPEED_FACTOR`] times a dimension's spread `ranges[k]`
/// per unit of phase (the dimension named `names[k]`): two observations
/// at (nearly) the same phase with different values, which no motion and
/// no pass-through can meet. The error names the set, both observations
/// (1-based, in the order given), the dimension and the speed. Dimensions
/// with no recorded spread (`ranges` empty, or a zero spread) are not
/// checked.
pub fn check_speeds(batch: &Batch, ranges: &[f64], names: &[String]) -> Result<()> {
    let d_y = batch.d_y();
    if ranges.len() != d_y {
        return Ok(());
    }
    for s in 0..batch.n_sets() {
        let mut obs: Vec<(usize, f64)> = batch
            .observation_range(s)
            .enumerate()
            .map(|(i, o)| (i, batch.observation_t(o)))
            .collect();
        obs.sort_by(|a, b| a.1.total_cmp(&b.1));
        let first = batch.observation_range(s).start;
        for w in obs.windows(2) {
            let ((i, ti), (j, tj)) = (w[0], w[1]);
            let (yi, yj) = (
                batch.observation_y(first + i),
                batch.observation_y(first + j),
            );
            for k in 0..d_y {
                let dy = (yj[k] - yi[k]).abs();
                let limit = MAX_SPEED_FACTOR * ranges[k];
                if limit > 0.0 && dy > limit * (tj - ti) {
                    let speed = dy / (tj - ti);
                    let name = names.get(k).map_or_else(|| format!("{k}"), String::clone);
                    return Err(Error::InvalidConfig {
                        name: "observations",
                        reason: format!(
                            "condition set {}: observations {} (t={ti}, {name}={}) and {} (t={tj}, {name}={}) ask for a speed of {speed:.4e} per unit of phase in {name}, more than {MAX_SPEED_FACTOR} times its spread in the training demos ({}): no motion meets both",
                            s + 1,
                            i.min(j) + 1,
                            yi[k],
                            i.max(j) + 1,
                            yj[k],
                            ranges[k]
                        ),
                    });
                }
            }
        }
    }
    Ok(())
}

/// One condition set's observations as the interpolant sees them: the
/// phases and misses (`d_y` a row) as given when no two phases lie within
/// [`SAME_PHASE`] of each other; else distinct phases (sorted, nearer
/// ones merged at their mean phase) with the mean miss of each. `obs` is
/// the (phase, index) of each observation, sorted by phase.
fn merge_same_phase(
    obs: &[(f64, usize)],
    resid: &[f64],
    d_y: usize,
    ts: &mut Vec<f64>,
    merged: &mut Vec<f64>,
) {
    ts.clear();
    merged.clear();
    if obs.windows(2).all(|w| w[1].0 - w[0].0 >= SAME_PHASE) {
        let mut given = obs.to_vec();
        given.sort_by_key(|o| o.1);
        ts.extend(given.iter().map(|o| o.0));
        merged.extend_from_slice(resid);
        return;
    }
    let mut i = 0;
    while i < obs.len() {
        let mut j = i + 1;
        while j < obs.len() && obs[j].0 - obs[i].0 < SAME_PHASE {
            j += 1;
        }
        let n = (j - i) as f64;
        ts.push(obs[i..j].iter().map(|o| o.0).sum::<f64>() / n);
        for k in 0..d_y {
            merged.push(obs[i..j].iter().map(|o| resid[o.1 * d_y + k]).sum::<f64>() / n);
        }
        i = j;
    }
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
        // With orientation groups the bend is made in the model's chart
        // (each group's rotation vector at its reference), so that an
        // observed orientation is met as a rotation and every mean stays a
        // unit quaternion.
        let mut chart = None;
        if let Some(info) = self.inner.info() {
            let c = info.chart()?;
            if c.is_identity() {
                check_speeds(batch, &info.ranges, &info.value_names)?;
            } else {
                // A quaternion's components jump with its sign: the speed
                // check reads the other dimensions only.
                let mut ranges = info.ranges.clone();
                for (cols, _) in c.groups() {
                    for &k in cols {
                        if let Some(r) = ranges.get_mut(k) {
                            *r = 0.0;
                        }
                    }
                }
                check_speeds(batch, &ranges, &info.value_names)?;
                chart = Some(c);
            }
        }
        let (d_tp, d_y) = (self.d_tp(), self.d_y());
        let d_b = chart.as_ref().map_or(d_y, |c| c.d_network());
        let encode = |t: f64, row: &[f64], out: &mut Vec<f64>| -> Result<()> {
            match &chart {
                None => {
                    out.extend_from_slice(row);
                    Ok(())
                }
                Some(c) => c.encode(t, row, out),
            }
        };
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
        let (mut gram, mut resid, mut ts, mut merged, mut alpha, mut order) = (
            Vec::new(),
            Vec::new(),
            Vec::new(),
            Vec::new(),
            Vec::new(),
            Vec::new(),
        );
        let (mut row, mut bent, mut step) = (Vec::new(), Vec::new(), Vec::new());
        for s in 0..batch.n_sets() {
            let (obs, qs, fr) = (
                batch.observation_range(s),
                batch.query_range(s),
                full.set_range(s),
            );
            // The misses of every observation, n x d_b (in the chart), in
            // the order given.
            resid.clear();
            for (i, o) in obs.clone().enumerate() {
                row.clear();
                let t = batch.observation_t(o);
                encode(t, batch.observation_y(o), &mut row)
                    .map_err(|e| Error::Parse(format!("observation {}: {e}", o + 1)))?;
                let n = row.len();
                encode(t, full.mean(fr.start + qs.len() + i), &mut row)?;
                resid.extend((0..n).map(|k| row[k] - row[n + k]));
            }
            order.clear();
            order.extend(
                obs.clone()
                    .enumerate()
                    .map(|(i, o)| (batch.observation_t(o), i)),
            );
            order.sort_by(|a: &(f64, usize), b| a.0.total_cmp(&b.0));
            merge_same_phase(&order, &resid, d_b, &mut ts, &mut merged);
            let n = ts.len();
            let length = self.set_length(&ts, &merged, d_b);
            factored_gram(&ts, length, &mut gram);
            // The queries' means in the chart, bent dimension by dimension.
            bent.clear();
            for (j, q) in qs.clone().enumerate() {
                encode(batch.query_t(q), full.mean(fr.start + j), &mut bent)?;
            }
            for k in 0..d_b {
                alpha.clear();
                alpha.extend((0..n).map(|i| merged[i * d_b + k]));
                cholesky_solve(&gram, n, &mut alpha);
                if chart.is_some() {
                    // One step of iterative refinement: the jitter leaves a
                    // miss of about 1e-9 of the residual, which for an
                    // orientation is an angle; the second solve takes it
                    // to rounding (orientations are met within 1e-9 rad
                    // whatever the miss).
                    refine(
                        &gram,
                        &ts,
                        length,
                        &merged[..],
                        d_b,
                        k,
                        &mut alpha,
                        &mut step,
                    );
                }
                for (j, q) in qs.clone().enumerate() {
                    let tq = batch.query_t(q);
                    let bend: f64 = ts
                        .iter()
                        .zip(&alpha)
                        .map(|(&t, a)| a * kernel(length, tq, t))
                        .sum();
                    bent[j * d_b + k] += bend;
                }
            }
            for (j, q) in qs.clone().enumerate() {
                let (mean, std) = (
                    &mut out.mean[q * d_y..(q + 1) * d_y],
                    &mut out.std[q * d_y..(q + 1) * d_y],
                );
                let b = &bent[j * d_b..(j + 1) * d_b];
                match &chart {
                    None => mean.copy_from_slice(b),
                    Some(c) => c.decode_mean(batch.query_t(q), b, mean),
                }
                std.copy_from_slice(full.std(fr.start + j));
            }
        }
        Ok(())
    }
}

/// Adds to `alpha` (the interpolant's weights of dimension `k` of
/// `resid`, `ts.len() x d` row-major, through the factored jittered Gram
/// matrix `gram` of `ts`) the solve of what the interpolant still misses
/// at `ts`.
#[allow(clippy::too_many_arguments)]
fn refine(
    gram: &[f64],
    ts: &[f64],
    length: f64,
    resid: &[f64],
    d: usize,
    k: usize,
    alpha: &mut [f64],
    step: &mut Vec<f64>,
) {
    let n = ts.len();
    step.clear();
    step.extend((0..n).map(|i| {
        let at: f64 = (0..n)
            .map(|j| alpha[j] * kernel(length, ts[i], ts[j]))
            .sum();
        resid[i * d + k] - at
    }));
    cholesky_solve(gram, n, step);
    for (a, s) in alpha.iter_mut().zip(step.iter()) {
        *a += s;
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
