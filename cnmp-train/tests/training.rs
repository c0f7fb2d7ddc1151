//! The training loop: it learns, it is reproducible, it resumes exactly, and
//! it stops with a clear error when the loss diverges.

use cnmp_core::{Cnmp, Precision};
use cnmp_train::{evaluate, train, Dataset, Error, LrSchedule, ObsNoise, TrainConfig};

fn quick(steps: u64) -> TrainConfig {
    TrainConfig {
        steps,
        validate_every: 100,
        ..TrainConfig::default()
    }
}

#[test]
fn training_lowers_the_validation_error() {
    let data = Dataset::builtin("updown").unwrap();
    let untrained = Cnmp::new(
        cnmp_core::CnmpConfig {
            d_tp: 1,
            d_y: 1,
            ..Default::default()
        },
        0,
    )
    .unwrap();
    let before = evaluate(&untrained, &data).unwrap().selection_mse();
    let report = train(&data, &quick(1500), &mut |_| {}).unwrap();
    assert_eq!(report.steps, 1500);
    assert!(
        report.best_valid_mse < before / 20.0,
        "{} vs {before}",
        report.best_valid_mse
    );
    assert!(report.best_valid_mse < 2e-3, "{}", report.best_valid_mse);
    assert_eq!(report.model.info().skills.len(), 2);
    assert_eq!(report.model.info().skills[1].name, "down");
}

#[test]
fn the_data_driven_choices_travel_with_the_model_and_the_report() {
    let data = Dataset::builtin("updown").unwrap();
    for (noise, expect) in [(ObsNoise::Auto, 0.0), (ObsNoise::Fixed(0.3), 0.3)] {
        let config = TrainConfig {
            obs_noise: noise,
            start_obs: 0.5,
            ..quick(20)
        };
        let report = train(&data, &config, &mut |_| {}).unwrap();
        assert_eq!(report.profile, data.profile(&config));
        assert_eq!(report.profile.obs_noise, expect);
        let info = Cnmp::from_bytes(&report.model.to_bytes())
            .unwrap()
            .info()
            .clone();
        assert_eq!(info.obs_noise, Some(expect));
        assert_eq!(info.start_obs, Some(0.5));
        assert_eq!(info.pass_through, report.profile.pass_through);
        assert_eq!(info.pass_through, data.pass_through_length());
    }
}

#[test]
fn same_seed_same_model() {
    let data = Dataset::builtin("three-skills").unwrap();
    let a = train(&data, &quick(200), &mut |_| {}).unwrap().model;
    let b = train(&data, &quick(200), &mut |_| {}).unwrap().model;
    assert!(a == b, "same seed gave different models");
    let c = train(
        &data,
        &TrainConfig {
            seed: 1,
            ..quick(200)
        },
        &mut |_| {},
    )
    .unwrap()
    .model;
    assert_ne!(a.params(), c.params());
}

#[test]
fn resuming_continues_exactly() {
    resumes_exactly(Precision::F64);
}

#[test]
fn resuming_continues_exactly_in_single_precision() {
    resumes_exactly(Precision::F32);
}

#[test]
fn single_precision_training_learns_as_double_does() {
    // One seed's 1,500 steps are a chaotic path: a last-bit difference in
    // the first steps (f32 against f64, or one instruction set's Adam
    // against another's) ends anywhere within a few times of the other.
    // The mean over seeds is what the precision decides.
    let data = Dataset::builtin("updown").unwrap();
    let run = |precision, seed| {
        let config = TrainConfig {
            precision,
            seed,
            ..quick(1500)
        };
        train(&data, &config, &mut |_| {}).unwrap()
    };
    let (mut single_sum, mut double_sum) = (0.0, 0.0);
    for seed in 0..4 {
        let single = run(Precision::F32, seed);
        let double = run(Precision::F64, seed);
        eprintln!(
            "seed {seed}: f32 {:.3e}, f64 {:.3e}",
            single.best_valid_mse, double.best_valid_mse
        );
        assert!(single.best_valid_mse < 2e-3, "{}", single.best_valid_mse);
        // The model's f64 weights are exactly f32 values.
        assert!(single
            .model
            .params()
            .iter()
            .all(|&p| f64::from(p as f32) == p));
        single_sum += single.best_valid_mse;
        double_sum += double.best_valid_mse;
    }
    assert!(
        single_sum < 3.0 * double_sum,
        "mean f32 {:.3e} against f64 {:.3e}",
        single_sum / 4.0,
        double_sum / 4.0
    );
}

fn resumes_exactly(precision: Precision) {
    let data = Dataset::builtin("updown").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let base = TrainConfig {
        lr_schedule: LrSchedule::Constant,
        precision,
        ..quick(400)
    };
    let straight = dir.path().join("straight.ckpt");
    train(
        &data,
        &TrainConfig {
            checkpoint: Some(straight.clone()),
            ..base.clone()
        },
        &mut |_| {},
    )
    .unwrap();
    let split = dir.path().join("split.ckpt");
    let first = TrainConfig {
        steps: 200,
        checkpoint: Some(split.clone()),
        ..base.clone()
    };
    train(&data, &first, &mut |_| {}).unwrap();
    let mut seen = Vec::new();
    let rest = TrainConfig {
        checkpoint: Some(split.clone()),
        ..base
    };
    let report = cnmp_train::resume(&data, &split, &rest, &mut |p| seen.push(p.step)).unwrap();
    assert_eq!(report.steps, 400);
    assert_eq!(seen.first(), Some(&300));
    // The checkpoint holds the current model: both runs end bit for bit alike.
    let (a, b) = (Cnmp::load(&straight).unwrap(), Cnmp::load(&split).unwrap());
    assert!(a
        .params()
        .iter()
        .zip(b.params())
        .all(|(x, y)| x.to_bits() == y.to_bits()));
}

#[test]
fn divergence_is_an_error_naming_the_step() {
    let data = Dataset::builtin("updown").unwrap();
    let mut config = quick(1000);
    config.adam.lr = 1e300;
    config.lr_schedule = LrSchedule::Constant;
    match train(&data, &config, &mut |_| {}) {
        Err(Error::Diverged {
            step,
            checkpoint: None,
            ..
        }) => assert!((1..=1000).contains(&step)),
        other => panic!("expected divergence, got {other:?}"),
    }
}

#[test]
fn bad_settings_are_errors() {
    let data = Dataset::builtin("updown").unwrap();
    for config in [
        TrainConfig {
            batch_size: 0,
            ..quick(10)
        },
        TrainConfig {
            targets: 0,
            ..quick(10)
        },
        TrainConfig {
            time_budget: Some(-1.0),
            ..quick(10)
        },
        TrainConfig {
            start_obs: f64::NAN,
            ..quick(10)
        },
        TrainConfig {
            start_obs: 1.01,
            ..quick(10)
        },
    ] {
        assert!(matches!(
            train(&data, &config, &mut |_| {}),
            Err(Error::InvalidSetting { .. })
        ));
    }
}
