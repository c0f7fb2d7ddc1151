//! End-to-end tests of the `cnmp` binary: train, predict, eval, demo, and
//! the one-line errors with exit code 2 on bad input; and what a new user
//! meets first: errors that name every missing argument, training that
//! says what it will do, skill names for `--tp`, and `cnmp plot` of every
//! CSV the toolkit writes.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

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

    let eval = |extra: &[&str]| {
        let mut args = vec![
            "eval",
            "--model",
            model.to_str().unwrap(),
            "--dataset",
            "updown",
        ];
        args.extend_from_slice(extra);
        let o = cnmp(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        stdout(&o)
    };
    let v: serde_json::Value =
        serde_json::from_str(eval(&["--json"]).lines().last().unwrap()).unwrap();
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
            // The smoothness of the group's roughest prediction against
            // its demo (updown's demos are straight lines, so the ratios
            // are large: only that they are reported is checked here; the
            // LASA benchmark's tests check their values).
            let s = &cell["smoothness"];
            let (jump, jerk) = (
                s["velocity_jump_ratio"].as_f64().unwrap(),
                s["jerk_ratio"].as_f64().unwrap(),
            );
            assert!(
                jump > 0.0 && jump.is_finite() && jerk > 0.0 && jerk.is_finite(),
                "{v}"
            );
        }
    }
    let table = eval(&[]);
    assert!(table.contains("v-jump/demo"), "{table}");
}

/// Observations no motion can meet are refused on one line (exit 2); two
/// close ones that ask for different corrections bend the mean through
/// both without swinging beyond them; a long --pass-through still meets
/// observations set close together.
#[test]
fn pass_through_refuses_impossible_observations_and_does_not_swing() {
    let dir = tempfile::tempdir().unwrap();
    let model = train_updown(dir.path());
    let out = dir.path().join("p.csv");
    let predict = |obs: &str, extra: &[&str]| -> Output {
        let mut args = vec![
            "predict",
            "--model",
            model.to_str().unwrap(),
            "--obs",
            obs,
            "--tp",
            "0",
            "--steps",
            "201",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        cnmp(&args)
    };
    let o = predict("0.5,0.1;0.5001,0.9", &[]);
    assert_input_error(&o, "observations 1 (t=0.5, y=0.1) and 2 (t=0.5001, y=0.9)");
    assert!(!out.exists(), "nothing written for refused input");
    let rows = |out: &Path| -> Vec<(f64, f64)> {
        std::fs::read_to_string(out)
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| {
                let mut f = l.split(',').map(|x| x.parse::<f64>().unwrap());
                (f.next().unwrap(), f.next().unwrap())
            })
            .collect()
    };
    let obs = "0.5,0.2;0.51,0.4";
    for extra in [
        &[][..],
        &["--pass-through", "2"][..],
        &["--pass-through", "0.3"][..],
    ] {
        let o = predict(obs, extra);
        assert!(o.status.success(), "{extra:?}: {}", stderr(&o));
        let with = rows(&out);
        let o = predict(obs, &["--pass-through", "off"]);
        assert!(o.status.success(), "{}", stderr(&o));
        let plain = rows(&out);
        // Rows 100 and 102 are the phases 0.5 and 0.51.
        assert_eq!((plain[100].0, plain[102].0), (0.5, 0.51));
        let misses = [0.2 - plain[100].1, 0.4 - plain[102].1];
        let lo = misses.iter().fold(0.0f64, |m, &x| m.min(x));
        let hi = misses.iter().fold(0.0f64, |m, &x| m.max(x));
        let big = lo.abs().max(hi.abs());
        let slack = (cnmp_core::OVERSHOOT + 0.1) * big;
        for (w, p) in with.iter().zip(&plain) {
            let bend = w.1 - p.1;
            assert!(
                bend >= lo - slack && bend <= hi + slack,
                "{extra:?}: bend {bend} at t={} outside [{lo}, {hi}] +- {slack}",
                w.0
            );
        }
        assert!(
            (with[100].1 - 0.2).abs() < 1e-6,
            "{extra:?}: {}",
            with[100].1
        );
        assert!(
            (with[102].1 - 0.4).abs() < 1e-6,
            "{extra:?}: {}",
            with[102].1
        );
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
        "--boxes",
        concat!(env!("CARGO_MANIFEST_DIR"), "/../data/baxter-boxes"),
        "--boxes-time-budget",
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
        assert!(summary["lasa"]["promp"][p]["rmse"].as_f64().unwrap() > 0.0);
    }
    // The report page shows every figure drawn, each beside it.
    let page = std::fs::read_to_string(dir.path().join("index.html")).unwrap();
    for f in [
        "updown_predictions.png",
        "blend_trajectory.png",
        "plan_kept_tree.png",
        "lasa.png",
    ] {
        assert!(page.contains(&format!("<img src=\"{f}\"")), "{f}");
    }
    for src in page.split("<img src=\"").skip(1) {
        let f = &src[..src.find('"').unwrap()];
        assert!(
            dir.path().join(f).is_file(),
            "{f} on the page but not beside it"
        );
    }
    assert!(page.contains("<th>thesis MSE</th>") && page.contains("<th>ProMP RMSE (mm)</th>"));
    // The pushed reach: open loop the plan's next setpoint asks for the
    // whole push and is refused; closed loop the command follows the arm.
    assert!(page.contains("<img src=\"pushed_run.png\""));
    let pushed = &summary["pushed-run"];
    let open = pushed["open loop"]["fault"].as_str().unwrap();
    assert!(
        open.contains("elbow_joint") && open.contains("from the measured"),
        "{open}"
    );
    assert!(pushed["closed loop"]["fault"].is_null(), "{pushed}");
    let error = |run: &str| {
        pushed[run]["largest_tracking_error_after_push_rad"]
            .as_f64()
            .unwrap()
    };
    assert!(error("closed loop") < 0.5 * error("open loop"), "{pushed}");
    // The task-space part: after a second of training either a plan went to
    // Baxter's joints and is drawn, or the page says why not.
    let boxes = &summary["baxter-boxes"];
    assert!(boxes["steps"].as_u64().unwrap() > 0, "{boxes}");
    if boxes["plan"].is_null() {
        let why = boxes["why"].as_str().unwrap();
        let shown = why
            .replace('&', "&amp;")
            .replace('<', "&lt;")
            .replace('>', "&gt;")
            .replace('"', "&quot;");
        assert!(page.contains(&shown), "{why}");
        assert!(!dir.path().join("boxes_joints.png").exists());
    } else {
        assert!(page.contains("<img src=\"boxes_joints.png\""));
        assert!(
            boxes["fk_position_error_m"].as_f64().unwrap() < 1e-6,
            "{boxes}"
        );
        assert!(dir.path().join("boxes_joints.csv").is_file());
    }
    // `cnmp plot` draws every CSV the demo writes.
    let mut csvs = 0;
    for e in std::fs::read_dir(dir.path()).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "csv") {
            let png = p.with_extension("plot.png");
            let o = cnmp(&["plot", p.to_str().unwrap(), "--out", png.to_str().unwrap()]);
            // A 1-second model may leave a pruner nothing to keep: a file
            // with a header alone is refused, naming why.
            let rows = std::fs::read_to_string(&p).unwrap().lines().count() - 1;
            if rows < 2 {
                assert_input_error(&o, "data rows, a figure needs two or more");
            } else {
                assert!(o.status.success(), "{}: {}", p.display(), stderr(&o));
                csvs += 1;
            }
        }
    }
    assert!(csvs >= 10, "{csvs} CSVs");
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Exit code 2 and exactly `line` on stderr.
fn refused(args: &[&str], line: &str) {
    let o = cnmp(args);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    assert_eq!(stderr(&o).trim_end(), line, "{args:?}");
}

#[test]
fn missing_arguments_are_named_with_their_group_on_one_line() {
    refused(
        &["train", "--out", "m.cnmp"],
        "error: missing one of --dataset, --data (see cnmp train --help)",
    );
    refused(
        &["train", "--dataset", "updown"],
        "error: missing --out (see cnmp train --help)",
    );
    refused(
        &["train", "--steps", "10"],
        "error: missing --out and one of --dataset, --data (see cnmp train --help)",
    );
    refused(
        &["predict"],
        "error: missing --model, --obs and --out (see cnmp predict --help)",
    );
    refused(
        &["blend", "--model", "x"],
        "error: missing --cond and --out (see cnmp blend --help)",
    );
    refused(&["plot"], "error: missing FILE (see cnmp plot --help)");
    refused(
        &["robot", "check", "--traj", "x.csv"],
        "error: missing --robot (see cnmp robot check --help)",
    );
}

fn train_with(dir: &Path, extra: &[&str]) -> (PathBuf, Output) {
    let model = dir.join("m.cnmp");
    let mut args = vec!["train", "--dataset", "updown", "--seed", "1", "--out"];
    args.push(s(&model));
    args.extend(extra);
    let o = cnmp(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    (model, o)
}

#[test]
fn training_says_what_it_will_do_and_shows_progress_on_a_pipe() {
    let dir = tempfile::tempdir().unwrap();
    let (_, o) = train_with(dir.path(), &["--steps", "300", "--validate-every", "100"]);
    let err = stderr(&o);
    let first = err.lines().next().unwrap();
    for part in [
        "training on `updown` (6 demos + 4 for validation, 1 value, 1 task parameter)",
        "variant both",
        "encoder 128-128, representation 128, decoder 128-128",
        "for 300 steps",
        "in f64",
        "checkpoints to ",
        "m.cnmp.ckpt every 10 s",
    ] {
        assert!(
            first.contains(part),
            "`{part}` not in the start line: {first}"
        );
    }
    // stderr is a pipe here: progress comes as lines, the first at step 0,
    // which has no loss yet and says nothing of one.
    let second = err.lines().nth(1).unwrap();
    assert!(second.starts_with("step 0 valid "), "{err}");
    assert!(!err.contains("NaN"), "{err}");
    // -q: nothing on stderr.
    let (_, o) = train_with(dir.path(), &["--steps", "50", "-q"]);
    assert_eq!(stderr(&o), "");
    // The defaults are in --help.
    let help = String::from_utf8(cnmp(&["train", "--help"]).stdout).unwrap();
    assert!(
        help.contains("[default: 60 when --steps is not given either"),
        "{help}"
    );
    assert!(help.contains("[default: 1000000"), "{help}");
}

#[test]
fn training_without_steps_or_budget_announces_the_default_budget() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m.cnmp");
    let mut child = Command::new(env!("CARGO_BIN_EXE_cnmp"))
        .args(["train", "--dataset", "updown", "--out", s(&out)])
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stderr.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(
        line.contains("for 60 s (the default without --steps or --time-budget)"),
        "{line}"
    );
}

#[test]
fn predict_takes_a_skill_name_for_tp() {
    let dir = tempfile::tempdir().unwrap();
    let model = train_updown(dir.path());
    let predict = |tp: &str, out: &Path| {
        cnmp(&[
            "predict",
            "--model",
            s(&model),
            "--obs",
            "0,0.1",
            "--tp",
            tp,
            "--steps",
            "20",
            "--out",
            s(out),
        ])
    };
    let (by_name, by_number) = (dir.path().join("a.csv"), dir.path().join("b.csv"));
    for (tp, out) in [("down", &by_name), ("2", &by_number)] {
        let o = predict(tp, out);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    assert_eq!(
        std::fs::read_to_string(&by_name).unwrap(),
        std::fs::read_to_string(&by_number).unwrap()
    );
    let o = predict("sideways", &by_name);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        stderr(&o).trim_end(),
        "error: --tp: entry 1 `sideways` is not a number (or a skill: up, down)"
    );
}

/// The width of a PNG (its IHDR), after checking the signature.
fn png_width(path: &Path) -> u32 {
    let b = std::fs::read(path).unwrap();
    assert!(b.starts_with(b"\x89PNG"), "{}", path.display());
    u32::from_be_bytes([b[16], b[17], b[18], b[19]])
}

/// `cnmp plot FILE` of `file`: the PNG beside it, its width.
fn plot(file: &Path) -> u32 {
    let o = cnmp(&["plot", s(file)]);
    assert!(o.status.success(), "{}: {}", file.display(), stderr(&o));
    png_width(&file.with_extension("png"))
}

#[test]
fn plot_draws_every_csv_the_commands_write() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let model = train_updown(d);
    let m = s(&model);
    let pred = d.join("pred.csv");
    let o = cnmp(&[
        "predict",
        "--model",
        m,
        "--obs",
        "0,0.1",
        "--tp",
        "up",
        "--out",
        s(&pred),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // One panel (560 px) and the legend.
    let one = plot(&pred);
    assert!((560..1000).contains(&one), "{one}");

    let (blend, path) = (d.join("blend.csv"), d.join("path.csv"));
    let o = cnmp(&[
        "blend",
        "--model",
        m,
        "--cond",
        "t=0;tp=up;y=-0.05",
        "--cond",
        "t=1;tp=down;y=0.05",
        "--out",
        s(&blend),
        "--path-out",
        s(&path),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The value with its conditions and the task parameter: two panels.
    assert!(plot(&blend) >= 2 * 560, "blend");
    // The path's phase, task parameter and value: three panels.
    assert!(plot(&path) >= 3 * 480, "path");

    let plan = d.join("plan.csv");
    let o = cnmp(&[
        "plan",
        "--model",
        m,
        "--start",
        "0",
        "--depth",
        "2",
        "--prune",
        "none",
        "--out",
        s(&plan),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(plot(&plan) >= 640, "plan");

    // A recording whose joints belong to no known robot: the joints alone,
    // without --robot.
    let rec = d.join("rec.csv");
    std::fs::write(
        &rec,
        "Time,ROS secs,ROS nsecs,a,b\n0,0,0,0.1,0.2\n100,0,100000000,0.2,0.1\n200,0,200000000,0.3,0.0\n",
    )
    .unwrap();
    assert!(plot(&rec) > 0);
    assert_input_error(
        &cnmp(&["plot", s(&rec), "--dims", "cartesian"]),
        "pass --robot",
    );

    // A file of no known kind, and recorder flags on a prediction.
    let other = d.join("other.csv");
    std::fs::write(&other, "a,b\n1,2\n3,4\n").unwrap();
    assert_input_error(
        &cnmp(&["plot", s(&other)]),
        "not a CSV the toolkit writes (columns a,b)",
    );
    assert_input_error(
        &cnmp(&["plot", s(&pred), "--robot", "ur10"]),
        "are for robot recordings",
    );
    // A bad cell names its line and column.
    std::fs::write(&other, "t,y_mean,y_std\n0,1,0.1\n1,x,0.1\n").unwrap();
    assert_input_error(&cnmp(&["plot", s(&other)]), "other.csv:3:2");
}
