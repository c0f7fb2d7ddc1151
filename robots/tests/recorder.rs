//! The recorder CSV layout: read, write, convert to and from demos (read
//! by cnmp-train's loader, which follows the same file rules).

use std::path::Path;

use cnmp_train::Dataset;
use robots::{Arm, IkConfig, JointTrajectory, Recording, Side, POSE_COLUMNS};

/// The value columns of a Cartesian demo (the pose by its bare names).
const CARTESIAN: [&str; 7] = ["p_x", "p_y", "p_z", "q_x", "q_y", "q_z", "q_w"];

/// Loads recordings as training demos through cnmp-train's loader: each
/// `(file, text, tp)` written to `dir`, with a manifest picking `values`.
fn load(dir: &Path, files: &[(&str, &str, f64)], values: &[&str]) -> Dataset {
    let mut manifest = format!(
        "values = [{}]\ntask_parameters = [\"tp\"]\n",
        values
            .iter()
            .map(|v| format!("\"{v}\""))
            .collect::<Vec<_>>()
            .join(", ")
    );
    for (file, text, tp) in files {
        std::fs::write(dir.join(file), text).unwrap();
        manifest += &format!("[[demo]]\nfile = \"{file}\"\ntp = [{tp:?}]\n");
    }
    std::fs::write(dir.join("dataset.toml"), manifest).unwrap();
    Dataset::from_dir(dir, None).unwrap()
}

const UR10_FILE: &str = "Time,ROS secs,ROS nsecs,________p_x________,________p_y________,________p_z________,________q_x________,________q_y________,________q_z________,________q_w________,gripper_position,gripper_force,shoulder_pan_joint,shoulder_lift_joint,elbow_joint,wrist_1_joint,wrist_2_joint,wrist_3_joint
0,1600000000,500000000,0.1,0.2,0.3,0,0,0,1,0.08,1.5,0,-1.57,0,-1.57,0,0
10,1600000000,510000000,0.1,0.2,0.31,0,0,0,1,0.07,1.5,0.01,-1.57,0,-1.57,0,0
20,1600000000,520000000,0.1,0.2,0.32,0,0,0,1,0.06,1.5,0.02,-1.57,0,-1.57,0,0
";

#[test]
fn reads_and_writes_the_ur10_layout_unchanged() {
    let rec = Recording::from_reader(UR10_FILE.as_bytes(), "ur10.csv").unwrap();
    assert_eq!(rec.arms.len(), 1);
    assert_eq!(rec.arms[0].joint_names[0], "shoulder_pan_joint");
    assert_eq!(rec.samples.len(), 3);
    assert_eq!(rec.samples[1].ros_nsecs, 510000000);
    assert_eq!(rec.samples[2].arms[0].pose[2], 0.32);
    let mut out = Vec::new();
    rec.to_writer(&mut out).unwrap();
    assert_eq!(String::from_utf8(out).unwrap(), UR10_FILE);
    let t = rec.table();
    assert_eq!(t.names[3], POSE_COLUMNS[0]);
    assert_eq!(
        t.column("gripper_position").unwrap(),
        vec![0.08, 0.07, 0.06]
    );
}

#[test]
fn both_baxter_arms_round_trip_through_a_file() {
    let (l, r) = (Arm::baxter(Side::Left), Arm::baxter(Side::Right));
    let times: Vec<f64> = (0..5).map(|i| i as f64 * 0.01).collect();
    let rows = |a: &Arm, s: f64| {
        times
            .iter()
            .map(|t| a.home().iter().map(|q| q + s * t).collect())
            .collect()
    };
    let tl = JointTrajectory::new(l.joint_names().to_vec(), &times, rows(&l, 1.0)).unwrap();
    let tr = JointTrajectory::new(r.joint_names().to_vec(), &times, rows(&r, -1.0)).unwrap();
    let rec = Recording::from_trajectories(&[(&l, &tl), (&r, &tr)]).unwrap();
    let dir = std::env::temp_dir().join(format!("robots-rec-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("baxter.csv");
    rec.write(&path).unwrap();
    let back = Recording::read(&path).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(back, rec);
    assert_eq!(back.arms[1].joint_names[0], "right_s0");
    // Poses are the FK of the joints.
    let p = r.fk(&back.samples[3].arms[1].joints).unwrap();
    assert_eq!(p.to_array(), back.samples[3].arms[1].pose);
    assert_eq!(back.joint_trajectory(1).unwrap().points[4].time, 0.04);
}

#[test]
fn demos_in_joint_and_cartesian_space() {
    let dir = tempfile::tempdir().unwrap();
    let joints = Arm::ur10().joint_names().to_vec();
    let joints: Vec<&str> = joints.iter().map(String::as_str).collect();
    let ds = load(dir.path(), &[("ur10.csv", UR10_FILE, 1.0)], &joints);
    let d = &ds.demos[0];
    assert_eq!(d.phase, vec![0.0, 0.5, 1.0]);
    assert_eq!(d.row(1)[0], 0.01);
    let cart: Vec<&str> = CARTESIAN.into_iter().chain(["gripper_position"]).collect();
    let ds = load(dir.path(), &[("ur10.csv", UR10_FILE, 1.0)], &cart);
    let names = &ds.value_names;
    assert_eq!(names.len(), 8);
    assert_eq!(names[7], "gripper_position");
    assert_eq!(
        ds.demos[0].row(2),
        &[0.1, 0.2, 0.32, 0.0, 0.0, 0.0, 1.0, 0.06]
    );
    let ds = load(
        dir.path(),
        &[("a.csv", UR10_FILE, 1.0), ("b.csv", UR10_FILE, 2.0)],
        &joints,
    );
    assert_eq!(ds.demos.len(), 2);
    assert_eq!(ds.value_names.len(), 6);
}

#[test]
fn demo_back_to_a_recording_by_fk_and_by_ik() {
    let arm = Arm::ur10();
    let times: Vec<f64> = (0..20).map(|i| i as f64 * 0.05).collect();
    let rows: Vec<Vec<f64>> = times
        .iter()
        .map(|t| vec![0.3 * t, -1.2, 1.4 - 0.2 * t, -1.8, -1.57, 0.2])
        .collect();
    let mut tr = JointTrajectory::new(arm.joint_names().to_vec(), &times, rows.clone()).unwrap();
    for p in &mut tr.points {
        p.gripper = Some(p.time);
    }
    let rec = Recording::from_trajectory(&arm, &tr).unwrap();
    let mut text = Vec::new();
    rec.to_writer(&mut text).unwrap();
    let text = String::from_utf8(text).unwrap();
    let dir = tempfile::tempdir().unwrap();
    // Joint-space demo -> recording: poses by FK.
    let values: Vec<&str> = arm
        .joint_names()
        .iter()
        .map(String::as_str)
        .chain(["gripper_position"])
        .collect();
    // A demo of the loaded set back to a recording (IK where it has poses).
    let back_of = |ds: &Dataset| {
        let demo = &ds.demos[0];
        Recording::from_phases(
            &arm,
            &demo.phase,
            &demo.values,
            &ds.value_names,
            0.95,
            &IkConfig::default(),
        )
        .unwrap()
    };
    let ds = load(dir.path(), &[("x.csv", &text, 1.0)], &values);
    let back = back_of(&ds);
    for (a, b) in back.samples.iter().zip(&rec.samples) {
        assert!((a.time_ms - b.time_ms).abs() < 1e-9);
        assert_eq!(a.arms[0].joints, b.arms[0].joints);
        assert!((a.arms[0].gripper_position - b.arms[0].gripper_position).abs() < 1e-12);
    }
    // Cartesian demo -> recording: joints by IK seeded from home, then
    // along the path from the previous solution; FK of those joints gives
    // the poses back.
    let ds = load(dir.path(), &[("x.csv", &text, 1.0)], &CARTESIAN);
    let back = back_of(&ds);
    for (a, b) in back.samples.iter().zip(&rec.samples) {
        let pa = robots::Pose::from_array(a.arms[0].pose);
        let pb = robots::Pose::from_array(b.arms[0].pose);
        assert!(pa.position_distance(&pb) < 1e-6);
        assert!(pa.orientation_distance(&pb) < 1e-6);
    }
    // And compute_joints / compute_poses on a recording.
    let mut r2 = rec.clone();
    r2.compute_joints(&[&arm], &IkConfig::default()).unwrap();
    r2.compute_poses(&[&arm]).unwrap();
    for (a, b) in r2.samples.iter().zip(&rec.samples) {
        let pa = robots::Pose::from_array(a.arms[0].pose);
        assert!(pa.position_distance(&robots::Pose::from_array(b.arms[0].pose)) < 1e-6);
    }
}

#[test]
fn samples_keep_the_line_they_stand_on_in_the_file() {
    // Blank lines (one of them CRLF) before the second row and between the
    // second and third: each sample keeps its editor line.
    let l: Vec<&str> = UR10_FILE.lines().collect();
    let text = [l[0], l[1], "", "\r", l[2], "", l[3]].join("\n") + "\n";
    let rec = Recording::from_reader(text.as_bytes(), "gaps.csv").unwrap();
    assert_eq!(rec.samples.len(), 3);
    assert_eq!(rec.lines, vec![2, 5, 7]);
    assert_eq!((rec.line(0), rec.line(1), rec.line(2)), (2, 5, 7));
    // The rows themselves are those of the file without the gaps.
    let plain = Recording::from_reader(UR10_FILE.as_bytes(), "ur10.csv").unwrap();
    assert_eq!(plain.lines, vec![2, 3, 4]);
    assert_eq!(rec, plain);

    // A recording built in memory names the line each row takes when written.
    let arm = Arm::ur10();
    let tr = plain.joint_trajectory(0).unwrap();
    let built = Recording::from_trajectory(&arm, &tr).unwrap();
    assert!(built.lines.is_empty());
    assert_eq!(built.line(2), 4);
}

#[test]
fn malformed_files_name_line_and_column() {
    let bad = UR10_FILE.replace("0.07,1.5,0.01", "0.07,oops,0.01");
    let e = Recording::from_reader(bad.as_bytes(), "bad.csv").unwrap_err();
    match e {
        robots::Error::Csv { line, column, .. } => assert_eq!((line, column), (3, 12)),
        other => panic!("{other}"),
    }
    let e = Recording::from_reader("a,b\n1,2\n".as_bytes(), "x.csv")
        .unwrap_err()
        .to_string();
    assert!(e.contains("Time"), "{e}");
    let e = Recording::from_reader(
        "Time,________p_x________,________p_y________\n".as_bytes(),
        "x.csv",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("x.csv:1:4"), "{e}");
}

#[test]
fn named_rows_of_a_prediction_become_a_recording() {
    let arm = Arm::ur10();
    let mut names: Vec<String> = vec!["t".into()];
    for j in arm.joint_names() {
        names.push(format!("{j}_mean"));
        names.push(format!("{j}_std"));
    }
    let times: Vec<f64> = (0..10).map(|i| i as f64 * 0.1).collect();
    let rows: Vec<Vec<f64>> = times
        .iter()
        .map(|t| {
            let mut r = vec![*t];
            for q in arm.home() {
                r.push(q + 0.1 * t);
                r.push(0.01);
            }
            r
        })
        .collect();
    let rec =
        Recording::from_named_rows(&arm, &times, &names, &rows, &IkConfig::default()).unwrap();
    assert_eq!(rec.samples.len(), 10);
    assert_eq!(rec.arms[0].joint_names, arm.joint_names());
    assert!((rec.samples[9].arms[0].joints[1] - (arm.home()[1] + 0.1 * 0.9)).abs() < 1e-12);
    assert!((rec.samples[9].time_ms - 900.0).abs() < 1e-9);
    let bad = vec!["y".to_string()];
    let one: Vec<Vec<f64>> = times.iter().map(|t| vec![*t]).collect();
    assert!(Recording::from_named_rows(&arm, &times, &bad, &one, &IkConfig::default()).is_err());
}
