//! The thesis's Cartesian Baxter experiment end to end through the binary
//! (`examples/baxter-boxes/run.sh`): train on the three pick-and-place
//! skills of `data/baxter-boxes`, plan from the box on the table to its new
//! place, IK to Baxter's joints, the safety check, FK back to the plan.

use std::path::Path;
use std::process::{Command, Output};

use robots::{Arm, Pose, Recording, Side};

fn cnmp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cnmp"))
        .args(args)
        .output()
        .unwrap()
}

/// `cnmp robot ik --robot ROBOT --traj TRAJ --seconds-per-phase SECS --out OUT`.
fn robot_ik(robot: &str, traj: &Path, secs: &str, out: &Path) -> Output {
    cnmp(&[
        "robot",
        "ik",
        "--robot",
        robot,
        "--traj",
        traj.to_str().unwrap(),
        "--seconds-per-phase",
        secs,
        "--out",
        out.to_str().unwrap(),
    ])
}

fn text(o: &Output) -> String {
    format!(
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// The start and goal of `examples/baxter-boxes/run.sh`.
const START: &str = "0.60,0.70,-0.15,0.3153224,0.9489846,0,0";
const GOAL: &str = "0.72,0.02,-0.15,0.1699671,0.9854497,0,0";

fn data() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../data/baxter-boxes"))
}

/// Reads the seven pose means of a plan CSV, leaving out the rows that
/// repeat the previous row's `t` (the next skill's start at a junction),
/// as `cnmp robot ik` does.
fn planned_poses(path: &Path) -> Vec<Pose> {
    read_poses(path, false)
}

/// Every row's pose mean of a plan CSV, the junctions' repeated rows too.
fn planned_poses_all(path: &Path) -> Vec<Pose> {
    read_poses(path, true)
}

fn read_poses(path: &Path, repeats: bool) -> Vec<Pose> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let cols: Vec<usize> = robots::POSE_COLUMNS
        .iter()
        .map(|c| {
            header
                .iter()
                .position(|h| *h == format!("{c}_mean"))
                .unwrap_or_else(|| panic!("no {c}_mean in {header:?}"))
        })
        .collect();
    let mut last_t = f64::NEG_INFINITY;
    let mut out = Vec::new();
    for l in lines {
        let cells: Vec<&str> = l.split(',').collect();
        let t: f64 = cells[0].parse().unwrap();
        if repeats || t > last_t {
            out.push(Pose::from_array(std::array::from_fn(|k| {
                cells[cols[k]].parse().unwrap()
            })));
        }
        last_t = t;
    }
    out
}

/// The model of `data/baxter-boxes` (8000 steps, seed 0), trained once
/// for the tests of this file.
fn boxes_model() -> &'static Path {
    static MODEL: std::sync::OnceLock<(tempfile::TempDir, std::path::PathBuf)> =
        std::sync::OnceLock::new();
    let (_, model) = MODEL.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let model = dir.path().join("boxes.cnmp");
        let o = cnmp(&[
            "train",
            "--data",
            data().to_str().unwrap(),
            "--steps",
            "8000",
            "--seed",
            "0",
            "--out",
            model.to_str().unwrap(),
            "-q",
        ]);
        assert!(o.status.success(), "{}", text(&o));
        (dir, model)
    });
    model
}

/// The rows of a CSV by column name.
fn columns(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| {
            l.split(',')
                .map(|c| c.parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    (header, rows)
}

/// The fastest turn per unit phase from one row to the next of the
/// quaternion in columns `q` (x, y, z, w) of `rows`, phase in column `t`
/// scaled to [0, 1].
fn turn_speed(rows: &[Vec<f64>], t: usize, q: [usize; 4]) -> f64 {
    let (t0, t1) = (rows[0][t], rows[rows.len() - 1][t]);
    let quat = |r: &[f64]| {
        let v = q.map(|c| r[c]);
        let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        cnmp_core::Quat::new(v.map(|x| x / n)).unwrap()
    };
    rows.windows(2)
        .map(|w| quat(&w[0]).angle(quat(&w[1])) / ((w[1][t] - w[0][t]) / (t1 - t0)))
        .fold(0.0, f64::max)
}

#[test]
fn a_blend_of_pose_skills_turns_no_faster_than_their_demos() {
    // The fastest turn of the demos of the two skills blended, measured as
    // training records it (row to row over the phase step).
    let demo_turn = |skill: &str| {
        (1..=6)
            .map(|k| {
                let (names, rows) = columns(&data().join(format!("{skill}_{k}.csv")));
                let col = |n: &str| names.iter().position(|c| c.trim_matches('_') == n).unwrap();
                turn_speed(&rows, col("Time"), ["q_x", "q_y", "q_z", "q_w"].map(col))
            })
            .fold(0.0, f64::max)
    };
    let limit = demo_turn("table_to_green").max(demo_turn("green_to_yellow"));
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("blend.csv");
    // From the box on the table (the start of table_to_green's first demo,
    // phase 0) to its place on the yellow block (the end of
    // green_to_yellow's first demo, phase 1).
    let (names, first) = columns(&data().join("table_to_green_1.csv"));
    let (_, last) = columns(&data().join("green_to_yellow_1.csv"));
    let pose = |row: &[f64]| {
        robots::POSE_COLUMNS
            .iter()
            .map(|c| row[names.iter().position(|n| n == c).unwrap()].to_string())
            .collect::<Vec<_>>()
            .join(",")
    };
    let from = format!("t=0;tp=table_to_green;y={}", pose(&first[0]));
    let to = format!("t=1;tp=green_to_yellow;y={}", pose(&last[last.len() - 1]));
    for schedule in ["linear", "minjerk", "sigmoid:10"] {
        let o = cnmp(&[
            "blend",
            "--model",
            boxes_model().to_str().unwrap(),
            "--cond",
            &from,
            "--cond",
            &to,
            "--schedule",
            schedule,
            "--steps",
            "400",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", text(&o));
        let (header, rows) = columns(&out);
        let col = |n: &str| {
            header
                .iter()
                .position(|c| {
                    c.strip_suffix("_mean")
                        .is_some_and(|c| c.trim_matches('_') == n)
                })
                .unwrap()
        };
        let turn = turn_speed(&rows, 0, ["q_x", "q_y", "q_z", "q_w"].map(col));
        // Sampling the blend's path at other phases than its sub-steps
        // rounds a little: 0.5 %.
        assert!(
            turn <= limit * 1.005,
            "{schedule}: the blend turns {turn:.4} rad per unit phase, the demos at most {limit:.4}"
        );
    }
}

/// `cnmp plan` of the boxes model from [`START`] to [`GOAL`], three skills
/// deep, into `out`, with `extra` flags.
fn plan_args<'a>(model: &'a Path, out: &'a Path, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
        "plan",
        "--model",
        model.to_str().unwrap(),
        "--start",
        START,
        "--goal",
        GOAL,
        "--depth",
        "3",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    args
}

#[test]
fn the_baxter_boxes_plan_runs_on_baxter_joints() {
    let dir = tempfile::tempdir().unwrap();
    let model = boxes_model().to_path_buf();
    let plan = dir.path().join("plan.csv");
    let o = cnmp(&plan_args(&model, &plan, &["--json"]));
    assert!(o.status.success(), "{}", text(&o));
    let summary: serde_json::Value =
        serde_json::from_str(String::from_utf8_lossy(&o.stdout).lines().last().unwrap()).unwrap();
    assert_eq!(
        summary["plan"],
        serde_json::json!(["table_to_green", "green_to_yellow", "over_blue"]),
        "{}",
        text(&o)
    );
    assert_eq!(summary["trajectory_reaches_goal"], true, "{}", text(&o));
    // The junction is a pose distance and checks the three skills' start
    // regions (a long-trained model follows any start pose, and then only
    // the regions keep `table_to_green` from following itself).
    assert_eq!(summary["junction"]["start_regions"], 3, "{}", text(&o));
    assert!(summary["junction"]["pose_distance"].as_f64().unwrap() > 0.0);
    // Each skill starts where the last one ended (`--junctions auto`, the
    // default): the two rows of a junction are one pose.
    let (_, rows) = columns(&plan);
    let junctions: Vec<usize> = (1..rows.len())
        .filter(|&i| rows[i][0] == rows[i - 1][0])
        .collect();
    assert_eq!(junctions.len(), 2);
    let poses = planned_poses_all(&plan);
    for &i in &junctions {
        assert!(poses[i].position_distance(&poses[i - 1]) < 1e-9, "row {i}");
        assert!(
            poses[i].orientation_distance(&poses[i - 1]) < 1e-9,
            "row {i}"
        );
    }
    // So the plan runs at the demonstrations' own pace (6 to 9 s a
    // skill). The searched predictions as they are (`--junctions off`)
    // jump by millimetres at each junction, which in one control step
    // breaks Baxter's acceleration limits at that pace.
    let joints = dir.path().join("joints.csv");
    let o = robot_ik("baxter-left", &plan, "8", &joints);
    assert!(o.status.success(), "{}", text(&o));
    let open = dir.path().join("open.csv");
    let mut args = plan_args(&model, &open, &["--junctions", "off"]);
    let o = cnmp(&args);
    assert!(o.status.success(), "{}", text(&o));
    let refused = robot_ik(
        "baxter-left",
        &open,
        "8",
        &dir.path().join("open-joints.csv"),
    );
    assert_eq!(refused.status.code(), Some(1), "{}", text(&refused));
    assert!(
        text(&refused).contains("acceleration"),
        "{}",
        text(&refused)
    );
    // A junction setting that is no length is refused naming the flag.
    *args.iter_mut().find(|a| **a == "off").unwrap() = "-1";
    let o = cnmp(&args);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--junctions"), "{}", text(&o));
    let o = cnmp(&[
        "robot",
        "check",
        "--robot",
        "baxter-left",
        "--traj",
        joints.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    // FK of the joints gives back the planned poses.
    let arm = Arm::baxter(Side::Left);
    let rec = Recording::read(&joints).unwrap();
    let planned = planned_poses(&plan);
    assert_eq!(rec.samples.len(), planned.len());
    for (i, (s, want)) in rec.samples.iter().zip(&planned).enumerate() {
        let got = arm.fk(&s.arms[0].joints).unwrap();
        assert!(got.position_distance(want) < 1e-3, "row {i}");
        assert!(got.orientation_distance(want) < 0.01, "row {i}");
    }
    let played = dir.path().join("played.csv");
    let o = cnmp(&[
        "robot",
        "play",
        "--robot",
        "baxter-left",
        "--traj",
        joints.to_str().unwrap(),
        "--out",
        played.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
}

/// A pose trajectory in the layout `cnmp plan` writes: `t`, `skill`, then
/// `<dim>_mean`, `<dim>_std` per pose column, from FK of a smooth joint path
/// of `arm` (`n` points).
fn pose_csv(arm: &Arm, n: usize, path: &Path) -> Vec<Pose> {
    let mut header = vec!["t".to_string(), "skill".to_string()];
    for c in robots::POSE_COLUMNS {
        header.push(format!("{c}_mean"));
        header.push(format!("{c}_std"));
    }
    let mut text = header.join(",") + "\n";
    let mut poses = Vec::new();
    for i in 0..n {
        let t = i as f64 / (n - 1) as f64;
        let q: Vec<f64> = arm
            .home()
            .iter()
            .enumerate()
            .map(|(k, h)| {
                h + 0.3 * (t * std::f64::consts::PI).sin() * if k % 2 == 0 { 1.0 } else { -0.5 }
            })
            .collect();
        let p = arm.fk(&q).unwrap();
        // The sign of the quaternion alternates, as a model's raw output
        // might: IK takes q and -q as one rotation.
        let s = if i % 2 == 0 { 1.0 } else { -1.0 };
        let v = p.to_array();
        let mut row = vec![format!("{t}"), "move".to_string()];
        for (k, x) in v.iter().enumerate() {
            row.push(format!("{}", if k >= 3 { s * x } else { *x }));
            row.push("0.001".to_string());
        }
        text += &(row.join(",") + "\n");
        poses.push(p);
    }
    std::fs::write(path, text).unwrap();
    poses
}

#[test]
fn robot_ik_turns_a_pose_trajectory_into_checked_continuous_joints() {
    let dir = tempfile::tempdir().unwrap();
    for (robot, arm) in [
        ("baxter-left", Arm::baxter(Side::Left)),
        ("ur10", Arm::ur10()),
    ] {
        let plan = dir.path().join(format!("{robot}-plan.csv"));
        let poses = pose_csv(&arm, 120, &plan);
        let out = dir.path().join(format!("{robot}-joints.csv"));
        let o = robot_ik(robot, &plan, "6", &out);
        assert!(o.status.success(), "{robot}: {}", text(&o));
        let rec = Recording::read(&out).unwrap();
        assert_eq!(rec.samples.len(), poses.len());
        assert!((rec.samples.last().unwrap().time_ms - 6000.0).abs() < 1e-6);
        let mut prev: Option<Vec<f64>> = None;
        for (s, want) in rec.samples.iter().zip(&poses) {
            let q = &s.arms[0].joints;
            let got = arm.fk(q).unwrap();
            assert!(got.position_distance(want) < 1e-6, "{robot}");
            assert!(got.orientation_distance(want) < 1e-6, "{robot}");
            // The recorded pose columns are FK of the joints.
            assert!(Pose::from_array(s.arms[0].pose).position_distance(&got) < 1e-9);
            if let Some(p) = &prev {
                let step = p
                    .iter()
                    .zip(q)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                assert!(step < 0.05, "{robot}: a joint jumps by {step} rad");
            }
            prev = Some(q.clone());
        }
    }
    // Too fast for the arm: the safety check refuses it, exit 1.
    let plan = dir.path().join("fast.csv");
    pose_csv(&Arm::ur10(), 120, &plan);
    let o = robot_ik("ur10", &plan, "0.05", &dir.path().join("x.csv"));
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(!dir.path().join("x.csv").exists());
    // No pose columns: bad input, one line naming the file and the column.
    std::fs::write(dir.path().join("bad.csv"), "t,y_mean\n0,1\n1,2\n").unwrap();
    let o = robot_ik(
        "ur10",
        &dir.path().join("bad.csv"),
        "10",
        &dir.path().join("y.csv"),
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("bad.csv") && e.contains("p_x"), "{e}");
    assert_eq!(e.trim().lines().count(), 1, "{e}");
}
