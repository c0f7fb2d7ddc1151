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
    "two-arms" => two_arms,
    "reach" => reach,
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
    /// - `two-arms`: the thesis's two-arm example (table 4.4). Values
    ///   `[left_arm, object, right_arm]`, each at 0 (left), 1 (centre) or 2
    ///   (right); eight skills with one-hot task parameters (see
    ///   [`TWO_ARMS_SKILLS`]), three demos each with a constant offset of
    ///   -0.05, 0 or 0.05 on every dimension, and one validation demo at
    ///   0.025. The arm rests for the first 15 % of the phase, moves with a
    ///   smoothstep until 85 %, then rests; the object moves only while it is
    ///   held (pick-place skills), with the arm.
    ///
    /// - `reach`: a UR10 reaching one goal from different starts, in joint
    ///   space (values: the six joints as `ur_description` names them, rad;
    ///   no task parameter). Each demo moves from its start `s` to the goal
    ///   `g` along `s + (g - s) m(x) + b sin(pi x)` (`m` minimum jerk, `b`
    ///   a fixed bump) over 4 s in 200 rows; eight training starts and two
    ///   validation starts, each within 0.3 rad of a base pose per joint.
    ///   For closed-loop execution: a motion conditioned on a pushed state
    ///   still ends at the goal.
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
        ..Default::default()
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
        ..Default::default()
    }
}

/// The skills of `two-arms`: name, state before, state after, over
/// `[left_arm, object, right_arm]`.
pub const TWO_ARMS_SKILLS: [(&str, [f64; 3], [f64; 3]); 8] = [
    ("left-move-to-centre", [0.0, 1.0, 2.0], [1.0, 1.0, 2.0]),
    ("left-move-to-side", [1.0, 1.0, 2.0], [0.0, 1.0, 2.0]),
    (
        "left-pick-place-to-centre",
        [0.0, 0.0, 2.0],
        [1.0, 1.0, 2.0],
    ),
    ("left-pick-place-to-side", [1.0, 1.0, 2.0], [0.0, 0.0, 2.0]),
    ("right-move-to-centre", [0.0, 1.0, 2.0], [0.0, 1.0, 1.0]),
    ("right-move-to-side", [0.0, 1.0, 1.0], [0.0, 1.0, 2.0]),
    (
        "right-pick-place-to-centre",
        [0.0, 2.0, 2.0],
        [0.0, 1.0, 1.0],
    ),
    ("right-pick-place-to-side", [0.0, 1.0, 1.0], [0.0, 2.0, 2.0]),
];

/// Smooth 0 -> 1 over phase `x`: rest until 0.15, smoothstep, rest from 0.85.
fn two_arms_profile(x: f64) -> f64 {
    let u = ((x - 0.15) / 0.7).clamp(0.0, 1.0);
    u * u * (3.0 - 2.0 * u)
}

/// The `two-arms` dataset (see [`Dataset::builtin`]).
fn two_arms() -> Dataset {
    let x = linspace(0.0, 1.0, STEPS);
    let n = TWO_ARMS_SKILLS.len();
    let mut demos = Vec::new();
    for (offset, validation) in [(-0.05, false), (0.0, false), (0.05, false), (0.025, true)] {
        for (k, (name, from, to)) in TWO_ARMS_SKILLS.iter().enumerate() {
            let mut tp = vec![0.0; n];
            tp[k] = 1.0;
            // Every dimension that changes moves along the same profile: the
            // arm that acts, and the object only while that arm holds it.
            let y = x
                .iter()
                .flat_map(|&x| {
                    let s = two_arms_profile(x);
                    (0..3).map(move |d| from[d] + s * (to[d] - from[d]) + offset)
                })
                .collect();
            let kind = if validation { " (validation)" } else { "" };
            demos.push(demo(
                format!("{name} offset={offset}{kind}"),
                &x,
                y,
                &tp,
                name,
                validation,
            ));
        }
    }
    demos.sort_by_key(|d| d.validation);
    Dataset {
        value_names: vec!["left_arm".into(), "object".into(), "right_arm".into()],
        tp_names: TWO_ARMS_SKILLS
            .iter()
            .map(|(name, _, _)| format!("tp_{name}"))
            .collect(),
        demos,
        // The object is the world; all three dimensions are discrete.
        world: vec!["object".into()],
        levels: ["left_arm", "object", "right_arm"]
            .iter()
            .map(|n| (n.to_string(), vec![0.0, 1.0, 2.0]))
            .collect(),
        ..Default::default()
    }
}

/// The joints of `reach`: a UR10's, as `ur_description` names them.
const REACH_JOINTS: [&str; 6] = [
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
];

/// The `reach` dataset (see [`Dataset::builtin`]).
fn reach() -> Dataset {
    let base = [-0.4, -1.9, 1.6, -1.3, -0.5, 0.2];
    let goal = [0.5, -1.2, 0.9, -1.8, 0.3, 0.9];
    let bump = [0.15, -0.1, 0.2, 0.1, -0.15, 0.1];
    let duration = 4.0;
    let t = linspace(0.0, duration, STEPS);
    let min_jerk = |x: f64| x * x * x * (10.0 - 15.0 * x + 6.0 * x * x);
    let demos = (0..10)
        .map(|k| {
            let start: Vec<f64> = (0..6)
                .map(|j| base[j] + 0.3 * (1.7 * k as f64 + 2.3 * j as f64 + 0.5).sin())
                .collect();
            let mut y = Vec::with_capacity(STEPS * 6);
            for &ti in &t {
                let x = ti / duration;
                for j in 0..6 {
                    y.push(
                        start[j]
                            + (goal[j] - start[j]) * min_jerk(x)
                            + bump[j] * (std::f64::consts::PI * x).sin(),
                    );
                }
            }
            let validation = k >= 8;
            let name = format!("reach {k}{}", if validation { " (validation)" } else { "" });
            Demo {
                skill: None,
                ..demo(name, &t, y, &[], "", validation)
            }
        })
        .collect();
    Dataset {
        value_names: REACH_JOINTS.iter().map(|s| s.to_string()).collect(),
        demos,
        ..Default::default()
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
    fn two_arms_object_moves_only_while_held() {
        let data = Dataset::builtin("two-arms").unwrap();
        assert_eq!(data.training().count(), 24);
        assert_eq!(data.skills().len(), 8);
        for d in data.training() {
            let first = d.row(0).to_vec();
            let last = d.row(d.len() - 1).to_vec();
            let held = d.skill.as_deref().is_some_and(|s| s.contains("pick-place"));
            assert_eq!((first[1] - last[1]).abs() > 0.5, held, "{}", d.name);
            // Smooth: small steps everywhere.
            for i in 1..d.len() {
                let step = d
                    .row(i)
                    .iter()
                    .zip(d.row(i - 1))
                    .map(|(a, b)| (a - b).abs());
                assert!(step.fold(0.0, f64::max) < 0.02, "{}", d.name);
            }
        }
    }

    #[test]
    fn reach_ends_at_one_goal_from_different_starts() {
        let data = Dataset::builtin("reach").unwrap();
        assert_eq!((data.training().count(), data.validation().count()), (8, 2));
        let last = |d: &Demo| d.row(d.len() - 1).to_vec();
        let goal = last(&data.demos[0]);
        for d in &data.demos {
            assert!(last(d)
                .iter()
                .zip(&goal)
                .all(|(a, b)| (a - b).abs() < 1e-12));
            let spread = (d.row(0)[0] - data.demos[0].row(0)[0]).abs();
            assert!(spread < 0.61);
        }
        let starts: Vec<f64> = data.demos.iter().map(|d| d.row(0)[2]).collect();
        let range = starts.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
            - starts.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!(range > 0.4, "{range}");
    }

    #[test]
    fn every_listed_name_builds() {
        for name in BUILTIN_DATASETS {
            let data = Dataset::builtin(name).unwrap();
            data.check().unwrap();
        }
    }
}
