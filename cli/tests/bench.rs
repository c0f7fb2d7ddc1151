//! `cnmp bench lasa` end to end on the real Leaf_1 shape shipped in
//! `data/lasa`: the --json line (with the ProMP baseline, the coverage and
//! the ratio to ProMP, the smoothness), the via-points met, the tables, and
//! one-line errors.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn cnmp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cnmp"))
        .args(args)
        .output()
        .expect("runs")
}

fn shapes() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/lasa")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn bench_lasa_reports_every_protocol_and_meets_the_via_points() {
    let data = shapes();
    let o = cnmp(&[
        "bench",
        "lasa",
        "--data",
        data.to_str().unwrap(),
        "--folds",
        "1,4",
        "--time-budget-per-fold",
        "60",
        "--steps",
        "8000",
        "--jobs",
        "2",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    let v: serde_json::Value = serde_json::from_str(out.lines().last().unwrap()).unwrap();
    let mean_demo = v["mean_demo"].as_f64().unwrap();
    for p in ["start", "start_mid", "three"] {
        let r = v[p].as_f64().unwrap();
        assert!(
            r > 0.0 && r < mean_demo,
            "{p}: {r} vs mean demo {mean_demo}"
        );
        assert_eq!(v["per_shape"]["Leaf_1"][p].as_f64().unwrap(), r);
        // Fold by fold, in the order of the folds asked for.
        let folds = v["per_fold"].as_array().unwrap();
        let held: Vec<u64> = folds
            .iter()
            .map(|f| f["held_out"].as_u64().unwrap())
            .collect();
        assert_eq!(held, [1, 4]);
        let mean: f64 = folds.iter().map(|f| f[p].as_f64().unwrap()).sum::<f64>() / 2.0;
        assert!(
            (mean - r).abs() <= 1e-12 * r,
            "{p}: folds' mean {mean} vs {r}"
        );
        assert!(folds.iter().all(|f| f["shape"] == "Leaf_1"));
        assert!(v["model_alone"][p].as_f64().unwrap() > 0.0);
        // The ProMP baseline, the CNMP's 2-std coverage and their ratio,
        // overall and per shape (one shape here: the same numbers).
        for o in [&v, &v["per_shape"]["Leaf_1"]] {
            let promp = o["promp"][p].as_f64().unwrap();
            assert!(promp.is_finite() && promp > 0.0, "{p}: ProMP {promp}");
            assert!(
                promp < mean_demo,
                "{p}: ProMP {promp} vs mean demo {mean_demo}"
            );
            let cov = o["coverage_2std"][p].as_f64().unwrap();
            assert!((0.0..=1.0).contains(&cov), "{p}: coverage {cov}");
            let ratio = o["ratio_to_promp"][p].as_f64().unwrap();
            let rmse = o[p].as_f64().unwrap();
            assert!(
                (ratio - rmse / promp).abs() <= 1e-12 * ratio,
                "{p}: ratio {ratio} vs {rmse} / {promp}"
            );
        }
    }
    // The bench's own ProMP scores what ../shared/reference/lasa_promp.py
    // (movement_primitives 0.9.1) scores on these two folds.
    for (p, python) in [
        ("start", 3.2204660720641147),
        ("start_mid", 2.9782095883412283),
        ("three", 1.8718526721549495),
    ] {
        let rust = v["promp"][p].as_f64().unwrap();
        assert!((rust - python).abs() < 1e-9, "{p}: {rust} vs {python}");
    }
    assert_eq!(v["folds"], 2);
    assert!(v["via_error_max"].as_f64().unwrap() < 1e-3, "{v}");
    // Progress went to stderr, one line per fold.
    let err = stderr(&o);
    assert!(err.contains("[2/2] Leaf_1 demo"), "{err}");
}

#[test]
fn bench_lasa_table_shows_promp_ratio_and_coverage() {
    let data = shapes();
    let o = cnmp(&[
        "bench",
        "lasa",
        "--data",
        data.to_str().unwrap(),
        "--folds",
        "0",
        "--time-budget-per-fold",
        "5",
        "--steps",
        "100",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    let header = out
        .lines()
        .find(|l| l.starts_with("ProMP"))
        .unwrap_or_else(|| panic!("no ProMP table in {out}"));
    assert!(
        header.contains("CNMP / ProMP") && header.contains("2-std coverage"),
        "{header}"
    );
    assert!(
        out.lines()
            .any(|l| l.starts_with("largest v-jump/demo") && l.contains("jerk")),
        "{out}"
    );
    // Each of the three tables has a Leaf_1 row and an `all` row.
    assert_eq!(
        out.lines().filter(|l| l.starts_with("Leaf_1")).count(),
        3,
        "{out}"
    );
    assert_eq!(
        out.lines().filter(|l| l.starts_with("all ")).count(),
        3,
        "{out}"
    );
    assert!(stderr(&o).contains("ProMP "), "{}", stderr(&o));
}

#[test]
fn bench_lasa_bad_input_is_one_line() {
    let data = shapes();
    let d = data.to_str().unwrap();
    let cases: [(&[&str], &str); 8] = [
        (&["--folds", "0,x"], "--folds: `x`"),
        (&["--folds", "9"], "no demo 9"),
        (&["--time-budget-per-fold", "0"], "--time-budget-per-fold"),
        (&["--augment", "convex:7"], "--augment"),
        (
            &["--obs-noise", "loud"],
            "--obs-noise: `loud` is not `auto` or a number",
        ),
        (&["--obs-noise=-1"], "--obs-noise: `-1`"),
        (
            &["--start-obs", "1.5"],
            "--start-obs: `1.5` is not a probability in [0, 1]",
        ),
        (&["--start-obs", "NaN"], "--start-obs: `NaN`"),
    ];
    for (extra, needle) in cases {
        let mut args = vec!["bench", "lasa", "--data", d];
        args.extend_from_slice(extra);
        let o = cnmp(&args);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {}", stderr(&o));
        let err = stderr(&o);
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(err.contains(needle), "`{needle}` not in {err}");
    }
    let o = cnmp(&["bench", "lasa", "--data", "/no/such/dir"]);
    assert_ne!(o.status.code(), Some(0));
    assert!(stderr(&o).contains("/no/such/dir"), "{}", stderr(&o));
}

/// The default (smooth) network meets the smoothness bars (the
/// largest velocity jump at most 2x the demo's, the integrated squared jerk
/// at most 3x); the thesis's ReLU network, chains of straight segments
/// whose velocity jumps at every kink, does not.
#[test]
fn bench_lasa_default_meets_the_smoothness_bars_and_relu_does_not() {
    let data = shapes();
    for (extra, smooth) in [
        (vec![], true),
        (
            vec!["--activation", "relu", "--phase-scale", "torch"],
            false,
        ),
    ] {
        let mut args = vec![
            "bench",
            "lasa",
            "--data",
            data.to_str().unwrap(),
            "--folds",
            "1",
            "--steps",
            "2000",
            "--json",
        ];
        args.extend(extra);
        let o = cnmp(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let out = String::from_utf8_lossy(&o.stdout);
        let v: serde_json::Value = serde_json::from_str(out.lines().last().unwrap()).unwrap();
        for p in ["start", "start_mid", "three"] {
            let m = &v["smoothness_max"][p];
            let jump = m["velocity_jump_ratio"].as_f64().unwrap();
            let jerk = m["jerk_ratio"].as_f64().unwrap();
            assert!(jump > 0.0 && jerk > 0.0, "{p}: {m}");
            assert_eq!(jump <= 2.0 && jerk <= 3.0, smooth, "{p}: {m}");
            assert_eq!(&v["per_shape"]["Leaf_1"]["smoothness_max"][p], m);
        }
    }
}

/// With --steps and no --time-budget-per-fold the folds train by the step
/// count alone: the same command gives the same numbers (a clock budget
/// would pace the learning-rate schedule by the machine's speed), and the
/// start line says so.
#[test]
fn bench_lasa_at_a_fixed_step_count_is_reproducible() {
    let data = shapes();
    let run = || {
        let o = cnmp(&[
            "bench",
            "lasa",
            "--data",
            data.to_str().unwrap(),
            "--folds",
            "2",
            "--steps",
            "200",
            "--json",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(
            stderr(&o).contains("the step count alone per fold"),
            "{}",
            stderr(&o)
        );
        let out = String::from_utf8_lossy(&o.stdout).into_owned();
        let mut v: serde_json::Value = serde_json::from_str(out.lines().last().unwrap()).unwrap();
        v.as_object_mut().unwrap().remove("seconds_per_fold");
        // The seconds each fold trained: the one field that is the clock's.
        for f in v["per_fold"].as_array_mut().unwrap() {
            assert!(f.as_object_mut().unwrap().remove("seconds").is_some());
        }
        v
    };
    let (a, b) = (run(), run());
    assert_eq!(a["steps_per_fold"], 200.0);
    assert_eq!(a, b);
}
