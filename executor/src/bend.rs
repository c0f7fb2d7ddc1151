//! Bending a prediction through chosen observations: the Gaussian-kernel
//! interpolant of its misses.

use faer::linalg::solvers::Solve;
use faer::{Mat, Side};

/// Jitter added to the kernel matrix's diagonal; raised tenfold until the
/// matrix factors (observations at nearly one phase with different
/// values are then met in the least-squares sense).
const JITTER: f64 = 1e-9;

fn kernel(length: f64, a: f64, b: f64) -> f64 {
    let d = (a - b) / length;
    (-0.5 * d * d).exp()
}

/// The interpolant, with a squared-exponential kernel of `length` (phase
/// units), of misses at the phases `ts`: several columns at once (the
/// joints of one or more predictions). It is the posterior mean of a
/// Gaussian process on the misses, as `cnmp_core::PassThrough` bends a
/// prediction; here the caller chooses which observations it goes through.
#[derive(Clone, Debug)]
pub(crate) struct Bend {
    length: f64,
    ts: Vec<f64>,
    weights: Mat<f64>,
}

impl Bend {
    /// The interpolant through `misses` (`ts.len()` rows of `cols` values,
    /// row-major) at `ts`.
    pub(crate) fn fit(length: f64, ts: &[f64], misses: &[f64], cols: usize) -> Bend {
        let n = ts.len();
        let rhs = Mat::from_fn(n, cols, |i, c| misses[i * cols + c]);
        let mut jitter = JITTER;
        let weights = loop {
            let gram = Mat::from_fn(n, n, |i, j| {
                kernel(length, ts[i], ts[j]) + if i == j { jitter } else { 0.0 }
            });
            match gram.llt(Side::Lower) {
                Ok(llt) => break llt.solve(&rhs),
                // The kernel matrix is positive definite with any positive
                // jitter; rounding may still need more.
                Err(_) if jitter < 1.0 => jitter *= 10.0,
                Err(_) => break Mat::zeros(n, cols),
            }
        };
        Bend {
            length,
            ts: ts.to_vec(),
            weights,
        }
    }

    /// The interpolant of column `c` at phase `t`.
    pub(crate) fn at(&self, t: f64, c: usize) -> f64 {
        self.ts
            .iter()
            .enumerate()
            .map(|(i, &ti)| self.weights[(i, c)] * kernel(self.length, t, ti))
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn it_meets_its_points_and_fades_between_and_beyond_them() {
        let b = Bend::fit(0.1, &[0.2, 0.6], &[1.0, -2.0, 0.5, 0.0], 2);
        assert!((b.at(0.2, 0) - 1.0).abs() < 1e-6 && (b.at(0.6, 1) - 0.0).abs() < 1e-6);
        assert!((b.at(0.6, 0) - 0.5).abs() < 1e-6 && (b.at(0.2, 1) + 2.0).abs() < 1e-6);
        assert!(b.at(1.0, 0).abs() < 1e-3);
        // Two points at one phase with different values: met in the
        // least-squares sense, no blow-up.
        let b = Bend::fit(0.3, &[0.5, 0.5], &[1.0, 3.0], 1);
        assert!((b.at(0.5, 0) - 2.0).abs() < 1e-6, "{}", b.at(0.5, 0));
    }
}
