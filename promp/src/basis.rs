//! Normalised radial basis functions over phase.

/// The normalised Gaussian basis of one value dimension: `n` centres
/// evenly spaced on [0, 1] (as `numpy.linspace(0, 1, n)`), width
/// `h = -1 / (8 n^2 ln overlap)`, activations divided by their sum at each
/// phase.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Basis {
    centers: Vec<f64>,
    h: f64,
}

impl Basis {
    /// `n >= 1` functions; `overlap` in (0, 1).
    pub(crate) fn new(n: usize, overlap: f64) -> Self {
        let h = -1.0 / (8.0 * (n * n) as f64 * overlap.ln());
        Basis {
            centers: linspace01(n),
            h,
        }
    }

    /// Number of functions.
    pub(crate) fn len(&self) -> usize {
        self.centers.len()
    }

    /// The activations at phase `s` (time already divided by the
    /// duration), written into `out` (`len()` of them).
    pub(crate) fn activations_into(&self, s: f64, out: &mut [f64]) {
        for (o, c) in out.iter_mut().zip(&self.centers) {
            let d = s - c;
            *o = (-(d * d) / (2.0 * self.h)).exp();
        }
        let sum: f64 = out.iter().sum();
        for o in out {
            *o /= sum;
        }
    }

    /// The activations at each phase of `phases`, `phases.len() x len()`
    /// row-major.
    pub(crate) fn activations(&self, phases: &[f64]) -> Vec<f64> {
        let n = self.len();
        let mut out = vec![0.0; phases.len() * n];
        for (row, &s) in out.chunks_exact_mut(n).zip(phases) {
            self.activations_into(s, row);
        }
        out
    }
}

/// `n` evenly spaced points from 0 to 1 computed as NumPy's `linspace`
/// does (`k * step`, the last exactly 1).
fn linspace01(n: usize) -> Vec<f64> {
    if n == 1 {
        return vec![0.0];
    }
    let step = 1.0 / (n - 1) as f64;
    let mut c: Vec<f64> = (0..n).map(|k| k as f64 * step).collect();
    c[n - 1] = 1.0;
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn activations_sum_to_one_and_peak_at_their_centre() {
        let b = Basis::new(5, 0.7);
        let mut a = vec![0.0; 5];
        b.activations_into(0.5, &mut a);
        assert!((a.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert_eq!(
            a.iter().cloned().fold(f64::MIN, f64::max),
            a[2],
            "the middle centre is 0.5: {a:?}"
        );
        assert_eq!(linspace01(5), [0.0, 0.25, 0.5, 0.75, 1.0]);
        assert_eq!(Basis::new(1, 0.7).activations(&[0.0, 0.3]), [1.0, 1.0]);
    }
}
