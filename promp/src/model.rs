//! The primitive: settings, fitting (EM), conditioning and trajectories.

use faer::linalg::solvers::DenseSolveCore;
use faer::{Mat, MatRef};

use crate::basis::Basis;
use crate::error::{Error, Result};

/// The coefficient of the next step in the package's EM (its `gamma`):
/// each demo enters the fit through `y[j] - 0.7 y[j + 1]`.
const GAMMA: f64 = 0.7;

/// Singular values below this fraction of the largest are dropped by the
/// pseudo-inverses (NumPy's `pinv` default `rcond`).
const PINV_RCOND: f64 = 1e-15;

/// Settings of a ProMP. `Default` is the `movement_primitives` package's:
/// 10 weights per dimension, EM for at most 1000 iterations or until the
/// weight mean moves less than 1e-5, basis overlap 0.7.
#[derive(Clone, Debug, PartialEq)]
pub struct ProMpConfig {
    /// Basis functions (weights) per value dimension (`n_weights_per_dim`).
    pub weights_per_dim: usize,
    /// Largest number of EM iterations of [`ProMp::fit`] (`n_iter`).
    pub max_iter: usize,
    /// EM stops once an iteration moves the weight mean by less than this
    /// (Euclidean norm; `min_delta`).
    pub min_delta: f64,
    /// How much neighbouring basis functions overlap, in (0, 1): the width
    /// is `h = -1 / (8 n^2 ln overlap)` for `n` functions.
    pub overlap: f64,
}

impl Default for ProMpConfig {
    fn default() -> Self {
        ProMpConfig {
            weights_per_dim: 10,
            max_iter: 1000,
            min_delta: 1e-5,
            overlap: 0.7,
        }
    }
}

impl ProMpConfig {
    /// Checks every setting; the error names the one out of range.
    pub fn validate(&self) -> Result<()> {
        if self.weights_per_dim == 0 {
            return Err(Error::InvalidSetting {
                name: "weights_per_dim",
                reason: "a primitive needs at least one basis function".into(),
            });
        }
        if !(self.min_delta >= 0.0 && self.min_delta.is_finite()) {
            return Err(Error::InvalidSetting {
                name: "min_delta",
                reason: format!("{} is not a finite distance >= 0", self.min_delta),
            });
        }
        if !(self.overlap > 0.0 && self.overlap < 1.0) {
            return Err(Error::InvalidSetting {
                name: "overlap",
                reason: format!("{} is not in (0, 1)", self.overlap),
            });
        }
        Ok(())
    }
}

/// One demonstration: `times.len()` rows of `n_dims` values, row-major.
/// [`ProMp::fit`] divides the times by their largest value (so a demo from
/// 0 to its duration covers phases 0 to 1), as the package does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trajectory<'a> {
    /// Time of each row.
    pub times: &'a [f64],
    /// Values, `times.len() x n_dims`, row-major.
    pub values: &'a [f64],
}

impl<'a> Trajectory<'a> {
    /// A demonstration of `values` (`times.len() x n_dims`, row-major).
    pub fn new(times: &'a [f64], values: &'a [f64]) -> Self {
        Trajectory { times, values }
    }
}

/// A probabilistic movement primitive: a Gaussian over the weights of
/// normalised radial basis functions, one set of `weights_per_dim` per
/// value dimension, the same computation as `movement_primitives.promp.ProMP`.
///
/// Weights are ordered dimension-major (all weights of dimension 0, then
/// dimension 1, ...), as in the package, so [`ProMp::weight_mean`] and
/// [`ProMp::weight_cov`] compare with its `weight_mean` and `weight_cov`
/// entry by entry.
#[derive(Clone, Debug, PartialEq)]
pub struct ProMp {
    n_dims: usize,
    basis: Basis,
    config: ProMpConfig,
    mean: Vec<f64>,
    cov: Vec<f64>,
    noise_variance: f64,
    iterations: usize,
}

impl ProMp {
    /// The prior the package starts from: weight mean 0, weight
    /// covariance the identity.
    pub fn new(n_dims: usize, config: &ProMpConfig) -> Result<Self> {
        config.validate()?;
        if n_dims == 0 {
            return Err(Error::InvalidSetting {
                name: "n_dims",
                reason: "a primitive needs at least one value dimension".into(),
            });
        }
        let n = n_dims * config.weights_per_dim;
        let mut cov = vec![0.0; n * n];
        for i in 0..n {
            cov[i * n + i] = 1.0;
        }
        Ok(ProMp {
            n_dims,
            basis: Basis::new(config.weights_per_dim, config.overlap),
            config: config.clone(),
            mean: vec![0.0; n],
            cov,
            noise_variance: 1.0,
            iterations: 0,
        })
    }

    /// A primitive with the given weight distribution (`mean` of
    /// [`ProMp::n_weights`] entries, `cov` of that squared, row-major);
    /// the package's `from_weight_distribution`.
    pub fn from_weight_distribution(
        n_dims: usize,
        config: &ProMpConfig,
        mean: Vec<f64>,
        cov: Vec<f64>,
    ) -> Result<Self> {
        let mut p = ProMp::new(n_dims, config)?;
        let n = p.n_weights();
        check_len(&mean, n, "weight mean")?;
        check_len(&cov, n * n, "weight covariance")?;
        check_finite(&mean, "weight mean")?;
        check_finite(&cov, "weight covariance")?;
        p.mean = mean;
        p.cov = cov;
        Ok(p)
    }

    /// Fits a primitive of `n_dims` value dimensions to `demos` by the
    /// package's expectation-maximisation (`ProMP(n_dims,
    /// weights_per_dim).imitate(Ts, Ys)`): from the prior of
    /// [`ProMp::new`], each iteration takes the posterior of every demo's
    /// weights (pseudo-inverses, as the package), then the weight mean,
    /// weight covariance and noise variance that best explain them, until
    /// the mean moves less than `min_delta` or `max_iter` iterations are
    /// done.
    pub fn fit(n_dims: usize, demos: &[Trajectory<'_>], config: &ProMpConfig) -> Result<Self> {
        let mut p = ProMp::new(n_dims, config)?;
        p.imitate(demos)?;
        Ok(p)
    }

    fn imitate(&mut self, demos: &[Trajectory<'_>]) -> Result<()> {
        if demos.is_empty() {
            return Err(Error::InvalidInput("no demonstrations to fit".into()));
        }
        let (nd, nw) = (self.n_dims, self.basis.len());
        let n = nd * nw;
        let stats = demos
            .iter()
            .map(|d| DemoStats::new(&self.basis, nd, d))
            .collect::<Result<Vec<_>>>()?;
        let n_samples: usize = demos.iter().map(|d| d.times.len()).sum();
        let m = demos.len();

        let mut mu = Mat::from_fn(n, 1, |i, _| self.mean[i]);
        let mut w = MatRef::from_row_major_slice(&self.cov, n, n).to_owned();
        let mut var = 1.0;
        let mut means = Mat::<f64>::zeros(m, n);
        let mut covs: Vec<Mat<f64>> = Vec::with_capacity(m);
        for it in 0..self.config.max_iter {
            // Expectation: the posterior of each demo's weights.
            let w_inv = pinv(w.as_ref())?;
            let prior = &w_inv * &mu;
            covs.clear();
            for (i, s) in stats.iter().enumerate() {
                let precision = Mat::from_fn(n, n, |r, c| s.a[(r, c)] / var + w_inv[(r, c)]);
                let cov = pinv(precision.as_ref())?;
                let rhs = Mat::from_fn(n, 1, |r, _| s.b[(r, 0)] / var + prior[(r, 0)]);
                let mean = &cov * &rhs;
                for r in 0..n {
                    means[(i, r)] = mean[(r, 0)];
                }
                covs.push(cov);
            }
            // Maximisation.
            let new_mu = Mat::from_fn(n, 1, |r, _| {
                (0..m).map(|i| means[(i, r)]).sum::<f64>() / m as f64
            });
            let centered = Mat::from_fn(m, n, |i, r| means[(i, r)] - new_mu[(r, 0)]);
            let mut scatter = centered.transpose() * &centered;
            for c in &covs {
                scatter += c;
            }
            w = Mat::from_fn(n, n, |r, c| scatter[(r, c)] / m as f64);
            let mut v = 0.0;
            for (i, (s, c)) in stats.iter().zip(&covs).enumerate() {
                let mi = Mat::from_fn(n, 1, |r, _| means[(i, r)]);
                let mut trace = 0.0;
                for r in 0..n {
                    for k in 0..n {
                        trace += s.a[(r, k)] * c[(k, r)];
                    }
                }
                v += trace;
                v += s.rtr;
                v -= 2.0 * dot(s.b.as_ref(), mi.as_ref());
                let ami = &s.a * &mi;
                v += dot(mi.as_ref(), ami.as_ref());
            }
            let norm_means = means.norm_l2();
            var = v / (norm_means * m as f64 * nd as f64 * n_samples as f64 + 2.0);
            let delta = (&new_mu - &mu).norm_l2();
            mu = new_mu;
            self.iterations = it + 1;
            if !(delta.is_finite() && var.is_finite()) {
                return Err(Error::Numerical(format!(
                    "EM iteration {} gave values that are not finite",
                    it + 1
                )));
            }
            if delta < self.config.min_delta {
                break;
            }
        }
        self.mean = (0..n).map(|r| mu[(r, 0)]).collect();
        self.cov = row_major(w.as_ref());
        self.noise_variance = var;
        Ok(())
    }

    /// The primitive conditioned on passing through `y_mean` (`n_dims`
    /// values) with covariance `y_cov` (`n_dims x n_dims`, row-major) at
    /// time `t` of a motion of duration `t_max`: the Gaussian update of the
    /// weight distribution (Paraschos et al. 2013, equations 5 and 6), the
    /// package's `condition_position`. Chain calls for several via-points.
    pub fn condition_position(
        &self,
        y_mean: &[f64],
        y_cov: &[f64],
        t: f64,
        t_max: f64,
    ) -> Result<ProMp> {
        let (nd, nw) = (self.n_dims, self.basis.len());
        let n = nd * nw;
        check_len(y_mean, nd, "via-point")?;
        check_len(y_cov, nd * nd, "via-point covariance")?;
        check_finite(y_mean, "via-point")?;
        check_finite(y_cov, "via-point covariance")?;
        if !(t.is_finite() && t_max > 0.0 && t_max.is_finite()) {
            return Err(Error::InvalidInput(format!(
                "via-point time {t} of duration {t_max}: the time must be finite and the duration positive"
            )));
        }
        let mut act = vec![0.0; nw];
        self.basis.activations_into(t / t_max, &mut act);
        let psi = Mat::from_fn(n, nd, |r, d| if r / nw == d { act[r % nw] } else { 0.0 });
        let w = MatRef::from_row_major_slice(&self.cov, n, n);
        let mu = Mat::from_fn(n, 1, |r, _| self.mean[r]);
        let s = Mat::from_fn(nd, nd, |i, j| y_cov[i * nd + j]) + psi.transpose() * w * &psi;
        let s_inv = s.partial_piv_lu().inverse();
        let common = w * &psi * &s_inv;
        let y = Mat::from_fn(nd, 1, |i, _| y_mean[i]);
        let new_mu = &mu + &common * (&y - psi.transpose() * &mu);
        let new_w = w - &common * psi.transpose() * w;
        let mean: Vec<f64> = (0..n).map(|r| new_mu[(r, 0)]).collect();
        let cov = row_major(new_w.as_ref());
        if mean.iter().chain(&cov).any(|v| !v.is_finite()) {
            return Err(Error::Numerical(
                "conditioning gave values that are not finite (is the via-point covariance singular?)"
                    .into(),
            ));
        }
        Ok(ProMp {
            mean,
            cov,
            ..self.clone()
        })
    }

    /// The mean at each of `phases` (time divided by the duration, 0 to
    /// 1), `phases.len() x n_dims` row-major.
    ///
    /// The package's `mean_trajectory(T)` divides `T` by its largest value
    /// first; on a grid that ends at the duration (the usual call) the two
    /// agree, and here a single phase means that phase.
    pub fn mean_trajectory(&self, phases: &[f64]) -> Result<Vec<f64>> {
        let (nd, nw) = (self.n_dims, self.basis.len());
        check_finite(phases, "phases")?;
        let act = self.basis.activations(phases);
        let mut out = Vec::with_capacity(phases.len() * nd);
        for a in act.chunks_exact(nw) {
            for d in 0..nd {
                out.push(a.iter().zip(&self.mean[d * nw..]).map(|(x, m)| x * m).sum());
            }
        }
        Ok(out)
    }

    /// The variance of each value at each of `phases` (as
    /// [`ProMp::mean_trajectory`]), `phases.len() x n_dims` row-major,
    /// clipped at 0 (the package's `var_trajectory`).
    pub fn var_trajectory(&self, phases: &[f64]) -> Result<Vec<f64>> {
        let (nd, nw) = (self.n_dims, self.basis.len());
        let n = nd * nw;
        check_finite(phases, "phases")?;
        let act = self.basis.activations(phases);
        let mut out = Vec::with_capacity(phases.len() * nd);
        for a in act.chunks_exact(nw) {
            for d in 0..nd {
                let mut v = 0.0;
                for (k, ak) in a.iter().enumerate() {
                    let row = &self.cov[(d * nw + k) * n + d * nw..][..nw];
                    v += ak * row.iter().zip(a).map(|(c, al)| c * al).sum::<f64>();
                }
                out.push(v.max(0.0));
            }
        }
        Ok(out)
    }

    /// Number of value dimensions.
    pub fn n_dims(&self) -> usize {
        self.n_dims
    }

    /// Basis functions per value dimension.
    pub fn weights_per_dim(&self) -> usize {
        self.basis.len()
    }

    /// Number of weights, `n_dims * weights_per_dim`.
    pub fn n_weights(&self) -> usize {
        self.n_dims * self.basis.len()
    }

    /// The settings the primitive was made with.
    pub fn config(&self) -> &ProMpConfig {
        &self.config
    }

    /// Mean of the weights, dimension-major.
    pub fn weight_mean(&self) -> &[f64] {
        &self.mean
    }

    /// Covariance of the weights, `n_weights x n_weights` row-major.
    pub fn weight_cov(&self) -> &[f64] {
        &self.cov
    }

    /// The observation-noise variance EM ended with (1 before any fit; a
    /// conditioned primitive keeps its parent's).
    pub fn noise_variance(&self) -> f64 {
        self.noise_variance
    }

    /// EM iterations done by [`ProMp::fit`] (0 for a prior; a conditioned
    /// primitive keeps its parent's).
    pub fn iterations(&self) -> usize {
        self.iterations
    }
}

/// What EM needs of one demo, computed once: with `phi` its basis
/// activations and `H` the identity minus [`GAMMA`] on the
/// superdiagonal, `a = (phi H^T)(phi H^T)^T` and `b = (phi H^T) H y` per
/// dimension (block-diagonal over the dimensions), `rtr = |H y|^2`.
#[derive(Debug)]
struct DemoStats {
    a: Mat<f64>,
    b: Mat<f64>,
    rtr: f64,
}

impl DemoStats {
    fn new(basis: &Basis, nd: usize, demo: &Trajectory<'_>) -> Result<Self> {
        let steps = demo.times.len();
        if steps == 0 {
            return Err(Error::InvalidInput("a demonstration has no rows".into()));
        }
        check_len(demo.values, steps * nd, "demonstration values")?;
        check_finite(demo.values, "demonstration values")?;
        let nw = basis.len();
        let n = nd * nw;
        let phi = basis.activations(&phases(demo.times)?);
        // g = phi H^T, nw x steps: column j is phi_j - GAMMA phi_{j+1}.
        let g = Mat::from_fn(nw, steps, |k, j| {
            if j + 1 < steps {
                phi[j * nw + k] - GAMMA * phi[(j + 1) * nw + k]
            } else {
                phi[j * nw + k]
            }
        });
        let block = &g * g.transpose();
        let mut a = Mat::<f64>::zeros(n, n);
        let mut b = Mat::<f64>::zeros(n, 1);
        let mut rtr = 0.0;
        for d in 0..nd {
            let y = |j: usize| demo.values[j * nd + d];
            let r = Mat::from_fn(steps, 1, |j, _| {
                if j + 1 < steps {
                    y(j) - GAMMA * y(j + 1)
                } else {
                    y(j)
                }
            });
            rtr += dot(r.as_ref(), r.as_ref());
            let gr = &g * &r;
            for k in 0..nw {
                b[(d * nw + k, 0)] = gr[(k, 0)];
                for l in 0..nw {
                    a[(d * nw + k, d * nw + l)] = block[(k, l)];
                }
            }
        }
        Ok(DemoStats { a, b, rtr })
    }
}

/// The Moore-Penrose pseudo-inverse from the SVD, dropping singular values
/// at or below [`PINV_RCOND`] times the largest (NumPy's `pinv`).
fn pinv(a: MatRef<'_, f64>) -> Result<Mat<f64>> {
    let svd = a
        .svd()
        .map_err(|e| Error::Numerical(format!("the SVD did not converge ({e:?})")))?;
    let s = svd.S().column_vector();
    let (u, v) = (svd.U(), svd.V());
    let k = s.nrows();
    let smax = (0..k).map(|j| s[j]).fold(0.0, f64::max);
    let cutoff = PINV_RCOND * smax;
    let mut vs = v.get(.., ..k).to_owned();
    for j in 0..k {
        let inv = if s[j] > cutoff { 1.0 / s[j] } else { 0.0 };
        for r in 0..vs.nrows() {
            vs[(r, j)] *= inv;
        }
    }
    Ok(&vs * u.get(.., ..k).transpose())
}

fn dot(a: MatRef<'_, f64>, b: MatRef<'_, f64>) -> f64 {
    (0..a.nrows()).map(|r| a[(r, 0)] * b[(r, 0)]).sum()
}

fn row_major(m: MatRef<'_, f64>) -> Vec<f64> {
    (0..m.nrows())
        .flat_map(|r| (0..m.ncols()).map(move |c| m[(r, c)]))
        .collect()
}

/// `times` divided by their largest value (a demo's phases).
fn phases(times: &[f64]) -> Result<Vec<f64>> {
    check_finite(times, "times")?;
    let max = times.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    if times.is_empty() {
        return Ok(Vec::new());
    }
    if max <= 0.0 {
        return Err(Error::InvalidInput(format!(
            "times end at {max}: the largest time (the duration) must be positive"
        )));
    }
    Ok(times.iter().map(|t| t / max).collect())
}

fn check_len(v: &[f64], expected: usize, what: &'static str) -> Result<()> {
    if v.len() == expected {
        Ok(())
    } else {
        Err(Error::DimensionMismatch {
            expected,
            found: v.len(),
            what,
        })
    }
}

fn check_finite(v: &[f64], what: &'static str) -> Result<()> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(i) => Err(Error::InvalidInput(format!(
            "{what}: entry {i} is {}, not a finite number",
            v[i]
        ))),
    }
}

#[cfg(test)]
mod tests;
