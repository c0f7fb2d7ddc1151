//! Predicted trajectories and the metrics of a blend.

/// A predicted trajectory: mean and standard deviation of every output
/// dimension at each phase, in data units.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trajectory {
    /// Phases, increasing.
    pub t: Vec<f64>,
    /// Means, `t.len() x d_y`, row-major.
    pub mean: Vec<f64>,
    /// Standard deviations, same layout.
    pub std: Vec<f64>,
    /// Number of output dimensions.
    pub d_y: usize,
}

impl Trajectory {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether there is no point.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Mean at point `i`.
    pub fn mean_at(&self, i: usize) -> &[f64] {
        &self.mean[i * self.d_y..(i + 1) * self.d_y]
    }

    /// Standard deviation at point `i`.
    pub fn std_at(&self, i: usize) -> &[f64] {
        &self.std[i * self.d_y..(i + 1) * self.d_y]
    }

    /// The largest change of the mean between consecutive points, per
    /// dimension (zeros for fewer than two points).
    pub fn max_step(&self) -> Vec<f64> {
        max_step(&self.mean, self.d_y)
    }
}

/// Largest absolute change between consecutive rows of a row-major
/// `n x d` array, per column.
///
/// ```
/// assert_eq!(blend::max_step(&[0.0, 0.0, 1.0, -1.0, 1.5, -3.0], 2), vec![1.0, 2.0]);
/// ```
pub fn max_step(values: &[f64], d: usize) -> Vec<f64> {
    let mut out = vec![0.0f64; d];
    if d == 0 {
        return out;
    }
    for (prev, next) in values.chunks_exact(d).zip(values.chunks_exact(d).skip(1)) {
        for ((o, p), n) in out.iter_mut().zip(prev).zip(next) {
            *o = o.max((n - p).abs());
        }
    }
    out
}

/// How well a trajectory meets its conditions and how smooth it is.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Quality {
    /// Euclidean distance between the trajectory's mean at each
    /// condition's time and the condition's values, in the order the
    /// conditions were given.
    pub condition_errors: Vec<f64>,
    /// The largest per-step change of the mean over the query times, per
    /// output dimension.
    pub max_step: Vec<f64>,
}

/// The metrics of a blend and of its baseline.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Metrics {
    /// The blended trajectory.
    pub blend: Quality,
    /// The plain CNMP conditioned on all the conditions at once (the
    /// baseline of thesis fig. 4.16).
    pub baseline: Quality,
}
