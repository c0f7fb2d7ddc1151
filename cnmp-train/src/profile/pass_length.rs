//! The pass-through length a model records: chosen from its training
//! demonstrations by leave-one-demo-out ([`Dataset::pass_through_length`]).

use crate::dataset::Dataset;

/// Shortest candidate length (phase units).
pub const PASS_THROUGH_MIN: f64 = 0.02;

/// Longest candidate length (phase units): a miss at the start then still
/// carries 88 % of itself to the end of the motion. Longer kernels make
/// the interpolant through several observations ill-conditioned.
pub const PASS_THROUGH_MAX: f64 = 2.0;

/// Number of candidate lengths, evenly spaced in log from
/// [`PASS_THROUGH_MIN`] to [`PASS_THROUGH_MAX`] (12 % apart).
pub const PASS_THROUGH_CANDIDATES: usize = 41;

/// Phases at which each held-out demo is compared.
pub const LOO_PHASES: usize = 101;

/// The candidate lengths, shortest first.
pub fn pass_through_candidates() -> Vec<f64> {
    let n = PASS_THROUGH_CANDIDATES;
    let ratio = (PASS_THROUGH_MAX / PASS_THROUGH_MIN).ln();
    (0..n)
        .map(|i| {
            if i + 1 == n {
                PASS_THROUGH_MAX
            } else {
                PASS_THROUGH_MIN * (ratio * i as f64 / (n - 1) as f64).exp()
            }
        })
        .collect()
}

/// The candidate with the least score (the first on a tie) of a non-empty
/// list of `(candidate, score)`: how each leave-one-demo-out choice picks.
pub(crate) fn least(scores: &[(f64, f64)]) -> f64 {
    let mut best = scores[0];
    for &s in &scores[1..] {
        if s.1 < best.1 {
            best = s;
        }
    }
    best.0
}

impl Dataset {
    /// The pass-through kernel length chosen from the training demos by
    /// leave-one-demo-out; `None` when the demos cannot tell. Training
    /// records it in the model ([`cnmp_core::ModelInfo::pass_through`]).
    ///
    /// [`cnmp_core::PassThrough`] adds to a prediction its miss at each
    /// observation times a Gaussian kernel of phase, `exp(-d^2 / (2 l^2))`.
    /// How far a miss should carry is a property of the data: when the
    /// demos of a task differ by a constant offset (the built-in sets), a
    /// miss at the start persists to the end; when they start apart and
    /// meet at a common goal (LASA), it fades. So:
    ///
    /// - Training demos are grouped by task parameters (exactly equal
    ///   vectors); a group of `m >= 2` demos gives `m` folds. Each demo is
    ///   resampled to [`LOO_PHASES`] evenly spaced phases and divided per
    ///   dimension by the training data's standard deviation.
    /// - In the fold of demo `i`, the mean of the other demos of its group
    ///   plays the model that knows nothing of `i`. It misses `i`'s first
    ///   point by `r`, and a pass-through of length `l` bends it by
    ///   `r exp(-t^2 / (2 l^2))`.
    /// - The score of `l` ([`Dataset::pass_through_scores`]) is the squared
    ///   error of the bent mean against demo `i`, summed over phases,
    ///   dimensions and folds; the length returned is the candidate
    ///   ([`pass_through_candidates`]) with the least score, the shortest
    ///   on a tie.
    ///
    /// Conditioning on the first point is the case met most (a robot's
    /// current state); the same length serves any observations. `None`
    /// when no group has two demos, or when every group's demos start at
    /// the same point. The cost is a few operations per phase, dimension,
    /// demo and candidate, and the result is deterministic.
    ///
    /// ```
    /// // updown's demos of a skill differ by a constant offset: a miss at
    /// // the start carries to the end, so the longest candidate wins.
    /// let data = cnmp_train::Dataset::builtin("updown")?;
    /// assert_eq!(data.pass_through_length(), Some(cnmp_train::profile::PASS_THROUGH_MAX));
    /// # Ok::<(), cnmp_train::Error>(())
    /// ```
    pub fn pass_through_length(&self) -> Option<f64> {
        self.pass_through_scores().map(|s| least(&s))
    }

    /// The training demos grouped by task parameters (exactly equal
    /// vectors, in order of first appearance), each resampled to
    /// [`LOO_PHASES`] evenly spaced phases and divided per dimension by the
    /// training data's standard deviation: what the leave-one-demo-out
    /// choices compare.
    pub(crate) fn loo_groups(&self) -> Vec<Vec<Vec<f64>>> {
        let d = self.d_y();
        let scale = self.fit_normaliser().scale;
        // Training demos grouped by task parameters, in order of first
        // appearance, each resampled and normalised.
        let mut groups: Vec<(Vec<f64>, Vec<Vec<f64>>)> = Vec::new();
        for demo in self.training() {
            if demo.len() < 2 || demo.values.len() != demo.len() * d {
                continue;
            }
            let rows: Vec<f64> = (0..LOO_PHASES)
                .flat_map(|i| demo.at(i as f64 / (LOO_PHASES - 1) as f64))
                .enumerate()
                .map(|(j, v)| v / scale[j % d])
                .collect();
            match groups.iter_mut().find(|g| g.0 == demo.tp) {
                Some(g) => g.1.push(rows),
                None => groups.push((demo.tp.clone(), vec![rows])),
            }
        }
        groups.into_iter().map(|g| g.1).collect()
    }

    /// Each candidate length with its leave-one-demo-out score: the summed
    /// squared error (in units of each dimension's standard deviation) of
    /// the mean of the other demos of a task, bent through the held-out
    /// demo's first point by a pass-through of that length, against the
    /// held-out demo. `None` when no task has two training demos with
    /// different first points.
    pub fn pass_through_scores(&self) -> Option<Vec<(f64, f64)>> {
        let d = self.d_y();
        if d == 0 {
            return None;
        }
        let groups = self.loo_groups();
        let kernels: Vec<(f64, Vec<f64>)> = pass_through_candidates()
            .into_iter()
            .map(|l| {
                let k = (0..LOO_PHASES)
                    .map(|i| {
                        let t = i as f64 / (LOO_PHASES - 1) as f64 / l;
                        (-0.5 * t * t).exp()
                    })
                    .collect();
                (l, k)
            })
            .collect();
        let mut scores = vec![0.0; kernels.len()];
        let mut informative = false;
        for demos in groups.iter().filter(|g| g.len() >= 2) {
            let m = demos.len() as f64;
            let total: Vec<f64> = (0..LOO_PHASES * d)
                .map(|j| demos.iter().map(|y| y[j]).sum())
                .collect();
            for y in demos {
                // The residual of the mean of the others, at every phase.
                let resid: Vec<f64> = (0..LOO_PHASES * d)
                    .map(|j| y[j] - (total[j] - y[j]) / (m - 1.0))
                    .collect();
                let start = &resid[..d];
                informative |= start.iter().any(|r| *r != 0.0);
                for (score, (_, k)) in scores.iter_mut().zip(&kernels) {
                    for (i, ki) in k.iter().enumerate() {
                        for (r, s) in resid[i * d..(i + 1) * d].iter().zip(start) {
                            let e = r - s * ki;
                            *score += e * e;
                        }
                    }
                }
            }
        }
        informative.then(|| kernels.iter().map(|(l, _)| *l).zip(scores).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::Demo;

    /// Two 1-D demos whose difference is `gap * profile(t)`.
    fn pair(profile: impl Fn(f64) -> f64) -> Dataset {
        let n = 80;
        let phase: Vec<f64> = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
        let demo = |k: f64| {
            let values = phase.iter().map(|&t| t + k * profile(t)).collect();
            Demo::new(format!("d{k}"), phase.clone(), values)
        };
        Dataset {
            value_names: vec!["y".into()],
            demos: vec![demo(0.0), demo(1.0)],
            ..Dataset::default()
        }
    }

    #[test]
    fn candidates_span_the_range_in_even_ratios() {
        let c = pass_through_candidates();
        assert_eq!(c.len(), PASS_THROUGH_CANDIDATES);
        assert!((c[0] - PASS_THROUGH_MIN).abs() < 1e-15);
        assert_eq!(*c.last().unwrap(), PASS_THROUGH_MAX);
        let r = c[1] / c[0];
        for w in c.windows(2) {
            assert!((w[1] / w[0] - r).abs() < 1e-9);
        }
    }

    #[test]
    fn the_length_follows_how_far_a_start_difference_carries() {
        // A difference that fades as a Gaussian of length 0.3 is matched
        // by the candidate nearest 0.3.
        let l = pair(|t| (-0.5 * (t / 0.3) * (t / 0.3)).exp())
            .pass_through_length()
            .unwrap();
        let nearest = pass_through_candidates()
            .into_iter()
            .min_by(|a, b| {
                (a.ln() - 0.3f64.ln())
                    .abs()
                    .total_cmp(&(b.ln() - 0.3f64.ln()).abs())
            })
            .unwrap();
        assert_eq!(l, nearest);
        // A difference that fades fast gets a short kernel, one that stays
        // the longest.
        let fast = pair(|t| (1.0 - 10.0 * t).max(0.0))
            .pass_through_length()
            .unwrap();
        assert!(fast < 0.1, "{fast}");
        assert_eq!(pair(|_| 1.0).pass_through_length(), Some(PASS_THROUGH_MAX));
    }

    #[test]
    fn no_length_without_two_demos_of_a_task_or_a_start_difference() {
        let mut one = pair(|_| 1.0);
        one.demos.truncate(1);
        assert_eq!(one.pass_through_length(), None);
        // Two demos, but of different tasks.
        let mut two = pair(|_| 1.0);
        two.tp_names = vec!["tp".into()];
        two.demos[0].tp = vec![1.0];
        two.demos[1].tp = vec![2.0];
        assert_eq!(two.pass_through_length(), None);
        // The same start: nothing to learn from.
        assert_eq!(pair(|t| t * (1.0 - t)).pass_through_length(), None);
        // A validation demo is not trained on, and not used here.
        let mut val = pair(|_| 1.0);
        val.demos[1].validation = true;
        assert_eq!(val.pass_through_length(), None);
    }
}
