//! End-to-end tests of the `cnmp` binary: train, predict, eval, demo, and
//! the one-line errors with exit code 2 on bad input.

use std::path::Path;
use std::process::{Command, Output};

fn cnmp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cnmp"))
        .args(args)
        .output()
        .expect("runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Asserts a bad-input failure: exit code 2 and one readable line on stderr.
fn assert_input_error(o: &Output, needle: &str) {
    assert_eq!(o.status.code(), Some(2), "stderr: {}", stderr(o));
    let err = stderr(o);
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "one line expected: {err}"
    );
    assert!(err.contains(needle), "`{needle}` not in: {err}");
}

fn train_updown(dir: &Path) -> std::path::PathBuf {
    let model = dir.join("m.cnmp");
    let o = cnmp(&[
        "train",
        "--dataset",
        "updown",
        "--steps",
        "300",
        "--seed",
        "3",
        "--out",
        model.to_str().unwrap(),
        "--json",
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let last = stdout(&o).lines().last().unwrap().to_string();
    let v: serde_json::Value = serde_json::from_str(&last).unwrap();
    assert_eq!(v["steps"], 300);
    assert_eq!(v["pass_through"], 2.0, "{last}");
    for k in ["seconds", "steps_per_s", "best_valid_mse"] {
        assert!(v[k].as_f64().unwrap() >= 0.0, "{k} in {last}");
    }
    model
}

#[test]
fn train_predict_eval_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let model = train_updown(dir.path());
    let out = dir.path().join("p.csv");
    let o = cnmp(&[
        "predict",
        "--model",
        model.to_str().unwrap(),
        "--obs",
        "0,-0.15",
        "--tp",
        "1",
        "--steps",
        "50",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,y_mean,y_std"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 50);
    assert_eq!(rows[0][0], 0.0);
    assert_eq!(rows[49][0], 1.0);
    assert!(rows.iter().all(|r| r[2] > 0.0));

    // With --pass-through the mean meets the observations exactly.
    let o = cnmp(&[
        "predict",
        "--model",
        model.to_str().unwrap(),
        "--obs",
        "0,-0.15;0.5,0.4",
        "--tp",
        "1",
        "--steps",
        "3",
        "--pass-through",
        "0.1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert!((rows[0][1] + 0.15).abs() < 1e-6, "{text}");
    assert!((rows[1][1] - 0.4).abs() < 1e-6, "{text}");

    // Without the flag the mean meets them too (the model's own length,
    // recorded at training and reported by --json); `off` and 0 give the
    // model as it is, which does not.
    let predict = |extra: &[&str]| {
        let mut args = vec![
            "predict",
            "--model",
            model.to_str().unwrap(),
            "--obs",
            "0,-0.15;0.5,0.4",
            "--tp",
            "1",
            "--steps",
            "3",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let o = cnmp(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        std::fs::read_to_string(&out).unwrap()
    };
    let means = |text: &str| -> Vec<f64> {
        text.lines()
            .skip(1)
            .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
            .collect()
    };
    let default = predict(&[]);
    let m = means(&default);
    assert!(
        (m[0] + 0.15).abs() < 1e-6 && (m[1] - 0.4).abs() < 1e-6,
        "{default}"
    );
    assert_eq!(predict(&["--pass-through", "auto"]), default);
    // updown's demos of a skill differ by a constant: the longest candidate.
    assert_eq!(predict(&["--pass-through", "2"]), default);
    let off = predict(&["--pass-through", "off"]);
    assert_eq!(predict(&["--pass-through", "0"]), off);
    let m = means(&off);
    assert!(
        (m[0] + 0.15).abs() > 1e-6 || (m[1] - 0.4).abs() > 1e-6,
        "{off}"
    );

    let o = cnmp(&[
        "eval",
        "--model",
        model.to_str().unwrap(),
        "--dataset",
        "updown",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(stdout(&o).lines().last().unwrap()).unwrap();
    for kind in ["demonstrated", "interpolated"] {
        for tp in ["1", "2"] {
            let cell = &v[kind][tp];
            let (mse, rmse) = (
                cell["mse"].as_f64().unwrap(),
                cell["rmse"].as_f64().unwrap(),
            );
            assert!(
                (rmse * rmse - mse).abs() < 1e-12 && cell["mae"].as_f64().is_some(),
                "{v}"
            );
        }
    }
}

#[test]
fn training_resumes_from_its_checkpoint() {
    let dir = tempfile::tempdir().unwrap();
    let model = train_updown(dir.path());
    let ckpt = format!("{}.ckpt", model.display());
    assert!(Path::new(&ckpt).exists());
    let o = cnmp(&[
        "train",
        "--dataset",
        "updown",
        "--steps",
        "500",
        "--resume",
        &ckpt,
        "--out",
        dir.path().join("m2.cnmp").to_str().unwrap(),
        "--json",
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(stdout(&o).lines().last().unwrap()).unwrap();
    assert_eq!(v["steps"], 500);
}

#[test]
fn bad_input_is_one_line_and_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let model = train_updown(dir.path());
    let m = model.to_str().unwrap();
    let out = dir.path().join("x.csv");
    let out = out.to_str().unwrap();
    let predict = |obs: &str, tp: &str| {
        cnmp(&[
            "predict", "--model", m, "--obs", obs, "--tp", tp, "--out", out,
        ])
    };
    assert_input_error(&predict("0,0.1,0.2", "1"), "expected 2");
    assert_input_error(&predict("0,abc", "1"), "`abc`");
    assert_input_error(&predict("0,0.1", "1,2"), "task parameters");
    assert_input_error(&predict("1.5,0.1", "1"), "outside [0, 1]");
    for bad in ["-1", "sideways", "inf", "nan"] {
        let o = cnmp(&[
            "predict",
            "--model",
            m,
            "--obs",
            "0,0.1",
            "--tp",
            "1",
            "--out",
            out,
            &format!("--pass-through={bad}"),
        ]);
        assert_input_error(&o, "--pass-through: ");
    }
    assert_input_error(
        &cnmp(&["train", "--dataset", "nope", "--out", out]),
        "unknown built-in dataset",
    );
    assert_input_error(
        &cnmp(&["train", "--data", "/nonexistent/dir", "--out", out]),
        "/nonexistent/dir",
    );
    assert_input_error(
        &cnmp(&[
            "train",
            "--dataset",
            "updown",
            "--variant",
            "sideways",
            "--out",
            out,
        ]),
        "sideways",
    );

    // A truncated model file names the file and the problem.
    let bytes = std::fs::read(&model).unwrap();
    let cut = dir.path().join("cut.cnmp");
    std::fs::write(&cut, &bytes[..bytes.len() / 3]).unwrap();
    let o = cnmp(&[
        "predict",
        "--model",
        cut.to_str().unwrap(),
        "--obs",
        "0,0.1",
        "--tp",
        "1",
        "--out",
        out,
    ]);
    assert_input_error(&o, "cut.cnmp");
    assert_input_error(
        &cnmp(&[
            "eval",
            "--model",
            "/no/such/model.cnmp",
            "--dataset",
            "updown",
        ]),
        "model.cnmp",
    );

    // A CSV with a bad cell names file, line and column.
    let data = dir.path().join("data");
    std::fs::create_dir(&data).unwrap();
    std::fs::write(data.join("a.csv"), "t,x\n0,1\n0.5,oops\n1,2\n").unwrap();
    assert_input_error(
        &cnmp(&["train", "--data", data.to_str().unwrap(), "--out", out]),
        "a.csv:3:2",
    );
}

#[test]
fn demo_writes_models_tables_and_figures() {
    let dir = tempfile::tempdir().unwrap();
    let o = cnmp(&[
        "demo",
        "--out",
        dir.path().to_str().unwrap(),
        "--time-budget",
        "1",
        "--lasa",
        concat!(env!("CARGO_MANIFEST_DIR"), "/../data/lasa"),
        "--lasa-time-budget",
        "1",
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in [
        "lasa.png",
        "lasa_prediction.csv",
        "updown.cnmp",
        "updown_eval.json",
        "updown_predictions.csv",
        "updown_predictions.png",
        "three-skills.cnmp",
        "three-skills_predictions.png",
        "two-arms.cnmp",
        "summary.json",
    ] {
        let p = dir.path().join(f);
        assert!(
            p.metadata().map(|m| m.len() > 0).unwrap_or(false),
            "{f} missing"
        );
    }
    let png = std::fs::read(dir.path().join("updown_predictions.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["lasa"]["shape"], "Leaf_1");
    for p in ["start", "start_mid", "three"] {
        assert!(summary["lasa"]["scores"][p]["via_error"].as_f64().unwrap() < 1e-3);
    }
}
