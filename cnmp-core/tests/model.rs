//! Prediction invariants and model files.

use cnmp_core::{
    Batch, Cnmp, CnmpConfig, Container, Error, ModelInfo, Normaliser, Observation, Predictor,
    Query, Skill, Variant,
};
use proptest::prelude::*;

fn model(variant: Variant) -> Cnmp {
    let c = CnmpConfig {
        variant,
        d_tp: 2,
        d_y: 2,
        ..Default::default()
    };
    let info = ModelInfo {
        value_names: vec!["x".into(), "y".into()],
        tp_names: vec!["a".into(), "b".into()],
        skills: vec![Skill {
            name: "up".into(),
            tp: vec![1.0, 0.0],
        }],
        ..Default::default()
    };
    Cnmp::new(c, 11)
        .unwrap()
        .with_info(info)
        .unwrap()
        .with_normaliser(Normaliser {
            shift: vec![0.5, -3.0],
            scale: vec![2.0, 0.25],
        })
        .unwrap()
}

fn queries(tp: &[f64]) -> Vec<Query> {
    (0..20)
        .map(|i| Query::new(i as f64 / 19.0, tp.to_vec()))
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// The mean over observations makes the prediction independent of their order.
    #[test]
    fn permutation_invariance(
        obs in prop::collection::vec((0.0f64..1.0, -2.0f64..2.0, -2.0f64..2.0), 1..6),
        shift in 0usize..6,
        variant in prop::sample::select(Variant::ALL.to_vec()),
    ) {
        let m = model(variant);
        let tp = [0.3, 0.7];
        let o: Vec<Observation> = obs.iter().map(|&(t, a, b)| Observation::new(t, tp, [a, b])).collect();
        let mut r = o.clone();
        r.rotate_left(shift % o.len());
        r.reverse();
        let p1 = m.predict_one(&o, &queries(&tp)).unwrap();
        let p2 = m.predict_one(&r, &queries(&tp)).unwrap();
        for (a, b) in p1.mean.iter().zip(&p2.mean).chain(p1.std.iter().zip(&p2.std)) {
            prop_assert!((a - b).abs() <= 1e-12 * (1.0 + a.abs()));
        }
    }

    /// The single-precision copy predicts what the model does, to f32's
    /// precision, for every variant and any sets.
    #[test]
    fn f32_copy_matches_the_model(
        sets in prop::collection::vec(
            prop::collection::vec((0.0f64..1.0, -2.0f64..2.0, -4.0f64..4.0), 1..5),
            1..6,
        ),
        variant in prop::sample::select(Variant::ALL.to_vec()),
    ) {
        let m = model(variant);
        let fast = m.cast::<f32>();
        // One type: the settings, names and normalisation are the model's,
        // and only the weights are rounded (widening back is exact).
        prop_assert_eq!(fast.config(), m.config());
        prop_assert_eq!(fast.info(), m.info());
        prop_assert_eq!(fast.normaliser(), m.normaliser());
        prop_assert_eq!(&fast.cast::<f64>().cast::<f32>(), &fast);
        prop_assert_eq!(fast.precision(), cnmp_core::Precision::F32);
        let mut batch = Batch::new(2, 2);
        for (k, obs) in sets.iter().enumerate() {
            let tp = [k as f64 * 0.3, 1.0 - k as f64 * 0.2];
            let o: Vec<Observation> = obs.iter().map(|&(t, a, b)| Observation::new(t, tp, [a, b])).collect();
            batch.push_set(&o, &queries(&tp)).unwrap();
        }
        let (a, b) = (m.predict(&batch).unwrap(), fast.predict(&batch).unwrap());
        // Data scales 2 and 0.25 (the normaliser): errors relative to them.
        for (i, (x, y)) in a.mean.iter().zip(&b.mean).chain(a.std.iter().zip(&b.std)).enumerate() {
            let scale = if i % 2 == 0 { 2.0 } else { 0.25 };
            prop_assert!((x - y).abs() < 1e-5 * scale * (1.0 + x.abs()), "{} vs {}", x, y);
        }
        // And it checks its input as the model does.
        let mut bad = Batch::new(1, 2);
        bad.begin_set();
        bad.observe(0.0, &[0.0], &[0.0, 0.0]).unwrap();
        prop_assert!(fast.predict(&bad).is_err());
    }

    /// A batch large enough to be predicted in chunks of sets (more than
    /// 256 queries), with a set larger than a chunk among them, gives what
    /// each set gives alone, in both precisions.
    #[test]
    fn chunked_batches_match_single_sets(
        sizes in prop::collection::vec((1usize..6, 1usize..40), 8..30),
        big in 0usize..8,
        variant in prop::sample::select(Variant::ALL.to_vec()),
    ) {
        let m = model(variant);
        let fast = m.cast::<f32>();
        let mut batch = Batch::new(2, 2);
        let mut sets = Vec::new();
        for (s, &(n_obs, n_q)) in sizes.iter().enumerate() {
            let n_q = if s == big { 300 } else { n_q };
            let tp = [s as f64 * 0.1, 0.5];
            let obs: Vec<Observation> = (0..n_obs)
                .map(|k| Observation::new(k as f64 / 6.0, tp, [s as f64 * 0.01, -(k as f64)]))
                .collect();
            let q: Vec<Query> = (0..n_q).map(|i| Query::new(i as f64 / n_q as f64, tp.to_vec())).collect();
            batch.push_set(&obs, &q).unwrap();
            sets.push((obs, q));
        }
        prop_assert!(batch.n_queries() > 256);
        // f32 sums in another order where the matrices' shapes differ.
        for (p, tol) in [(&m as &dyn Predictor, 1e-12), (&fast, 1e-5)] {
            let all = p.predict(&batch).unwrap();
            for (s, (obs, q)) in sets.iter().enumerate() {
                let one = p.predict_one(obs, q).unwrap();
                for (k, i) in all.set_range(s).enumerate() {
                    for d in 0..2 {
                        let (a, b) = (all.mean(i)[d], one.mean(k)[d]);
                        prop_assert!((a - b).abs() < tol * (1.0 + a.abs()), "{} vs {}", a, b);
                        let (a, b) = (all.std(i)[d], one.std(k)[d]);
                        prop_assert!((a - b).abs() < tol * (1.0 + a.abs()), "{} vs {}", a, b);
                    }
                }
            }
        }
    }

    /// Many sets in one batch give exactly what each set gives alone.
    #[test]
    fn batched_sets_match_single_sets(seed in 0u64..1000) {
        let m = model(Variant::Both);
        let mut batch = Batch::new(2, 2);
        let mut singles = Vec::new();
        for s in 0..4 {
            let tp = [s as f64 * 0.25, (seed % 7) as f64 * 0.1];
            let obs: Vec<Observation> = (0..=s)
                .map(|k| Observation::new(k as f64 * 0.2, tp, [seed as f64 * 1e-3, k as f64]))
                .collect();
            let q = queries(&tp);
            batch.push_set(&obs, &q).unwrap();
            singles.push(m.predict_one(&obs, &q).unwrap());
        }
        let all = m.predict(&batch).unwrap();
        for (s, single) in singles.iter().enumerate() {
            for (k, q) in all.set_range(s).enumerate() {
                for d in 0..2 {
                    prop_assert!((all.mean(q)[d] - single.mean(k)[d]).abs() < 1e-12);
                    prop_assert!((all.std(q)[d] - single.std(k)[d]).abs() < 1e-12);
                }
            }
        }
    }

    /// Sets that share observations (as the executor's two sets of a tick
    /// share the start and the goal, and the prediction encodes each
    /// distinct observation once) give, to the bit, what each set gives
    /// alone, in both precisions and every variant.
    #[test]
    fn shared_observations_predict_as_each_set_alone(
        shared in prop::collection::vec((0.0f64..1.0, -2.0f64..2.0, -2.0f64..2.0), 1..3),
        own in prop::collection::vec((0.0f64..1.0, -2.0f64..2.0), 1..3),
        variant in prop::sample::select(Variant::ALL.to_vec()),
    ) {
        let m = model(variant);
        let fast = m.cast::<f32>();
        let tp = [0.3, -0.2];
        let mut batch = Batch::new(2, 2);
        let mut sets = Vec::new();
        for (s, &(t, v)) in own.iter().enumerate() {
            let mut obs: Vec<Observation> = shared
                .iter()
                .map(|&(t, a, b)| Observation::new(t, tp, [a, b]))
                .collect();
            obs.push(Observation::new(t, tp, [v, s as f64]));
            let q = queries(&tp);
            batch.push_set(&obs, &q).unwrap();
            sets.push((obs, q));
        }
        prop_assert!(batch.n_observations() <= 8);
        for p in [&m as &dyn Predictor, &fast] {
            let all = p.predict(&batch).unwrap();
            for (s, (obs, q)) in sets.iter().enumerate() {
                let one = p.predict_one(obs, q).unwrap();
                for (k, i) in all.set_range(s).enumerate() {
                    prop_assert_eq!(all.mean(i), one.mean(k));
                    prop_assert_eq!(all.std(i), one.std(k));
                }
            }
        }
    }
}

#[test]
fn save_load_predicts_bit_for_bit() {
    let dir = std::env::temp_dir().join(format!("cnmp-core-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for variant in Variant::ALL {
        let m = model(variant);
        let path = dir.join(format!("{variant}.cnmp"));
        m.save(&path).unwrap();
        let back = Cnmp::load(&path).unwrap();
        assert_eq!(back, m);
        let obs = [Observation::new(0.1, [1.0, 0.0], [0.3, -0.4])];
        let a = m.predict_one(&obs, &queries(&[1.0, 0.0])).unwrap();
        let b = back.predict_one(&obs, &queries(&[1.0, 0.0])).unwrap();
        assert!(a
            .mean
            .iter()
            .zip(&b.mean)
            .all(|(x, y)| x.to_bits() == y.to_bits()));
        assert!(a
            .std
            .iter()
            .zip(&b.std)
            .all(|(x, y)| x.to_bits() == y.to_bits()));
        assert_eq!(back.info().skills[0].name, "up");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn broken_files_are_errors() {
    let bytes = model(Variant::Both).to_container().to_bytes();
    let p = std::path::Path::new("m.cnmp");
    for cut in [0, 5, 8, 100, bytes.len() / 2, bytes.len() - 1] {
        let e = Container::from_bytes(&bytes[..cut], p).unwrap_err();
        assert!(matches!(e, Error::Format { .. }), "cut {cut}: {e}");
    }
    let mut corrupt = bytes.clone();
    let n = corrupt.len();
    corrupt[n - 3] ^= 0x40;
    let e = Container::from_bytes(&corrupt, p).unwrap_err();
    assert!(e.to_string().contains("checksum"), "{e}");

    let mut c = model(Variant::Both).to_container();
    c.metadata.insert("format_version".into(), "99".into());
    let mut back = Container::from_bytes(&c.to_bytes(), p).unwrap();
    let e = Cnmp::from_container(&mut back, p).unwrap_err();
    assert!(matches!(e, Error::Version { found: 99, .. }), "{e}");

    let mut c = model(Variant::Both).to_container();
    c.tensors.remove("decoder.2.bias");
    let e = Cnmp::from_container(&mut c, p).unwrap_err();
    assert!(e.to_string().contains("decoder.2.bias"), "{e}");
}

#[test]
fn bad_inputs_are_errors() {
    // Recorded skill speeds must name a skill and give one finite speed
    // per dimension.
    let with_speeds = |name: &str, v: Vec<f64>| {
        let mut info = model(Variant::Both).info().clone();
        info.speeds.insert(name.into(), v);
        model(Variant::Both).with_info(info)
    };
    assert!(with_speeds("up", vec![0.5, 1.0]).is_ok());
    assert!(with_speeds("nope", vec![0.5, 1.0]).is_err());
    assert!(with_speeds("up", vec![0.5]).is_err());
    assert!(with_speeds("up", vec![0.5, f64::NAN]).is_err());
    assert!(with_speeds("up", vec![-1.0, 0.0]).is_err());

    let m = model(Variant::Both);
    let mut b = Batch::new(2, 2);
    assert!(matches!(
        b.observe(0.0, &[1.0], &[0.0, 0.0]),
        Err(Error::DimensionMismatch {
            expected: 2,
            found: 1,
            ..
        })
    ));
    assert!(matches!(
        b.observe(f64::NAN, &[1.0, 0.0], &[0.0, 0.0]),
        Err(Error::NonFinite { .. })
    ));
    b.begin_set();
    b.query(0.5, &[1.0, 0.0]).unwrap();
    assert!(matches!(
        m.predict(&b),
        Err(Error::EmptyConditions { set: 0 })
    ));
    let wrong = Batch::new(1, 2);
    assert!(matches!(
        m.predict(&wrong),
        Err(Error::DimensionMismatch { .. })
    ));
    let bad = CnmpConfig {
        d_y: 0,
        ..Default::default()
    };
    assert!(matches!(
        Cnmp::new(bad, 0),
        Err(Error::InvalidConfig { .. })
    ));
}
