//! The conditioning path of a blend through many conditions, and its
//! prediction.

use cnmp_core::{Batch, Observation, PassThroughSetting, PoseDistance, Prediction, Predictor};

use crate::error::Result;
use crate::follow::{Follow, Grid, Hold};
use crate::outcome::{Blend, Transition};
use crate::schedule::{lerp, lerp_into, Schedule};
use crate::trajectory::{max_step, Metrics, Quality, Trajectory};

/// What the path needs besides the [`Transition`]s: the conditions'
/// trajectories on the search grid (in time order), the integrated
/// [`PathKind::Follow`] path of each transition, and the held paths before
/// the first condition and after the last, if any.
#[derive(Default)]
pub(crate) struct Legs {
    pub(crate) grids: Vec<Grid>,
    pub(crate) follow: Vec<Option<Follow>>,
    pub(crate) before: Option<Hold>,
    pub(crate) after: Option<Hold>,
}

/// The conditioning path of many conditions.
pub(crate) struct Path<'a, S> {
    pub(crate) conditions: &'a [Observation],
    pub(crate) order: &'a [usize],
    pub(crate) transitions: &'a [Transition],
    pub(crate) legs: &'a Legs,
    pub(crate) schedule: &'a S,
    /// The orientation groups of the values: each mixed quaternion is
    /// normalised back to a unit one.
    pub(crate) groups: &'a [[usize; 4]],
}

impl<S: Schedule> Path<'_, S> {
    /// Writes the observation used at phase `t` into `obs`.
    pub(crate) fn at(&self, t: f64, obs: &mut Observation) {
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
        normalise_groups(&mut obs.y, self.groups);
    }
}

/// Each orientation group of `y` scaled to a unit quaternion (a mix of
/// two unit quaternions on one side is never zero).
fn normalise_groups(y: &mut [f64], groups: &[[usize; 4]]) {
    for g in groups {
        let n = g.iter().map(|&c| y[c] * y[c]).sum::<f64>().sqrt();
        if n > 0.0 {
            for &c in g {
                y[c] /= n;
            }
        }
    }
}

/// Predicts along a conditioning path: one call for a set per query time
/// and per condition time (each its own observation, through the pass
/// through if any), one for the baseline set (all conditions, queried at
/// the query and condition times, the plain model).
pub(crate) fn predict_path<P: Predictor + ?Sized>(
    model: &P,
    pass_through: PassThroughSetting,
    conditions: &[Observation],
    times: &[f64],
    metric: &PoseDistance,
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
    let pred = pass_through.predict(model, &batch)?;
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
            .map(|(i, c)| metric.distance(p.mean(n + i), &c.y))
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
