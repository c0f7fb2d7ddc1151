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
    let auto = PassThroughSetting::default()
        .predict(&plain, &batch)
        .unwrap();
    assert_eq!(auto, by_length(&plain, DEFAULT_PASS_THROUGH));
    // One that records a length uses it, in f64 and in f32.
    let info = ModelInfo {
        pass_through: Some(0.35),
        ..plain.info().clone()
    };
    let m = plain.clone().with_info(info).unwrap();
    let auto = PassThroughSetting::Auto.predict(&m, &batch).unwrap();
    assert_eq!(auto, by_length(&m, 0.35));
    for (q, y) in [(0, [2.0, -1.0, 0.5]), (2, [0.0, 0.0, 1.0])] {
        for k in 0..3 {
            assert!((auto.mean(q)[k] - y[k]).abs() < 1e-6, "{q} {k}");
        }
    }
    let single = m.cast::<f32>();
    assert_eq!(
        PassThroughSetting::Auto.predict(&single, &batch).unwrap(),
        PassThrough::new(&single, 0.35)
            .unwrap()
            .predict(&batch)
            .unwrap()
    );
    // A length given wins; off is the model as it is.
    assert_eq!(
        PassThroughSetting::Length(0.2).predict(&m, &batch).unwrap(),
        by_length(&m, 0.2)
    );
    assert_eq!(
        PassThroughSetting::Off.predict(&m, &batch).unwrap(),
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
    /// constant) through many close observations: the pass-through still
    /// meets them all.
    #[test]
    fn meets_dense_observations_with_a_long_kernel(
        seed in 0u64..1000,
        gaps in prop::collection::vec(0.002f64..0.3, 0..8),
        values in prop::collection::vec(-3.0f64..3.0, 27),
        length in 0.1f64..2.0,
    ) {
        let m = model(Variant::Both, seed);
        let mut batch = Batch::new(1, 3);
        batch.begin_set();
        let ts = phases_from(0.0, &gaps);
        for (i, &t) in ts.iter().enumerate() {
            batch.observe(t, &[0.5], &values[3 * i..3 * i + 3]).unwrap();
        }
        for &t in &ts {
            batch.query(t, &[0.5]).unwrap();
        }
        let pred = PassThrough::new(&m, length).unwrap().predict(&batch).unwrap();
        for o in 0..batch.n_observations() {
            for k in 0..3 {
                prop_assert!((pred.mean(o)[k] - batch.observation_y(o)[k]).abs() < 1e-5,
                    "observation {o} at {} dim {k}: {} vs {}", ts[o], pred.mean(o)[k], batch.observation_y(o)[k]);
            }
        }
    }
}

/// Phases from `first` on, `gaps` apart, up to 1.
fn phases_from(first: f64, gaps: &[f64]) -> Vec<f64> {
    let mut ts = vec![first];
    for g in gaps {
        let t = ts[ts.len() - 1] + g;
        if t > 1.0 {
            break;
        }
        ts.push(t);
    }
    ts
}

/// The Gaussian-kernel interpolant of misses `r` at phases `ts` for one
/// fixed `length`, evaluated at `t` (Gaussian elimination; small sets).
fn bend_of(ts: &[f64], r: &[f64], length: f64, t: f64) -> f64 {
    let n = ts.len();
    let k = |a: f64, b: f64| (-0.5 * ((a - b) / length).powi(2)).exp();
    let mut a: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            let mut row: Vec<f64> = (0..n).map(|j| k(ts[i], ts[j])).collect();
            row[i] += 1e-9;
            row.push(r[i]);
            row
        })
        .collect();
    for c in 0..n {
        let p = (c..n)
            .max_by(|&x, &y| a[x][c].abs().total_cmp(&a[y][c].abs()))
            .unwrap();
        a.swap(c, p);
        for i in c + 1..n {
            let f = a[i][c] / a[c][c];
            for j in c..=n {
                a[i][j] -= f * a[c][j];
            }
        }
    }
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        x[i] = (a[i][n] - (i + 1..n).map(|j| a[i][j] * x[j]).sum::<f64>()) / a[i][i];
    }
    (0..n).map(|i| x[i] * k(t, ts[i])).sum()
}

/// One set with observations at `ts` that miss the model by `miss` (dim 0;
/// dims 1 and 2 by half and minus it) and queries on a grid of `grid`
/// phases over the motion, 0 to 1; returns the batch and the bend per query and
/// dimension (pass-through minus model).
fn bends(m: &Cnmp, ts: &[f64], miss: &[f64], length: f64, grid: usize) -> (Batch, Vec<[f64; 3]>) {
    let mut probe = Batch::new(1, 3);
    probe.begin_set();
    probe.observe(0.0, &[0.5], &[0.0, 0.0, 0.0]).unwrap();
    for &t in ts {
        probe.query(t, &[0.5]).unwrap();
    }
    // The model's mean at each phase given the set's observations: a
    // first guess from one neutral observation, then refined, since the
    // observations condition the model too (the misses move with them).
    let mut ys: Vec<[f64; 3]> = vec![[0.0; 3]; ts.len()];
    for _ in 0..30 {
        let mut b = Batch::new(1, 3);
        b.begin_set();
        for (i, &t) in ts.iter().enumerate() {
            b.observe(t, &[0.5], &ys[i]).unwrap();
        }
        for &t in ts {
            b.query(t, &[0.5]).unwrap();
        }
        let p = m.predict(&b).unwrap();
        for (i, y) in ys.iter_mut().enumerate() {
            let mu = p.mean(i);
            *y = [mu[0] + miss[i], mu[1] + 0.5 * miss[i], mu[2] - miss[i]];
        }
    }
    let mut batch = Batch::new(1, 3);
    batch.begin_set();
    for (i, &t) in ts.iter().enumerate() {
        batch.observe(t, &[0.5], &ys[i]).unwrap();
    }
    for g in 0..grid {
        batch.query(g as f64 / (grid - 1) as f64, &[0.5]).unwrap();
    }
    let via = PassThrough::new(m, length)
        .unwrap()
        .predict(&batch)
        .unwrap();
    let plain = m.predict(&batch).unwrap();
    let out = (0..grid)
        .map(|q| std::array::from_fn(|k| via.mean(q)[k] - plain.mean(q)[k]))
        .collect();
    (batch, out)
}

#[test]
fn shortens_the_kernel_only_where_it_must() {
    let m = model(Variant::Both, 7);
    let mut batch = Batch::new(1, 3);
    batch.begin_set();
    for i in 0..8 {
        let t = i as f64 / 7.0;
        batch
            .observe(t, &[0.5], &[(3.0 * t).sin(), t, -t * t])
            .unwrap();
        batch.query(t, &[0.5]).unwrap();
    }
    let miss = |p: &cnmp_core::Prediction| {
        (0..8)
            .flat_map(|o| (0..3).map(move |k| (o, k)))
            .map(|(o, k)| (p.mean(o)[k] - batch.observation_y(o)[k]).abs())
            .fold(0.0, f64::max)
    };
    // A kernel of 2 through 8 observations 1/7 apart is ill-conditioned:
    // a fixed kernel of 2 would miss them (bend_of shows by how much), the
    // pass-through shortens it and meets them.
    let via = PassThrough::new(&m, 2.0).unwrap();
    assert_eq!(via.length(), 2.0);
    let met = via.predict(&batch).unwrap();
    assert!(miss(&met) < 1e-6, "{}", miss(&met));
    let plain = m.predict(&batch).unwrap();
    let ts: Vec<f64> = (0..8).map(|i| i as f64 / 7.0).collect();
    let r: Vec<f64> = (0..8)
        .map(|o| batch.observation_y(o)[0] - plain.mean(o)[0])
        .collect();
    let fixed_miss = (0..8)
        .map(|o| (bend_of(&ts, &r, 2.0, ts[o]) - r[o]).abs())
        .fold(0.0, f64::max);
    assert!(fixed_miss > 1e-4, "{fixed_miss}");
    // One observation, or two far apart with misses that do not swing:
    // the length as given, the plain Gaussian-process interpolant.
    let mut sparse = Batch::new(1, 3);
    sparse.begin_set();
    sparse.observe(0.0, &[0.5], &[1.0, 2.0, 3.0]).unwrap();
    sparse.observe(1.0, &[0.5], &[0.0, 0.0, 0.0]).unwrap();
    for i in 0..=10 {
        sparse.query(i as f64 / 10.0, &[0.5]).unwrap();
    }
    sparse.query(0.0, &[0.5]).unwrap();
    sparse.query(1.0, &[0.5]).unwrap();
    sparse.begin_set();
    sparse.observe(0.3, &[0.5], &[4.0, 4.0, 4.0]).unwrap();
    sparse.query(0.9, &[0.5]).unwrap();
    sparse.query(0.3, &[0.5]).unwrap();
    let via = PassThrough::new(&m, 0.8).unwrap().predict(&sparse).unwrap();
    let plain = m.predict(&sparse).unwrap();
    for k in 0..3 {
        let r0 = [1.0, 2.0, 3.0][k] - plain.mean(11)[k];
        let r1 = -plain.mean(12)[k];
        for i in 0..=10 {
            let want = plain.mean(i)[k] + bend_of(&[0.0, 1.0], &[r0, r1], 0.8, i as f64 / 10.0);
            assert!(
                (via.mean(i)[k] - want).abs() < 1e-9,
                "{k} {i}: {} vs {want}",
                via.mean(i)[k]
            );
        }
        let r = 4.0 - plain.mean(14)[k];
        let want = plain.mean(13)[k] + r / (1.0 + 1e-9) * (-0.5 * (0.6f64 / 0.8).powi(2)).exp();
        assert!((via.mean(13)[k] - want).abs() < 1e-9, "{}", via.mean(13)[k]);
    }
    // Repeated phases are met in the least-squares sense: their mean.
    let mut rep = Batch::new(1, 3);
    rep.begin_set();
    rep.observe(0.3, &[0.0], &[1.0, 1.0, 1.0]).unwrap();
    rep.observe(0.3, &[0.0], &[3.0, 3.0, 3.0]).unwrap();
    rep.query(0.3, &[0.0]).unwrap();
    let pred = PassThrough::new(&m, 2.0).unwrap().predict(&rep).unwrap();
    for k in 0..3 {
        assert!((pred.mean(0)[k] - 2.0).abs() < 1e-3, "{}", pred.mean(0)[k]);
    }
}

/// Two close observations asking for opposite corrections: a kernel of
/// 0.1 through them would swing to many times the misses between and
/// beside them (bend_of shows it); the pass-through's bend stays within
/// the misses' range, and still meets both.
#[test]
fn close_opposite_misses_do_not_swing() {
    let m = model(Variant::Both, 3);
    let ts = [0.5, 0.51];
    let miss = [0.2, -0.2];
    let fixed_peak = (0..=2000)
        .map(|g| bend_of(&ts, &miss, 0.1, g as f64 / 2000.0).abs())
        .fold(0.0, f64::max);
    assert!(fixed_peak > 1.0, "{fixed_peak}");
    let (batch, b) = bends(&m, &ts, &miss, 0.1, 2001);
    let peak = b.iter().map(|x| x[0].abs()).fold(0.0, f64::max);
    assert!(peak <= 0.2 * (1.0 + cnmp_core::OVERSHOOT + 0.1), "{peak}");
    let via = PassThrough::new(&m, 0.1).unwrap();
    let mut at = Batch::new(1, 3);
    at.begin_set();
    for o in 0..2 {
        at.observe(ts[o], &[0.5], batch.observation_y(o)).unwrap();
    }
    for &t in &ts {
        at.query(t, &[0.5]).unwrap();
    }
    let p = via.predict(&at).unwrap();
    for o in 0..2 {
        for k in 0..3 {
            assert!((p.mean(o)[k] - batch.observation_y(o)[k]).abs() < 1e-6);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Any observations at least SAME_PHASE apart, any kernel: the
    /// pass-through's bend on a fine grid stays within
    /// the range of the misses (and zero) widened by OVERSHOOT of the
    /// largest (plus a little: the check grid is coarser than this one).
    #[test]
    fn the_bend_stays_within_the_misses(
        seed in 0u64..1000,
        gaps in prop::collection::vec(0.002f64..0.4, 1..6),
        misses in prop::collection::vec(-1.0f64..1.0, 7),
        length in 0.02f64..2.0,
    ) {
        let m = model(Variant::Both, seed);
        let ts = phases_from(0.1, &gaps);
        let miss = &misses[..ts.len()];
        let (_, b) = bends(&m, &ts, miss, length, 801);
        for k in 0..3 {
            let scale = [1.0, 0.5, -1.0][k];
            let r: Vec<f64> = miss.iter().map(|x| x * scale).collect();
            let lo = r.iter().fold(0.0f64, |a, &x| a.min(x));
            let hi = r.iter().fold(0.0f64, |a, &x| a.max(x));
            let big = r.iter().fold(0.0f64, |a, &x| a.max(x.abs()));
            let slack = (cnmp_core::OVERSHOOT + 0.1) * big + 1e-9;
            for (q, x) in b.iter().enumerate() {
                prop_assert!(x[k] >= lo - slack && x[k] <= hi + slack,
                    "dim {k} query {q}: bend {} outside [{lo}, {hi}] +- {slack} (ts {ts:?})", x[k]);
            }
        }
    }
}
