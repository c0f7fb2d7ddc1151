//! Validation as the thesis does it: condition on the first point of each
//! trajectory, predict all its points, and compare the predicted mean.

use cnmp_core::{Batch, Cnmp, Predictor};
use serde::Serialize;

use crate::dataset::{Dataset, Demo};
use crate::error::Result;
use crate::smoothness::{even_phases, smoothness, spline_resample, Smoothness, SMOOTHNESS_PHASES};

/// Error measures of predicted means against demonstrations, in data
/// units: over the value dimensions outside every orientation group
/// (positions and the like), and for each group the geodesic angle.
#[derive(Clone, Debug, PartialEq, Serialize, Default)]
pub struct Metrics {
    /// Mean squared error.
    pub mse: f64,
    /// Mean absolute error.
    pub mae: f64,
    /// Root of the mean squared error.
    pub rmse: f64,
    /// One entry per orientation group of the model, in its order.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub orientation: Vec<AngleMetrics>,
    /// How smooth the prediction is against the demo
    /// ([`crate::smoothness`]): the predicted mean at
    /// [`SMOOTHNESS_PHASES`] evenly spaced phases over the demo's, against
    /// the demo resampled there by a natural cubic spline, over every value
    /// dimension; for a group, the largest ratios of its demos. `None` for
    /// a demo of one row.
    pub smoothness: Option<Smoothness>,
}

/// The orientation error of one group: the geodesic angle (radians)
/// between predicted and demonstrated orientations.
#[derive(Clone, Debug, PartialEq, Serialize, Default)]
pub struct AngleMetrics {
    /// The group, named by the value name of its `x`.
    pub group: String,
    /// The mean angle.
    pub mean: f64,
    /// The root of the mean squared angle.
    pub rms: f64,
}

impl Metrics {
    /// The error a model is selected by: the MSE of the other dimensions
    /// plus, per group, `rho^2` times the mean squared angle (`rho` the
    /// pose distance weight, value units per radian), so that both are in
    /// squared value units.
    pub fn pose_mse(&self, rho: f64) -> f64 {
        self.mse
            + self
                .orientation
                .iter()
                .map(|a| rho * rho * a.rms * a.rms)
                .sum::<f64>()
    }
}

/// Metrics of the demos sharing one task-parameter vector.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GroupMetrics {
    /// The task parameters as the data writes them (`1` or `[1,0,0]`).
    pub tp: String,
    /// Number of demos in the group.
    pub demos: usize,
    /// Their metrics (per-demo values averaged over the group's demos).
    pub metrics: Metrics,
}

/// The thesis table: metrics by task parameter for the training
/// ("demonstrated") and validation ("interpolated") demos.
#[derive(Clone, Debug, PartialEq, Serialize, Default)]
pub struct EvalReport {
    /// Training demos, by task parameter.
    pub demonstrated: Vec<GroupMetrics>,
    /// Validation demos, by task parameter.
    pub interpolated: Vec<GroupMetrics>,
    /// The model's pose distance weight, with which
    /// [`EvalReport::selection_mse`] weighs orientation errors
    /// ([`Metrics::pose_mse`]; 1 without orientation groups).
    #[serde(skip)]
    pub pose_weight: f64,
}

impl EvalReport {
    /// Mean MSE over the validation groups, or over the training groups
    /// when there is no validation demo.
    pub fn selection_mse(&self) -> f64 {
        let groups = if self.interpolated.is_empty() {
            &self.demonstrated
        } else {
            &self.interpolated
        };
        groups
            .iter()
            .map(|g| g.metrics.pose_mse(self.pose_weight))
            .sum::<f64>()
            / groups.len().max(1) as f64
    }

    /// The table as `cnmp eval --json` prints it:
    /// `{"demonstrated": {"<tp>": {"mse", "mae", "rmse", "smoothness"}}, "interpolated": {...}}`
    /// (`smoothness`: `{"velocity_jump_ratio", "jerk_ratio"}`, the group's
    /// worst demo, or null),
    /// with orientation groups also `"orientation": {"<group>": {"mean", "rms"}}`
    /// (radians) per task parameter.
    pub fn to_json(&self) -> serde_json::Value {
        let groups = |groups: &[GroupMetrics]| {
            let mut m = serde_json::Map::new();
            for g in groups {
                let mut v = serde_json::json!({"mse": g.metrics.mse, "mae": g.metrics.mae, "rmse": g.metrics.rmse, "smoothness": g.metrics.smoothness});
                if !g.metrics.orientation.is_empty() {
                    let mut o = serde_json::Map::new();
                    for a in &g.metrics.orientation {
                        o.insert(
                            a.group.clone(),
                            serde_json::json!({"mean": a.mean, "rms": a.rms}),
                        );
                    }
                    v["orientation"] = serde_json::Value::Object(o);
                }
                m.insert(g.tp.clone(), v);
            }
            serde_json::Value::Object(m)
        };
        serde_json::json!({
            "demonstrated": groups(&self.demonstrated),
            "interpolated": groups(&self.interpolated),
        })
    }

    /// Mean MSE over every group of both kinds.
    pub fn mean_mse(&self) -> f64 {
        let all: Vec<f64> = self
            .demonstrated
            .iter()
            .chain(&self.interpolated)
            .map(|g| g.metrics.mse)
            .collect();
        all.iter().sum::<f64>() / all.len().max(1) as f64
    }
}

/// Formats task parameters as the data writes them: `1` or `[1,0,0]`.
pub fn tp_label(tp: &[f64]) -> String {
    match tp {
        [] => "-".to_string(),
        [x] => format!("{x}"),
        xs => format!(
            "[{}]",
            xs.iter()
                .map(|x| format!("{x}"))
                .collect::<Vec<_>>()
                .join(",")
        ),
    }
}

/// Per-demo metrics: condition on the first point, predict every point
/// (and the smoothness of the prediction, [`Metrics::smoothness`]).
pub fn demo_metrics<'a>(
    model: &Cnmp,
    demos: impl IntoIterator<Item = &'a Demo>,
) -> Result<Vec<Metrics>> {
    demo_errors(model, demos.into_iter().collect(), true)
}

/// [`demo_metrics`], with the smoothness only when `smooth` (validation
/// during training selects by the errors alone).
fn demo_errors(model: &Cnmp, demos: Vec<&Demo>, smooth: bool) -> Result<Vec<Metrics>> {
    let c = model.config();
    let chart = model.chart();
    let d_y = model.d_data();
    let n_groups = chart.groups().len();
    // Predictions go in chunks of at most EVAL_CHUNK queries, so memory
    // does not grow with the data (a chunk is one or more whole demos, or a
    // piece of a long one conditioned on the same first point; data that
    // fits in one chunk is predicted in one batch, as before).
    let mut sums: Vec<(f64, f64)> = vec![(0.0, 0.0); demos.len()];
    // Per demo and group: sum of angles, sum of squared angles.
    let mut angles: Vec<Vec<(f64, f64)>> = vec![vec![(0.0, 0.0); n_groups]; demos.len()];
    let mut batch = Batch::new(c.d_tp, d_y);
    // (demo, first row) of each set in the batch
    let mut sets: Vec<(usize, usize)> = Vec::new();
    let mut queries = 0usize;
    let flush = |batch: &mut Batch,
                 sets: &mut Vec<(usize, usize)>,
                 sums: &mut Vec<(f64, f64)>,
                 angles: &mut Vec<Vec<(f64, f64)>>|
     -> Result<()> {
        if sets.is_empty() {
            return Ok(());
        }
        let pred = model.predict(batch)?;
        for (s, &(k, first)) in sets.iter().enumerate() {
            let d = demos[k];
            let (sq, ab) = &mut sums[k];
            for (i, q) in pred.set_range(s).enumerate() {
                let (p, y) = (pred.mean(q), d.row(first + i));
                for &j in chart.plain() {
                    *sq += (p[j] - y[j]) * (p[j] - y[j]);
                    *ab += (p[j] - y[j]).abs();
                }
                for (g, (a, a2)) in angles[k].iter_mut().enumerate() {
                    let angle = chart.quat(g, p)?.angle(chart.quat(g, y)?);
                    *a += angle;
                    *a2 += angle * angle;
                }
            }
        }
        *batch = Batch::new(c.d_tp, d_y);
        sets.clear();
        Ok(())
    };
    for (k, d) in demos.iter().enumerate() {
        let mut first = 0;
        while first < d.len() {
            if queries >= EVAL_CHUNK {
                flush(&mut batch, &mut sets, &mut sums, &mut angles)?;
                queries = 0;
            }
            let n = (d.len() - first).min(EVAL_CHUNK - queries);
            batch.push_trajectory([(d.phase[0], d.row(0))], &d.tp, &d.phase[first..first + n])?;
            sets.push((k, first));
            first += n;
            queries += n;
        }
    }
    flush(&mut batch, &mut sets, &mut sums, &mut angles)?;
    let smooth = demos
        .iter()
        .map(|d| match smooth {
            true => demo_smoothness(model, d),
            false => Ok(None),
        })
        .collect::<Result<Vec<_>>>()?;
    let names = &model.info().value_names;
    Ok(demos
        .iter()
        .zip(sums)
        .zip(angles)
        .zip(smooth)
        .map(|(((d, (sq, ab)), angles), smoothness)| {
            let n = ((d.len() * chart.plain().len()) as f64).max(1.0);
            let rows = d.len() as f64;
            Metrics {
                mse: sq / n,
                mae: ab / n,
                rmse: (sq / n).sqrt(),
                orientation: angles
                    .iter()
                    .zip(chart.groups())
                    .map(|((a, a2), (cols, _))| AngleMetrics {
                        group: names[cols[0]].clone(),
                        mean: a / rows,
                        rms: (a2 / rows).sqrt(),
                    })
                    .collect(),
                smoothness,
            }
        })
        .collect())
}

/// The smoothness of `model`'s mean conditioned on `demo`'s first row, as
/// [`Metrics::smoothness`] measures it.
fn demo_smoothness(model: &Cnmp, d: &Demo) -> Result<Option<Smoothness>> {
    let (Some(&a), Some(&b)) = (d.phase.first(), d.phase.last()) else {
        return Ok(None);
    };
    if d.len() < 2 || b <= a {
        return Ok(None);
    }
    let d_y = model.d_data();
    let t = even_phases(a, b, SMOOTHNESS_PHASES);
    let mut batch = Batch::new(model.config().d_tp, d_y);
    batch.push_trajectory([(d.phase[0], d.row(0))], &d.tp, &t)?;
    let pred = model.predict(&batch)?;
    let reference = spline_resample(&d.phase, &d.values, d_y, &t);
    Ok(Some(smoothness(&t, &pred.mean, &reference, d_y)))
}

/// Largest number of queries predicted at once by [`demo_metrics`].
pub const EVAL_CHUNK: usize = 16_384;

fn grouped(model: &Cnmp, demos: Vec<&Demo>, smooth: bool) -> Result<Vec<GroupMetrics>> {
    let per_demo = demo_errors(model, demos.clone(), smooth)?;
    let mut groups: Vec<(String, Vec<Metrics>)> = Vec::new();
    for (d, m) in demos.iter().zip(per_demo) {
        let label = tp_label(&d.tp);
        match groups.iter_mut().find(|(l, _)| *l == label) {
            Some((_, v)) => v.push(m),
            None => groups.push((label, vec![m])),
        }
    }
    Ok(groups
        .into_iter()
        .map(|(tp, ms)| {
            let n = ms.len() as f64;
            let mse = ms.iter().map(|m| m.mse).sum::<f64>() / n;
            let mae = ms.iter().map(|m| m.mae).sum::<f64>() / n;
            let orientation = (0..ms[0].orientation.len())
                .map(|g| {
                    let ms2 = ms.iter().map(|m| m.orientation[g].rms.powi(2)).sum::<f64>() / n;
                    AngleMetrics {
                        group: ms[0].orientation[g].group.clone(),
                        mean: ms.iter().map(|m| m.orientation[g].mean).sum::<f64>() / n,
                        rms: ms2.sqrt(),
                    }
                })
                .collect();
            let smoothness = ms
                .iter()
                .filter_map(|m| m.smoothness)
                .reduce(Smoothness::max);
            GroupMetrics {
                tp,
                demos: ms.len(),
                metrics: Metrics {
                    mse,
                    mae,
                    rmse: mse.sqrt(),
                    orientation,
                    smoothness,
                },
            }
        })
        .collect())
}

/// The thesis table for `model` on `dataset`, with the smoothness of each
/// prediction.
pub fn evaluate(model: &Cnmp, dataset: &Dataset) -> Result<EvalReport> {
    evaluate_with(model, dataset, true)
}

/// [`evaluate`] without the smoothness: the errors validation selects by.
pub(crate) fn validation_errors(model: &Cnmp, dataset: &Dataset) -> Result<EvalReport> {
    evaluate_with(model, dataset, false)
}

fn evaluate_with(model: &Cnmp, dataset: &Dataset, smooth: bool) -> Result<EvalReport> {
    // Dimensions are matched by name: a model of (x, y) is not scored on
    // (y, x). A model with the default names `y0, y1, ...` is unnamed and
    // matched by position.
    let names = &model.info().value_names;
    let unnamed = cnmp_core::ModelInfo::unnamed(0, names.len()).value_names;
    if *names != dataset.value_names && *names != unnamed {
        return Err(crate::Error::Dataset(format!(
            "the model's values are [{}], the data's [{}]: they must match by name and order",
            names.join(", "),
            dataset.value_names.join(", ")
        )));
    }
    if model
        .info()
        .orientations
        .iter()
        .map(|g| g.columns)
        .ne(dataset.orientations.iter().copied())
    {
        return Err(crate::Error::Dataset(
            "the model's orientation groups differ from the data's".into(),
        ));
    }
    Ok(EvalReport {
        demonstrated: grouped(model, dataset.training().collect(), smooth)?,
        interpolated: grouped(model, dataset.validation().collect(), smooth)?,
        pose_weight: model.info().pose_weight(),
    })
}
