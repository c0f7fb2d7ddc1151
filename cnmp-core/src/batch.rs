use crate::error::{same_len, Error, Result};

/// One conditioning point: phase, task parameters and values, in data units.
#[derive(Clone, Debug, PartialEq)]
pub struct Observation {
    /// Phase in [0, 1].
    pub t: f64,
    /// Task parameters (empty when the model has none).
    pub tp: Vec<f64>,
    /// Sensorimotor values, one per output dimension.
    pub y: Vec<f64>,
}

impl Observation {
    /// An observation at phase `t`.
    pub fn new(t: f64, tp: impl Into<Vec<f64>>, y: impl Into<Vec<f64>>) -> Self {
        Observation {
            t,
            tp: tp.into(),
            y: y.into(),
        }
    }
}

/// A point to predict: phase and task parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct Query {
    /// Phase in [0, 1].
    pub t: f64,
    /// Task parameters (empty when the model has none).
    pub tp: Vec<f64>,
}

impl Query {
    /// A query at phase `t`.
    pub fn new(t: f64, tp: impl Into<Vec<f64>>) -> Self {
        Query { t, tp: tp.into() }
    }
}

/// Many condition sets, each with its own observations and queries, in data
/// units, stored flat so that thousands of sets cost no allocation each.
///
/// The model's variant decides which parts reach the encoder and the decoder:
/// callers always give the full (t, tp, y) observation and (t, tp) query.
/// Queries may carry target values, which training needs.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Batch {
    d_tp: usize,
    d_y: usize,
    pub(crate) obs_t: Vec<f64>,
    pub(crate) obs_tp: Vec<f64>,
    pub(crate) obs_y: Vec<f64>,
    pub(crate) obs_start: Vec<usize>,
    pub(crate) q_t: Vec<f64>,
    pub(crate) q_tp: Vec<f64>,
    pub(crate) q_y: Vec<f64>,
    pub(crate) q_start: Vec<usize>,
    targets_missing: Option<usize>,
}

impl Batch {
    /// An empty batch for a model with `d_tp` task parameters and `d_y` values.
    pub fn new(d_tp: usize, d_y: usize) -> Self {
        Batch {
            d_tp,
            d_y,
            obs_start: vec![0],
            q_start: vec![0],
            ..Default::default()
        }
    }

    /// Removes every set, keeping the memory.
    pub fn clear(&mut self) {
        for v in [
            &mut self.obs_t,
            &mut self.obs_tp,
            &mut self.obs_y,
            &mut self.q_t,
            &mut self.q_tp,
            &mut self.q_y,
        ] {
            v.clear();
        }
        self.obs_start.truncate(1);
        self.q_start.truncate(1);
        self.targets_missing = None;
    }

    /// Copies the sets `sets` into `out` (cleared first), their target
    /// values with them where every query has one.
    pub(crate) fn copy_sets(&self, sets: std::ops::Range<usize>, out: &mut Batch) {
        out.clear();
        out.d_tp = self.d_tp;
        out.d_y = self.d_y;
        let (o0, o1) = (self.obs_start[sets.start], self.obs_start[sets.end]);
        let (q0, q1) = (self.q_start[sets.start], self.q_start[sets.end]);
        out.obs_t.extend_from_slice(&self.obs_t[o0..o1]);
        out.obs_tp
            .extend_from_slice(&self.obs_tp[o0 * self.d_tp..o1 * self.d_tp]);
        out.obs_y
            .extend_from_slice(&self.obs_y[o0 * self.d_y..o1 * self.d_y]);
        out.q_t.extend_from_slice(&self.q_t[q0..q1]);
        out.q_tp
            .extend_from_slice(&self.q_tp[q0 * self.d_tp..q1 * self.d_tp]);
        if self.q_y.len() == self.q_t.len() * self.d_y {
            out.q_y
                .extend_from_slice(&self.q_y[q0 * self.d_y..q1 * self.d_y]);
        }
        for s in sets.start..sets.end {
            out.obs_start.push(self.obs_start[s + 1] - o0);
            out.q_start.push(self.q_start[s + 1] - q0);
        }
    }

    /// Number of task parameters.
    pub fn d_tp(&self) -> usize {
        self.d_tp
    }

    /// Number of values.
    pub fn d_y(&self) -> usize {
        self.d_y
    }

    /// Number of condition sets.
    pub fn n_sets(&self) -> usize {
        self.obs_start.len() - 1
    }

    /// Number of queries over all sets.
    pub fn n_queries(&self) -> usize {
        self.q_t.len()
    }

    /// Number of observations over all sets.
    pub fn n_observations(&self) -> usize {
        self.obs_t.len()
    }

    /// Range of the queries of set `s` in the flat query order.
    pub fn query_range(&self, s: usize) -> std::ops::Range<usize> {
        self.q_start[s]..self.q_start[s + 1]
    }

    /// Range of the observations of set `s`.
    pub fn observation_range(&self, s: usize) -> std::ops::Range<usize> {
        self.obs_start[s]..self.obs_start[s + 1]
    }

    /// Checks that a predictor of `d_tp` task parameters and `d_y` output
    /// dimensions can predict the batch: its dimensions are those
    /// ([`Error::DimensionMismatch`]) and every set has an observation
    /// ([`Error::EmptyConditions`]).
    pub fn check_for(&self, d_tp: usize, d_y: usize) -> Result<()> {
        same_len("batch task parameters", d_tp, self.d_tp)?;
        same_len("batch values", d_y, self.d_y)?;
        match (0..self.n_sets()).find(|&s| self.observation_range(s).is_empty()) {
            Some(set) => Err(Error::EmptyConditions { set }),
            None => Ok(()),
        }
    }

    /// Starts a new condition set; the observations and queries that follow
    /// belong to it.
    pub fn begin_set(&mut self) {
        self.obs_start.push(self.obs_t.len());
        self.q_start.push(self.q_t.len());
    }

    fn require_set(&mut self) {
        if self.n_sets() == 0 {
            self.begin_set();
        }
    }

    /// Adds an observation to the current set (starting one if none).
    pub fn observe(&mut self, t: f64, tp: &[f64], y: &[f64]) -> Result<()> {
        same_len("observation task parameters", self.d_tp, tp.len())?;
        same_len("observation values", self.d_y, y.len())?;
        finite("observation", std::iter::once(&t).chain(tp).chain(y))?;
        check_phase(t)?;
        self.require_set();
        self.obs_t.push(t);
        self.obs_tp.extend_from_slice(tp);
        self.obs_y.extend_from_slice(y);
        *self.obs_start.last_mut().expect("a set exists") = self.obs_t.len();
        Ok(())
    }

    /// Adds a query to the current set.
    pub fn query(&mut self, t: f64, tp: &[f64]) -> Result<()> {
        self.push_query(t, tp)?;
        self.targets_missing.get_or_insert(self.q_t.len() - 1);
        self.q_y.extend(std::iter::repeat_n(f64::NAN, self.d_y));
        Ok(())
    }

    /// Adds a query with its target values (for training and evaluation).
    pub fn target(&mut self, t: f64, tp: &[f64], y: &[f64]) -> Result<()> {
        same_len("target values", self.d_y, y.len())?;
        finite("target", y.iter())?;
        self.push_query(t, tp)?;
        self.q_y.extend_from_slice(y);
        Ok(())
    }

    fn push_query(&mut self, t: f64, tp: &[f64]) -> Result<()> {
        // One bound for every front end: a count of phases, an array of
        // them and sets x phases all meet it here, before any prediction
        // is allocated.
        if self.q_t.len() >= crate::MAX_PHASES {
            return Err(Error::InvalidConfig {
                name: "phases",
                reason: format!(
                    "more than {} query points in one prediction (sets x phases; each is a prediction held in memory)",
                    crate::MAX_PHASES
                ),
            });
        }
        same_len("query task parameters", self.d_tp, tp.len())?;
        finite("query", std::iter::once(&t).chain(tp))?;
        check_phase(t)?;
        self.require_set();
        self.q_t.push(t);
        self.q_tp.extend_from_slice(tp);
        *self.q_start.last_mut().expect("a set exists") = self.q_t.len();
        Ok(())
    }

    /// Adds a whole set from owned observations and queries.
    pub fn push_set(&mut self, obs: &[Observation], queries: &[Query]) -> Result<()> {
        self.begin_set();
        for o in obs {
            self.observe(o.t, &o.tp, &o.y)?;
        }
        for q in queries {
            self.query(q.t, &q.tp)?;
        }
        Ok(())
    }

    /// Adds one condition set of a trajectory: observations `(t, y)` that
    /// all carry task parameters `tp`, queried with `tp` at every phase of
    /// `phases` (the set "condition on these points, predict the whole
    /// trajectory").
    ///
    /// ```
    /// let mut batch = cnmp_core::Batch::new(1, 1);
    /// batch.push_trajectory([(0.0, &[0.5][..])], &[1.0], &cnmp_core::phases(5)?)?;
    /// assert_eq!((batch.n_sets(), batch.n_observations(), batch.n_queries()), (1, 1, 5));
    /// # Ok::<(), cnmp_core::Error>(())
    /// ```
    pub fn push_trajectory<'y>(
        &mut self,
        obs: impl IntoIterator<Item = (f64, &'y [f64])>,
        tp: &[f64],
        phases: &[f64],
    ) -> Result<()> {
        self.begin_set();
        for (t, y) in obs {
            self.observe(t, tp, y)?;
        }
        for &t in phases {
            self.query(t, tp)?;
        }
        Ok(())
    }

    /// Index of the first query without targets, if any.
    pub fn first_missing_target(&self) -> Option<usize> {
        self.targets_missing
    }

    /// Target values of query `q` (NaN where none was given).
    pub fn target_values(&self, q: usize) -> &[f64] {
        &self.q_y[q * self.d_y..(q + 1) * self.d_y]
    }

    /// Phase of observation `o` (in the flat order over all sets).
    pub fn observation_t(&self, o: usize) -> f64 {
        self.obs_t[o]
    }

    /// Task parameters of observation `o`.
    pub fn observation_tp(&self, o: usize) -> &[f64] {
        &self.obs_tp[o * self.d_tp..(o + 1) * self.d_tp]
    }

    /// Values of observation `o`.
    pub fn observation_y(&self, o: usize) -> &[f64] {
        &self.obs_y[o * self.d_y..(o + 1) * self.d_y]
    }

    /// Phase of query `q`.
    pub fn query_t(&self, q: usize) -> f64 {
        self.q_t[q]
    }

    /// Task parameters of query `q`.
    pub fn query_tp(&self, q: usize) -> &[f64] {
        &self.q_tp[q * self.d_tp..(q + 1) * self.d_tp]
    }
}

/// The one check of the rule that a phase lies in [0, 1]: every
/// observation and query of a [`Batch`] passes it
/// ([`Error::PhaseOutOfRange`] otherwise), and parsers that read a phase
/// before there is a batch use it too.
///
/// ```
/// assert!(cnmp_core::check_phase(1.0).is_ok());
/// assert_eq!(cnmp_core::check_phase(1.5).unwrap_err().to_string(), "phase t=1.5 is outside [0, 1]");
/// ```
pub fn check_phase(t: f64) -> Result<()> {
    if (0.0..=1.0).contains(&t) {
        Ok(())
    } else {
        Err(Error::PhaseOutOfRange { t })
    }
}

/// Every value finite and within [`crate::MAX_MAGNITUDE`] (the bound the
/// number parsers of every front end apply to text, here for arrays too:
/// beyond it the network's arithmetic overflows).
fn finite<'a>(what: &'static str, vals: impl Iterator<Item = &'a f64>) -> Result<()> {
    for (index, v) in vals.enumerate() {
        if !v.is_finite() {
            return Err(Error::NonFinite { what, index });
        }
        if v.abs() > crate::MAX_MAGNITUDE {
            return Err(Error::Magnitude {
                what,
                index,
                value: *v,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Class 3 and 8 of the reliability review: values beyond +-1e100 and
    /// more query points than `MAX_PHASES` are refused by the batch itself,
    /// so an array from Python meets the rule a flag's text meets.
    #[test]
    fn huge_values_and_too_many_queries_are_refused() {
        let mut b = Batch::new(1, 1);
        b.begin_set();
        let e = b.observe(0.5, &[1e101], &[0.0]).unwrap_err();
        assert!(
            e.to_string()
                .contains("value 1e101 in observation (index 1) is beyond +-1e100"),
            "{e}"
        );
        let e = b.query(0.5, &[-1e300]).unwrap_err();
        assert!(e.to_string().contains("beyond +-1e100"), "{e}");
        b.observe(0.5, &[1e100], &[0.0]).unwrap();
        for _ in 0..crate::MAX_PHASES {
            b.query(0.5, &[0.0]).unwrap();
        }
        let e = b.query(0.5, &[0.0]).unwrap_err();
        assert!(
            e.to_string().contains("more than 1000000 query points"),
            "{e}"
        );
    }
}
