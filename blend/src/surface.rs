//! The task-parameter interpolation surface between two skills.

use cnmp_core::{phases, Batch, Observation, Predictor};

use crate::blender::{check_conditions, check_times};
use crate::error::{finite, same_len, Result};
use crate::schedule::lerp_into;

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
