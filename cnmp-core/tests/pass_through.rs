#![allow(clippy::needless_range_loop)] // index loops over parallel arrays read plainer here
//! `PassThrough`: the mean meets every observation, and far from the
//! observations the prediction is the inner model's.

use cnmp_core::{Batch, Cnmp, CnmpConfig, PassThrough, Predictor, Variant};
use proptest::prelude::*;

fn model(variant: Variant, seed: u64) -> Cnmp {
    let config = CnmpConfig {
        variant,
        d_tp: 1,
        d_y: 3,
        encoder_hidden: vec![24],
        representation: 24,
        decoder_hidden: vec![24],
        ..Default::default()
    };
    Cnmp::new(config, seed).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn meets_every_observation(
        seed in 0u64..1000,
        v in 0usize..3,
        obs in prop::collection::vec((0.0f64..=1.0, -3.0f64..3.0, -3.0f64..3.0, -3.0f64..3.0), 1..5),
        length in 0.02f64..0.3,
    ) {
        let variant = [Variant::Both, Variant::ConditionOnly, Variant::QueryOnly][v];
        let m = model(variant, seed);
        // Observations at least 2 lengths apart can all be met exactly.
        let mut ts: Vec<f64> = Vec::new();
        let mut batch = Batch::new(1, 3);
        batch.begin_set();
        for (t, a, b, c) in &obs {
            if ts.iter().all(|u| (u - t).abs() > 2.0 * length) {
                ts.push(*t);
                batch.observe(*t, &[0.5], &[*a, *b, *c]).unwrap();
            }
        }
        for o in 0..batch.n_observations() {
            batch.query(batch.observation_t(o), &[0.5]).unwrap();
        }
        let via = PassThrough::new(&m, length).unwrap();
        let pred = via.predict(&batch).unwrap();
        let plain = m.predict(&batch).unwrap();
        for o in 0..batch.n_observations() {
            for k in 0..3 {
                prop_assert!((pred.mean(o)[k] - batch.observation_y(o)[k]).abs() < 1e-5,
                    "observation {o} dim {k}: {} vs {}", pred.mean(o)[k], batch.observation_y(o)[k]);
                // The inner model's std (up to rounding: the wrapper's batch
                // has more rows, so the products are blocked differently).
                prop_assert!((pred.std(o)[k] - plain.std(o)[k]).abs() <= 1e-12 * plain.std(o)[k]);
            }
        }
    }
}

#[test]
fn far_from_the_observations_nothing_changes() {
    let m = model(Variant::Both, 1);
    let mut batch = Batch::new(1, 3);
    batch.begin_set();
    batch.observe(0.0, &[1.0], &[5.0, -5.0, 2.0]).unwrap();
    for i in 0..=10 {
        batch.query(i as f64 / 10.0, &[1.0]).unwrap();
    }
    // A second set with other observations is corrected on its own.
    batch.begin_set();
    batch.observe(1.0, &[1.0], &[0.0, 0.0, 0.0]).unwrap();
    batch.query(0.0, &[1.0]).unwrap();
    let via = PassThrough::new(&m, 0.05).unwrap();
    let pred = via.predict(&batch).unwrap();
    let plain = m.predict(&batch).unwrap();
    assert!((pred.mean(0)[0] - 5.0).abs() < 1e-6);
    // At t = 1, 20 lengths away, the bend is below 1e-80.
    for k in 0..3 {
        assert!((pred.mean(10)[k] - plain.mean(10)[k]).abs() < 1e-12);
        assert!((pred.mean(11)[k] - plain.mean(11)[k]).abs() < 1e-12);
    }
    // The bend decays monotonically away from the observation.
    let bend = |q: usize| (pred.mean(q)[0] - plain.mean(q)[0]).abs();
    assert!(bend(0) > bend(1) && bend(1) > bend(2));
}

#[test]
fn repeated_phases_do_not_fail() {
    let m = model(Variant::QueryOnly, 2);
    let mut batch = Batch::new(1, 3);
    batch.begin_set();
    batch.observe(0.3, &[0.0], &[1.0, 1.0, 1.0]).unwrap();
    batch.observe(0.3, &[0.0], &[3.0, 3.0, 3.0]).unwrap();
    batch.query(0.3, &[0.0]).unwrap();
    let pred = PassThrough::new(&m, 0.1).unwrap().predict(&batch).unwrap();
    // Two values at one phase: met in the least-squares sense (their mean).
    for k in 0..3 {
        assert!((pred.mean(0)[k] - 2.0).abs() < 1e-3, "{}", pred.mean(0)[k]);
    }
}

#[test]
fn bad_length_is_an_error() {
    let m = model(Variant::Both, 0);
    for l in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = PassThrough::new(&m, l).unwrap_err().to_string();
        assert!(e.contains("`pass_through`"), "{e}");
    }
}

#[test]
fn predictions_pass_through_by_default_with_the_recorded_length() {
    use cnmp_core::{ModelInfo, PassThroughSetting, DEFAULT_PASS_THROUGH};
    let plain = model(Variant::Both, 4);
    let mut batch = Batch::new(1, 3);
    batch
        .push_trajectory(
            [(0.0, &[2.0, -1.0, 0.5][..]), (0.7, &[0.0, 0.0, 1.0][..])],
            &[0.5],
            &[0.0, 0.3, 0.7, 1.0],
        )
        .unwrap();
    let by_length = |m: &Cnmp, l: f64| PassThrough::new(m, l).unwrap().predict(&batch).unwrap();
    // A model that records no length (an older file) falls back to the
    // default.
    assert_eq!(plain.info().pass_through, None);
    let auto = plain
        .predict_through(&batch, PassThroughSetting::default())
        .unwrap();
    assert_eq!(auto, by_length(&plain, DEFAULT_PASS_THROUGH));
    // One that records a length uses it, in f64 and in f32.
    let info = ModelInfo {
        pass_through: Some(0.35),
        ..plain.info().clone()
    };
    let m = plain.clone().with_info(info).unwrap();
    let auto = m.predict_through(&batch, PassThroughSetting::Auto).unwrap();
    assert_eq!(auto, by_length(&m, 0.35));
    for (q, y) in [(0, [2.0, -1.0, 0.5]), (2, [0.0, 0.0, 1.0])] {
        for k in 0..3 {
            assert!((auto.mean(q)[k] - y[k]).abs() < 1e-6, "{q} {k}");
        }
    }
    let single = m.cast::<f32>();
    assert_eq!(
        single
            .predict_through(&batch, PassThroughSetting::Auto)
            .unwrap(),
        PassThrough::new(&single, 0.35)
            .unwrap()
            .predict(&batch)
            .unwrap()
    );
    // A length given wins; off is the model as it is.
    assert_eq!(
        m.predict_through(&batch, PassThroughSetting::Length(0.2))
            .unwrap(),
        by_length(&m, 0.2)
    );
    assert_eq!(
        m.predict_through(&batch, PassThroughSetting::Off).unwrap(),
        m.predict(&batch).unwrap()
    );
}

#[test]
fn pass_through_settings_parse_and_print_the_same_words() {
    use cnmp_core::PassThroughSetting as S;
    for (text, want) in [
        ("auto", S::Auto),
        (" auto ", S::Auto),
        ("off", S::Off),
        ("0", S::Off),
        ("0.0", S::Off),
        ("0.25", S::Length(0.25)),
        ("1e-2", S::Length(0.01)),
    ] {
        let got: S = text.parse().unwrap();
        assert_eq!(got, want, "{text}");
        assert_eq!(got.to_string().parse::<S>().unwrap(), got);
    }
    for bad in ["-0.1", "nan", "inf", "-inf", "sideways", "", "0.1.2"] {
        let e = bad.parse::<S>().unwrap_err().to_string();
        assert!(e.contains("pass_through"), "{bad}: {e}");
    }
    assert_eq!(S::from_length(0.0).unwrap(), S::Off);
    assert!(S::from_length(-1.0).is_err());
    assert!(S::from_length(f64::NAN).is_err());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// A long kernel (as training records for demos that differ by a
    /// constant) through many close observations: the adaptive
    /// pass-through still meets them all.
    #[test]
    fn adaptive_meets_dense_observations_with_a_long_kernel(
        seed in 0u64..1000,
        gaps in prop::collection::vec(0.002f64..0.3, 0..8),
        values in prop::collection::vec(-3.0f64..3.0, 27),
        length in 0.1f64..2.0,
    ) {
        let m = model(Variant::Both, seed);
        let mut batch = Batch::new(1, 3);
        batch.begin_set();
        let mut t = 0.0;
        let mut ts = vec![t];
        for g in &gaps {
            t += g;
            if t > 1.0 {
                break;
            }
            ts.push(t);
        }
        for (i, &t) in ts.iter().enumerate() {
            batch.observe(t, &[0.5], &values[3 * i..3 * i + 3]).unwrap();
        }
        for &t in &ts {
            batch.query(t, &[0.5]).unwrap();
        }
        let pred = PassThrough::adaptive(&m, length).unwrap().predict(&batch).unwrap();
        for o in 0..batch.n_observations() {
            for k in 0..3 {
                prop_assert!((pred.mean(o)[k] - batch.observation_y(o)[k]).abs() < 1e-5,
                    "observation {o} at {} dim {k}: {} vs {}", ts[o], pred.mean(o)[k], batch.observation_y(o)[k]);
            }
        }
    }
}

#[test]
fn adaptive_shortens_the_kernel_only_where_it_must() {
    let m = model(Variant::Both, 7);
    let dense = |batch: &mut Batch| {
        batch.begin_set();
        for i in 0..8 {
            let t = i as f64 / 7.0;
            batch
                .observe(t, &[0.5], &[(3.0 * t).sin(), t, -t * t])
                .unwrap();
            batch.query(t, &[0.5]).unwrap();
        }
    };
    let mut batch = Batch::new(1, 3);
    dense(&mut batch);
    let miss = |p: &cnmp_core::Prediction| {
        (0..8)
            .flat_map(|o| (0..3).map(move |k| (o, k)))
            .map(|(o, k)| (p.mean(o)[k] - batch.observation_y(o)[k]).abs())
            .fold(0.0, f64::max)
    };
    // A kernel of 2 through 8 observations 1/7 apart: ill-conditioned,
    // the fixed one misses, the adaptive one meets them.
    let fixed = PassThrough::new(&m, 2.0).unwrap().predict(&batch).unwrap();
    let adaptive = PassThrough::adaptive(&m, 2.0).unwrap();
    assert!(adaptive.is_adaptive() && adaptive.length() == 2.0);
    let adapted = adaptive.predict(&batch).unwrap();
    assert!(miss(&fixed) > 1e-4, "{}", miss(&fixed));
    assert!(miss(&adapted) < 1e-6, "{}", miss(&adapted));
    // One observation, or observations far apart: the length as given,
    // the same numbers as a fixed pass-through.
    let mut sparse = Batch::new(1, 3);
    sparse.begin_set();
    sparse.observe(0.0, &[0.5], &[1.0, 2.0, 3.0]).unwrap();
    sparse.observe(1.0, &[0.5], &[0.0, 0.0, 0.0]).unwrap();
    for i in 0..=10 {
        sparse.query(i as f64 / 10.0, &[0.5]).unwrap();
    }
    sparse.begin_set();
    sparse.observe(0.3, &[0.5], &[4.0, 4.0, 4.0]).unwrap();
    sparse.query(0.9, &[0.5]).unwrap();
    assert_eq!(
        PassThrough::adaptive(&m, 0.8)
            .unwrap()
            .predict(&sparse)
            .unwrap(),
        PassThrough::new(&m, 0.8).unwrap().predict(&sparse).unwrap()
    );
    // Repeated phases are met in the least-squares sense, as before.
    let mut rep = Batch::new(1, 3);
    rep.begin_set();
    rep.observe(0.3, &[0.0], &[1.0, 1.0, 1.0]).unwrap();
    rep.observe(0.3, &[0.0], &[3.0, 3.0, 3.0]).unwrap();
    rep.query(0.3, &[0.0]).unwrap();
    let pred = PassThrough::adaptive(&m, 2.0)
        .unwrap()
        .predict(&rep)
        .unwrap();
    for k in 0..3 {
        assert!((pred.mean(0)[k] - 2.0).abs() < 1e-3, "{}", pred.mean(0)[k]);
    }
}
