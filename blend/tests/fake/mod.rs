//! An analytic stand-in for a trained CNMP, for tests: the mean at a query
//! is `f(t, tp) + offset`, where the offset is the mean over the set's
//! observations of `y - f(t_obs, tp_obs)`. Given observations on one
//! `f(., tp)` curve it reproduces them exactly, as a perfectly trained
//! model would.

use cnmp_core::{Batch, Prediction, Predictor};

/// `f(t, tp, out)` writes the `d_y` means of the demonstrated skill at
/// phase `t` and task parameters `tp`.
pub(crate) struct Analytic<F> {
    pub(crate) d_tp: usize,
    pub(crate) d_y: usize,
    pub(crate) f: F,
    pub(crate) std: f64,
}

impl<F> std::fmt::Debug for Analytic<F> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Analytic(d_tp={}, d_y={})", self.d_tp, self.d_y)
    }
}

impl<F: Fn(f64, &[f64], &mut [f64]) + Send + Sync> Predictor for Analytic<F> {
    fn d_tp(&self) -> usize {
        self.d_tp
    }

    fn d_y(&self) -> usize {
        self.d_y
    }

    fn predict_into(&self, batch: &Batch, out: &mut Prediction) -> cnmp_core::Result<()> {
        let d_y = self.d_y;
        out.reset(d_y, batch);
        let mut f = vec![0.0; d_y];
        let mut offset = vec![0.0; d_y];
        for s in 0..batch.n_sets() {
            let obs = batch.observation_range(s);
            if obs.is_empty() {
                return Err(cnmp_core::Error::EmptyConditions { set: s });
            }
            offset.fill(0.0);
            for o in obs.clone() {
                (self.f)(batch.observation_t(o), batch.observation_tp(o), &mut f);
                let y = batch.observation_y(o);
                for k in 0..d_y {
                    offset[k] += (y[k] - f[k]) / obs.len() as f64;
                }
            }
            for q in batch.query_range(s) {
                (self.f)(batch.query_t(q), batch.query_tp(q), &mut f);
                for k in 0..d_y {
                    out.mean[q * d_y + k] = f[k] + offset[k];
                    out.std[q * d_y + k] = self.std;
                }
            }
        }
        Ok(())
    }
}

/// The `updown` skills as a perfect model would know them: slope 1/2 at
/// tp 1, -1/2 at tp 2, linear in tp between.
pub(crate) fn updown() -> Analytic<impl Fn(f64, &[f64], &mut [f64]) + Send + Sync> {
    Analytic {
        d_tp: 1,
        d_y: 1,
        f: |t: f64, tp: &[f64], out: &mut [f64]| out[0] = (1.5 - tp[0]) * t,
        std: 0.01,
    }
}

/// The `three-skills` shapes (line, parabola, sine, one-hot task
/// parameters, mixed linearly), each known up to an offset.
pub(crate) fn three_skills() -> Analytic<impl Fn(f64, &[f64], &mut [f64]) + Send + Sync> {
    Analytic {
        d_tp: 3,
        d_y: 1,
        f: |t: f64, tp: &[f64], out: &mut [f64]| {
            out[0] = tp[0] * (-0.5 * t)
                + tp[1] * (-0.7 * t * t + 1.4 * t)
                + tp[2] * 0.1 * (10.0 * (t - 1.4)).sin();
        },
        std: 0.01,
    }
}
