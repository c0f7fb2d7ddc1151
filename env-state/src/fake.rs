//! An analytic stand-in for a model trained on symbolic transitions.

use cnmp_core::{Batch, Prediction, Predictor, Skill};

/// An analytic [`Predictor`] of skills that each take the state from one
/// point to another, as a model trained on such demos would predict them.
///
/// Skill `k` (one-hot task parameters, read by their largest entry) goes from
/// `from[k]` to `to[k]` along a smooth profile (rest, smoothstep, rest).
/// Conditioned on `y0` at t = 0, the prediction follows the demos shifted by
/// `y0 - from[k]`, clamped per dimension to `±spread` (the offsets the demos
/// showed): from a state the skill was never shown, the predicted start
/// jumps back to where its demos start.
#[derive(Clone, Debug, PartialEq)]
pub struct TransitionModel {
    from: Vec<Vec<f64>>,
    to: Vec<Vec<f64>>,
    names: Vec<String>,
    spread: f64,
    std: f64,
}

impl TransitionModel {
    /// One skill per `(name, from, to)`; all states of the same length.
    ///
    /// # Panics
    /// When the table is empty or the states differ in length.
    pub fn new<const D: usize>(table: &[(&str, [f64; D], [f64; D])]) -> Self {
        assert!(!table.is_empty(), "a transition model needs a skill");
        TransitionModel {
            from: table.iter().map(|(_, f, _)| f.to_vec()).collect(),
            to: table.iter().map(|(_, _, t)| t.to_vec()).collect(),
            names: table.iter().map(|(n, _, _)| (*n).to_string()).collect(),
            spread: 0.05,
            std: 0.01,
        }
    }

    /// Sets how far a start may be shifted from the demos' (default 0.05).
    pub fn with_spread(mut self, spread: f64) -> Self {
        self.spread = spread;
        self
    }

    /// The skills, with one-hot task parameters.
    pub fn skills(&self) -> Vec<Skill> {
        let n = self.names.len();
        self.names
            .iter()
            .enumerate()
            .map(|(k, name)| {
                let mut tp = vec![0.0; n];
                tp[k] = 1.0;
                Skill {
                    name: name.clone(),
                    tp,
                }
            })
            .collect()
    }
}

fn profile(t: f64) -> f64 {
    let u = ((t - 0.15) / 0.7).clamp(0.0, 1.0);
    u * u * (3.0 - 2.0 * u)
}

impl Predictor for TransitionModel {
    fn d_tp(&self) -> usize {
        self.names.len()
    }

    fn d_y(&self) -> usize {
        self.from[0].len()
    }

    fn predict_into(&self, batch: &Batch, out: &mut Prediction) -> cnmp_core::Result<()> {
        let d = self.d_y();
        batch.check_for(self.d_tp(), d)?;
        out.reset(d, batch);
        for s in 0..batch.n_sets() {
            let y0 = batch.observation_y(batch.observation_range(s).start);
            for q in batch.query_range(s) {
                let tp = batch.query_tp(q);
                let k = (0..tp.len())
                    .max_by(|a, b| tp[*a].total_cmp(&tp[*b]))
                    .unwrap_or(0);
                let p = profile(batch.query_t(q));
                for (i, y) in y0.iter().enumerate() {
                    let (f, e) = (self.from[k][i], self.to[k][i]);
                    let shift = (y - f).clamp(-self.spread, self.spread);
                    out.mean[q * d + i] = f + shift + p * (e - f);
                    out.std[q * d + i] = self.std;
                }
            }
        }
        Ok(())
    }
}
