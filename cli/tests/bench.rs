//! `cnmp bench lasa` end to end on the real Leaf_1 shape shipped in
//! `data/lasa`: the --json line, the via-points met, and one-line errors.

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
        assert!(v["model_alone"][p].as_f64().unwrap() > 0.0);
    }
    assert_eq!(v["folds"], 2);
    assert!(v["via_error_max"].as_f64().unwrap() < 1e-3, "{v}");
    // Progress went to stderr, one line per fold.
    let err = stderr(&o);
    assert!(err.contains("[2/2] Leaf_1 demo"), "{err}");
}

#[test]
fn bench_lasa_bad_input_is_one_line() {
    let data = shapes();
    let d = data.to_str().unwrap();
    let cases: [(&[&str], &str); 4] = [
        (&["--folds", "0,x"], "--folds: `x`"),
        (&["--folds", "9"], "no demo 9"),
        (&["--time-budget-per-fold", "0"], "--time-budget-per-fold"),
        (&["--augment", "convex:7"], "--augment"),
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
