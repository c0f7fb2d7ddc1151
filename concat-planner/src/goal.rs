//! Goals and tolerances on plain `f64` states.

use cnmp_core::{euclidean, PoseDistance};

use crate::error::{Error, Result};

/// How close two states must be, and the metric that measures a move.
///
/// `PerDim` with an infinite entry ignores that dimension, which is how a goal
/// on a subset of the dimensions is written (see [`StateGoal::on_dims`]).
#[derive(Clone, Debug, PartialEq)]
pub enum Tolerance {
    /// Euclidean distance at most this.
    Euclidean(f64),
    /// Every dimension within this (the max-abs, Chebyshev, distance).
    MaxAbs(f64),
    /// Dimension `d` within entry `d`; `f64::INFINITY` ignores a dimension.
    PerDim(Vec<f64>),
    /// The pose distance ([`PoseDistance`]: position plus `rho` times the
    /// geodesic angle of each orientation group) at most `tol`.
    Pose {
        /// The distance.
        metric: PoseDistance,
        /// Largest distance.
        tol: f64,
    },
}

impl Tolerance {
    /// Checks the tolerance for states of `d` dimensions: non-negative, not
    /// NaN, the right length.
    pub fn validate(&self, d: usize, what: &'static str) -> Result<()> {
        let bad = |v: f64| v.is_nan() || v < 0.0;
        match self {
            Tolerance::Pose { metric, .. } if metric.dims() != d => Err(Error::DimensionMismatch {
                what: format!("{what} pose distance"),
                expected: d,
                found: metric.dims(),
            }),
            Tolerance::Euclidean(v) | Tolerance::MaxAbs(v) | Tolerance::Pose { tol: v, .. }
                if bad(*v) || v.is_infinite() =>
            {
                Err(Error::InvalidSetting {
                    name: what,
                    reason: format!("tolerance {v} must be finite and at least 0"),
                })
            }
            Tolerance::PerDim(v) if v.len() != d => Err(Error::DimensionMismatch {
                what: format!("{what} tolerances"),
                expected: d,
                found: v.len(),
            }),
            Tolerance::PerDim(v) => match v.iter().position(|x| bad(*x)) {
                Some(i) => Err(Error::InvalidSetting {
                    name: what,
                    reason: format!("tolerance of dimension {i} ({}) must be at least 0", v[i]),
                }),
                None => Ok(()),
            },
            _ => Ok(()),
        }
    }

    /// How far `a` lies outside the tolerance region around `b`, in the
    /// metric of [`Tolerance::step`]; 0 when within.
    pub fn excess(&self, a: &[f64], b: &[f64]) -> f64 {
        match self {
            Tolerance::Euclidean(tol) => (euclidean(a, b) - tol).max(0.0),
            Tolerance::Pose { metric, tol } => (metric.distance(a, b) - tol).max(0.0),
            Tolerance::MaxAbs(tol) => (max_abs(a, b) - tol).max(0.0),
            Tolerance::PerDim(tols) => a
                .iter()
                .zip(b)
                .zip(tols)
                .filter(|(_, t)| t.is_finite())
                .map(|((x, y), t)| ((x - y).abs() - t).max(0.0))
                .fold(0.0, f64::max),
        }
    }

    /// Whether `a` is within the tolerance of `b`.
    pub fn within(&self, a: &[f64], b: &[f64]) -> bool {
        match self {
            Tolerance::Euclidean(tol) => euclidean(a, b) <= *tol,
            Tolerance::Pose { metric, tol } => metric.distance(a, b) <= *tol,
            Tolerance::MaxAbs(tol) => max_abs(a, b) <= *tol,
            Tolerance::PerDim(tols) => a
                .iter()
                .zip(b)
                .zip(tols)
                .all(|((x, y), t)| (x - y).abs() <= *t),
        }
    }

    /// Length of a move from `a` to `b` in this tolerance's metric: a move
    /// of length `l` changes [`Tolerance::excess`] by at most `l`.
    pub fn step(&self, a: &[f64], b: &[f64]) -> f64 {
        match self {
            Tolerance::Euclidean(_) => euclidean(a, b),
            Tolerance::Pose { metric, .. } => metric.distance(a, b),
            Tolerance::MaxAbs(_) => max_abs(a, b),
            Tolerance::PerDim(tols) => a
                .iter()
                .zip(b)
                .zip(tols)
                .filter(|(_, t)| t.is_finite())
                .map(|((x, y), _)| (x - y).abs())
                .fold(0.0, f64::max),
        }
    }
}

/// Largest absolute difference over the dimensions.
pub(crate) fn max_abs(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Where a plan should end.
///
/// One required method; [`Goal::distance`] and [`Goal::step_length`] feed
/// the A* heuristic and default to 0 (an uninformed search). Any
/// `Fn(&[f64]) -> bool` is a goal.
pub trait Goal: Send + Sync {
    /// Whether `state` reaches the goal.
    fn reached(&self, state: &[f64]) -> bool;

    /// How far `state` is from the goal region; 0 inside it. A move of
    /// [`Goal::step_length`] `l` must change it by at most `l`.
    fn distance(&self, _state: &[f64]) -> f64 {
        0.0
    }

    /// Length of a move from `from` to `to` in the goal's metric.
    fn step_length(&self, _from: &[f64], _to: &[f64]) -> f64 {
        0.0
    }
}

impl<F> Goal for F
where
    F: Fn(&[f64]) -> bool + Send + Sync,
{
    fn reached(&self, state: &[f64]) -> bool {
        self(state)
    }
}

impl Goal for Box<dyn Goal> {
    fn reached(&self, state: &[f64]) -> bool {
        (**self).reached(state)
    }
    fn distance(&self, state: &[f64]) -> f64 {
        (**self).distance(state)
    }
    fn step_length(&self, from: &[f64], to: &[f64]) -> f64 {
        (**self).step_length(from, to)
    }
}

/// A target state with a tolerance.
#[derive(Clone, Debug, PartialEq)]
pub struct StateGoal {
    target: Vec<f64>,
    tol: Tolerance,
}

impl StateGoal {
    /// Reached when the state is within `tol` of `target`.
    pub fn new(target: Vec<f64>, tol: Tolerance) -> Result<Self> {
        if let Some(index) = target.iter().position(|v| !v.is_finite()) {
            return Err(Error::NonFinite {
                what: "goal",
                index,
            });
        }
        tol.validate(target.len(), "goal tolerance")?;
        Ok(StateGoal { target, tol })
    }

    /// Euclidean distance to `target` at most `tol`.
    pub fn euclidean(target: Vec<f64>, tol: f64) -> Result<Self> {
        Self::new(target, Tolerance::Euclidean(tol))
    }

    /// The pose distance `metric` to `target` at most `tol` (a goal pose:
    /// orientations compared by their geodesic angle, `q` and `-q` alike).
    pub fn pose(target: Vec<f64>, metric: PoseDistance, tol: f64) -> Result<Self> {
        Self::new(target, Tolerance::Pose { metric, tol })
    }

    /// Each dimension `d` within `tols[d]` of `target[d]`.
    pub fn per_dim(target: Vec<f64>, tols: Vec<f64>) -> Result<Self> {
        Self::new(target, Tolerance::PerDim(tols))
    }

    /// A goal on some dimensions only, of states with `d` dimensions: each
    /// `(dim, value, tol)` asks dimension `dim` to be within `tol` of
    /// `value`; the other dimensions are free.
    pub fn on_dims(d: usize, dims: &[(usize, f64, f64)]) -> Result<Self> {
        let mut target = vec![0.0; d];
        let mut tols = vec![f64::INFINITY; d];
        for &(i, v, t) in dims {
            if i >= d {
                return Err(Error::InvalidSetting {
                    name: "goal",
                    reason: format!("dimension {i} is out of range (the state has {d})"),
                });
            }
            target[i] = v;
            tols[i] = t;
        }
        Self::new(target, Tolerance::PerDim(tols))
    }

    /// The target state.
    pub fn target(&self) -> &[f64] {
        &self.target
    }

    /// The tolerance.
    pub fn tolerance(&self) -> &Tolerance {
        &self.tol
    }
}

impl Goal for StateGoal {
    fn reached(&self, state: &[f64]) -> bool {
        self.tol.within(state, &self.target)
    }
    fn distance(&self, state: &[f64]) -> f64 {
        self.tol.excess(state, &self.target)
    }
    fn step_length(&self, from: &[f64], to: &[f64]) -> f64 {
        self.tol.step(from, to)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tolerances() {
        let g = StateGoal::euclidean(vec![0.0, 0.0], 1.0).unwrap();
        assert!(g.reached(&[0.6, 0.6]));
        assert!(!g.reached(&[0.8, 0.8]));
        assert!((g.distance(&[3.0, 4.0]) - 4.0).abs() < 1e-12);
        let g = StateGoal::on_dims(3, &[(1, 2.0, 0.1)]).unwrap();
        assert!(g.reached(&[100.0, 2.05, -7.0]));
        assert!((g.distance(&[100.0, 3.0, 0.0]) - 0.9).abs() < 1e-12);
        assert_eq!(g.step_length(&[0.0, 0.0, 0.0], &[5.0, 0.5, 9.0]), 0.5);
        assert!(StateGoal::per_dim(vec![0.0], vec![-1.0]).is_err());
        assert!(StateGoal::per_dim(vec![0.0], vec![1.0, 1.0]).is_err());
        assert!(StateGoal::on_dims(2, &[(2, 0.0, 0.1)]).is_err());
    }

    #[test]
    fn a_pose_goal_measures_turns_by_angle_and_ignores_the_sign() {
        let m = PoseDistance::new(4, vec![[0, 1, 2, 3]], 2.0).unwrap();
        let h = 0.05f64;
        // A turn of 0.1 rad about z counts 0.2, whichever sign the state has.
        let g = StateGoal::pose(vec![0.0, 0.0, 0.0, 1.0], m.clone(), 0.25).unwrap();
        assert!(g.reached(&[0.0, 0.0, h.sin(), h.cos()]));
        assert!(g.reached(&[0.0, 0.0, -h.sin(), -h.cos()]));
        assert!(!g.reached(&[0.0, 0.0, (3.0 * h).sin(), (3.0 * h).cos()]));
        assert!((g.distance(&[0.0, 0.0, (3.0 * h).sin(), (3.0 * h).cos()]) - 0.35).abs() < 1e-12);
        assert!(StateGoal::pose(vec![0.0; 3], m, 0.1).is_err());
    }

    #[test]
    fn closure_goal() {
        let g = |s: &[f64]| s[0] > 1.0;
        assert!(g.reached(&[2.0]));
        assert_eq!(Goal::distance(&g, &[0.0]), 0.0);
    }
}
