//! What a blend produces: the blended trajectory, its conditioning path and
//! transitions, the baseline and the metrics.

use cnmp_core::Observation;

use crate::trajectory::{Metrics, Trajectory};
#[cfg(doc)]
use crate::{BlendConfig, PathKind, Window};

/// One transition between two consecutive conditions (in time): the
/// conditioning point moves from `start`, the point of the first
/// condition's trajectory closest to the second's, to `end`, the matching
/// point on the second condition's trajectory.
#[derive(Clone, Debug, PartialEq)]
pub struct Transition {
    /// Index of the earlier condition, as given.
    pub from: usize,
    /// Index of the later condition, as given.
    pub to: usize,
    /// Start of the conditioning path: a point of `from`'s trajectory, with
    /// `from`'s task parameters.
    pub start: Observation,
    /// End of the conditioning path: a point of `to`'s trajectory, with
    /// `to`'s task parameters.
    pub end: Observation,
    /// Search distance between `start` and `end` (0 where the two
    /// trajectories intersect: then only the task parameters change).
    pub distance: f64,
    /// The query times over which the conditioning point moves (see
    /// [`Window`]); before it condition `from` holds, after it `to`.
    pub window: [f64; 2],
    /// The speed a [`PathKind::Follow`] path is held to, per dimension, in
    /// change per unit phase: [`BlendConfig::speed_limit`], or the
    /// fastest of all the conditions' predicted trajectories.
    pub speed_limit: Vec<f64>,
    /// The conditioning point's fastest change per unit phase within the
    /// window, per dimension.
    pub path_speed: Vec<f64>,
}

/// The result of a blend.
#[derive(Clone, Debug, PartialEq)]
pub struct Blend {
    /// The blended trajectory at every query time.
    pub trajectory: Trajectory,
    /// The conditioning path: the one observation used at each query time.
    /// Its task parameters are also the query's.
    pub path: Vec<Observation>,
    /// The transitions between consecutive conditions, in time order.
    pub transitions: Vec<Transition>,
    /// The plain CNMP conditioned on all the conditions at once, queried
    /// with [`Blend::baseline_tp`], at the same query times.
    pub baseline: Trajectory,
    /// The task parameters of the baseline's queries: the mean of the
    /// conditions' task parameters.
    pub baseline_tp: Vec<f64>,
    /// Condition errors and largest steps of the blend and the baseline.
    pub metrics: Metrics,
}
