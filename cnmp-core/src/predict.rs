use crate::batch::{Batch, Observation, Query};
use crate::error::Result;
use crate::meta::ModelInfo;

/// Means and standard deviations for every query of a [`Batch`], in data
/// units, flat in query order (`d_y` values per query).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Prediction {
    d_y: usize,
    /// Means, `n_queries x d_y`, row-major.
    pub mean: Vec<f64>,
    /// Standard deviations, same layout.
    pub std: Vec<f64>,
    q_start: Vec<usize>,
}

impl Prediction {
    /// Sizes the buffers for `batch`, keeping their memory.
    pub fn reset(&mut self, d_y: usize, batch: &Batch) {
        let m = batch.n_queries();
        self.d_y = d_y;
        self.mean.clear();
        self.mean.resize(m * d_y, 0.0);
        self.std.clear();
        self.std.resize(m * d_y, 0.0);
        self.q_start.clear();
        self.q_start
            .extend((0..batch.n_sets()).map(|s| batch.query_range(s).start));
        self.q_start.push(m);
    }

    /// Number of output dimensions.
    pub fn d_y(&self) -> usize {
        self.d_y
    }

    /// Number of queries.
    pub fn len(&self) -> usize {
        self.mean.len().checked_div(self.d_y).unwrap_or(0)
    }

    /// Whether there is no query.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Number of condition sets.
    pub fn n_sets(&self) -> usize {
        self.q_start.len().saturating_sub(1)
    }

    /// The queries of set `s`, as a range of query indices.
    pub fn set_range(&self, s: usize) -> std::ops::Range<usize> {
        self.q_start[s]..self.q_start[s + 1]
    }

    /// Mean of query `q`.
    pub fn mean(&self, q: usize) -> &[f64] {
        &self.mean[q * self.d_y..(q + 1) * self.d_y]
    }

    /// Standard deviation of query `q`.
    pub fn std(&self, q: usize) -> &[f64] {
        &self.std[q * self.d_y..(q + 1) * self.d_y]
    }
}

/// Anything that answers queries given condition sets: a trained [`crate::Cnmp`],
/// or an analytic stand-in in tests of the parts built on top.
pub trait Predictor: Send + Sync {
    /// Number of task parameters.
    fn d_tp(&self) -> usize;

    /// Number of output dimensions.
    fn d_y(&self) -> usize;

    /// What a trained model records (names, skills, the pass-through
    /// length training chose, ...); `None` for a predictor that is no
    /// trained model (an analytic stand-in), whose pass-through then uses
    /// [`DEFAULT_PASS_THROUGH`](crate::DEFAULT_PASS_THROUGH).
    fn info(&self) -> Option<&ModelInfo> {
        None
    }

    /// Predicts every query of every set of `batch` into `out`.
    fn predict_into(&self, batch: &Batch, out: &mut Prediction) -> Result<()>;

    /// Allocating form of [`Predictor::predict_into`].
    fn predict(&self, batch: &Batch) -> Result<Prediction> {
        let mut out = Prediction::default();
        self.predict_into(batch, &mut out)?;
        Ok(out)
    }

    /// One condition set and its queries.
    fn predict_one(&self, obs: &[Observation], queries: &[Query]) -> Result<Prediction> {
        let mut batch = Batch::new(self.d_tp(), self.d_y());
        batch.push_set(obs, queries)?;
        self.predict(&batch)
    }
}

impl<P: Predictor + ?Sized> Predictor for &P {
    fn d_tp(&self) -> usize {
        (**self).d_tp()
    }
    fn d_y(&self) -> usize {
        (**self).d_y()
    }
    fn info(&self) -> Option<&ModelInfo> {
        (**self).info()
    }
    fn predict_into(&self, batch: &Batch, out: &mut Prediction) -> Result<()> {
        (**self).predict_into(batch, out)
    }
}

/// The Euclidean distance between two states of as many values (a
/// predicted mean and a condition, a state and a goal).
pub fn euclidean(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}
