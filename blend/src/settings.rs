//! The settings of a blend: search, window, path and pass-through, and the
//! speed limit a model's recorded demo speeds give.

use cnmp_core::{Observation, PassThroughSetting, Settings};

use crate::closest::{check_weights, Search};
use crate::error::{Error, Result};

/// Settings of a [`Blender`](crate::Blender), checked once
/// ([`Settings::check`]; [`Blender::new`](crate::Blender::new) checks
/// them). `Default`: the thesis's all-pairs search over 200 points with
/// unweighted distance, and the path that follows the blend
/// ([`PathKind::Follow`]) over the whole span. `path: Thesis` is the
/// thesis's blend.
///
/// | setting | default | range |
/// |---|---|---|
/// | `search` | `all-pairs` | `all-pairs`, `same-time` |
/// | `search_points` | 200 | >= 2 |
/// | `weights` | all 1 | finite, >= 0, one positive, one per output dimension |
/// | `window` | `span` | `span`, `closest[:W]` with W in [0, 1] |
/// | `path` | `follow` | `follow`, `thesis` |
/// | `pass_through` | [`DEFAULT_PASS_THROUGH`] | `auto` (the model's own length), `off`, a kernel length > 0 ([`PassThroughSetting`]) |
/// | `speed_limit` | the demonstrations' speed, else the conditions' predictions' | finite, >= 0, one per output dimension |
/// | `time_weight` | 1e-3 | finite, >= 0 |
/// | `rho` | the model's pose weight ([`cnmp_core::ModelInfo::pose_distance`]) | finite, >= 0 |
#[derive(Clone, Debug, PartialEq)]
pub struct BlendConfig {
    /// Which pairs of points the closest-point search compares.
    pub search: Search,
    /// Number of evenly spaced phases in [0, 1] at which each condition's
    /// trajectory is predicted for the closest-point search (at least 2).
    pub search_points: usize,
    /// Per-dimension weights of the search distance (`None`: all 1).
    /// Finite, non-negative, at least one positive, one per output dimension.
    pub weights: Option<Vec<f64>>,
    /// When, within two conditions' time span, the transition runs.
    pub window: Window,
    /// How the conditioning point moves during a transition.
    pub path: PathKind,
    /// Make the blend's predictions pass through their observations
    /// ([`cnmp_core::PassThrough`] with this kernel length, in phase): the
    /// conditions' trajectories then start exactly on their conditions,
    /// and each query answered with a path point at its own time (as
    /// [`PathKind::Follow`] does) exactly on it. A trained CNMP meets an
    /// observation with task parameters between its skills' only roughly.
    /// The baseline stays the plain CNMP. [`PassThroughSetting::Off`]:
    /// the model as it is; [`PassThroughSetting::Auto`]: the length the
    /// model recorded at training.
    pub pass_through: PassThroughSetting,
    /// The fastest change per unit phase a [`PathKind::Follow`] path may
    /// make in each dimension: the demonstrations' own speed, where known
    /// ([`speed_limit_of`] reads what training recorded in a model).
    /// `None`: the fastest of the conditions' predicted trajectories,
    /// measured over 5 % of the phase, which is as good as the model.
    pub speed_limit: Option<Vec<f64>>,
    /// Weight of the phase difference in the all-pairs search distance,
    /// `d² = sum_d w_d (a_d - b_d)² + time_weight (t_a - t_b)²`. 0 is the
    /// thesis's distance over the output dimensions only; the small default
    /// (1e-3) only decides between pairs about as close in value, which
    /// one-dimensional skills have in plenty (every value both trajectories
    /// take is a zero-distance pair), in favour of the pair closest in time:
    /// crossing skills then meet at their crossing.
    pub time_weight: f64,
    /// The pose distance weight: the length (data units) one radian of
    /// turn counts as in the closest-point distance `|dp| + rho *
    /// angle(dq)` of a model with orientation groups (see
    /// [`cnmp_core::PoseDistance`]). `None`: the weight the model recorded
    /// from its training data. Ignored without orientation groups.
    pub rho: Option<f64>,
}

/// How the conditioning point moves between two conditions' trajectories
/// within a transition's window.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub enum PathKind {
    /// The point stays at the query time and follows the blend: its values
    /// integrate the two trajectories' velocities mixed by the schedule,
    /// plus the share of the gap left at the window's end that the schedule
    /// gives each instant (see the crate documentation). Each dimension is
    /// held to [`BlendConfig::speed_limit`]: the demonstrations' recorded
    /// speed where the model has it, else the fastest of the conditions'
    /// predicted trajectories (the gap's share is reshaped, the path still
    /// ends on the second trajectory), so a blend moves no faster than the
    /// skills it blends wherever the window leaves the time to. Before the
    /// first condition and after the last, the path holds the skill's own
    /// prediction to the same limit. The thesis's path turns about the
    /// closest points instead, and picks up speed with the distance from
    /// them. The default.
    #[default]
    Follow,
    /// The thesis's (figs. 4.13-4.15): time, values and task parameters
    /// move from the closest point on the first trajectory to the closest
    /// point on the second, `(1 - m) start + m end`.
    Thesis,
}

impl std::str::FromStr for PathKind {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self> {
        match s {
            "follow" => Ok(PathKind::Follow),
            "thesis" => Ok(PathKind::Thesis),
            _ => Err(Error::InvalidSetting {
                name: "path",
                reason: format!("`{s}` is not follow or thesis"),
            }),
        }
    }
}

/// When a transition between two conditions runs, in query time. Either
/// way it lies within the two conditions' span, so a short span makes it
/// fast.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[non_exhaustive]
pub enum Window {
    /// Over the whole span, from the first condition's time to the
    /// second's (the thesis's transition). The default.
    #[default]
    Span,
    /// Centred on the closest points' times and as wide as they are apart
    /// plus `width` times the span (`width` in [0, 1]), shifted to fit in
    /// the span. The task parameters then change where the two
    /// trajectories are close, so the blend moves little faster than the
    /// skills it blends; `width = 0` with intersecting trajectories
    /// switches at the crossing.
    Closest {
        /// Extra width as a fraction of the span, in [0, 1].
        width: f64,
    },
}

/// The default [`BlendConfig::pass_through`] kernel length, in phase
/// (the core's one default).
pub use cnmp_core::DEFAULT_PASS_THROUGH;

impl BlendConfig {
    /// Checks every setting; [`Blender::new`](crate::Blender::new) calls it,
    /// so a bad setting is an error before any blend.
    pub fn validate(&self) -> Result<()> {
        if self.search_points < 2 {
            return Err(Error::InvalidSetting {
                name: "search_points",
                reason: format!("must be at least 2, got {}", self.search_points),
            });
        }
        if let Some(w) = &self.weights {
            check_weights(Some(w), w.len())?;
        }
        if !(self.time_weight.is_finite() && self.time_weight >= 0.0) {
            return Err(Error::InvalidSetting {
                name: "time_weight",
                reason: format!("must be finite and >= 0, got {}", self.time_weight),
            });
        }
        self.pass_through.validate()?;
        if let Some(rho) = self.rho {
            if !(rho.is_finite() && rho >= 0.0) {
                return Err(Error::InvalidSetting {
                    name: "rho",
                    reason: format!("must be finite and >= 0, got {rho}"),
                });
            }
        }
        if let Some(l) = &self.speed_limit {
            if l.iter().any(|v| !(v.is_finite() && *v >= 0.0)) {
                return Err(Error::InvalidSetting {
                    name: "speed_limit",
                    reason: format!("speeds must be finite and >= 0, got {l:?}"),
                });
            }
        }
        if let Window::Closest { width } = self.window {
            if !(0.0..=1.0).contains(&width) {
                return Err(Error::InvalidSetting {
                    name: "window",
                    reason: format!(
                        "the closest-point window's width must be in [0, 1], got {width}"
                    ),
                });
            }
        }
        Ok(())
    }
}

impl Settings for BlendConfig {
    type Error = Error;

    fn validate(&self) -> Result<()> {
        BlendConfig::validate(self)
    }
}

impl Default for BlendConfig {
    fn default() -> Self {
        BlendConfig {
            search: Search::AllPairs,
            search_points: 200,
            weights: None,
            window: Window::Span,
            path: PathKind::Follow,
            pass_through: PassThroughSetting::Length(DEFAULT_PASS_THROUGH),
            speed_limit: None,
            time_weight: 1e-3,
            rho: None,
        }
    }
}

/// The speed limit of a blend through `conditions` from what training
/// recorded in a model ([`ModelInfo::speeds`]): per dimension, the fastest
/// of the skills the conditions' task parameters name. `None` where a
/// condition names no skill with a recorded speed (a mix of skills, say, or
/// a model from before speeds were recorded).
///
/// [`ModelInfo::speeds`]: cnmp_core::ModelInfo::speeds
pub fn speed_limit_of(info: &cnmp_core::ModelInfo, conditions: &[Observation]) -> Option<Vec<f64>> {
    let mut limit: Option<Vec<f64>> = None;
    for c in conditions {
        let s = info.speed_of(&c.tp)?;
        match &mut limit {
            Some(l) => l.iter_mut().zip(s).for_each(|(l, s)| *l = l.max(*s)),
            None => limit = Some(s.to_vec()),
        }
    }
    limit
}
