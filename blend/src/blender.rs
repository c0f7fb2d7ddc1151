//! Blending skills through conditions: the conditioning path and its
//! prediction.

use cnmp_core::{Batch, Observation, PassThrough, Prediction, Predictor};

use crate::closest::{check_weights, Search};
use crate::error::{finite, phase, same_len, Error, Result};
use crate::follow::{lerp_speed, Follow, Grid, Hold};
use crate::schedule::{lerp, lerp_into, Schedule, ScheduleKind};
use crate::trajectory::{max_step, Metrics, Quality, Trajectory};

/// Settings of a [`Blender`]. `Default`: the thesis's all-pairs search over
/// 200 points with unweighted distance, and the path that follows the blend
/// ([`PathKind::Follow`]) over the whole span. `path: Thesis` is the
/// thesis's blend.
#[derive(Clone, Debug, PartialEq)]
pub struct BlendSettings {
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
    /// The baseline stays the plain CNMP. `None`: the model as it is.
    pub pass_through: Option<f64>,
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
}

/// How the conditioning point moves between two conditions' trajectories
/// within a transition's window.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub enum PathKind {
    /// The point stays at the query time and follows the blend: its values
    /// integrate the two trajectories' velocities mixed by the schedule,
    /// plus the share of the gap left at the window's end that the schedule
    /// gives each instant (see the crate documentation). Where that would
    /// move faster than the fastest of the conditions' trajectories, the
    /// dimension is held to that speed (the gap's share is reshaped, the
    /// path still ends on the second trajectory), so a blend moves no
    /// faster than the skills it blends wherever the window leaves the time
    /// to. The
    /// thesis's path turns about the closest points instead, and picks up
    /// speed with the distance from them. The default.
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

/// The default [`BlendSettings::pass_through`] kernel length, in phase.
pub const DEFAULT_PASS_THROUGH: f64 = 0.1;

impl Default for BlendSettings {
    fn default() -> Self {
        BlendSettings {
            search: Search::AllPairs,
            search_points: 200,
            weights: None,
            window: Window::Span,
            path: PathKind::Follow,
            pass_through: Some(DEFAULT_PASS_THROUGH),
            speed_limit: None,
            time_weight: 1e-3,
        }
    }
}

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
    /// change per unit phase: [`BlendSettings::speed_limit`], or the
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

/// Blends skills through conditions with a [`Schedule`].
///
/// See the crate documentation for the method; [`Blender::blend`] runs it
/// for any number of conditions, [`Blender::single_point`] is the
/// single-conditioning-point blend of thesis fig. 4.11.
pub struct Blender<S = ScheduleKind> {
    schedule: S,
    settings: BlendSettings,
}

impl<S> std::fmt::Debug for Blender<S> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Blender")
            .field("schedule", &std::any::type_name::<S>())
            .field("settings", &self.settings)
            .finish()
    }
}

impl<S: Schedule> Blender<S> {
    /// A blender with these settings; bad settings are an error here.
    pub fn new(schedule: S, settings: BlendSettings) -> Result<Self> {
        if settings.search_points < 2 {
            return Err(Error::InvalidSetting {
                name: "search_points",
                reason: format!("must be at least 2, got {}", settings.search_points),
            });
        }
        if let Some(w) = &settings.weights {
            check_weights(Some(w), w.len())?;
        }
        if !(settings.time_weight.is_finite() && settings.time_weight >= 0.0) {
            return Err(Error::InvalidSetting {
                name: "time_weight",
                reason: format!("must be finite and >= 0, got {}", settings.time_weight),
            });
        }
        if let Some(l) = settings.pass_through {
            if !(l > 0.0 && l.is_finite()) {
                return Err(Error::InvalidSetting {
                    name: "pass_through",
                    reason: format!("the kernel length must be positive and finite, got {l}"),
                });
            }
        }
        if let Some(l) = &settings.speed_limit {
            if l.iter().any(|v| !(v.is_finite() && *v >= 0.0)) {
                return Err(Error::InvalidSetting {
                    name: "speed_limit",
                    reason: format!("speeds must be finite and >= 0, got {l:?}"),
                });
            }
        }
        if let Window::Closest { width } = settings.window {
            if !(0.0..=1.0).contains(&width) {
                return Err(Error::InvalidSetting {
                    name: "window",
                    reason: format!(
                        "the closest-point window's width must be in [0, 1], got {width}"
                    ),
                });
            }
        }
        Ok(Blender { schedule, settings })
    }

    /// The schedule.
    pub fn schedule(&self) -> &S {
        &self.schedule
    }

    /// The settings.
    pub fn settings(&self) -> &BlendSettings {
        &self.settings
    }

    /// Blends through `conditions` (any order; each an observation
    /// `(t, tp, y)` in data units) and predicts at `times` (increasing
    /// phases in [0, 1]).
    ///
    /// Before the first condition in time the first holds, after the last
    /// the last holds; between two consecutive conditions the conditioning
    /// point moves along their [`Transition`] with the schedule, over
    /// exactly their time span. Three predictor calls in all: one for the
    /// conditions' trajectories (the closest-point search), one for every
    /// query time and the conditions' times, one for the baseline.
    pub fn blend<P: Predictor + ?Sized>(
        &self,
        model: &P,
        conditions: &[Observation],
        times: &[f64],
    ) -> Result<Blend> {
        let (d_tp, d_y) = (model.d_tp(), model.d_y());
        check_conditions(conditions, d_tp, d_y)?;
        check_times(times)?;
        if let Some(w) = &self.settings.weights {
            same_len("distance weights", d_y, w.len())?;
        }
        if let Some(l) = &self.settings.speed_limit {
            same_len("speed limits", d_y, l.len())?;
        }
        let order = time_order(conditions)?;
        let (transitions, legs) = self.transitions(model, conditions, &order)?;
        let path = Path {
            conditions,
            order: &order,
            transitions: &transitions,
            legs: &legs,
            schedule: &self.schedule,
        };
        let mut blend = predict_path(
            model,
            self.settings.pass_through,
            conditions,
            times,
            |t, obs| path.at(t, obs),
        )?;
        blend.transitions = transitions;
        Ok(blend)
    }

    /// The single-conditioning-point blend (thesis fig. 4.11): one
    /// observation at `observation.t` with values `observation.y`, whose
    /// task parameters go from `observation.tp` (at phase 0) to `tp_to`
    /// (at phase 1) by the schedule; each query time `t` is answered with
    /// the observation of phase `t`, its task parameters also in the query.
    ///
    /// The baseline is the plain CNMP with the observation as given.
    pub fn single_point<P: Predictor + ?Sized>(
        &self,
        model: &P,
        observation: &Observation,
        tp_to: &[f64],
        times: &[f64],
    ) -> Result<Blend> {
        let (d_tp, d_y) = (model.d_tp(), model.d_y());
        let conditions = std::slice::from_ref(observation);
        check_conditions(conditions, d_tp, d_y)?;
        same_len("target task parameters", d_tp, tp_to.len())?;
        finite(|| "target task parameters".into(), tp_to)?;
        check_times(times)?;
        predict_path(
            model,
            self.settings.pass_through,
            conditions,
            times,
            |t, obs| {
                obs.t = observation.t;
                obs.y.clone_from(&observation.y);
                obs.tp.resize(d_tp, 0.0);
                let m = self.schedule.mix_clamped(t);
                lerp_into(&observation.tp, tp_to, m, &mut obs.tp);
            },
        )
    }

    /// The transitions between consecutive conditions in time: predicts
    /// every condition's trajectory over the search grid in one call and
    /// runs the closest-point search on each consecutive pair.
    fn transitions<P: Predictor + ?Sized>(
        &self,
        model: &P,
        conditions: &[Observation],
        order: &[usize],
    ) -> Result<(Vec<Transition>, Legs)> {
        if order.len() < 2 {
            return Ok((Vec::new(), Legs::default()));
        }
        let n = self.settings.search_points;
        let grid: Vec<f64> = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
        let mut batch = Batch::new(model.d_tp(), model.d_y());
        for &c in order {
            let cond = &conditions[c];
            batch.begin_set();
            batch.observe(cond.t, &cond.tp, &cond.y)?;
            for &t in &grid {
                batch.query(t, &cond.tp)?;
            }
        }
        let pred = predict_through(model, self.settings.pass_through, &batch)?;
        let d_y = model.d_y();
        let rows = |k: usize| &pred.mean[k * n * d_y..(k + 1) * n * d_y];
        // The phase as one more column of the search, where it has a weight.
        let tw = self.settings.time_weight;
        let with_time = tw > 0.0 && self.settings.search == Search::AllPairs;
        let dim = d_y + usize::from(with_time);
        let weights: Option<Vec<f64>> = match (&self.settings.weights, with_time) {
            (w, false) => w.clone(),
            (Some(w), true) => Some(w.iter().copied().chain([tw]).collect()),
            (None, true) => Some(vec![1.0; d_y].into_iter().chain([tw]).collect()),
        };
        let columns = |k: usize| -> std::borrow::Cow<'_, [f64]> {
            if with_time {
                let mut v = Vec::with_capacity(n * dim);
                for (row, &t) in rows(k).chunks_exact(d_y).zip(&grid) {
                    v.extend_from_slice(row);
                    v.push(t);
                }
                v.into()
            } else {
                rows(k).into()
            }
        };
        // Each condition's trajectory on the search grid, in time order.
        let grids: Vec<Grid> = (0..order.len())
            .map(|k| Grid {
                rows: rows(k).to_vec(),
                n,
                d: d_y,
            })
            .collect();
        // The given limit, or the fastest of all the conditions'
        // trajectories, per dimension.
        let speed_limit = match &self.settings.speed_limit {
            Some(l) => l.clone(),
            None => {
                let mut limit = vec![0.0f64; d_y];
                for g in &grids {
                    for (l, s) in limit.iter_mut().zip(g.speed()) {
                        *l = l.max(s);
                    }
                }
                limit
            }
        };
        let mut out = Vec::with_capacity(order.len() - 1);
        let mut legs = Vec::with_capacity(order.len() - 1);
        for k in 0..order.len() - 1 {
            let p =
                self.settings
                    .search
                    .find(&columns(k), &columns(k + 1), dim, weights.as_deref())?;
            let (from, to) = (order[k], order[k + 1]);
            let (a, b) = (&grids[k], &grids[k + 1]);
            let start = &rows(k)[p.i * d_y..(p.i + 1) * d_y];
            let end = &rows(k + 1)[p.j * d_y..(p.j + 1) * d_y];
            let span = [conditions[from].t, conditions[to].t];
            let closest = [grid[p.i].min(grid[p.j]), grid[p.i].max(grid[p.j])];
            let window = match self.settings.window {
                Window::Span => span,
                Window::Closest { width } => place(
                    closest,
                    closest[1] - closest[0] + width * (span[1] - span[0]),
                    span,
                ),
            };
            let (path_speed, follow) = if window[1] <= window[0] {
                // A switch at one instant: a jump wherever the points differ.
                let jump = start.iter().zip(end);
                let speed = jump.map(|(x, y)| if x == y { 0.0 } else { f64::INFINITY });
                (speed.collect(), None)
            } else {
                match self.settings.path {
                    PathKind::Follow => {
                        let f = Follow::new(a, b, window, &self.schedule, &speed_limit);
                        (f.speed().to_vec(), Some(f))
                    }
                    PathKind::Thesis => (lerp_speed(start, end, window, &self.schedule), None),
                }
            };
            legs.push(follow);
            out.push(Transition {
                from,
                to,
                start: Observation::new(grid[p.i], conditions[from].tp.clone(), start),
                end: Observation::new(grid[p.j], conditions[to].tp.clone(), end),
                distance: p.distance,
                window,
                speed_limit: speed_limit.clone(),
                path_speed,
            });
        }
        // Before the first condition and after the last, the follow path
        // holds the skill's prediction to the same speed.
        let (first, last) = (&conditions[order[0]], &conditions[order[order.len() - 1]]);
        let (before, after) = match self.settings.path {
            PathKind::Follow => (
                Hold::new(&grids[0], [0.0, first.t], true, &first.y, &speed_limit),
                Hold::new(
                    &grids[order.len() - 1],
                    [last.t, 1.0],
                    false,
                    &last.y,
                    &speed_limit,
                ),
            ),
            PathKind::Thesis => (None, None),
        };
        Ok((
            out,
            Legs {
                grids,
                follow: legs,
                before,
                after,
            },
        ))
    }
}

/// A window of width `w` (at most the span) centred on `closest`, shifted
/// to fit in `span`.
fn place(closest: [f64; 2], w: f64, span: [f64; 2]) -> [f64; 2] {
    let [ta, tb] = span;
    let w = w.min(tb - ta);
    let lo = ta + 0.5 * w;
    let centre = (0.5 * (closest[0] + closest[1])).clamp(lo, (tb - 0.5 * w).max(lo));
    [(centre - 0.5 * w).max(ta), (centre + 0.5 * w).min(tb)]
}

/// What the path needs besides the [`Transition`]s: the conditions'
/// trajectories on the search grid (in time order), the integrated
/// [`PathKind::Follow`] path of each transition, and the held paths before
/// the first condition and after the last, if any.
#[derive(Default)]
struct Legs {
    grids: Vec<Grid>,
    follow: Vec<Option<Follow>>,
    before: Option<Hold>,
    after: Option<Hold>,
}

/// The conditioning path of many conditions.
struct Path<'a, S> {
    conditions: &'a [Observation],
    order: &'a [usize],
    transitions: &'a [Transition],
    legs: &'a Legs,
    schedule: &'a S,
}

impl<S: Schedule> Path<'_, S> {
    /// Writes the observation used at phase `t` into `obs`.
    fn at(&self, t: f64, obs: &mut Observation) {
        let first = &self.conditions[self.order[0]];
        let last = &self.conditions[self.order[self.order.len() - 1]];
        let hold = if self.transitions.is_empty() || t < first.t {
            Some(first)
        } else if t > last.t {
            Some(last)
        } else {
            None
        };
        if let Some(c) = hold {
            obs.clone_from(c);
            let held = if t < first.t {
                &self.legs.before
            } else {
                &self.legs.after
            };
            if let (Some(h), false) = (held, self.transitions.is_empty()) {
                obs.t = t;
                h.at(t, &mut obs.y);
            }
            return;
        }
        // The transition whose span holds t: the last one starting at or
        // before t (t == last.t falls in the final one, at its end).
        let k = self
            .order
            .partition_point(|&c| self.conditions[c].t <= t)
            .clamp(1, self.transitions.len())
            - 1;
        let tr = &self.transitions[k];
        let [t0, t1] = tr.window;
        let s = if t1 > t0 {
            (t - t0) / (t1 - t0)
        } else if t < t0 {
            0.0
        } else {
            1.0
        };
        let m = self.schedule.mix_clamped(s);
        // Where the mix is still 0 the earlier condition holds, where it is
        // already 1 the later one: they lie on the same trajectories as the
        // path's ends, and a CNMP meets its own observation best.
        if m <= 0.0 {
            obs.clone_from(&self.conditions[tr.from]);
            return;
        }
        if m >= 1.0 {
            obs.clone_from(&self.conditions[tr.to]);
            return;
        }
        obs.tp.resize(tr.start.tp.len(), 0.0);
        lerp_into(&tr.start.tp, &tr.end.tp, m, &mut obs.tp);
        obs.y.resize(tr.start.y.len(), 0.0);
        match &self.legs.follow[k] {
            Some(f) => {
                obs.t = t;
                let g = &self.legs.grids;
                f.at(&g[k], &g[k + 1], t, m, &mut obs.y);
            }
            None => {
                obs.t = lerp(tr.start.t, tr.end.t, m);
                lerp_into(&tr.start.y, &tr.end.y, m, &mut obs.y);
            }
        }
    }
}

/// `model`'s prediction of `batch`, through [`PassThrough`] when a kernel
/// length is given.
fn predict_through<P: Predictor + ?Sized>(
    model: &P,
    pass_through: Option<f64>,
    batch: &Batch,
) -> Result<Prediction> {
    Ok(match pass_through {
        Some(l) => PassThrough::new(model, l)?.predict(batch)?,
        None => model.predict(batch)?,
    })
}

/// Predicts along a conditioning path: one call for a set per query time
/// and per condition time (each its own observation, through the pass
/// through if any), one for the baseline set (all conditions, queried at
/// the query and condition times, the plain model).
fn predict_path<P: Predictor + ?Sized>(
    model: &P,
    pass_through: Option<f64>,
    conditions: &[Observation],
    times: &[f64],
    path_at: impl Fn(f64, &mut Observation),
) -> Result<Blend> {
    let (d_tp, d_y) = (model.d_tp(), model.d_y());
    let n_c = conditions.len();
    let mut batch = Batch::new(d_tp, d_y);
    let mut path = Vec::with_capacity(times.len());
    let mut obs = Observation::new(0.0, Vec::new(), Vec::new());
    for (k, &t) in times
        .iter()
        .chain(conditions.iter().map(|c| &c.t))
        .enumerate()
    {
        path_at(t, &mut obs);
        batch.begin_set();
        batch.observe(obs.t, &obs.tp, &obs.y)?;
        batch.query(t, &obs.tp)?;
        if k < times.len() {
            path.push(obs.clone());
        }
    }
    let pred = predict_through(model, pass_through, &batch)?;
    let mut baseline_tp = vec![0.0; d_tp];
    for c in conditions {
        for (b, v) in baseline_tp.iter_mut().zip(&c.tp) {
            *b += v / n_c as f64;
        }
    }
    let mut batch = Batch::new(d_tp, d_y);
    batch.begin_set();
    for c in conditions {
        batch.observe(c.t, &c.tp, &c.y)?;
    }
    for &t in times.iter().chain(conditions.iter().map(|c| &c.t)) {
        batch.query(t, &baseline_tp)?;
    }
    let base = model.predict(&batch)?;

    let n = times.len();
    let trajectory = Trajectory {
        t: times.to_vec(),
        mean: pred.mean[..n * d_y].to_vec(),
        std: pred.std[..n * d_y].to_vec(),
        d_y,
    };
    let baseline = Trajectory {
        t: times.to_vec(),
        mean: base.mean[..n * d_y].to_vec(),
        std: base.std[..n * d_y].to_vec(),
        d_y,
    };
    let errors = |p: &Prediction| -> Vec<f64> {
        conditions
            .iter()
            .enumerate()
            .map(|(i, c)| distance(p.mean(n + i), &c.y))
            .collect()
    };
    let metrics = Metrics {
        blend: Quality {
            condition_errors: errors(&pred),
            max_step: max_step(&trajectory.mean, d_y),
        },
        baseline: Quality {
            condition_errors: errors(&base),
            max_step: max_step(&baseline.mean, d_y),
        },
    };
    Ok(Blend {
        trajectory,
        path,
        transitions: Vec::new(),
        baseline,
        baseline_tp,
        metrics,
    })
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// Checks every condition against the model's dimensions and ranges.
pub(crate) fn check_conditions(conditions: &[Observation], d_tp: usize, d_y: usize) -> Result<()> {
    if conditions.is_empty() {
        return Err(Error::NoConditions);
    }
    for (i, c) in conditions.iter().enumerate() {
        let name = || format!("condition {}", i + 1);
        phase(name, c.t)?;
        same_len(
            format!("condition {} task parameters", i + 1),
            d_tp,
            c.tp.len(),
        )?;
        same_len(format!("condition {} values", i + 1), d_y, c.y.len())?;
        finite(|| format!("condition {} task parameters", i + 1), &c.tp)?;
        finite(|| format!("condition {} values", i + 1), &c.y)?;
    }
    Ok(())
}

/// Query times: at least one, each in [0, 1], increasing.
pub(crate) fn check_times(times: &[f64]) -> Result<()> {
    if times.is_empty() {
        return Err(Error::Empty {
            what: "the list of query times",
        });
    }
    for (i, &t) in times.iter().enumerate() {
        phase(|| format!("query time {}", i + 1), t)?;
        if i > 0 && t <= times[i - 1] {
            return Err(Error::InvalidSetting {
                name: "times",
                reason: format!(
                    "query times must increase: time {} ({t}) follows {}",
                    i + 1,
                    times[i - 1]
                ),
            });
        }
    }
    Ok(())
}

/// Indices of the conditions sorted by time; two at the same time are an error.
fn time_order(conditions: &[Observation]) -> Result<Vec<usize>> {
    let mut order: Vec<usize> = (0..conditions.len()).collect();
    order.sort_by(|&a, &b| conditions[a].t.total_cmp(&conditions[b].t));
    for w in order.windows(2) {
        let (a, b) = (w[0], w[1]);
        if conditions[a].t == conditions[b].t {
            return Err(Error::SameTime {
                first: a.min(b) + 1,
                second: a.max(b) + 1,
                t: conditions[a].t,
            });
        }
    }
    Ok(order)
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

/// Evenly spaced phases from 0 to 1 (`steps` of them, at least 2).
///
/// ```
/// assert_eq!(blend::phases(3)?, vec![0.0, 0.5, 1.0]);
/// # Ok::<(), blend::Error>(())
/// ```
pub fn phases(steps: usize) -> Result<Vec<f64>> {
    if steps < 2 {
        return Err(Error::InvalidSetting {
            name: "steps",
            reason: format!("at least 2 phases are needed, got {steps}"),
        });
    }
    Ok((0..steps).map(|i| i as f64 / (steps - 1) as f64).collect())
}

/// Predictions over a grid of task parameters between two skills, all
/// conditioned on one observation (its values and time; its task
/// parameters replaced by each row's): the task-parameter interpolation
/// surface that a heat map over time x task parameter shows.
#[derive(Clone, Debug, PartialEq)]
pub struct Surface {
    /// The mix of each row, from 0 (`tp_from`) to 1 (`tp_to`).
    pub mix: Vec<f64>,
    /// The task parameters of each row.
    pub tp: Vec<Vec<f64>>,
    /// The phases of each column.
    pub t: Vec<f64>,
    /// Means, `rows x columns x d_y`, row-major.
    pub mean: Vec<f64>,
    /// Number of output dimensions.
    pub d_y: usize,
}

impl Surface {
    /// The mean at row `r` (task parameters) and column `c` (phase).
    pub fn mean_at(&self, r: usize, c: usize) -> &[f64] {
        let i = (r * self.t.len() + c) * self.d_y;
        &self.mean[i..i + self.d_y]
    }
}

/// Computes the [`Surface`] of `rows` task-parameter vectors evenly mixed
/// from `tp_from` to `tp_to`, conditioned on `observation`, at `times`. One
/// predictor call.
pub fn tp_surface<P: Predictor + ?Sized>(
    model: &P,
    observation: &Observation,
    tp_from: &[f64],
    tp_to: &[f64],
    rows: usize,
    times: &[f64],
) -> Result<Surface> {
    let (d_tp, d_y) = (model.d_tp(), model.d_y());
    check_conditions(std::slice::from_ref(observation), d_tp, d_y)?;
    same_len("first task parameters", d_tp, tp_from.len())?;
    same_len("second task parameters", d_tp, tp_to.len())?;
    finite(|| "first task parameters".into(), tp_from)?;
    finite(|| "second task parameters".into(), tp_to)?;
    check_times(times)?;
    let mix = phases(rows)?;
    let mut batch = Batch::new(d_tp, d_y);
    let mut tps = Vec::with_capacity(rows);
    for &m in &mix {
        let mut tp = vec![0.0; d_tp];
        lerp_into(tp_from, tp_to, m, &mut tp);
        batch.begin_set();
        batch.observe(observation.t, &tp, &observation.y)?;
        for &t in times {
            batch.query(t, &tp)?;
        }
        tps.push(tp);
    }
    let pred = model.predict(&batch)?;
    Ok(Surface {
        mix,
        tp: tps,
        t: times.to_vec(),
        mean: pred.mean,
        d_y,
    })
}
