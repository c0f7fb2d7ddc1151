//! Blends on models trained here (seeded, a fixed number of steps): the
//! built-in `updown` and `three-skills` sets, and a pair of six-joint arm
//! motions of the kind a user records on a UR10. What the blend issue asks:
//! the conditions met, and never a step faster than the fastest step of the
//! demonstrations blended (within 10 %), for every schedule but `step`.

use std::sync::OnceLock;

use blend::{phases, speed_limit_of, BlendConfig, Blender, ScheduleKind};
use cnmp_core::{Cnmp, Observation, Variant};
use cnmp_train::{train, Dataset, Demo, TrainConfig};
use proptest::prelude::*;

/// Training steps of every model here.
const STEPS: u64 = 6_000;

const SMOOTH: [&str; 5] = ["linear", "sigmoid:10", "sigmoid:3", "log", "minjerk"];

fn trained(data: &Dataset, variant: Variant, steps: u64) -> Cnmp {
    let config = TrainConfig {
        steps,
        validate_every: steps,
        seed: 7,
        ..TrainConfig::default().with_variant(variant)
    };
    train(data, &config, &mut |_| {}).unwrap().model
}

struct Set {
    data: Dataset,
    model: Cnmp,
}

/// A built-in set and a model trained on it once per test binary.
fn builtin(cell: &'static OnceLock<Set>, name: &str) -> &'static Set {
    cell.get_or_init(|| {
        let data = Dataset::builtin(name).unwrap();
        let model = trained(&data, Variant::Both, STEPS);
        Set { data, model }
    })
}

fn updown() -> &'static Set {
    static SET: OnceLock<Set> = OnceLock::new();
    builtin(&SET, "updown")
}

fn three_skills() -> &'static Set {
    static SET: OnceLock<Set> = OnceLock::new();
    builtin(&SET, "three-skills")
}

/// Two joint-space motions of a six-joint arm, 200 points each, three
/// demos per motion (the target a little different each time): a
/// minimum-jerk reach to the left, and a reach to the right that lifts the
/// shoulder and bends the elbow on the way. Condition-only, tp 1 and 2.
fn joints() -> &'static Set {
    static SET: OnceLock<Set> = OnceLock::new();
    SET.get_or_init(|| {
        let home = [0.0, -1.57, 1.57, -1.57, -1.57, 0.0];
        let left = [1.2, -1.1, 1.3, -1.8, -1.57, 0.6];
        let right = [-1.0, -1.3, 1.0, -1.3, -1.4, -0.8];
        let lift = [0.0, -0.5, 0.7, 0.0, 0.0, 0.0];
        let n = 200;
        let mut demos = Vec::new();
        for (tp, target, bump, skill) in [
            (1.0, left, [0.0; 6], "reach-left"),
            (2.0, right, lift, "reach-right"),
        ] {
            for (k, shift) in [-0.05, 0.0, 0.05].into_iter().enumerate() {
                let phase: Vec<f64> = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
                let mut values = Vec::with_capacity(n * 6);
                for &s in &phase {
                    let m = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
                    for j in 0..6 {
                        let goal = target[j] + shift * (j as f64 - 2.5) / 2.5;
                        values.push(
                            home[j]
                                + (goal - home[j]) * m
                                + bump[j] * (std::f64::consts::PI * s).sin(),
                        );
                    }
                }
                demos.push(Demo {
                    name: format!("{skill} {k}"),
                    phase,
                    values,
                    tp: vec![tp],
                    skill: Some(skill.into()),
                    validation: false,
                });
            }
        }
        let data = Dataset {
            value_names: (1..=6).map(|j| format!("joint{j}")).collect(),
            tp_names: vec!["tp".into()],
            demos,
            ..Default::default()
        };
        let model = trained(&data, Variant::ConditionOnly, STEPS);
        Set { data, model }
    })
}

/// The fastest per-step change of the training demos with task parameters
/// among `tps`, per dimension, for `steps` evenly spaced query times (the
/// demos' own fastest change per unit phase, times the query spacing).
fn demo_step(data: &Dataset, tps: &[&[f64]], steps: usize) -> Vec<f64> {
    let d = data.d_y();
    let mut out = vec![0.0f64; d];
    for demo in data.training().filter(|x| tps.contains(&x.tp.as_slice())) {
        for i in 1..demo.len() {
            let dt = demo.phase[i] - demo.phase[i - 1];
            for (j, o) in out.iter_mut().enumerate() {
                let v = (demo.row(i)[j] - demo.row(i - 1)[j]).abs() / dt;
                *o = o.max(v / (steps - 1) as f64);
            }
        }
    }
    out
}

fn blend_with(set: &Set, schedule: &str, conds: &[Observation], steps: usize) -> blend::Blend {
    let schedule: ScheduleKind = schedule.parse().unwrap();
    // The demonstrations' speed, as training recorded it in the model.
    let settings = BlendConfig {
        speed_limit: speed_limit_of(set.model.info(), conds),
        ..Default::default()
    };
    assert!(settings.speed_limit.is_some());
    Blender::new(schedule, settings)
        .unwrap()
        .blend(&set.model, conds, &phases(steps).unwrap())
        .unwrap()
}

fn assert_within_demo_speed(set: &Set, r: &blend::Blend, conds: &[Observation], what: &str) {
    let tps: Vec<&[f64]> = conds.iter().map(|c| c.tp.as_slice()).collect();
    let limit = demo_step(&set.data, &tps, r.trajectory.len());
    let worst = r
        .metrics
        .blend
        .max_step
        .iter()
        .zip(&limit)
        .map(|(s, l)| s / l)
        .fold(0.0, f64::max);
    eprintln!(
        "{what}: fastest step {worst:.3}x the demos' (worst dimension), condition errors {:?}",
        r.metrics.blend.condition_errors
    );
    for (j, (step, lim)) in r.metrics.blend.max_step.iter().zip(&limit).enumerate() {
        assert!(
            *step <= 1.1 * lim,
            "{what}: dimension {j} steps {step}, the demos at most {lim} ({:.3}x)",
            step / lim
        );
    }
}

#[test]
fn updown_meets_both_conditions_at_the_demos_speed() {
    let set = updown();
    let conds = [
        Observation::new(0.0, [1.0], [-0.05]),
        Observation::new(1.0, [2.0], [0.05]),
    ];
    for schedule in SMOOTH {
        let r = blend_with(set, schedule, &conds, 200);
        let m = &r.metrics;
        assert!(
            m.blend.condition_errors.iter().all(|e| *e < 0.01),
            "{schedule}: {m:?}"
        );
        assert!(
            m.baseline.condition_errors.iter().any(|e| *e > 0.05),
            "{m:?}"
        );
        assert_within_demo_speed(set, &r, &conds, schedule);
    }
}

#[test]
fn three_skills_meets_three_conditions_at_the_demos_speed() {
    let set = three_skills();
    // Thesis figs. 4.14-4.16: on a line demo at 0, a parabola demo at 0.5, a
    // sine demo at 1.
    let conds = [
        Observation::new(0.0, [1.0, 0.0, 0.0], [0.99]),
        Observation::new(0.5, [0.0, 1.0, 0.0], [0.525]),
        Observation::new(1.0, [0.0, 0.0, 1.0], [0.3 + 0.1 * (-4.0f64).sin()]),
    ];
    for schedule in SMOOTH {
        let r = blend_with(set, schedule, &conds, 200);
        let e = &r.metrics.blend.condition_errors;
        assert!(e.iter().all(|e| *e < 0.02), "{schedule}: {e:?}");
        assert_within_demo_speed(set, &r, &conds, schedule);
    }
}

#[test]
fn six_joint_pair_blends_at_the_demos_speed() {
    let set = joints();
    let first = set.data.demos.iter().find(|d| d.tp == [1.0]).unwrap();
    let second = set.data.demos.iter().find(|d| d.tp == [2.0]).unwrap();
    // From the start of a left reach to the end of a right reach, and from
    // the middle of one to the end of the other.
    for (t0, t1) in [(0.0, 1.0), (0.4, 1.0), (0.0, 0.7)] {
        let at = |d: &Demo, t: f64| d.row((t * (d.len() - 1) as f64).round() as usize).to_vec();
        let conds = [
            Observation::new(t0, [1.0], at(first, t0)),
            Observation::new(t1, [2.0], at(second, t1)),
        ];
        for schedule in SMOOTH {
            let r = blend_with(set, schedule, &conds, 200);
            let e = &r.metrics.blend.condition_errors;
            assert!(e.iter().all(|e| *e < 0.01), "{schedule}: {e:?}");
            assert_within_demo_speed(set, &r, &conds, &format!("{schedule} {t0}-{t1}"));
        }
    }
}

proptest! {
    // Seeded: the models are trained here, so CI draws the same cases
    // every run (1,500 random cases passed when this was written).
    #![proptest_config(ProptestConfig {
        cases: 64,
        rng_seed: proptest::test_runner::RngSeed::Fixed(3),
        ..ProptestConfig::default()
    })]

    /// Two or three conditions, each a point of a random training demo at a
    /// random time (at least 0.3 apart), that ask for no more speed than
    /// the demos have: the blend never steps faster than the demos'
    /// fastest step, within 10 %.
    #[test]
    fn a_trained_blend_never_outpaces_its_demos(
        three in any::<bool>(),
        picks in prop::collection::vec(0usize..100, 2..=3),
        gaps in prop::collection::vec(0.3f64..0.5, 2),
        start in 0.0f64..0.2,
        schedule in 0usize..SMOOTH.len(),
    ) {
        let set = if three { three_skills() } else { updown() };
        let demos: Vec<&Demo> = set.data.training().collect();
        let mut t = start;
        let mut conds = Vec::new();
        for (k, &p) in picks.iter().enumerate() {
            let demo = demos[p % demos.len()];
            let i = (t.min(1.0) * (demo.len() - 1) as f64).round() as usize;
            conds.push(Observation::new(demo.phase[i], demo.tp.clone(), demo.row(i).to_vec()));
            if k < gaps.len() {
                t += gaps[k];
            }
        }
        let steps = 200;
        let tps: Vec<&[f64]> = conds.iter().map(|c| c.tp.as_slice()).collect();
        let limit = demo_step(&set.data, &tps, steps)[0];
        let asked = conds
            .windows(2)
            .map(|w| (w[1].y[0] - w[0].y[0]).abs() / (w[1].t - w[0].t) / (steps - 1) as f64)
            .fold(0.0, f64::max);
        prop_assume!(asked <= 0.9 * limit);
        let r = blend_with(set, SMOOTH[schedule], &conds, steps);
        let step = r.metrics.blend.max_step[0];
        let at = r.trajectory.mean.windows(2).position(|w| (w[1] - w[0]).abs() == step);
        prop_assert!(
            step <= 1.1 * limit,
            "{}: {step} vs {limit} at step {at:?}, conditions {conds:?}, windows {:?}",
            SMOOTH[schedule],
            r.transitions.iter().map(|t| (t.window, t.speed_limit[0], t.path_speed[0])).collect::<Vec<_>>()
        );
        for e in &r.metrics.blend.condition_errors {
            prop_assert!(*e < 0.01, "{e}");
        }
    }
}
