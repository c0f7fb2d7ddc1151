//! Built-in datasets of the thesis experiments, 200 steps each.
//!
//! The values match the PyTorch reference (`updown()` and `three_skills()`
//! of `cnmp_torch.py`) to rounding: `linspace` is computed as numpy does
//! (`start + i * step`, the last point set to `stop`).

use crate::dataset::{phase_of, Dataset, Demo};
use crate::error::{Error, Result};

/// Steps per built-in demonstration.
const STEPS: usize = 200;

/// Declares the built-in datasets once: the public name list and the lookup.
/// Adding a dataset is one line here (plus its function).
macro_rules! builtins {
    ($($name:literal => $build:path),* $(,)?) => {
        /// Names of the built-in datasets, for [`Dataset::builtin`].
        pub const BUILTIN_DATASETS: &[&str] = &[$($name),*];

        fn build(name: &str) -> Option<Dataset> {
            match name {
                $($name => Some($build()),)*
                _ => None,
            }
        }
    };
}

builtins! {
    "updown" => updown,
    "three-skills" => three_skills,
}

impl Dataset {
    /// A built-in dataset by name, one of [`BUILTIN_DATASETS`].
    ///
    /// - `updown`: lines `y = x / p0 + p1`, `x` in [-0.5, 0.5], phase `x +
    ///   0.5`. Skill `up` (tp 1, `p0 = 2`, `p1` in {0.1, 0.2, 0.3}) and
    ///   `down` (tp 2, `p0 = -2`, `p1` in {0.2, 0.3, 0.4}); validation demos
    ///   (2, 0.155), (2, 0.22), (-2, 0.25), (-2, 0.35).
    /// - `three-skills`: `x` = phase in [0, 1] and one-hot task parameters
    ///   `tp_line`, `tp_parabola`, `tp_sine`: lines `-0.5 x + c` (c in {0.99,
    ///   0.49}), parabolas `-0.7 x² + 1.4 x + c` (c in {0.0, 0.4}), sines
    ///   `0.1 sin(10 (x - 1.4)) + c` (c in {0.3, 1.0}); validation demos with
    ///   c = 0.74, 0.2, 0.65.
    ///
    /// Training demos come first, then the validation demos, in the order
    /// above.
    ///
    /// ```
    /// let data = cnmp_train::Dataset::builtin("updown")?;
    /// assert_eq!(data.training().count(), 6);
    /// assert_eq!(data.validation().count(), 4);
    /// # Ok::<(), cnmp_train::Error>(())
    /// ```
    pub fn builtin(name: &str) -> Result<Dataset> {
        build(name).ok_or_else(|| Error::UnknownDataset {
            name: name.to_string(),
            available: BUILTIN_DATASETS.join(", "),
        })
    }
}

/// `n` evenly spaced points from `start` to `stop`, as numpy computes them.
fn linspace(start: f64, stop: f64, n: usize) -> Vec<f64> {
    if n == 1 {
        return vec![start];
    }
    let step = (stop - start) / (n - 1) as f64;
    let mut v: Vec<f64> = (0..n).map(|i| i as f64 * step + start).collect();
    if let Some(last) = v.last_mut() {
        *last = stop;
    }
    v
}

fn demo(name: String, t: &[f64], y: Vec<f64>, tp: &[f64], skill: &str, validation: bool) -> Demo {
    Demo {
        name,
        // The times of built-in data always increase.
        phase: phase_of(t).unwrap_or_default(),
        values: y,
        tp: tp.to_vec(),
        skill: Some(skill.to_string()),
        validation,
    }
}

/// The `updown` dataset (see [`Dataset::builtin`]).
fn updown() -> Dataset {
    let x = linspace(-0.5, 0.5, STEPS);
    let t: Vec<f64> = x.iter().map(|x| x + 0.5).collect();
    let line = |p0: f64, p1: f64, tp: f64, validation: bool| {
        let skill = if tp == 1.0 { "up" } else { "down" };
        let y = x.iter().map(|x| x / p0 + p1).collect();
        let kind = if validation { " (validation)" } else { "" };
        demo(
            format!("{skill} p0={p0} p1={p1}{kind}"),
            &t,
            y,
            &[tp],
            skill,
            validation,
        )
    };
    let mut demos = Vec::new();
    for p1 in [0.1, 0.2, 0.3] {
        demos.push(line(2.0, p1, 1.0, false));
    }
    for p1 in [0.2, 0.3, 0.4] {
        demos.push(line(-2.0, p1, 2.0, false));
    }
    for (p0, p1, tp) in [
        (2.0, 0.155, 1.0),
        (2.0, 0.22, 1.0),
        (-2.0, 0.25, 2.0),
        (-2.0, 0.35, 2.0),
    ] {
        demos.push(line(p0, p1, tp, true));
    }
    Dataset {
        value_names: vec!["y".into()],
        tp_names: vec!["tp".into()],
        demos,
    }
}

/// The `three-skills` dataset (see [`Dataset::builtin`]).
fn three_skills() -> Dataset {
    let x = linspace(0.0, 1.0, STEPS);
    let line = |x: f64, c: f64| -0.5 * x + c;
    let parabola = |x: f64, c: f64| -0.7 * (x * x) + 1.4 * x + c;
    let sine = |x: f64, c: f64| 0.1 * (10.0 * (x - 1.4)).sin() + c;
    type Shape = fn(f64, f64) -> f64;
    let skills: [(&str, Shape, [f64; 3]); 3] = [
        ("line", line, [1.0, 0.0, 0.0]),
        ("parabola", parabola, [0.0, 1.0, 0.0]),
        ("sine", sine, [0.0, 0.0, 1.0]),
    ];
    let make = |k: usize, c: f64, validation: bool| {
        let (skill, f, tp) = skills[k];
        let kind = if validation { " (validation)" } else { "" };
        demo(
            format!("{skill} c={c}{kind}"),
            &x,
            x.iter().map(|&x| f(x, c)).collect(),
            &tp,
            skill,
            validation,
        )
    };
    let mut demos = Vec::new();
    for (k, cs) in [(0, [0.99, 0.49]), (1, [0.0, 0.4]), (2, [0.3, 1.0])] {
        for c in cs {
            demos.push(make(k, c, false));
        }
    }
    for (k, c) in [(0, 0.74), (1, 0.2), (2, 0.65)] {
        demos.push(make(k, c, true));
    }
    Dataset {
        value_names: vec!["y".into()],
        tp_names: vec!["tp_line".into(), "tp_parabola".into(), "tp_sine".into()],
        demos,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linspace_ends_exactly() {
        let v = linspace(-0.5, 0.5, 200);
        assert_eq!(v.len(), 200);
        assert_eq!(v[0], -0.5);
        assert_eq!(v[199], 0.5);
        assert_eq!(linspace(0.0, 1.0, 1), vec![0.0]);
    }

    #[test]
    fn every_listed_name_builds() {
        for name in BUILTIN_DATASETS {
            let data = Dataset::builtin(name).unwrap();
            data.check().unwrap();
        }
    }
}
