//! An analytic stand-in for a trained model.

use cnmp_core::{Batch, Prediction, Predictor};

/// An analytic [`Predictor`] for tests, examples and benchmarks: each skill's
/// task-parameter vector is its displacement (`d_tp = d_y`).
///
/// Conditioned on `y0` at phase `t0` (the set's first observation), the
/// predicted mean at phase `t` is `c + (t - t0) * tp`, where `c` is `y0`
/// clamped into a box, as a model that cannot extrapolate past its
/// demonstrations would do: from a state outside the box the predicted start
/// jumps back to it. The predicted std is `base + growth * e`, where `e` is
/// how far `y0` lies outside the box (largest excess over the dimensions).
/// A skill can have a box of its own ([`ShiftModel::with_skill_box`]), as
/// skills whose demonstrations start in different places do.
#[derive(Clone, Debug, PartialEq)]
pub struct ShiftModel {
    lower: Vec<f64>,
    upper: Vec<f64>,
    base_std: f64,
    growth: f64,
    skill_boxes: Vec<(Vec<f64>, Vec<f64>, Vec<f64>)>,
}

impl ShiftModel {
    /// A model of `d` dimensions with no box (never jumps) and std 0.01.
    pub fn new(d: usize) -> Self {
        ShiftModel {
            lower: vec![f64::NEG_INFINITY; d],
            upper: vec![f64::INFINITY; d],
            base_std: 0.01,
            growth: 1.0,
            skill_boxes: Vec::new(),
        }
    }

    /// Gives the skill with task parameters `tp` its own box.
    pub fn with_skill_box(mut self, tp: Vec<f64>, lower: Vec<f64>, upper: Vec<f64>) -> Self {
        assert_eq!(tp.len(), self.lower.len(), "skill task-parameter length");
        assert_eq!(lower.len(), self.lower.len(), "box lower bound length");
        assert_eq!(upper.len(), self.upper.len(), "box upper bound length");
        self.skill_boxes.push((tp, lower, upper));
        self
    }

    fn box_of(&self, tp: &[f64]) -> (&[f64], &[f64]) {
        self.skill_boxes
            .iter()
            .find(|(t, _, _)| t.as_slice() == tp)
            .map_or((&self.lower, &self.upper), |(_, l, u)| (l, u))
    }

    /// Sets the box that the conditioned start is clamped into.
    pub fn with_box(mut self, lower: Vec<f64>, upper: Vec<f64>) -> Self {
        assert_eq!(lower.len(), self.lower.len(), "box lower bound length");
        assert_eq!(upper.len(), self.upper.len(), "box upper bound length");
        self.lower = lower;
        self.upper = upper;
        self
    }

    /// Sets the std inside the box and its growth per unit outside.
    pub fn with_std(mut self, base: f64, growth: f64) -> Self {
        self.base_std = base;
        self.growth = growth;
        self
    }

    /// How far `y` lies outside the box of the skill with task parameters
    /// `tp` (0 inside).
    pub fn outside_for(&self, tp: &[f64], y: &[f64]) -> f64 {
        let (lo, hi) = self.box_of(tp);
        y.iter()
            .enumerate()
            .map(|(i, v)| (lo[i] - v).max(v - hi[i]).max(0.0))
            .fold(0.0, f64::max)
    }

    /// `y` clamped into the box of the skill with task parameters `tp`.
    pub fn clamp_for(&self, tp: &[f64], y: &[f64]) -> Vec<f64> {
        let (lo, hi) = self.box_of(tp);
        y.iter()
            .enumerate()
            .map(|(i, v)| v.max(lo[i]).min(hi[i]))
            .collect()
    }

    /// How far `y` lies outside the common box (0 inside).
    pub fn outside(&self, y: &[f64]) -> f64 {
        self.outside_for(&[], y)
    }

    /// `y` clamped into the common box.
    pub fn clamp(&self, y: &[f64]) -> Vec<f64> {
        self.clamp_for(&[], y)
    }
}

impl Predictor for ShiftModel {
    fn d_tp(&self) -> usize {
        self.lower.len()
    }

    fn d_y(&self) -> usize {
        self.lower.len()
    }

    fn predict_into(&self, batch: &Batch, out: &mut Prediction) -> cnmp_core::Result<()> {
        let d = self.d_y();
        batch.check_for(self.d_tp(), d)?;
        out.reset(d, batch);
        for s in 0..batch.n_sets() {
            let obs = batch.observation_range(s);
            let t0 = batch.observation_t(obs.start);
            let y0 = batch.observation_y(obs.start);
            let qs = batch.query_range(s);
            let tp = if qs.is_empty() {
                &[][..]
            } else {
                batch.query_tp(qs.start)
            };
            let c = self.clamp_for(tp, y0);
            let std = self.base_std + self.growth * self.outside_for(tp, y0);
            for q in qs {
                let t = batch.query_t(q);
                let tp = batch.query_tp(q);
                for k in 0..d {
                    out.mean[q * d + k] = c[k] + (t - t0) * tp[k];
                    out.std[q * d + k] = std;
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shifts_and_clamps() {
        let m = ShiftModel::new(1)
            .with_box(vec![-1.0], vec![1.0])
            .with_skill_box(vec![-0.5], vec![0.4], vec![0.6]);
        let mut b = Batch::new(1, 1);
        for (y0, tp) in [(0.3, 0.5), (2.0, 0.5), (1e-7, -0.5)] {
            b.begin_set();
            b.observe(0.0, &[tp], &[y0]).unwrap();
            b.query(0.0, &[tp]).unwrap();
            b.query(1.0, &[tp]).unwrap();
        }
        let p = m.predict(&b).unwrap();
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        assert!(close(p.mean(0)[0], 0.3) && close(p.mean(1)[0], 0.8));
        assert!(close(p.std(0)[0], 0.01));
        assert!(close(p.mean(2)[0], 1.0) && close(p.mean(3)[0], 1.5));
        assert!(close(p.std(2)[0], 1.01));
        // The skill's own box: from ~0 the start jumps to 0.4.
        assert!(close(p.mean(4)[0], 0.4) && close(p.mean(5)[0], -0.1));
        assert!(close(p.std(4)[0], 0.01 + 0.4 - 1e-7));
    }
}
