//! How smooth a predicted trajectory is, against the demonstration it
//! predicts: the largest velocity jump between neighbouring phases and the
//! integrated squared jerk, each as a ratio to the demo's own, the demo
//! resampled to the same phases by a natural cubic spline through its
//! samples (so that resampling adds no kinks of its own).
//!
//! A network of ReLUs predicts a chain of straight segments: its velocity
//! jumps at every kink (the jump does not shrink as the phases get finer)
//! and its jerk is a spike there. A robot following it gets a step in
//! velocity at every kink.

use serde::{Deserialize, Serialize};

/// Smoothness measures of one trajectory on phases `t` (increasing),
/// Euclidean over the value dimensions, in data units per unit phase.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Default)]
pub struct Roughness {
    /// The largest `|v_{i+1} - v_i|`, `v_i` the velocity between phases `i`
    /// and `i + 1` (units per unit phase).
    pub velocity_jump: f64,
    /// The integral over the phase of the squared jerk (third derivative,
    /// from third divided differences; units^2 per unit phase^5).
    pub jerk: f64,
}

/// The smoothness of a prediction as ratios to its demo's [`Roughness`]
/// (1: as smooth as the demo; a piecewise-linear prediction is tens of
/// times rougher).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct Smoothness {
    /// The prediction's largest velocity jump over the demo's.
    pub velocity_jump_ratio: f64,
    /// The prediction's integrated squared jerk over the demo's.
    pub jerk_ratio: f64,
}

impl Smoothness {
    /// The larger of each ratio (for the worst over several predictions).
    pub fn max(self, other: Smoothness) -> Smoothness {
        Smoothness {
            velocity_jump_ratio: self.velocity_jump_ratio.max(other.velocity_jump_ratio),
            jerk_ratio: self.jerk_ratio.max(other.jerk_ratio),
        }
    }
}

/// Phases at which [`crate::evaluate`] measures each prediction's
/// smoothness (evenly spaced over the demo's phases).
pub const SMOOTHNESS_PHASES: usize = 1000;

/// The [`Roughness`] of `values` (`t.len() x d_y`, row-major) on phases `t`.
/// Fewer than three phases have no velocity jump, fewer than four no jerk.
pub fn roughness(t: &[f64], values: &[f64], d_y: usize) -> Roughness {
    let n = t.len();
    let row = |i: usize| &values[i * d_y..(i + 1) * d_y];
    // First divided differences (velocities between neighbours).
    let vel: Vec<f64> = (0..n.saturating_sub(1))
        .flat_map(|i| {
            let h = t[i + 1] - t[i];
            row(i + 1).iter().zip(row(i)).map(move |(b, a)| (b - a) / h)
        })
        .collect();
    let v = |i: usize| &vel[i * d_y..(i + 1) * d_y];
    let mut velocity_jump = 0.0f64;
    for i in 0..n.saturating_sub(2) {
        let d: f64 = v(i + 1)
            .iter()
            .zip(v(i))
            .map(|(b, a)| (b - a) * (b - a))
            .sum();
        velocity_jump = velocity_jump.max(d.sqrt());
    }
    // Second, then third divided differences; jerk = 6 f[t_i..t_{i+3}].
    let acc: Vec<f64> = (0..n.saturating_sub(2))
        .flat_map(|i| {
            let h = t[i + 2] - t[i];
            v(i + 1)
                .iter()
                .zip(v(i))
                .map(move |(b, a)| (b - a) / h)
                .collect::<Vec<_>>()
        })
        .collect();
    let (mut jerk, mut covered) = (0.0, 0.0);
    for i in 0..n.saturating_sub(3) {
        let h = t[i + 3] - t[i];
        let sq: f64 = (0..d_y)
            .map(|k| {
                let j = 6.0 * (acc[(i + 1) * d_y + k] - acc[i * d_y + k]) / h;
                j * j
            })
            .sum();
        // Each third difference stands for its span; the weighted mean
        // times the phases' range is the integral.
        jerk += sq * h;
        covered += h;
    }
    if covered > 0.0 {
        jerk *= (t[n - 1] - t[0]) / covered;
    }
    Roughness {
        velocity_jump,
        jerk,
    }
}

/// `prediction`'s [`Roughness`] as ratios to `demo`'s. `scale` is the
/// demo's extent (the Euclidean norm of its per-dimension ranges) and
/// `span` its phase range: a demo smoother than a straight line to within
/// 1e-9 of its extent (a line, a constant) counts as that much, so that
/// the ratios stay finite.
pub fn ratio(prediction: Roughness, demo: Roughness, scale: f64, span: f64) -> Smoothness {
    let tiny = 1e-9 * scale.max(f64::MIN_POSITIVE);
    let span = span.max(f64::MIN_POSITIVE);
    Smoothness {
        velocity_jump_ratio: prediction.velocity_jump / demo.velocity_jump.max(tiny / span),
        jerk_ratio: prediction.jerk / demo.jerk.max(tiny * tiny / span.powi(5)),
    }
}

/// The Euclidean norm of the per-dimension ranges of `values` (`n x d_y`).
pub fn extent(values: &[f64], d_y: usize) -> f64 {
    (0..d_y)
        .map(|k| {
            let col = values.iter().skip(k).step_by(d_y.max(1));
            let (lo, hi) = col.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            });
            if hi >= lo {
                (hi - lo) * (hi - lo)
            } else {
                0.0
            }
        })
        .sum::<f64>()
        .sqrt()
}

/// The smoothness of `prediction` against `demo`, both on phases `t`
/// (`demo` already resampled there, by [`spline_resample`]).
pub fn smoothness(t: &[f64], prediction: &[f64], demo: &[f64], d_y: usize) -> Smoothness {
    let span = match (t.first(), t.last()) {
        (Some(a), Some(b)) => b - a,
        _ => 0.0,
    };
    ratio(
        roughness(t, prediction, d_y),
        roughness(t, demo, d_y),
        extent(demo, d_y),
        span,
    )
}

/// The natural cubic spline through `(phase[i], values[i])` (`phase`
/// strictly increasing, `values` `phase.len() x d_y` row-major) evaluated
/// at `at`, `at.len() x d_y` row-major; phases outside the samples take
/// the spline's end segments. One or two samples give the constant or the
/// line through them.
pub fn spline_resample(phase: &[f64], values: &[f64], d_y: usize, at: &[f64]) -> Vec<f64> {
    let n = phase.len();
    let mut out = vec![0.0; at.len() * d_y];
    if n == 0 {
        return out;
    }
    if n == 1 {
        for (i, _) in at.iter().enumerate() {
            out[i * d_y..(i + 1) * d_y].copy_from_slice(&values[..d_y]);
        }
        return out;
    }
    let h: Vec<f64> = phase.windows(2).map(|w| w[1] - w[0]).collect();
    for k in 0..d_y {
        let y = |i: usize| values[i * d_y + k];
        // Second derivatives m (natural: m_0 = m_{n-1} = 0) by the Thomas
        // algorithm on the tridiagonal system of the inner knots.
        let mut m = vec![0.0; n];
        if n > 2 {
            let inner = n - 2;
            let mut c = vec![0.0; inner];
            let mut d = vec![0.0; inner];
            for j in 0..inner {
                let i = j + 1;
                let (a, b, cc) = (h[i - 1], 2.0 * (h[i - 1] + h[i]), h[i]);
                let rhs = 6.0 * ((y(i + 1) - y(i)) / h[i] - (y(i) - y(i - 1)) / h[i - 1]);
                if j == 0 {
                    c[j] = cc / b;
                    d[j] = rhs / b;
                } else {
                    let den = b - a * c[j - 1];
                    c[j] = cc / den;
                    d[j] = (rhs - a * d[j - 1]) / den;
                }
            }
            for j in (0..inner).rev() {
                m[j + 1] = d[j] - if j + 1 < inner { c[j] * m[j + 2] } else { 0.0 };
            }
        }
        let mut seg = 0;
        for (q, &x) in at.iter().enumerate() {
            // Segments in order for increasing `at`; a search otherwise.
            if !(seg < n - 1 && x >= phase[seg] && (x < phase[seg + 1] || seg == n - 2)) {
                seg = phase[1..n - 1].partition_point(|&p| p <= x);
            }
            let (i, hi) = (seg, h[seg]);
            let (a, b) = ((phase[i + 1] - x) / hi, (x - phase[i]) / hi);
            out[q * d_y + k] = a * y(i)
                + b * y(i + 1)
                + ((a * a * a - a) * m[i] + (b * b * b - b) * m[i + 1]) * hi * hi / 6.0;
        }
    }
    out
}

/// `n` evenly spaced phases from `a` to `b` (both included).
pub fn even_phases(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| {
            if i + 1 == n {
                b
            } else {
                a + (b - a) * (i as f64 / (n - 1).max(1) as f64)
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cubic_spline_reproduces_its_knots_and_cubics_inside() {
        let t: Vec<f64> = (0..30).map(|i| (i as f64 / 29.0).powf(1.3)).collect();
        let y: Vec<f64> = t.iter().flat_map(|&x| [x.sin(), 2.0 * x - 1.0]).collect();
        let back = spline_resample(&t, &y, 2, &t);
        for (a, b) in back.iter().zip(&y) {
            assert!((a - b).abs() < 1e-14, "{a} vs {b}");
        }
        // A line is reproduced everywhere; the sine closely inside.
        let at = even_phases(0.0, 1.0, 101);
        let r = spline_resample(&t, &y, 2, &at);
        for (i, &x) in at.iter().enumerate() {
            assert!((r[2 * i + 1] - (2.0 * x - 1.0)).abs() < 1e-13);
            assert!((r[2 * i] - x.sin()).abs() < 1e-4, "{x}");
        }
    }

    #[test]
    fn jerk_and_velocity_jumps_of_known_curves() {
        let t = even_phases(0.0, 1.0, 2001);
        // x = t^3 / 6 has jerk 1 everywhere: integral 1.
        let cubic: Vec<f64> = t.iter().map(|x| x * x * x / 6.0).collect();
        let r = roughness(&t, &cubic, 1);
        assert!((r.jerk - 1.0).abs() < 1e-6, "{}", r.jerk);
        // Its acceleration is t, the velocity jump between neighbours h * t.
        assert!((r.velocity_jump - 1.0 / 2000.0).abs() < 1e-6);
        // A kink: velocity 0 then 1, a jump of 1 whatever the grid.
        let kink: Vec<f64> = t.iter().map(|&x| (x - 0.5).max(0.0)).collect();
        let k = roughness(&t, &kink, 1);
        assert!((k.velocity_jump - 1.0).abs() < 1e-9 * 2000.0);
        let ratios = smoothness(&t, &kink, &cubic, 1);
        assert!(ratios.velocity_jump_ratio > 1000.0 && ratios.jerk_ratio > 1e6);
        // A line against itself: finite ratios of 0/tiny.
        let line: Vec<f64> = t.iter().flat_map(|&x| [x, -x]).collect();
        let s = smoothness(&t, &line, &line, 2);
        assert!(s.velocity_jump_ratio.is_finite() && s.jerk_ratio.is_finite());
        assert!(s.velocity_jump_ratio < 1e-3, "{s:?}");
    }
}
