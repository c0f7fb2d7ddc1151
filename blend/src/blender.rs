//! Blending skills through conditions: the conditioning path and its
//! prediction.

use cnmp_core::{AsChecked, Batch, Checked, Observation, PoseDistance, Predictor};

use crate::closest::{closest_pose, Search};
use crate::error::{finite, phase, same_len, Error, Result};
use crate::follow::{lerp_speed, Follow, Grid, Hold, TurnLimit};
use crate::outcome::{Blend, Transition};
use crate::path::{predict_path, Legs, Path};
use crate::schedule::{lerp_into, Schedule, ScheduleKind};
use crate::settings::{BlendConfig, PathKind, Window};

/// Blends skills through conditions with a [`Schedule`].
///
/// See the crate documentation for the method; [`Blender::blend`] runs it
/// for any number of conditions, [`Blender::single_point`] is the
/// single-conditioning-point blend of thesis fig. 4.11.
pub struct Blender<S = ScheduleKind> {
    schedule: S,
    settings: Checked<BlendConfig>,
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
    /// A blender with these settings (checked here, or already:
    /// [`cnmp_core::Checked`]); bad settings are an error here.
    pub fn new(schedule: S, settings: impl AsChecked<BlendConfig>) -> Result<Self> {
        let settings = settings.as_checked()?.into_owned();
        Ok(Blender { schedule, settings })
    }

    /// The schedule.
    pub fn schedule(&self) -> &S {
        &self.schedule
    }

    /// The settings.
    pub fn settings(&self) -> &BlendConfig {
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
        let metric = self.metric(model)?;
        let (transitions, legs) = self.transitions(model, conditions, &order, &metric)?;
        let path = Path {
            conditions,
            order: &order,
            transitions: &transitions,
            legs: &legs,
            schedule: &self.schedule,
            groups: metric.groups(),
        };
        let mut blend = predict_path(
            model,
            self.settings.pass_through,
            conditions,
            times,
            &metric,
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
        let metric = self.metric(model)?;
        predict_path(
            model,
            self.settings.pass_through,
            conditions,
            times,
            &metric,
            |t, obs| {
                obs.t = observation.t;
                obs.y.clone_from(&observation.y);
                obs.tp.resize(d_tp, 0.0);
                let m = self.schedule.mix_clamped(t);
                lerp_into(&observation.tp, tp_to, m, &mut obs.tp);
            },
        )
    }

    /// The pose distance of `model`'s values: its orientation groups with
    /// the `rho` setting or the model's own weight; Euclidean without
    /// groups (or for a predictor that carries no model information).
    pub fn metric<P: Predictor + ?Sized>(&self, model: &P) -> Result<PoseDistance> {
        match model.info() {
            Some(info) if info.value_names.len() == model.d_y() => {
                Ok(info.pose_distance(self.settings.rho)?)
            }
            _ => Ok(PoseDistance::euclidean(model.d_y())),
        }
    }

    /// The transitions between consecutive conditions in time: predicts
    /// every condition's trajectory over the search grid in one call and
    /// runs the closest-point search on each consecutive pair.
    fn transitions<P: Predictor + ?Sized>(
        &self,
        model: &P,
        conditions: &[Observation],
        order: &[usize],
        metric: &PoseDistance,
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
        let mut pred = self.settings.pass_through.predict(model, &batch)?;
        let d_y = model.d_y();
        // Every orientation on the first trajectory's side (q and -q are one
        // rotation), so that mixing two trajectories' quaternions mixes
        // rotations.
        align_signs(&mut pred.mean, d_y, metric.groups());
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
        let turn_limit = turn_limit(model, conditions, order, &grids, metric);
        let turn = (!turn_limit.is_empty()).then_some(TurnLimit {
            metric,
            limit: &turn_limit,
        });
        let mut out = Vec::with_capacity(order.len() - 1);
        let mut legs = Vec::with_capacity(order.len() - 1);
        for k in 0..order.len() - 1 {
            let p = if metric.groups().is_empty() {
                self.settings
                    .search
                    .find(&columns(k), &columns(k + 1), dim, weights.as_deref())?
            } else {
                closest_pose(
                    rows(k),
                    rows(k + 1),
                    metric,
                    self.settings.search,
                    self.settings.weights.as_deref(),
                    with_time.then_some((&grid[..], tw)),
                )?
            };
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
                        let f = Follow::new(a, b, window, &self.schedule, &speed_limit, turn);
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

/// How fast each orientation group of `metric` may turn in a transition
/// (rad per unit phase): the fastest turn training recorded for the
/// conditions' skills ([`cnmp_core::ModelInfo::turn_speeds`]), else the
/// fastest of the conditions' predicted trajectories (`grids`). Empty
/// without orientation groups.
fn turn_limit<P: Predictor + ?Sized>(
    model: &P,
    conditions: &[Observation],
    order: &[usize],
    grids: &[Grid],
    metric: &PoseDistance,
) -> Vec<f64> {
    let groups = metric.groups().len();
    let recorded = model.info().and_then(|info| {
        let mut limit = vec![0.0f64; groups];
        for &c in order {
            let speeds = info.turn_speed_of(&conditions[c].tp)?;
            if speeds.len() != groups {
                return None;
            }
            for (l, s) in limit.iter_mut().zip(speeds) {
                *l = l.max(*s);
            }
        }
        Some(limit)
    });
    recorded.unwrap_or_else(|| {
        (0..groups)
            .map(|g| {
                grids
                    .iter()
                    .map(|grid| grid.turn_speed(metric, g))
                    .fold(0.0, f64::max)
            })
            .collect()
    })
}

/// Flips the quaternion of each orientation group in each row of `rows`
/// (`d` values a row) to the side of the previous row's, the first row to
/// the side of `w >= 0`: sign-continuous trajectories on one hemisphere.
pub(crate) fn align_signs(rows: &mut [f64], d: usize, groups: &[[usize; 4]]) {
    for g in groups {
        let mut last = [0.0, 0.0, 0.0, 1.0];
        for row in rows.chunks_exact_mut(d) {
            let dot: f64 = (0..4).map(|k| row[g[k]] * last[k]).sum();
            if dot < 0.0 {
                for &c in g {
                    row[c] = -row[c];
                }
            }
            last = g.map(|c| row[c]);
        }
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
