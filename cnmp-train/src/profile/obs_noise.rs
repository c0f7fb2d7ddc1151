//! The observation noise a training run adds when told to choose it:
//! chosen from the training demonstrations by leave-one-demo-out
//! ([`Dataset::obs_noise_choice`]).

use super::pass_length::least;
use crate::dataset::Dataset;

/// The largest fixed observation noise, as a fraction of each dimension's
/// standard deviation: noise ten times the data's spread leaves nothing to
/// learn, and larger values overflow the loss.
pub const MAX_OBS_NOISE: f64 = 10.0;

/// The candidate noise levels (fractions of each dimension's standard
/// deviation): 0 and 24 levels evenly spaced in log from 0.01 to 1.
pub fn obs_noise_candidates() -> Vec<f64> {
    std::iter::once(0.0)
        .chain((0..24).map(|i| 0.01 * (100f64.ln() * i as f64 / 23.0).exp()))
        .collect()
}

impl Dataset {
    /// The observation noise (a fraction of each value dimension's
    /// standard deviation, see [`crate::TrainConfig::obs_noise`]) that the
    /// training demos call for, chosen by leave-one-demo-out; `None` when
    /// no task has three training demos.
    ///
    /// Six human demonstrations say little about how a motion changes with
    /// its start: trusting a start point exactly extrapolates the demos'
    /// variation too far, and a model trained on noisy observations learns
    /// to shrink towards the mean, as a Gaussian conditioned on a noisy
    /// observation does. How far to shrink is a property of the data: when
    /// the demos of a task are determined by their start (the built-in
    /// sets) the answer is not at all. So, per task with `m >= 3` training
    /// demos (grouped and resampled as for
    /// [`Dataset::pass_through_length`], in units of each dimension's
    /// standard deviation), demo `i` is predicted from the other `m - 1`
    /// by the Gaussian with their mean and sample covariance, conditioned
    /// on `i`'s first point observed with noise of standard deviation `f`:
    /// `mean + C[:, 0] (C[0, 0] + f^2 I)^-1 (y_i(0) - mean(0))`. The level
    /// with the least squared error over phases, dimensions and folds
    /// ([`obs_noise_candidates`], the smallest on a tie) is returned.
    ///
    /// ```
    /// // updown's demos of a skill differ by a constant offset: the start
    /// // tells the whole motion, so no noise is chosen.
    /// let data = cnmp_train::Dataset::builtin("updown")?;
    /// assert_eq!(data.obs_noise_choice(), Some(0.0));
    /// # Ok::<(), cnmp_train::Error>(())
    /// ```
    pub fn obs_noise_choice(&self) -> Option<f64> {
        self.obs_noise_scores().map(|s| least(&s))
    }

    /// Each candidate noise level with its leave-one-demo-out score
    /// ([`Dataset::obs_noise_choice`]); `None` when no task has three
    /// training demos.
    pub fn obs_noise_scores(&self) -> Option<Vec<(f64, f64)>> {
        let d = self.d_y();
        let groups = self.loo_groups();
        let candidates = obs_noise_candidates();
        let mut scores = vec![0.0; candidates.len()];
        let mut any = false;
        for demos in groups.iter().filter(|g| g.len() >= 3) {
            any = true;
            let len = demos[0].len();
            let m = demos.len() as f64;
            // Sums over the whole task, from which each fold takes out its
            // held-out demo: sum of y and of y y(0)^T.
            let mut sum = vec![0.0; len];
            let mut cross = vec![0.0; len * d];
            for y in demos {
                for j in 0..len {
                    sum[j] += y[j];
                    for k in 0..d {
                        cross[j * d + k] += y[j] * y[k];
                    }
                }
            }
            for held in demos {
                let n = m - 1.0;
                let mean: Vec<f64> = (0..len).map(|j| (sum[j] - held[j]) / n).collect();
                // C[:, 0] of the others: covariance of every value with
                // the first row's.
                let c0: Vec<f64> = (0..len * d)
                    .map(|jk| {
                        let (j, k) = (jk / d, jk % d);
                        let s = cross[jk] - held[j] * held[k];
                        (s - n * mean[j] * mean[k]) / (n - 1.0)
                    })
                    .collect();
                let innov: Vec<f64> = (0..d).map(|k| held[k] - mean[k]).collect();
                // A jitter of 1e-9 of the mean start variance keeps a start
                // dimension that no other demo varies from breaking the
                // solve (it then explains nothing).
                let jitter = 1e-9 * (0..d).map(|q| c0[q * d + q]).sum::<f64>() / d as f64;
                for (score, &f) in scores.iter_mut().zip(&candidates) {
                    let mut k = c0[..d * d].to_vec();
                    for q in 0..d {
                        k[q * d + q] += f * f + jitter;
                    }
                    let a = solve_spd(&mut k, &innov, d).unwrap_or_else(|| vec![0.0; d]);
                    for j in 0..len {
                        let row = &c0[j * d..(j + 1) * d];
                        let pred = mean[j] + row.iter().zip(&a).map(|(c, x)| c * x).sum::<f64>();
                        let e = held[j] - pred;
                        *score += e * e;
                    }
                }
            }
        }
        any.then(|| candidates.into_iter().zip(scores).collect())
    }

    /// For datasets whose tasks have two training demos at most, where
    /// [`Dataset::obs_noise_choice`] cannot tell: how much of the
    /// difference between the two demos of a task their starts do *not*
    /// explain, `sum |(a - b) - (a(0) - b(0))|^2 / sum |a - b|^2` over the
    /// phases, dimensions and two-demo tasks (grouped, resampled and
    /// normalised as for [`Dataset::pass_through_length`]). 0 when the
    /// demos differ by a constant offset (the start tells the whole
    /// motion, as in the built-in `three-skills`); around 1 or more when
    /// the offset fades or changes (human demos: pairs of LASA demos score
    /// 0.30 to 3.9). `None` when no task has exactly two training demos,
    /// or a task with three or more exists, or the demos do not differ.
    pub fn start_unexplained(&self) -> Option<f64> {
        let d = self.d_y();
        let groups = self.loo_groups();
        if groups.iter().any(|g| g.len() >= 3) {
            return None;
        }
        let (mut unexplained, mut total) = (0.0, 0.0);
        for pair in groups.iter().filter(|g| g.len() == 2) {
            let (a, b) = (&pair[0], &pair[1]);
            for j in 0..a.len().min(b.len()) {
                let diff = a[j] - b[j];
                let rest = diff - (a[j % d] - b[j % d]);
                unexplained += rest * rest;
                total += diff * diff;
            }
        }
        (total > 0.0 && unexplained.is_finite()).then(|| unexplained / total)
    }
}

/// Solves `k x = b` for a symmetric positive semi-definite `d x d` matrix
/// (overwritten by its Cholesky factor); `None` when it is singular.
fn solve_spd(k: &mut [f64], b: &[f64], d: usize) -> Option<Vec<f64>> {
    let tr: f64 = (0..d).map(|i| k[i * d + i]).sum();
    for j in 0..d {
        let mut s = k[j * d + j];
        for p in 0..j {
            s -= k[j * d + p] * k[j * d + p];
        }
        if !(s > 1e-15 * tr && s.is_finite()) {
            return None;
        }
        let l = s.sqrt();
        k[j * d + j] = l;
        for i in j + 1..d {
            let mut s = k[i * d + j];
            for p in 0..j {
                s -= k[i * d + p] * k[j * d + p];
            }
            k[i * d + j] = s / l;
        }
    }
    let mut x = b.to_vec();
    for i in 0..d {
        for p in 0..i {
            x[i] -= k[i * d + p] * x[p];
        }
        x[i] /= k[i * d + i];
    }
    for i in (0..d).rev() {
        for p in i + 1..d {
            x[i] -= k[p * d + i] * x[p];
        }
        x[i] /= k[i * d + i];
    }
    Some(x)
}

/// The level [`ObsNoise::Auto`] picks when the demos call for any noise
/// at all, as a fraction of each dimension's standard deviation (chosen on
/// LASA shapes with `cnmp-bench`; docs/RESULTS.md).
pub const AUTO_OBS_NOISE: f64 = 0.2;

/// The level [`ObsNoise::Auto`] picks for a dataset of two demos per task
/// whose starts do not explain their difference
/// ([`Dataset::start_unexplained`] above [`START_EXPLAINS`]): with two
/// demos a start far from both says little about the motion, and the
/// model then learns to keep close to the mean demo while the
/// pass-through carries it through the start (chosen by leave-shapes-out
/// on the few-demos benchmark of `cnmp-bench`, each half of the LASA
/// shapes choosing for the other; docs/RESULTS.md).
pub const FEW_DEMOS_OBS_NOISE: f64 = 4.0;

/// The largest [`Dataset::start_unexplained`] at which two demos per task
/// are taken as determined by their start (no noise).
pub const START_EXPLAINS: f64 = 0.1;

/// How much Gaussian noise training adds to every observation value (never
/// to targets), as a fraction of each value dimension's standard deviation
/// over the training demos.
///
/// Written `auto` or a number (`0` for none) in flags, checkpoints and
/// model files.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum ObsNoise {
    /// [`AUTO_OBS_NOISE`] when the training demos' leave-one-demo-out test
    /// finds that their start points are better trusted with noise
    /// ([`Dataset::obs_noise_choice`] above 0), else none: demos that a
    /// start point determines (the built-in sets) are learned exactly,
    /// human demos (LASA) are not over-extrapolated from their start.
    /// With two demos per task (no leave-one-out possible):
    /// [`FEW_DEMOS_OBS_NOISE`] when their starts do not explain their
    /// difference ([`Dataset::start_unexplained`] above
    /// [`START_EXPLAINS`]), else none; one demo per task: none.
    #[default]
    Auto,
    /// This fraction.
    Fixed(f64),
}

impl ObsNoise {
    /// No noise (the setting of checkpoints written before `auto`).
    pub fn none() -> Self {
        ObsNoise::Fixed(0.0)
    }

    /// The fraction used when training on `data`.
    pub fn resolve(&self, data: &Dataset) -> f64 {
        match *self {
            ObsNoise::Fixed(f) => f,
            ObsNoise::Auto => match data.obs_noise_choice() {
                Some(f) if f > 0.0 => AUTO_OBS_NOISE,
                Some(_) => 0.0,
                None => match data.start_unexplained() {
                    Some(r) if r > START_EXPLAINS => FEW_DEMOS_OBS_NOISE,
                    _ => 0.0,
                },
            },
        }
    }

    /// Checks the setting.
    pub(crate) fn check(&self) -> Result<(), String> {
        match *self {
            ObsNoise::Fixed(f) if !(0.0..=MAX_OBS_NOISE).contains(&f) => Err(format!(
                "must be `auto` or a fraction in [0, {MAX_OBS_NOISE}] of each dimension's std, got {}",
                cnmp_core::short_number(f)
            )),
            _ => Ok(()),
        }
    }
}

impl std::fmt::Display for ObsNoise {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ObsNoise::Auto => write!(f, "auto"),
            ObsNoise::Fixed(v) => write!(f, "{v}"),
        }
    }
}

impl std::str::FromStr for ObsNoise {
    type Err = crate::Error;

    /// Parses `auto` or a fraction >= 0; the error names the setting
    /// `obs_noise`.
    fn from_str(s: &str) -> crate::Result<Self> {
        let bad = |reason| crate::Error::InvalidSetting {
            name: "obs_noise",
            reason,
        };
        let v = if s == "auto" {
            ObsNoise::Auto
        } else {
            ObsNoise::Fixed(
                s.parse()
                    .map_err(|_| bad(format!("`{s}` is not `auto` or a number")))?,
            )
        };
        v.check().map_err(|e| bad(format!("`{s}`: {e}")))?;
        Ok(v)
    }
}

impl serde::Serialize for ObsNoise {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match *self {
            ObsNoise::Auto => s.serialize_str("auto"),
            ObsNoise::Fixed(v) => s.serialize_f64(v),
        }
    }
}

impl<'de> serde::Deserialize<'de> for ObsNoise {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(serde::Deserialize)]
        #[serde(untagged)]
        enum Raw {
            Number(f64),
            Text(String),
        }
        match Raw::deserialize(d)? {
            Raw::Number(v) => Ok(ObsNoise::Fixed(v)),
            Raw::Text(t) if t == "auto" => Ok(ObsNoise::Auto),
            Raw::Text(t) => Err(serde::de::Error::custom(format!(
                "obs_noise `{t}` is not `auto` or a number"
            ))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::Demo;

    /// Demos of one task: `start + shape(t) + wobble_i(t)` on 50 rows.
    /// With `wobble` 0 the start tells the whole demo (an offset that
    /// carries to the end); otherwise each demo also wanders on its own,
    /// independent of where it starts.
    fn demos(wobble: f64) -> Dataset {
        let starts = [0.0, 0.4, -0.3, 0.9, -0.7, 0.2];
        let demos = starts
            .iter()
            .enumerate()
            .map(|(i, &s)| {
                let phase: Vec<f64> = (0..50).map(|r| r as f64 / 49.0).collect();
                let values = phase
                    .iter()
                    .map(|&t| {
                        let own = wobble * ((i as f64 * 1.7 + 0.3) * (3.0 * t).sin());
                        s + (2.0 * t).sin() + own * t
                    })
                    .collect();
                Demo::new(format!("d{i}"), phase, values)
            })
            .collect();
        Dataset {
            value_names: vec!["y".into()],
            demos,
            ..Dataset::default()
        }
    }

    #[test]
    fn demos_determined_by_their_start_get_no_noise() {
        let data = demos(0.0);
        assert_eq!(data.obs_noise_choice(), Some(0.0));
        assert_eq!(ObsNoise::Auto.resolve(&data), 0.0);
    }

    #[test]
    fn demos_that_wander_on_their_own_get_noise() {
        let data = demos(3.0);
        let f = data.obs_noise_choice().unwrap();
        assert!(f > 0.0, "{f}");
        assert_eq!(ObsNoise::Auto.resolve(&data), AUTO_OBS_NOISE);
        assert_eq!(ObsNoise::Fixed(0.05).resolve(&data), 0.05);
    }

    #[test]
    fn two_demos_get_noise_only_when_their_starts_do_not_explain_them() {
        let mut data = demos(3.0);
        data.demos.truncate(2);
        assert_eq!(data.obs_noise_choice(), None);
        let r = data.start_unexplained().unwrap();
        assert!(r > START_EXPLAINS, "{r}");
        assert_eq!(ObsNoise::Auto.resolve(&data), FEW_DEMOS_OBS_NOISE);
        let mut offset = demos(0.0);
        offset.demos.truncate(2);
        assert!(offset.start_unexplained().unwrap() < 1e-12);
        assert_eq!(ObsNoise::Auto.resolve(&offset), 0.0);
        // One demo: nothing to compare, no noise.
        data.demos.truncate(1);
        assert_eq!(data.start_unexplained(), None);
        assert_eq!(ObsNoise::Auto.resolve(&data), 0.0);
    }

    #[test]
    fn parses_auto_and_fractions_and_refuses_the_rest() {
        assert_eq!("auto".parse::<ObsNoise>().unwrap(), ObsNoise::Auto);
        assert_eq!("0.3".parse::<ObsNoise>().unwrap(), ObsNoise::Fixed(0.3));
        for bad in ["", "-1", "nan", "inf", "Auto", "0.1x"] {
            assert!(bad.parse::<ObsNoise>().is_err(), "{bad}");
        }
        for v in [ObsNoise::Auto, ObsNoise::Fixed(0.25)] {
            let s = serde_json::to_string(&v).unwrap();
            assert_eq!(serde_json::from_str::<ObsNoise>(&s).unwrap(), v);
            assert_eq!(v.to_string().parse::<ObsNoise>().unwrap(), v);
        }
        assert!(serde_json::from_str::<ObsNoise>("\"loud\"").is_err());
    }

    #[test]
    fn the_solve_matches_a_known_system() {
        let mut k = vec![4.0, 2.0, 2.0, 3.0];
        let x = solve_spd(&mut k, &[2.0, 1.0], 2).unwrap();
        assert!((x[0] - 0.5).abs() < 1e-12 && x[1].abs() < 1e-12, "{x:?}");
        assert!(solve_spd(&mut [0.0, 0.0, 0.0, 0.0], &[1.0, 1.0], 2).is_none());
    }
}
