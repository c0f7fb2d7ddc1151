//! `cnmp robot ...` and `cnmp plot` of a recording end to end on the built binary.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use robots::{Arm, ArmColumns, JointTrajectory, Recording, Side};

fn cnmp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cnmp"))
        .args(args)
        .output()
        .unwrap()
}

/// `cnmp robot check --robot ROBOT --traj PATH`.
fn check(robot: &str, path: &Path) -> Output {
    cnmp(&[
        "robot",
        "check",
        "--robot",
        robot,
        "--traj",
        path.to_str().unwrap(),
    ])
}

fn text(o: &Output) -> String {
    format!(
        "stdout: {}\nstderr: {}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// A smooth 4 s trajectory from the arm's home at 50 Hz, gripper closing.
fn smooth(arm: &Arm) -> JointTrajectory {
    let times: Vec<f64> = (0..=200).map(|i| i as f64 * 0.02).collect();
    let rows = times
        .iter()
        .map(|t| {
            arm.home()
                .iter()
                .enumerate()
                .map(|(j, q)| {
                    let s = (std::f64::consts::PI * t / 4.0).sin();
                    q + 0.3 * (1.0 + 0.1 * j as f64) * s * s
                })
                .collect()
        })
        .collect();
    let mut tr = JointTrajectory::new(arm.joint_names().to_vec(), &times, rows).unwrap();
    for p in &mut tr.points {
        p.gripper = Some(0.085 * (1.0 - p.time / 4.0));
    }
    tr
}

fn write(dir: &Path, name: &str, rec: &Recording) -> PathBuf {
    let p = dir.join(name);
    rec.write(&p).unwrap();
    p
}

#[test]
fn check_passes_clean_and_refuses_a_jump_naming_point_and_joint() {
    let dir = tempfile::tempdir().unwrap();
    let arm = Arm::ur10();
    let tr = smooth(&arm);
    let good = write(
        dir.path(),
        "good.csv",
        &Recording::from_trajectory(&arm, &tr).unwrap(),
    );
    let o = check("ur10", &good);
    assert!(o.status.success(), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("safe: 201 points"));

    let mut bad = tr.clone();
    bad.points[57].positions[2] += 0.3;
    let bad = write(
        dir.path(),
        "bad.csv",
        &Recording::from_trajectory(&arm, &bad).unwrap(),
    );
    let o = check("ur10", &bad);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("point 57") && err.contains("elbow_joint") && err.contains("CSV line 59"),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1, "{err}");

    let o = check("kuka", &good);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let o = check("baxter-left", &good);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
}

#[test]
fn check_names_the_file_line_of_an_unsafe_point_after_blank_lines() {
    let dir = tempfile::tempdir().unwrap();
    let arm = Arm::ur10();
    let mut bad = smooth(&arm);
    bad.points[57].positions[2] += 0.3;
    let mut file = Vec::new();
    Recording::from_trajectory(&arm, &bad)
        .unwrap()
        .to_writer(&mut file)
        .unwrap();
    // Three blank lines after the header and two before point 57 (line 59
    // without them): the point now stands on line 64.
    let plain: Vec<String> = String::from_utf8(file)
        .unwrap()
        .lines()
        .map(String::from)
        .collect();
    let mut lines = plain.clone();
    lines.insert(58, String::new());
    lines.insert(58, String::new());
    for _ in 0..3 {
        lines.insert(1, String::new());
    }
    assert_eq!(lines[63], plain[58]);
    let path = dir.path().join("gaps.csv");
    std::fs::write(&path, lines.join("\n") + "\n").unwrap();
    let o = check("ur10", &path);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("point 57") && err.contains("elbow_joint") && err.contains("(CSV line 64)"),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1, "{err}");
}

#[test]
fn fk_then_ik_round_trip_through_files() {
    let dir = tempfile::tempdir().unwrap();
    let arm = Arm::baxter(Side::Right);
    let mut rec = Recording::from_trajectory(&arm, &smooth(&arm)).unwrap();
    // Joints only: drop the pose columns.
    rec.arms[0] = ArmColumns {
        has_pose: false,
        ..rec.arms[0].clone()
    };
    let joints = write(dir.path(), "joints.csv", &rec);
    let posed = dir.path().join("posed.csv");
    let o = cnmp(&[
        "robot",
        "fk",
        "--robot",
        "baxter-right",
        "--traj",
        joints.to_str().unwrap(),
        "--out",
        posed.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let p = Recording::read(&posed).unwrap();
    assert!(p.arms[0].has_pose);
    let want = arm.fk(&p.samples[100].arms[0].joints).unwrap().to_array();
    assert_eq!(p.samples[100].arms[0].pose, want);

    let back = dir.path().join("back.csv");
    let o = cnmp(&[
        "robot",
        "ik",
        "--robot",
        "baxter-right",
        "--traj",
        posed.to_str().unwrap(),
        "--out",
        back.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let b = Recording::read(&back).unwrap();
    for s in &b.samples {
        let got = arm.fk(&s.arms[0].joints).unwrap();
        let target = robots::Pose::from_array(s.arms[0].pose);
        assert!(got.position_distance(&target) < 1e-4);
        assert!(got.orientation_distance(&target) < 1e-3);
    }
}

#[test]
fn play_on_the_simulator_writes_what_it_executed() {
    let dir = tempfile::tempdir().unwrap();
    let arm = Arm::ur10();
    let traj = write(
        dir.path(),
        "t.csv",
        &Recording::from_trajectory(&arm, &smooth(&arm)).unwrap(),
    );
    let out = dir.path().join("executed.csv");
    let o = cnmp(&[
        "robot",
        "play",
        "--robot",
        "ur10",
        "--traj",
        traj.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let ex = Recording::read(&out).unwrap();
    // The first point (the arm put there: one row at time 0, not the
    // home pose beside it), then 4 s at 125 Hz; what it wrote passes the
    // safety check's time rule.
    assert_eq!(ex.samples.len(), 1 + 500);
    ex.check_times().unwrap();
    // From home with a far first point: refused, unless approached.
    let mut far = smooth(&arm);
    for p in &mut far.points {
        p.positions[0] += 0.5;
    }
    let far = write(
        dir.path(),
        "far.csv",
        &Recording::from_trajectory(&arm, &far).unwrap(),
    );
    let o = cnmp(&[
        "robot",
        "play",
        "--robot",
        "ur10",
        "--traj",
        far.to_str().unwrap(),
        "--start",
        "home",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("point 0"),
        "{}",
        text(&o)
    );
    let o = cnmp(&[
        "robot",
        "play",
        "--robot",
        "ur10",
        "--traj",
        far.to_str().unwrap(),
        "--start",
        "home",
        "--approach",
        "0.3",
    ]);
    assert!(o.status.success(), "{}", text(&o));
}

#[test]
fn plot_traj_writes_a_png() {
    let dir = tempfile::tempdir().unwrap();
    let arm = Arm::ur10();
    let traj = write(
        dir.path(),
        "t.csv",
        &Recording::from_trajectory(&arm, &smooth(&arm)).unwrap(),
    );
    for dims in ["joint", "cartesian"] {
        let png = dir.path().join(format!("{dims}.png"));
        let o = cnmp(&[
            "plot",
            traj.to_str().unwrap(),
            "--out",
            png.to_str().unwrap(),
            "--dims",
            dims,
        ]);
        assert!(o.status.success(), "{}", text(&o));
        let bytes = std::fs::read(&png).unwrap();
        assert!(
            bytes.len() > 10_000 && bytes.starts_with(b"\x89PNG"),
            "{}",
            bytes.len()
        );
    }
}

/// Over ROS 1 a URDF arm needs its controller's command topic (`--topic`):
/// without it play is a one-line input error naming the flag, before any
/// ROS connection; `--action` is ROS 2's.
#[cfg(feature = "ros1")]
#[test]
fn ros1_urdf_arm_needs_its_command_topic() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../robots/urdf/ur10.urdf");
    let arm = Arm::from_urdf_file(urdf, None, Some("tool0")).unwrap();
    assert_eq!(arm.kind(), None);
    let traj = write(
        dir.path(),
        "t.csv",
        &Recording::from_trajectory(&arm, &smooth(&arm)).unwrap(),
    );
    let t = traj.to_str().unwrap();
    let play = |extra: &[&str]| {
        let mut args = vec![
            "robot",
            "play",
            "--backend",
            "ros",
            "--robot",
            urdf,
            "--tip",
            "tool0",
            "--traj",
            t,
        ];
        args.extend_from_slice(extra);
        cnmp(&args)
    };
    for (extra, word) in [
        (&[][..], "--topic"),
        (
            &["--action", "/arm/follow_joint_trajectory"][..],
            "--action",
        ),
    ] {
        let o = play(extra);
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(word), "{err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
    }
}

/// Without the `ros2` feature, `--backend ros2` is a one-line input error
/// that says how to rebuild; `--topic` and `--action` exclude each other.
#[cfg(not(feature = "ros2"))]
#[test]
fn ros2_backend_without_the_feature_says_how_to_rebuild() {
    let dir = tempfile::tempdir().unwrap();
    let arm = Arm::ur10();
    let traj = write(
        dir.path(),
        "t.csv",
        &Recording::from_trajectory(&arm, &smooth(&arm)).unwrap(),
    );
    let t = traj.to_str().unwrap();
    let o = cnmp(&[
        "robot",
        "play",
        "--backend",
        "ros2",
        "--robot",
        "ur10",
        "--traj",
        t,
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--features ros2"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    let out = dir.path().join("rec.csv");
    let o = cnmp(&[
        "robot",
        "record",
        "--backend",
        "ros2",
        "--robot",
        "ur10",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--features ros2"));
    let o = cnmp(&[
        "robot",
        "play",
        "--backend",
        "ros2",
        "--robot",
        "ur10",
        "--traj",
        t,
        "--topic",
        "/a",
        "--action",
        "/b",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
}
