//! `--format recorder --robot R`: a joint-space prediction written in the
//! robot recorder layout, with poses by FK, that the safety check accepts.

use std::process::Command;

fn cnmp(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_cnmp"))
        .args(args)
        .output()
        .expect("runs")
}

#[test]
fn predict_writes_the_recorder_layout() {
    let dir = tempfile::tempdir().unwrap();
    let fixtures = concat!(env!("CARGO_MANIFEST_DIR"), "/../cnmp-train/tests/data/ur10");
    for f in ["pick_0.csv", "pick_1.csv"] {
        std::fs::copy(format!("{fixtures}/{f}"), dir.path().join(f)).unwrap();
    }
    std::fs::write(
        dir.path().join("dataset.toml"),
        "values = [\"shoulder_pan_joint\", \"shoulder_lift_joint\", \"elbow_joint\", \"wrist_1_joint\", \"wrist_2_joint\", \"wrist_3_joint\"]\n[[demo]]\nfile = \"pick_0.csv\"\n[[demo]]\nfile = \"pick_1.csv\"\n",
    )
    .unwrap();
    let model = dir.path().join("m.cnmp");
    let d = dir.path().to_str().unwrap();
    let o = cnmp(&[
        "train",
        "--data",
        d,
        "--steps",
        "200",
        "--out",
        model.to_str().unwrap(),
        "-q",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rec = dir.path().join("rec.csv");
    let (m, r) = (model.to_str().unwrap(), rec.to_str().unwrap());
    let obs = "0,0.2,0.3,0.4,0.5,0.6,0.7";
    let o = cnmp(&[
        "predict", "--model", m, "--obs", obs, "--format", "recorder", "--robot", "ur10", "--out",
        r,
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&rec).unwrap();
    let header = text.lines().next().unwrap();
    assert!(
        header.starts_with("Time,ROS secs,ROS nsecs,________p_x________"),
        "{header}"
    );
    assert!(header.contains("wrist_3_joint"));
    assert_eq!(text.lines().count(), 201);
    let o = cnmp(&["robot", "check", "--robot", "ur10", "--traj", r]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stdout));

    // The layout needs a robot, and the model's dimensions must be its joints.
    let o = cnmp(&[
        "predict", "--model", m, "--obs", obs, "--format", "recorder", "--out", r,
    ]);
    assert_eq!(o.status.code(), Some(2));
    let o = cnmp(&[
        "predict",
        "--model",
        m,
        "--obs",
        obs,
        "--format",
        "recorder",
        "--robot",
        "baxter-left",
        "--out",
        r,
    ]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}
