//! Blending through conditions, against an analytic stand-in for a trained
//! CNMP and against untrained networks of every variant.

#[allow(dead_code)]
mod fake;

use std::sync::atomic::{AtomicUsize, Ordering};

use blend::{
    phases, tp_surface, BlendConfig, Blender, Error, Linear, Logarithmic, MinimumJerk, PathKind,
    Schedule, ScheduleKind, Search, Sigmoid, Step, Window,
};
use cnmp_core::{
    Batch, Cnmp, CnmpConfig, Observation, PassThroughSetting, Prediction, Predictor, Variant,
};
use fake::Analytic;
use proptest::prelude::*;

/// Two skills in two dimensions, mixed by a two-entry task parameter.
fn two_d() -> Analytic<impl Fn(f64, &[f64], &mut [f64]) + Send + Sync> {
    Analytic {
        d_tp: 2,
        d_y: 2,
        f: |t: f64, tp: &[f64], out: &mut [f64]| {
            out[0] = tp[0] * (3.0 * t).sin() + tp[1] * t;
            out[1] = tp[0] * t * t - tp[1] * (2.0 * t).cos();
        },
        std: 0.02,
    }
}

fn schedules() -> Vec<ScheduleKind> {
    ["linear", "sigmoid:10", "step:0.5", "log", "minjerk"]
        .iter()
        .map(|s| s.parse().unwrap())
        .collect()
}

/// Counts predictor calls.
struct Counting<P> {
    inner: P,
    calls: AtomicUsize,
}

impl<P: Predictor> Predictor for Counting<P> {
    fn d_tp(&self) -> usize {
        self.inner.d_tp()
    }
    fn d_y(&self) -> usize {
        self.inner.d_y()
    }
    fn predict_into(&self, batch: &Batch, out: &mut Prediction) -> cnmp_core::Result<()> {
        self.calls.fetch_add(1, Ordering::Relaxed);
        self.inner.predict_into(batch, out)
    }
}

#[test]
fn updown_blend_passes_both_conditions_and_the_baseline_does_not() {
    let model = fake::updown();
    let conditions = [
        Observation::new(0.0, [1.0], [-0.05]),
        Observation::new(1.0, [2.0], [0.05]),
    ];
    for schedule in schedules() {
        let blender = Blender::new(schedule, BlendConfig::default()).unwrap();
        let r = blender
            .blend(&model, &conditions, &phases(200).unwrap())
            .unwrap();
        let m = &r.metrics;
        assert!(
            m.blend.condition_errors.iter().all(|e| *e < 1e-9),
            "{schedule}: {m:?}"
        );
        assert!(m.baseline.condition_errors.iter().any(|e| *e > 0.05));
        // The trajectories cross at t = 0.6, y = 0.25: the path sits there
        // and only the task parameter moves.
        let tr = &r.transitions[0];
        assert!(tr.distance < 0.01, "{tr:?}");
        assert!((tr.start.t - 0.6).abs() < 0.01 && (tr.end.t - 0.6).abs() < 0.01);
        assert!((tr.start.y[0] - 0.25).abs() < 0.01);
        assert_eq!((r.path[0].tp[0], r.path[199].tp[0]), (1.0, 2.0));
        // The trajectory starts on the ascending line, ends on the descending one.
        assert!((r.trajectory.mean_at(0)[0] + 0.05).abs() < 1e-9);
        assert!((r.trajectory.mean_at(199)[0] - 0.05).abs() < 1e-9);
        assert_eq!(r.baseline_tp, [1.5]);
    }
}

#[test]
fn the_closest_window_switches_where_the_skills_cross() {
    let model = fake::updown();
    let conditions = [
        Observation::new(0.0, [1.0], [-0.05]),
        Observation::new(1.0, [2.0], [0.05]),
    ];
    let times = phases(200).unwrap();
    for width in [0.0, 0.2] {
        let settings = BlendConfig {
            window: Window::Closest { width },
            ..Default::default()
        };
        let r = Blender::new(MinimumJerk, settings)
            .unwrap()
            .blend(&model, &conditions, &times)
            .unwrap();
        let [w0, w1] = r.transitions[0].window;
        assert!((0.5 * (w0 + w1) - 0.6).abs() < 0.01, "{w0} {w1}");
        assert!((w1 - w0 - width).abs() < 0.01);
        assert!(r.metrics.blend.condition_errors.iter().all(|e| *e < 1e-9));
        // Before the window the blend is the ascending line, after it the
        // descending one.
        assert!((r.trajectory.mean_at(40)[0] - (0.2 * 40.0 / 199.0 * 2.5 - 0.05)).abs() < 1e-9);
        let step = r.metrics.blend.max_step[0];
        let demo_step = 0.5 / 199.0;
        if width == 0.0 {
            assert!(step <= 1.1 * demo_step, "{step} vs {demo_step}");
        }
    }
    // Widths outside [0, 1] are refused.
    let bad = BlendConfig {
        window: Window::Closest { width: 1.5 },
        ..Default::default()
    };
    assert!(Blender::new(Linear, bad).is_err());
}

#[test]
fn a_blend_is_three_predictor_calls() {
    let model = Counting {
        inner: two_d(),
        calls: AtomicUsize::new(0),
    };
    let conditions = [
        Observation::new(0.1, [1.0, 0.0], [0.0, 0.0]),
        Observation::new(0.5, [0.0, 1.0], [0.3, 0.1]),
        Observation::new(0.9, [1.0, 1.0], [0.2, -0.4]),
    ];
    let blender = Blender::new(Linear, BlendConfig::default()).unwrap();
    let r = blender
        .blend(&model, &conditions, &phases(300).unwrap())
        .unwrap();
    assert_eq!(model.calls.load(Ordering::Relaxed), 3);
    assert_eq!(r.transitions.len(), 2);
    assert_eq!(r.trajectory.len(), 300);
    assert_eq!(r.baseline.len(), 300);
}

#[test]
fn conditions_may_come_in_any_order() {
    let model = two_d();
    let a = Observation::new(0.2, [1.0, 0.0], [0.1, 0.2]);
    let b = Observation::new(0.7, [0.0, 1.0], [-0.3, 0.1]);
    let blender = Blender::new(MinimumJerk, BlendConfig::default()).unwrap();
    let times = phases(101).unwrap();
    let r1 = blender
        .blend(&model, &[a.clone(), b.clone()], &times)
        .unwrap();
    let r2 = blender.blend(&model, &[b, a], &times).unwrap();
    assert_eq!(r1.trajectory, r2.trajectory);
    assert_eq!((r2.transitions[0].from, r2.transitions[0].to), (1, 0));
    // Errors come in the order given.
    let mut e = r2.metrics.blend.condition_errors.clone();
    e.reverse();
    assert_eq!(e, r1.metrics.blend.condition_errors);
}

#[test]
fn holds_before_the_first_and_after_the_last_condition() {
    let model = two_d();
    let a = Observation::new(0.3, [1.0, 0.0], [0.1, 0.2]);
    let b = Observation::new(0.6, [0.0, 1.0], [-0.3, 0.1]);
    let blender = Blender::new(Linear, BlendConfig::default()).unwrap();
    let times = phases(11).unwrap();
    let r = blender
        .blend(&model, &[a.clone(), b.clone()], &times)
        .unwrap();
    assert_eq!(r.path[0], a);
    assert_eq!(r.path[2], a);
    assert_eq!(r.path[7], b);
    assert_eq!(r.path[10], b);
    // Between them the task parameters are mixed linearly by the phase of the span.
    let tp = &r.path[4].tp; // t = 0.4: a third of the way
    assert!((tp[0] - 2.0 / 3.0).abs() < 1e-12 && (tp[1] - 1.0 / 3.0).abs() < 1e-12);
}

#[test]
fn one_condition_is_the_plain_cnmp() {
    let model = two_d();
    let c = Observation::new(0.4, [0.5, 0.5], [0.1, 0.2]);
    let blender = Blender::new(Linear, BlendConfig::default()).unwrap();
    let r = blender.blend(&model, &[c], &phases(20).unwrap()).unwrap();
    assert!(r.transitions.is_empty());
    // The analytic model meets its observation, so the pass-through adds
    // nothing but rounding.
    for (a, b) in r.trajectory.mean.iter().zip(&r.baseline.mean) {
        assert!((a - b).abs() < 1e-12, "{a} {b}");
    }
    assert!(r.metrics.blend.condition_errors[0] < 1e-12);
}

#[test]
fn single_point_blend_moves_the_task_parameter_only() {
    let model = fake::updown();
    let obs = Observation::new(0.3, [1.0], [0.1]);
    let blender = Blender::new(Sigmoid::new(8.0).unwrap(), BlendConfig::default()).unwrap();
    let r = blender
        .single_point(&model, &obs, &[2.0], &phases(50).unwrap())
        .unwrap();
    assert!(r.path.iter().all(|o| o.t == 0.3 && o.y == [0.1]));
    assert_eq!((r.path[0].tp[0], r.path[49].tp[0]), (1.0, 2.0));
    assert!(r.metrics.blend.condition_errors[0] < 1e-12);
    assert!(r.path.windows(2).all(|w| w[0].tp[0] <= w[1].tp[0]));
}

#[test]
fn the_interpolation_surface_spans_both_skills() {
    let model = fake::updown();
    let obs = Observation::new(0.0, [1.0], [0.0]);
    let s = tp_surface(&model, &obs, &[1.0], &[2.0], 5, &phases(11).unwrap()).unwrap();
    assert_eq!(
        s.tp,
        vec![vec![1.0], vec![1.25], vec![1.5], vec![1.75], vec![2.0]]
    );
    assert!((s.mean_at(0, 10)[0] - 0.5).abs() < 1e-12);
    assert!((s.mean_at(4, 10)[0] + 0.5).abs() < 1e-12);
    assert!(s.mean_at(2, 10)[0].abs() < 1e-12);
}

#[test]
fn every_variant_blends() {
    for variant in Variant::ALL {
        let config = CnmpConfig {
            variant,
            d_tp: 3,
            d_y: 2,
            encoder_hidden: vec![16],
            representation: 16,
            decoder_hidden: vec![16],
            ..Default::default()
        };
        let model = Cnmp::new(config, 3).unwrap();
        let conditions = [
            Observation::new(0.0, [1.0, 0.0, 0.0], [0.9, 0.1]),
            Observation::new(0.5, [0.0, 1.0, 0.0], [0.5, 0.2]),
            Observation::new(1.0, [0.0, 0.0, 1.0], [0.6, 0.3]),
        ];
        for search in [Search::AllPairs, Search::SameTime] {
            let settings = BlendConfig {
                search,
                search_points: 50,
                weights: Some(vec![1.0, 0.5]),
                ..Default::default()
            };
            let r = Blender::new(Logarithmic, settings)
                .unwrap()
                .blend(&model, &conditions, &phases(40).unwrap())
                .unwrap();
            assert_eq!(r.transitions.len(), 2, "{variant}");
            assert!(r.trajectory.mean.iter().all(|v| v.is_finite()));
            assert!(r.trajectory.std.iter().all(|v| *v > 0.0));
            assert_eq!(r.metrics.blend.max_step.len(), 2);
            assert_eq!(r.metrics.baseline.condition_errors.len(), 3);
            if search == Search::SameTime {
                assert!(r.transitions.iter().all(|t| t.start.t == t.end.t));
            }
        }
    }
}

#[test]
fn bad_input_is_a_clear_error() {
    let model = fake::updown();
    let blender = Blender::new(Linear, BlendConfig::default()).unwrap();
    let times = phases(10).unwrap();
    let good = Observation::new(0.0, [1.0], [0.0]);
    let run = |c: &[Observation]| blender.blend(&model, c, &times).unwrap_err();

    assert!(matches!(run(&[]), Error::NoConditions));
    let e = run(&[good.clone(), Observation::new(1.0, [2.0], [0.0, 1.0])]);
    assert!(
        matches!(&e, Error::DimensionMismatch { what, expected: 1, found: 2 } if what == "condition 2 values"),
        "{e}"
    );
    assert!(matches!(
        run(&[Observation::new(0.5, [1.0, 2.0], [0.0])]),
        Error::DimensionMismatch { .. }
    ));
    let e = run(&[Observation::new(1.5, [1.0], [0.0])]);
    assert!(matches!(e, Error::PhaseOutOfRange { t, .. } if t == 1.5));
    assert!(e.to_string().contains("outside [0, 1]"));
    assert!(matches!(
        run(&[Observation::new(-0.1, [1.0], [0.0])]),
        Error::PhaseOutOfRange { .. }
    ));
    assert!(matches!(
        run(&[Observation::new(0.5, [1.0], [f64::NAN])]),
        Error::NonFinite { .. }
    ));
    assert!(matches!(
        run(&[Observation::new(f64::NAN, [1.0], [0.0])]),
        Error::NonFinite { .. }
    ));
    assert!(matches!(
        run(&[good.clone(), Observation::new(0.0, [2.0], [0.1])]),
        Error::SameTime {
            first: 1,
            second: 2,
            ..
        }
    ));
    // Query times.
    for bad in [vec![], vec![0.5, 0.2], vec![0.0, 1.2]] {
        assert!(blender
            .blend(&model, std::slice::from_ref(&good), &bad)
            .is_err());
    }
    // Settings.
    let bad_settings = BlendConfig {
        search_points: 1,
        ..Default::default()
    };
    assert!(Blender::new(Linear, bad_settings).is_err());
    let weights = BlendConfig {
        weights: Some(vec![1.0, 1.0]),
        ..Default::default()
    };
    let b = Blender::new(Linear, weights).unwrap();
    assert!(matches!(
        b.blend(&model, std::slice::from_ref(&good), &times),
        Err(Error::DimensionMismatch { .. })
    ));
    // Single point: wrong target task parameters.
    assert!(blender
        .single_point(&model, &good, &[1.0, 2.0], &times)
        .is_err());
}

/// Schedule `kind` (0..6) with parameter `p` in [0, 1): the five built-in
/// ones and a closure.
fn make_schedule(kind: usize, p: f64) -> Box<dyn Schedule> {
    match kind {
        0 => Box::new(Linear),
        1 => Box::new(Sigmoid::new(0.1 + 60.0 * p).unwrap()),
        2 => Box::new(Step::new(0.001 + 0.999 * p).unwrap()),
        3 => Box::new(Logarithmic),
        4 => Box::new(MinimumJerk),
        _ => Box::new(move |s: f64| s.powf(1.0 + 4.0 * p)),
    }
}

/// 1 to 5 conditions at distinct times in [0, 1] (the ends included sometimes).
fn conditions() -> impl Strategy<Value = Vec<Observation>> {
    prop::collection::vec(
        (
            prop_oneof![Just(0.0), Just(1.0), 0.0f64..=1.0],
            prop::array::uniform2(0.0f64..2.0),
            prop::array::uniform2(-1.0f64..1.0),
        ),
        1..6,
    )
    .prop_map(|v| {
        let mut seen: Vec<f64> = Vec::new();
        v.into_iter()
            .filter(|(t, _, _)| {
                let fresh = seen.iter().all(|s| (s - t).abs() > 1e-3);
                seen.push(*t);
                fresh
            })
            .map(|(t, tp, y)| Observation::new(t, tp, y))
            .collect()
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn a_blend_passes_its_conditions(
        conds in conditions(),
        (kind, param) in (0usize..6, 0.0f64..1.0),
        steps in 2usize..120,
        same_time in any::<bool>(),
        width in prop::option::of(0.0f64..=1.0),
        thesis in any::<bool>(),
    ) {
        let model = two_d();
        let settings = BlendConfig {
            search: if same_time { Search::SameTime } else { Search::AllPairs },
            search_points: 64,
            weights: None,
            window: match width {
                None => Window::Span,
                Some(width) => Window::Closest { width },
            },
            path: if thesis { PathKind::Thesis } else { PathKind::Follow },
            time_weight: if same_time { 0.0 } else { 1e-3 },
            pass_through: if thesis { PassThroughSetting::Off } else { PassThroughSetting::Length(0.1) },
            speed_limit: None,
            rho: None,
        };
        let r = Blender::new(make_schedule(kind, param), settings).unwrap()
            .blend(&model, &conds, &phases(steps).unwrap()).unwrap();
        for (i, e) in r.metrics.blend.condition_errors.iter().enumerate() {
            prop_assert!(*e < 1e-9, "condition {i} missed by {e}");
        }
        // Every path point's task parameters lie between the skills'.
        for o in &r.path {
            for k in 0..2 {
                let lo = conds.iter().map(|c| c.tp[k]).fold(f64::INFINITY, f64::min);
                let hi = conds.iter().map(|c| c.tp[k]).fold(f64::NEG_INFINITY, f64::max);
                prop_assert!(o.tp[k] >= lo - 1e-12 && o.tp[k] <= hi + 1e-12);
            }
        }
        // A query time that is a condition's time lands on it.
        let times = phases(steps).unwrap();
        for c in &conds {
            if let Some(i) = times.iter().position(|t| *t == c.t) {
                let got = r.trajectory.mean_at(i);
                prop_assert!((got[0] - c.y[0]).abs() < 1e-9 && (got[1] - c.y[1]).abs() < 1e-9);
            }
        }
    }
}

/// A built-in set as the analytic stand-in knows it: its skills' task
/// parameters and the offsets its training demos span (`updown`'s lines
/// and `three-skills`' shapes differ from skill to skill only by them).
struct Set {
    skills: Vec<(Vec<f64>, [f64; 2])>,
}

fn updown_set() -> Set {
    // up: y = (t - 0.5) / 2 + p1, p1 in [0.1, 0.3]; down: -(t - 0.5) / 2 + p1,
    // p1 in [0.2, 0.4]; offsets at t = 0.
    Set {
        skills: vec![(vec![1.0], [-0.15, 0.05]), (vec![2.0], [0.45, 0.65])],
    }
}

fn three_skills_set() -> Set {
    // line c in [0.49, 0.99], parabola [0, 0.4], sine 0.1 sin(10 (t - 1.4)) + c, c in [0.3, 1.0].
    Set {
        skills: vec![
            (vec![1.0, 0.0, 0.0], [0.49, 0.99]),
            (vec![0.0, 1.0, 0.0], [0.0, 0.4]),
            (vec![0.0, 0.0, 1.0], [0.3 - 0.099, 1.0 - 0.099]),
        ],
    }
}

/// The fastest per-step change, over `times`, of the demos of `skills`.
fn demo_step<P: Predictor + ?Sized>(model: &P, tps: &[&[f64]], times: &[f64]) -> f64 {
    let mut b = Batch::new(model.d_tp(), 1);
    for tp in tps {
        b.begin_set();
        b.observe(0.0, tp, &[0.0]).unwrap();
        for &t in times {
            b.query(t, tp).unwrap();
        }
    }
    let p = model.predict(&b).unwrap();
    p.mean
        .chunks(times.len())
        .map(|m| blend::max_step(m, 1)[0])
        .fold(0.0, f64::max)
}

/// Linear, sigmoid (steepness in [1, 30]), logarithmic or minimum-jerk.
fn smooth_schedule(kind: usize, p: f64) -> ScheduleKind {
    match kind {
        0 => ScheduleKind::Linear(Linear),
        1 => ScheduleKind::Sigmoid(Sigmoid::new(1.0 + 29.0 * p).unwrap()),
        2 => ScheduleKind::Logarithmic(Logarithmic),
        _ => ScheduleKind::MinimumJerk(MinimumJerk),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    /// Conditions on the demos of random skills, two or three of them at
    /// times at least 0.3 apart: the default blend never steps faster than
    /// the fastest demo step of the skills it blends, within 10 %.
    #[test]
    fn a_blend_moves_no_faster_than_its_demos(
        three_skills in any::<bool>(),
        picks in prop::collection::vec((0usize..3, 0.0f64..=1.0), 2..=3),
        gaps in prop::collection::vec(0.3f64..0.5, 2),
        start in 0.0f64..0.2,
        (kind, p) in (0usize..4, 0.0f64..1.0),
        steps in 50usize..300,
    ) {
        let (set, model): (Set, Box<dyn Predictor>) = if three_skills {
            (three_skills_set(), Box::new(fake::three_skills()))
        } else {
            (updown_set(), Box::new(fake::updown()))
        };
        let mut t = start;
        let mut conds = Vec::new();
        for (k, &(skill, u)) in picks.iter().enumerate() {
            let (tp, [lo, hi]) = &set.skills[skill % set.skills.len()];
            let mut y = [0.0];
            let mut b = Batch::new(model.d_tp(), 1);
            b.begin_set();
            b.observe(0.0, tp, &[lo + u * (hi - lo)]).unwrap();
            b.query(t.min(1.0), tp).unwrap();
            y[0] = model.predict(&b).unwrap().mean[0];
            conds.push(Observation::new(t.min(1.0), tp.clone(), y));
            if k < gaps.len() {
                t += gaps[k];
            }
        }
        let times = phases(steps).unwrap();
        let tps: Vec<&[f64]> = conds.iter().map(|c| c.tp.as_slice()).collect();
        let limit = demo_step(&*model, &tps, &times);
        // What the conditions themselves ask: their values' change over the
        // time between them, per step.
        let asked = conds.windows(2).map(|w| {
            (w[1].y[0] - w[0].y[0]).abs() / (w[1].t - w[0].t) / (steps - 1) as f64
        }).fold(0.0, f64::max);
        prop_assume!(asked <= limit);
        let schedule = smooth_schedule(kind, p);
        let r = Blender::new(schedule, BlendConfig::default()).unwrap()
            .blend(&*model, &conds, &times).unwrap();
        let step = r.metrics.blend.max_step[0];
        prop_assert!(step <= 1.1 * limit, "{schedule}: {step} vs {limit} ({:?})", r.transitions);
        for e in &r.metrics.blend.condition_errors {
            prop_assert!(*e < 1e-9);
        }
    }
}

#[test]
fn the_speed_limit_comes_from_the_recorded_skill_speeds() {
    let mut info = cnmp_core::ModelInfo::unnamed(1, 2);
    for (name, tp, speed) in [("up", 1.0, [0.5, 2.0]), ("down", 2.0, [0.7, 1.0])] {
        info.skills.push(cnmp_core::Skill {
            name: name.into(),
            tp: vec![tp],
        });
        info.speeds.insert(name.into(), speed.to_vec());
    }
    let c = |tp: f64| Observation::new(0.0, [tp], [0.0, 0.0]);
    assert_eq!(
        blend::speed_limit_of(&info, &[c(1.0), c(2.0)]),
        Some(vec![0.7, 2.0])
    );
    assert_eq!(
        blend::speed_limit_of(&info, &[c(2.0)]),
        Some(vec![0.7, 1.0])
    );
    // A mix of skills has no recorded speed.
    assert_eq!(blend::speed_limit_of(&info, &[c(1.0), c(1.5)]), None);

    // A given limit holds the follow path: a tenth of the skills' speed
    // cannot cover updown's transition, so the path takes the least speed
    // that can, and the limit is reported.
    let model = fake::updown();
    let conditions = [
        Observation::new(0.0, [1.0], [-0.05]),
        Observation::new(1.0, [2.0], [0.05]),
    ];
    let settings = BlendConfig {
        speed_limit: Some(vec![0.05]),
        ..Default::default()
    };
    let r = Blender::new(Linear, settings)
        .unwrap()
        .blend(&model, &conditions, &phases(200).unwrap())
        .unwrap();
    assert_eq!(r.transitions[0].speed_limit, [0.05]);
    assert!(
        (r.transitions[0].path_speed[0] - 0.1).abs() < 0.01,
        "{:?}",
        r.transitions[0]
    );
    // Bad limits are errors.
    let bad = |l: Vec<f64>| BlendConfig {
        speed_limit: Some(l),
        ..Default::default()
    };
    assert!(Blender::new(Linear, bad(vec![-1.0])).is_err());
    let wrong_len = Blender::new(Linear, bad(vec![0.5, 0.5])).unwrap();
    assert!(wrong_len
        .blend(&model, &conditions, &phases(20).unwrap())
        .is_err());
}
