//! Schedules: 0 at the start, 1 at the end, in [0, 1] and monotone.

use blend::{mix_tp, Linear, Logarithmic, MinimumJerk, Schedule, ScheduleKind, Sigmoid, Step};
use proptest::prelude::*;

fn builtin() -> impl Strategy<Value = ScheduleKind> {
    prop_oneof![
        Just(ScheduleKind::Linear(Linear)),
        (1e-3f64..200.0).prop_map(|k| ScheduleKind::Sigmoid(Sigmoid::new(k).unwrap())),
        (1e-6f64..=1.0).prop_map(|a| ScheduleKind::Step(Step::new(a).unwrap())),
        Just(ScheduleKind::Logarithmic(Logarithmic)),
        Just(ScheduleKind::MinimumJerk(MinimumJerk)),
    ]
}

proptest! {
    #[test]
    fn builtin_schedules_hit_0_and_1_and_are_monotone(
        s in builtin(),
        a in 0.0f64..=1.0,
        b in 0.0f64..=1.0,
    ) {
        prop_assert_eq!(s.mix(0.0), 0.0);
        prop_assert!((s.mix(1.0) - 1.0).abs() < 1e-12, "{} at 1: {}", s, s.mix(1.0));
        let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
        let (m_lo, m_hi) = (s.mix(lo), s.mix(hi));
        prop_assert!((0.0..=1.0).contains(&m_lo) && (0.0..=1.0).contains(&m_hi));
        prop_assert!(m_lo <= m_hi + 1e-12, "{}: mix({lo}) = {m_lo} > mix({hi}) = {m_hi}", s);
        // Parsing the printed name gives the same schedule.
        let back: ScheduleKind = s.to_string().parse().unwrap();
        prop_assert!((back.mix(a) - s.mix(a)).abs() < 1e-12);
    }

    #[test]
    fn closures_are_clamped_into_0_1(gain in -5.0f64..5.0, bias in -2.0f64..2.0, s in -1.0f64..2.0) {
        let f = move |s: f64| gain * s + bias;
        let m = f.mix_clamped(s);
        prop_assert!((0.0..=1.0).contains(&m));
    }

    #[test]
    fn mixed_task_parameters_stay_between_the_skills(
        a in prop::collection::vec(-3.0f64..3.0, 1..5),
        m in 0.0f64..=1.0,
        seed in 0usize..5,
    ) {
        let b: Vec<f64> = a.iter().enumerate().map(|(i, x)| x * -0.5 + (i + seed) as f64).collect();
        let mut out = vec![0.0; a.len()];
        mix_tp(&a, &b, m, &mut out).unwrap();
        for ((o, x), y) in out.iter().zip(&a).zip(&b) {
            prop_assert!(*o >= x.min(*y) - 1e-12 && *o <= x.max(*y) + 1e-12);
        }
    }
}

#[test]
fn one_hot_mixing_keeps_the_sum() {
    let (a, b) = ([1.0, 0.0, 0.0], [0.0, 0.0, 1.0]);
    let mut out = [0.0; 3];
    for i in 0..=10 {
        let m = MinimumJerk.mix(i as f64 / 10.0);
        mix_tp(&a, &b, m, &mut out).unwrap();
        assert!((out.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }
    mix_tp(&a, &b, 0.0, &mut out).unwrap();
    assert_eq!(out, a);
    mix_tp(&a, &b, 1.0, &mut out).unwrap();
    assert_eq!(out, b);
    assert!(mix_tp(&a, &b[..2], 0.5, &mut out).is_err());
    let mut scalar = [0.0];
    mix_tp(&[1.0], &[2.0], 0.25, &mut scalar).unwrap();
    assert_eq!(scalar, [1.25]);
}

#[test]
fn sigmoid_is_symmetric() {
    let s = Sigmoid::new(10.0).unwrap();
    for i in 0..=20 {
        let x = i as f64 / 20.0;
        assert!((s.mix(x) + s.mix(1.0 - x) - 1.0).abs() < 1e-12);
    }
    assert!((s.mix(0.5) - 0.5).abs() < 1e-15);
}
