//! `cnmp plan` end to end, on an untrained model with three stored skills.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use cnmp_core::{Cnmp, CnmpConfig, ModelInfo, Skill};

fn model(dir: &Path) -> PathBuf {
    let config = CnmpConfig {
        d_tp: 3,
        d_y: 1,
        encoder_hidden: vec![16],
        representation: 16,
        decoder_hidden: vec![16],
        ..Default::default()
    };
    let mut info = ModelInfo::unnamed(3, 1);
    info.value_names = vec!["y".into()];
    info.skills = ["line", "parabola", "sine"]
        .iter()
        .enumerate()
        .map(|(i, n)| Skill {
            name: n.to_string(),
            tp: (0..3).map(|j| if i == j { 1.0 } else { 0.0 }).collect(),
        })
        .collect();
    let path = dir.join("m.cnmp");
    Cnmp::new(config, 5)
        .unwrap()
        .with_info(info)
        .unwrap()
        .save(&path)
        .unwrap();
    path
}

fn cnmp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cnmp"))
        .args(args)
        .output()
        .unwrap()
}

fn json(out: &Output) -> serde_json::Value {
    let stdout = String::from_utf8_lossy(&out.stdout);
    serde_json::from_str(stdout.lines().last().expect("a JSON line")).unwrap()
}

fn err(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).to_string()
}

#[test]
fn plans_every_sequence_and_writes_the_trajectory() {
    let dir = tempfile::tempdir().unwrap();
    let m = model(dir.path());
    let csv = dir.path().join("plan.csv");
    let tree = dir.path().join("tree.png");
    let out = cnmp(&[
        "plan",
        "--model",
        m.to_str().unwrap(),
        "--start",
        "0.5",
        "--depth",
        "3",
        "--out",
        csv.to_str().unwrap(),
        "--tree",
        tree.to_str().unwrap(),
        "--json",
    ]);
    assert!(out.status.success(), "{}", err(&out));
    let v = json(&out);
    assert_eq!(v["leaves"], 27);
    assert_eq!(v["sequences_kept"], 27);
    assert_eq!(v["expanded"], 39);
    assert_eq!(v["pruned"], 0);
    assert_eq!(v["plan"].as_array().unwrap().len(), 3);
    assert!(v["seconds"].as_f64().unwrap() >= 0.0);
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next().unwrap(), "t,skill,y_mean,y_std");
    assert_eq!(lines.count(), 600);
    assert!(tree.metadata().unwrap().len() > 1000);

    // The same search in the model's own precision: the same plan, the
    // trajectory within f32's rounding of the data's scale.
    let csv64 = dir.path().join("plan64.csv");
    let out = cnmp(&[
        "plan",
        "--model",
        m.to_str().unwrap(),
        "--start",
        "0.5",
        "--depth",
        "3",
        "--precision",
        "f64",
        "--out",
        csv64.to_str().unwrap(),
        "--json",
    ]);
    assert!(out.status.success(), "{}", err(&out));
    assert_eq!(json(&out)["plan"], v["plan"]);
    let column = |path: &Path| -> Vec<f64> {
        std::fs::read_to_string(path)
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(2).unwrap().parse().unwrap())
            .collect()
    };
    let (a, b) = (column(&csv), column(&csv64));
    assert_eq!(a.len(), b.len());
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(worst > 0.0 && worst < 1e-4, "{worst}");

    // A pruner that removes everything: the counts, then exit code 1.
    let out = cnmp(&[
        "plan",
        "--model",
        m.to_str().unwrap(),
        "--start",
        "0.5",
        "--depth",
        "3",
        "--prune",
        "std:0",
        "--out",
        csv.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let v = json(&out);
    assert_eq!(v["leaves"], 27);
    assert_eq!(v["pruned"], 3);
    assert_eq!(v["sequences_kept"], 0);
    assert!(err(&out).contains("every sequence was pruned"));
}

#[test]
fn named_skills_and_goals() {
    let dir = tempfile::tempdir().unwrap();
    let m = model(dir.path());
    let m = m.to_str().unwrap();
    let csv = dir.path().join("plan.csv");
    let c = csv.to_str().unwrap();
    let out = cnmp(&[
        "plan", "--model", m, "--skill", "a=1,0,0", "--skill", "b=0,0,1", "--start", "0.5",
        "--depth", "3", "--out", c, "--json",
    ]);
    assert!(out.status.success(), "{}", err(&out));
    assert_eq!(json(&out)["leaves"], 8);

    // The end of a known two-skill sequence as the goal: bfs and astar
    // find a plan of at most two skills. (The search runs in f32, whose
    // sums differ with the batch's shape in the last digits: tol 1e-5.)
    let out = cnmp(&[
        "plan", "--model", m, "--start", "0.5", "--depth", "2", "--out", c,
    ]);
    assert!(out.status.success(), "{}", err(&out));
    let text = std::fs::read_to_string(&csv).unwrap();
    let last = text.lines().last().unwrap();
    let goal = last.split(',').nth(2).unwrap().to_string();
    for s in ["bfs", "astar", "exhaustive", "beam:2"] {
        let out = cnmp(&[
            "plan",
            "--model",
            m,
            "--start",
            "0.5",
            "--goal",
            &goal,
            "--tol",
            "1e-5",
            "--depth",
            "3",
            "--strategy",
            s,
            "--out",
            c,
            "--json",
        ]);
        assert!(out.status.success(), "{s}: {}", err(&out));
        let v = json(&out);
        let n = v["plan"].as_array().unwrap().len();
        assert!((1..=3).contains(&n), "{s}: {v}");
        if s == "bfs" || s == "astar" {
            assert!(n <= 2, "{s}: {v}");
        }
    }
}

#[test]
fn bad_input_exits_with_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let m = model(dir.path());
    let m = m.to_str().unwrap();
    let c = dir.path().join("p.csv");
    let c = c.to_str().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (
            &["--skill", "a=1", "--start", "0.5", "--depth", "2"],
            "skill `a`",
        ),
        (
            &["--start", "0.5,1", "--depth", "2"],
            "--start: 2 values given",
        ),
        (&["--start", "0.5", "--depth", "0"], "depth"),
        (
            &["--start", "0.5", "--depth", "2", "--strategy", "zigzag"],
            "unknown strategy `zigzag`",
        ),
        (
            &["--start", "0.5", "--depth", "20"],
            "node budget of 10000000",
        ),
        (
            &["--start", "0.5", "--depth", "5", "--max-nodes", "100"],
            "node budget of 100",
        ),
        (
            &["--start", "0.5", "--depth", "2", "--strategy", "astar"],
            "needs a goal",
        ),
        (
            &["--start", "0.5", "--depth", "2", "--prune", "wobble:1"],
            "unknown pruner",
        ),
        (
            &["--start", "0.5", "--depth", "2", "--precision", "f16"],
            "--precision: unknown precision `f16` (expected f32 or f64)",
        ),
        (
            &["--start", "0.5", "--depth", "2", "--tol", "0.1"],
            "--tol needs a --goal",
        ),
        (
            &["--start", "0.5", "--goal", "1,2", "--depth", "2"],
            "--goal: 2 values",
        ),
    ];
    for (args, msg) in cases {
        let mut all = vec!["plan", "--model", m, "--out", c];
        all.extend_from_slice(args);
        let out = cnmp(&all);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", err(&out));
        let e = err(&out);
        assert!(e.contains(msg), "{args:?}: {e}");
        assert_eq!(e.trim().lines().count(), 1, "{e}");
    }
}

/// An untrained model with the `two-arms` names and eight one-hot skills.
fn two_arms_model(dir: &Path) -> PathBuf {
    let config = CnmpConfig {
        d_tp: 8,
        d_y: 3,
        encoder_hidden: vec![8],
        representation: 8,
        decoder_hidden: vec![8],
        ..Default::default()
    };
    let mut info = ModelInfo::unnamed(8, 3);
    info.value_names = vec!["left_arm".into(), "object".into(), "right_arm".into()];
    // As a model trained on `two-arms` carries them.
    info.world = vec!["object".into()];
    info.levels = info
        .value_names
        .iter()
        .map(|n| (n.clone(), vec![0.0, 1.0, 2.0]))
        .collect();
    info.skills = (0..8)
        .map(|i| Skill {
            name: format!("s{i}"),
            tp: (0..8).map(|j| if i == j { 1.0 } else { 0.0 }).collect(),
        })
        .collect();
    let path = dir.join("arms.cnmp");
    Cnmp::new(config, 5)
        .unwrap()
        .with_info(info)
        .unwrap()
        .save(&path)
        .unwrap();
    path
}

#[test]
fn goal_dims_and_constraints_are_checked() {
    let dir = tempfile::tempdir().unwrap();
    let m = two_arms_model(dir.path());
    let csv = dir.path().join("plan.csv");
    let run = |extra: &[&str]| {
        let mut args = vec![
            "plan",
            "--model",
            m.to_str().unwrap(),
            "--start",
            "0,0,2",
            "--depth",
            "1",
            "--out",
            csv.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        cnmp(&args)
    };
    for (extra, expected) in [
        (&["--goal-dims", "cup=2"][..], "unknown dimension `cup`"),
        (&["--goal-dims", "object=3"][..], "not a level"),
        (&["--goal-dims", "object"][..], "malformed goal"),
        (
            &["--goal-dims", "object=2", "--constraint", "left_arm=1 &"][..],
            "malformed constraint",
        ),
        (
            &["--goal-dims", "object=2", "--constraint", "head=1"][..],
            "unknown dimension `head`",
        ),
    ] {
        let out = run(extra);
        assert!(!out.status.success(), "{extra:?}");
        assert!(err(&out).contains(expected), "{extra:?}: {}", err(&out));
    }
    // Well formed: the search runs (an untrained model reaches nothing).
    let out = run(&[
        "--goal-dims",
        "object=2",
        "--tol",
        "0.1",
        "--constraint",
        "left_arm=1 & right_arm=1",
        "--world-jump",
        "0.2",
        "--json",
    ]);
    let v = json(&out);
    assert_eq!(v["expanded"], 8, "{}", err(&out));
}

/// The thesis's example end to end on a model trained with the defaults
/// (12,000 steps, seeded: the same model on every machine): exactly the
/// four-step plan with bfs and astar, no shorter one, and no row with both
/// arms in the centre.
#[test]
fn two_arms_trained_with_the_defaults_gives_the_thesis_plan() {
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("arms.cnmp");
    let out = cnmp(&[
        "train",
        "--dataset",
        "two-arms",
        "--steps",
        "12000",
        "--out",
        m.to_str().unwrap(),
        "-q",
    ]);
    assert!(out.status.success(), "{}", err(&out));
    let csv = dir.path().join("plan.csv");
    let plan = |strategy: &str, depth: &str| {
        cnmp(&[
            "plan",
            "--model",
            m.to_str().unwrap(),
            "--start",
            "0,0,2",
            "--goal-dims",
            "object=2",
            "--tol",
            "0.1",
            "--constraint",
            "left_arm=1 & right_arm=1",
            "--prune",
            "junction:0.2",
            "--world-jump",
            "0.2",
            "--depth",
            depth,
            "--strategy",
            strategy,
            "--out",
            csv.to_str().unwrap(),
            "--json",
        ])
    };
    for strategy in ["bfs", "astar"] {
        let v = json(&plan(strategy, "6"));
        assert_eq!(
            v["plan"],
            serde_json::json!([
                "left-pick-place-to-centre",
                "left-move-to-side",
                "right-move-to-centre",
                "right-pick-place-to-side"
            ]),
            "{strategy}: {v}"
        );
        let text = std::fs::read_to_string(&csv).unwrap();
        let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
        let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
        let (l, r) = (col("left_arm_mean"), col("right_arm_mean"));
        for row in text.lines().skip(1) {
            let f: Vec<&str> = row.split(',').collect();
            let (a, b): (f64, f64) = (f[l].parse().unwrap(), f[r].parse().unwrap());
            assert!(
                !((a - 1.0).abs() < 0.5 && (b - 1.0).abs() < 0.5),
                "both arms in the centre: {row}"
            );
        }
    }
    // No pruning flags at all: the default junction check (0.1 of each
    // dimension's spread, from the model) finds the same plan; with
    // `--prune none` a shorter one whose junctions jump (the ReLU network
    // teleports the object in one skill; the smooth one picks the object
    // up where it is not).
    let bare = |prune: &[&str]| {
        let mut args = vec![
            "plan",
            "--model",
            m.to_str().unwrap(),
            "--start",
            "0,0,2",
            "--goal-dims",
            "object=2",
            "--tol",
            "0.1",
            "--depth",
            "6",
            "--strategy",
            "bfs",
            "--out",
            csv.to_str().unwrap(),
            "--json",
        ];
        args.extend_from_slice(prune);
        json(&cnmp(&args))
    };
    let v = bare(&[]);
    assert_eq!(v["plan"].as_array().unwrap().len(), 4, "{v}");
    assert_eq!(v["plan"][3], "right-pick-place-to-side", "{v}");
    assert_eq!(v["junction"]["source"], "default", "{v}");
    assert_eq!(v["junction"]["fraction"], 0.1, "{v}");
    assert_eq!(
        v["junction"]["tolerance"].as_array().unwrap().len(),
        3,
        "{v}"
    );
    // The start region of each of the eight skills is checked too.
    assert_eq!(v["junction"]["start_regions"], 8, "{v}");
    let v = bare(&["--prune", "none"]);
    let unpruned = v["plan"].as_array().unwrap();
    assert!(!unpruned.is_empty() && unpruned.len() < 4, "{v}");
    assert_eq!(v["junction"]["source"], "none", "{v}");
    let short = plan("bfs", "3");
    assert!(
        !short.status.success(),
        "a plan of 3 skills: {}",
        String::from_utf8_lossy(&short.stdout)
    );
    assert!(err(&short).contains("no plan"), "{}", err(&short));
}
