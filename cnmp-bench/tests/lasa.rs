//! The via-point benchmark: folders load, errors name what is wrong, and on
//! a family of shapes that the start point determines, a trained model
//! conditioned on the start beats the mean demo and meets its via-points.

use std::fmt::Write as _;
use std::path::Path;

use cnmp_bench::lasa::{self, BenchConfig, PROTOCOLS};
use cnmp_bench::{FoldConfig, Folds};
use cnmp_core::PassThroughSetting;
use cnmp_train::{Augment, TrainConfig};

/// Demo `k` of a shape: from (20 + 4k, -10 - 3k) to the origin along a
/// bent path, 120 rows over a duration that differs per demo.
fn write_shape(dir: &Path, demos: usize) {
    std::fs::create_dir_all(dir).unwrap();
    for k in 0..demos {
        let (x0, y0) = (20.0 + 4.0 * k as f64, -10.0 - 3.0 * k as f64);
        let mut s = String::from("t,x,y\n");
        for i in 0..120 {
            let p = i as f64 / 119.0;
            let bend = (std::f64::consts::PI * p).sin() * 5.0;
            let t = p * (2.0 + 0.3 * k as f64);
            writeln!(
                s,
                "{t},{},{}",
                x0 * (1.0 - p) + bend,
                y0 * (1.0 - p) * (1.0 - p)
            )
            .unwrap();
        }
        std::fs::write(dir.join(format!("demo_{k}.csv")), s).unwrap();
    }
}

fn config() -> BenchConfig {
    BenchConfig {
        train: TrainConfig {
            steps: 2500,
            normalise: true,
            augment: Augment::Gaussian {
                fraction: 0.8,
                scale: 1.5,
            },
            ..TrainConfig::default()
        },
        pass_through: PassThroughSetting::Length(0.1),
        folds: FoldConfig {
            time_budget_per_fold: None,
            ..FoldConfig::default()
        },
    }
}

#[test]
fn a_held_out_demo_is_predicted_from_its_via_points() {
    let tmp = tempfile::tempdir().unwrap();
    write_shape(&tmp.path().join("Bent"), 5);
    let shapes = lasa::load_shapes(tmp.path()).unwrap();
    assert_eq!(shapes.len(), 1);
    assert_eq!(shapes[0].name, "Bent");
    // Demo 1 lies between the others: its start says where it goes. (The
    // mean of the other four is demo 2.25 of the family.)
    let (fold, _) = lasa::run_fold(&shapes[0], 1, &config()).unwrap();
    assert_eq!(fold.scores.len(), PROTOCOLS.len());
    for (p, s) in PROTOCOLS.iter().zip(&fold.scores) {
        assert!(s.via_error < 1e-4, "{}: via error {}", p.name, s.via_error);
        assert!(
            s.rmse < 0.5 * fold.mean_demo,
            "{}: {} vs mean demo {}",
            p.name,
            s.rmse,
            fold.mean_demo
        );
    }
    for s in fold.scores.iter().chain(&fold.raw).chain(&fold.promp) {
        assert!((0.0..=1.0).contains(&s.coverage_2std), "{s:?}");
    }
    assert_eq!(fold.promp, lasa::promp_fold(&shapes[0], 1).unwrap());
    let sum = lasa::summarise([&fold]);
    for p in 0..PROTOCOLS.len() {
        assert_eq!(sum.promp[p], fold.promp[p].rmse);
        assert_eq!(sum.coverage_2std[p], fold.scores[p].coverage_2std);
        assert_eq!(sum.ratio_to_promp[p], sum.rmse[p] / sum.promp[p]);
    }
    // The mean demo of this family misses demo 2 by exactly nothing at the
    // end and by the spread of the starts elsewhere: a few millimetres.
    assert!(
        fold.mean_demo > 0.5 && fold.mean_demo < 5.0,
        "{}",
        fold.mean_demo
    );
}

#[test]
fn the_promp_baseline_follows_the_family_from_its_start() {
    let tmp = tempfile::tempdir().unwrap();
    write_shape(&tmp.path().join("Bent"), 5);
    let shapes = lasa::load_shapes(tmp.path()).unwrap();
    // The family is linear in the demo index: a start point says where the
    // rest goes, and a linear-Gaussian model sees that from four demos.
    let promp = lasa::promp_fold(&shapes[0], 1).unwrap();
    assert_eq!(promp.len(), PROTOCOLS.len());
    for (p, s) in PROTOCOLS.iter().zip(&promp) {
        assert!(s.rmse.is_finite() && s.rmse > 0.0, "{}: {s:?}", p.name);
        assert!(s.rmse < 0.5, "{}: {s:?}", p.name);
        // Conditioning with variance 1 leaves the via-points nearly met.
        assert!(s.via_error < 1.0, "{}: {s:?}", p.name);
        assert!((0.0..=1.0).contains(&s.coverage_2std), "{}: {s:?}", p.name);
    }
    let e = lasa::promp_fold(&shapes[0], 5).unwrap_err().to_string();
    assert!(e.contains("no demo 5"), "{e}");
}

#[test]
fn coverage_counts_values_inside_two_std() {
    let mean = [0.0, 0.0, 0.0, 0.0];
    let std = [1.0, 1.0, 0.5, 0.0];
    let held = [2.0, -1.0, 1.5, 0.0];
    // 2 <= 2 and 1 <= 2 inside, 1.5 > 1 outside, 0 <= 0 inside.
    assert_eq!(lasa::coverage_2std(&mean, &std, &held), 0.75);
}

#[test]
fn folds_run_on_threads_in_order() {
    let tmp = tempfile::tempdir().unwrap();
    write_shape(&tmp.path().join("A"), 3);
    write_shape(&tmp.path().join("B"), 3);
    let mut cfg = config();
    cfg.train.steps = 50;
    let seen = std::sync::Mutex::new(0);
    let shapes = lasa::load_shapes(tmp.path()).unwrap();
    cfg.folds.folds = Folds::Only(vec![0, 2]);
    cfg.folds.jobs = 2;
    let out = cnmp_bench::run(&shapes, &cfg, &|_, k, n| {
        assert_eq!(n, 4);
        assert!(k <= 4);
        *seen.lock().unwrap() += 1;
    })
    .unwrap();
    assert_eq!(*seen.lock().unwrap(), 4);
    let order: Vec<(String, usize)> = out.iter().map(|f| (f.shape.clone(), f.held_out)).collect();
    assert_eq!(
        order,
        [
            ("A".into(), 0),
            ("A".into(), 2),
            ("B".into(), 0),
            ("B".into(), 2)
        ]
    );
    let s = lasa::summarise(&out);
    assert_eq!(s.folds, 4);
    assert_eq!(s.rmse.len(), 3);
}

#[test]
fn bad_folders_are_named() {
    let tmp = tempfile::tempdir().unwrap();
    let e = lasa::load_shapes(tmp.path()).unwrap_err().to_string();
    assert!(e.contains("no shape folders"), "{e}");
    write_shape(&tmp.path().join("Two"), 2);
    let e = lasa::load_shapes(tmp.path()).unwrap_err().to_string();
    assert!(e.contains("Two") && e.contains("at least 3"), "{e}");
    std::fs::write(
        tmp.path().join("Two/demo_2.csv"),
        "t,x,y\n0,1,2\n1,1,oops\n",
    )
    .unwrap();
    let e = lasa::load_shapes(tmp.path()).unwrap_err().to_string();
    assert!(e.contains("demo_2.csv") && e.contains('3'), "{e}");
    let e = lasa::load_shapes(&tmp.path().join("missing"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing"), "{e}");
}

#[test]
fn a_fold_past_the_demos_is_an_error() {
    let tmp = tempfile::tempdir().unwrap();
    write_shape(&tmp.path().join("S"), 3);
    let shapes = lasa::load_shapes(tmp.path()).unwrap();
    let e = lasa::run_fold(&shapes[0], 3, &config())
        .unwrap_err()
        .to_string();
    assert!(e.contains("no demo 3"), "{e}");
}
