//! `cnmp bench few-demos` end to end on its synthetic 7-joint set (no data
//! folder needed) and one fold of the shipped Leaf_1 shape, with small step
//! counts: the --json line, the table, and one-line errors naming the flag.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn cnmp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cnmp"))
        .args(args)
        .output()
        .expect("runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn shapes() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/lasa")
}

fn last_json(o: &Output) -> serde_json::Value {
    let out = String::from_utf8_lossy(&o.stdout);
    serde_json::from_str(out.lines().last().expect("a line")).expect("json")
}

#[test]
fn few_demos_json_reports_every_fold_against_the_mean_demo_and_promp() {
    let o = cnmp(&[
        "bench",
        "few-demos",
        "--steps",
        "400",
        "--time-budget-per-fold",
        "30",
        "--jobs",
        "2",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v = last_json(&o);
    assert_eq!(v["folds"], 3, "{v}");
    assert_eq!(v["pass_through"], "auto");
    let folds = v["per_fold"].as_array().unwrap();
    assert_eq!(folds.len(), 3);
    for (k, f) in folds.iter().enumerate() {
        assert_eq!(f["set"], "synthetic-7d");
        assert_eq!(f["held_out"], k);
        assert_eq!(f["steps"], 400);
        // The start is met whatever the model learnt in 400 steps.
        let start = f["start_error"].as_f64().unwrap();
        assert!(start < 1e-6, "fold {k}: start error {start}");
        // The model's own length, recorded at training.
        let l = f["pass_through"].as_f64().unwrap();
        assert!((0.02..=2.0).contains(&l), "fold {k}: length {l}");
        for key in ["cnmp", "model_alone", "mean_demo", "promp"] {
            let r = f[key].as_f64().unwrap();
            assert!(r.is_finite() && r > 0.0, "fold {k}: {key} {r}");
        }
        // The held-out start was moved: 7 joints, not all shifted by 0.
        let shift = f["shift"].as_array().unwrap();
        assert_eq!(shift.len(), 7);
        assert!(shift.iter().any(|s| s.as_f64().unwrap() != 0.0));
        // The mean demo knows nothing of the start.
        assert!(f["mean_demo"].as_f64().unwrap() > 0.1, "{f}");
    }
    let mean = |key: &str| folds.iter().map(|f| f[key].as_f64().unwrap()).sum::<f64>() / 3.0;
    for key in ["cnmp", "model_alone", "mean_demo", "promp"] {
        let overall = v[key].as_f64().unwrap();
        assert!((overall - mean(key)).abs() <= 1e-12 * overall, "{key}");
        assert_eq!(v["per_set"]["synthetic-7d"][key], v[key]);
    }
    assert!(v["start_error_max"].as_f64().unwrap() < 1e-6);
    let beating = folds
        .iter()
        .filter(|f| {
            let c = f["cnmp"].as_f64().unwrap();
            c < f["mean_demo"].as_f64().unwrap() && c < f["promp"].as_f64().unwrap()
        })
        .count();
    assert_eq!(v["folds_beating_both"], beating);
    assert_eq!(v["target_met"], beating == 3);
    let err = stderr(&o);
    assert!(err.contains("[3/3] synthetic-7d demo"), "{err}");
}

#[test]
fn few_demos_table_and_a_lasa_fold() {
    let data = shapes();
    let o = cnmp(&[
        "bench",
        "few-demos",
        "--data",
        data.to_str().unwrap(),
        "--folds",
        "1",
        "--steps",
        "200",
        "--pass-through",
        "0.3",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    // One fold per set, then a summary per set and `all`.
    assert_eq!(
        out.lines().filter(|l| l.starts_with("Leaf_1 ")).count(),
        2,
        "{out}"
    );
    assert_eq!(
        out.lines()
            .filter(|l| l.starts_with("synthetic-7d "))
            .count(),
        2,
        "{out}"
    );
    let all = out
        .lines()
        .find(|l| l.starts_with("all "))
        .expect("all row");
    assert!(all.contains("met") || all.contains("missed"), "{all}");
    assert!(out.contains("worst/promp"), "{out}");
    // The length given is used.
    assert!(
        out.lines()
            .filter(|l| l.starts_with("Leaf_1 "))
            .any(|l| l.contains(" 0.300 ")),
        "{out}"
    );
}

#[test]
fn few_demos_bad_input_is_one_line_naming_the_flag() {
    let data = shapes();
    let d = data.to_str().unwrap();
    let cases: [(&[&str], &str); 9] = [
        (&["--margin", "-1"], "--margin"),
        (&["--margin", "nan"], "--margin"),
        (
            &["--pass-through", "sideways"],
            "--pass-through: `sideways`",
        ),
        (&["--pass-through", "-0.5"], "--pass-through"),
        (&["--folds", "3"], "no demo 3"),
        (&["--folds", "0,x"], "--folds: `x`"),
        (&["--time-budget-per-fold", "0"], "--time-budget-per-fold"),
        (&["--jobs", "0"], "--jobs"),
        (&["--synthetic-seed", "x"], "--synthetic-seed"),
    ];
    for (extra, needle) in cases {
        let mut args = vec!["bench", "few-demos"];
        args.extend_from_slice(extra);
        let o = cnmp(&args);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {}", stderr(&o));
        let err = stderr(&o);
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(err.contains(needle), "`{needle}` not in {err}");
    }
    let o = cnmp(&["bench", "few-demos", "--no-synthetic"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--no-synthetic"), "{}", stderr(&o));
    let o = cnmp(&["bench", "few-demos", "--data", "/no/such/dir"]);
    assert_ne!(o.status.code(), Some(0));
    assert!(stderr(&o).contains("/no/such/dir"), "{}", stderr(&o));
    // --folds is checked against every set before anything trains.
    let o = cnmp(&["bench", "few-demos", "--data", d, "--folds", "5"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("no demo 5"), "{}", stderr(&o));
}
