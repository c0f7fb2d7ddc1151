//! The stitched trajectory of a sequence of skills.

use crate::goal::max_abs;

/// A whole trajectory over a sequence of skills: skill `i` covers the time
/// `[i, i + 1]` (its phase shifted by `i`), so the junctions lie at
/// `1, 2, ...`. Both ends of every segment are rows, so a junction has two
/// rows with the same time: the previous skill's end and the next one's start.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trajectory {
    /// Number of state dimensions.
    pub d_y: usize,
    /// Time of each row over the whole plan.
    pub t: Vec<f64>,
    /// Index of the skill of each row.
    pub skill: Vec<usize>,
    /// Means, `rows x d_y`, row-major.
    pub mean: Vec<f64>,
    /// Standard deviations, same layout.
    pub std: Vec<f64>,
    /// Times of the junctions between consecutive skills.
    pub junctions: Vec<f64>,
}

impl Trajectory {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether there is no row (an empty plan).
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Mean of row `i`.
    pub fn mean(&self, i: usize) -> &[f64] {
        &self.mean[i * self.d_y..(i + 1) * self.d_y]
    }

    /// Standard deviation of row `i`.
    pub fn std(&self, i: usize) -> &[f64] {
        &self.std[i * self.d_y..(i + 1) * self.d_y]
    }

    /// Largest absolute difference between consecutive rows, over the
    /// dimensions (the quantity the `sequence` pruner bounds).
    pub fn max_step(&self) -> f64 {
        (1..self.len())
            .map(|i| max_abs(self.mean(i), self.mean(i - 1)))
            .fold(0.0, f64::max)
    }

    /// For each junction, the largest absolute difference between the
    /// previous skill's end and the next skill's start.
    pub fn junction_jumps(&self) -> Vec<f64> {
        (1..self.len())
            .filter(|&i| self.t[i] == self.t[i - 1])
            .map(|i| max_abs(self.mean(i), self.mean(i - 1)))
            .collect()
    }

    pub(crate) fn push_row(&mut self, t: f64, skill: usize, mean: &[f64], std: &[f64]) {
        self.t.push(t);
        self.skill.push(skill);
        self.mean.extend_from_slice(mean);
        self.std.extend_from_slice(std);
    }
}
