//! The few-demos benchmark through the public API, on its synthetic set
//! with small step counts, and the pass-through length training records.

use cnmp_bench::few_demos::{self, FewConfig, DEMOS, START_TOLERANCE, SYNTHETIC_DIMS};
use cnmp_bench::lasa::PHASES;
use cnmp_bench::Folds;
use cnmp_core::{Batch, PassThrough, PassThroughSetting, Predictor};
use cnmp_train::profile::{
    FEW_DEMOS_OBS_NOISE, PASS_THROUGH_MAX, PASS_THROUGH_MIN, START_EXPLAINS,
};
use cnmp_train::{train, Dataset, ObsNoise, TrainConfig};

fn quick(steps: u64) -> FewConfig {
    let mut config = FewConfig {
        train: TrainConfig {
            steps,
            validate_every: steps,
            ..TrainConfig::default()
        },
        ..FewConfig::default()
    };
    // The step count alone: a loaded machine must not cut a fold short.
    config.folds.time_budget_per_fold = None;
    config
}

#[test]
fn a_fold_meets_the_start_and_scores_every_baseline() {
    let set = few_demos::synthetic(0);
    let (fold, model) = few_demos::run_fold(&set, 2, &quick(300)).unwrap();
    assert_eq!(
        (fold.set.as_str(), fold.held_out, fold.steps),
        ("synthetic-7d", 2, 300)
    );
    assert!(fold.start_error < START_TOLERANCE, "{fold:?}");
    // The model alone misses a start outside its demos' range.
    assert!(fold.raw_start_error > 1e-3, "{fold:?}");
    // The length used is the one training recorded from the two training
    // demos.
    let mut training = set.data.clone();
    training.demos.remove(2);
    let recorded = training.pass_through_length().unwrap();
    assert_eq!(model.info().pass_through, Some(recorded));
    assert_eq!(fold.length, Some(recorded));
    assert!((PASS_THROUGH_MIN..=PASS_THROUGH_MAX).contains(&recorded));
    for r in [fold.rmse, fold.raw_rmse, fold.mean_demo, fold.promp] {
        assert!(r.is_finite() && r > 0.0, "{fold:?}");
    }
    assert_eq!(fold.shift.len(), SYNTHETIC_DIMS);

    // The fold's CNMP score is the model's prediction from the shifted
    // start, through a pass-through of the recorded length.
    let held = set.data.demos[2].resample(PHASES);
    let start: Vec<f64> = (0..SYNTHETIC_DIMS)
        .map(|k| held[k] + fold.shift[k])
        .collect();
    let grid: Vec<f64> = (0..PHASES)
        .map(|i| i as f64 / (PHASES - 1) as f64)
        .collect();
    let mut batch = Batch::new(0, SYNTHETIC_DIMS);
    batch
        .push_trajectory([(0.0, start.as_slice())], &[], &grid)
        .unwrap();
    let pred = PassThrough::new(&model, recorded)
        .unwrap()
        .predict(&batch)
        .unwrap();
    let shifted: Vec<f64> = held
        .iter()
        .enumerate()
        .map(|(j, v)| v + fold.shift[j % SYNTHETIC_DIMS])
        .collect();
    let rmse = cnmp_bench::lasa::rmse(&pred.mean, &shifted, SYNTHETIC_DIMS);
    assert!(
        (rmse - fold.rmse).abs() <= 1e-12 * rmse,
        "{rmse} vs {}",
        fold.rmse
    );

    // Off scores the model alone.
    let off = FewConfig {
        pass_through: PassThroughSetting::Off,
        ..quick(300)
    };
    let (alone, _) = few_demos::run_fold(&set, 2, &off).unwrap();
    assert_eq!(alone.length, None);
    assert_eq!(alone.rmse, fold.raw_rmse);
    assert_eq!(alone.start_error, fold.raw_start_error);
}

#[test]
fn run_keeps_fold_order_and_summaries_agree() {
    let sets = [few_demos::synthetic(5)];
    let seen = std::sync::Mutex::new(Vec::new());
    let mut config = quick(150);
    config.folds.folds = Folds::Only(vec![1, 0]);
    config.folds.jobs = 2;
    let results = cnmp_bench::run(&sets, &config, &|f, k, n| {
        seen.lock().unwrap().push((f.held_out, k, n));
    })
    .unwrap();
    assert_eq!(
        results.iter().map(|f| f.held_out).collect::<Vec<_>>(),
        [1, 0]
    );
    let mut seen = seen.into_inner().unwrap();
    seen.sort();
    assert_eq!(seen.len(), 2);
    assert!(seen.iter().all(|s| s.2 == 2));
    let s = few_demos::summarise(&results);
    assert_eq!(s.folds, 2);
    assert!((s.rmse - (results[0].rmse + results[1].rmse) / 2.0).abs() < 1e-12);
    assert!(s.start_error_max < START_TOLERANCE);
    assert_eq!(s.target_met, results.iter().all(|f| f.target_met()));
}

#[test]
fn bad_folds_and_sets_are_errors_naming_them() {
    let set = few_demos::synthetic(0);
    let e = few_demos::run_fold(&set, DEMOS, &quick(10))
        .unwrap_err()
        .to_string();
    assert!(e.contains("no demo 3"), "{e}");
    let mut one = set.clone();
    one.data.demos.truncate(1);
    let e = few_demos::run_fold(&one, 0, &quick(10))
        .unwrap_err()
        .to_string();
    assert!(e.contains("at least 2"), "{e}");
    let e = few_demos::lasa_sets("/no/such/dir".as_ref())
        .unwrap_err()
        .to_string();
    assert!(e.contains("/no/such/dir"), "{e}");
}

#[test]
fn lasa_sets_keep_the_first_three_demos_of_each_shape() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/lasa");
    let sets = few_demos::lasa_sets(dir.as_ref()).unwrap();
    let full = cnmp_bench::lasa::load_shapes(dir.as_ref()).unwrap();
    assert_eq!(sets.len(), full.len());
    for (s, f) in sets.iter().zip(&full) {
        assert_eq!(s.data.demos.len(), DEMOS);
        assert_eq!(s.data.demos[..], f.data.demos[..DEMOS]);
    }
}

#[test]
fn training_records_the_length_chosen_from_the_demos() {
    let data = Dataset::builtin("updown").unwrap();
    let config = TrainConfig {
        steps: 20,
        validate_every: 20,
        ..TrainConfig::default()
    };
    let model = train(&data, &config, &mut |_| {}).unwrap().model;
    assert_eq!(model.info().pass_through, data.pass_through_length());
    assert_eq!(model.info().pass_through, Some(PASS_THROUGH_MAX));
    // Every score is finite and the recorded length has the least.
    let scores = data.pass_through_scores().unwrap();
    let best = scores.iter().map(|s| s.1).fold(f64::INFINITY, f64::min);
    assert!(scores.iter().all(|s| s.1.is_finite()));
    assert_eq!(
        scores.iter().find(|s| s.1 == best).unwrap().0,
        PASS_THROUGH_MAX
    );
}

#[test]
fn two_human_demos_get_the_few_demos_noise_and_offset_pairs_none() {
    // Every fold of the repository's LASA shape: two human demos, whose
    // starts do not explain how they differ.
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/lasa");
    for set in few_demos::lasa_sets(dir.as_ref()).unwrap() {
        for held in 0..DEMOS {
            let mut data = set.data.clone();
            data.demos.remove(held);
            let r = data.start_unexplained().unwrap();
            assert!(r > START_EXPLAINS, "{} fold {held}: {r}", set.name);
            assert_eq!(ObsNoise::Auto.resolve(&data), FEW_DEMOS_OBS_NOISE);
        }
    }
    // `three-skills`: two demos per skill, a constant offset apart.
    let skills = Dataset::builtin("three-skills").unwrap();
    assert!(skills.start_unexplained().unwrap() < 1e-12);
    assert_eq!(ObsNoise::Auto.resolve(&skills), 0.0);
    // Six demos of a shape: the leave-one-out test decides instead.
    let six = cnmp_bench::lasa::load_shapes(dir.as_ref()).unwrap();
    assert_eq!(six[0].data.start_unexplained(), None);
}
