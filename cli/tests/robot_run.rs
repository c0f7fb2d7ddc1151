//! `cnmp robot run` end to end on the simulated UR10: a model trained by
//! `cnmp train` on the built-in `reach` demos (seeded, fixed steps), a push
//! absorbed closed loop and refused open loop, a hold, every sensor fault
//! (exit 1, one line naming tick and joint, the run's CSV written), real
//! overruns in real time, and bad input (exit 2, naming the flag).

use std::path::Path;
use std::process::{Command, Output};
use std::sync::OnceLock;

const GOAL: &str = "0.5,-1.2,0.9,-1.8,0.3,0.9";

fn cnmp(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cnmp"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("runs")
}

/// The trained model's folder (kept for the whole test binary).
fn models() -> &'static Path {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        for (name, extra) in [
            ("reach.cnmp", vec!["--steps", "3000"]),
            ("wide.cnmp", vec!["--steps", "1", "--width", "1024"]),
        ] {
            let mut args = vec![
                "train",
                "--dataset",
                "reach",
                "--seed",
                "1",
                "-q",
                "--out",
                name,
            ];
            args.extend(extra);
            let o = cnmp(dir.path(), &args);
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        }
        dir
    })
    .path()
}

/// `cnmp robot run --model reach.cnmp --robot ur10 --duration 4 --goal GOAL
/// --out run.csv ARGS` in a fresh folder.
fn run(args: &[&str]) -> (Output, tempfile::TempDir) {
    run_model("reach.cnmp", args)
}

/// [`run`] of another model of [`models`]'s folder.
fn run_model(name: &str, args: &[&str]) -> (Output, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let model = models().join(name);
    let mut all = vec![
        "robot",
        "run",
        "--model",
        model.to_str().unwrap(),
        "--robot",
        "ur10",
    ];
    for (flag, default) in [("--goal", GOAL), ("--duration", "4"), ("--out", "run.csv")] {
        if !args.contains(&flag) {
            all.extend([flag, default]);
        }
    }
    all.extend_from_slice(args);
    (cnmp(dir.path(), &all), dir)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The error line of a run that ended with `code`.
fn error_line(o: &Output, code: i32) -> String {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(code), "{err}");
    let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("error: ")).collect();
    assert_eq!(lines.len(), 1, "{err}");
    lines[0].to_string()
}

/// The run's CSV: header and rows.
fn table(dir: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(dir.join("run.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

fn column(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

fn goal() -> Vec<f64> {
    GOAL.split(',').map(|v| v.parse().unwrap()).collect()
}

#[test]
fn a_push_is_absorbed_closed_loop_and_refused_open_loop() {
    let (o, dir) = run(&["--perturb", "2:elbow_joint:0.2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("closed loop on the simulated ur10 at 125 Hz: phase 1"),
        "{stdout}"
    );
    let (header, rows) = table(dir.path());
    let joints = robots::UR10_JOINTS;
    let mut want = vec!["time".to_string(), "phase".to_string()];
    want.extend(joints.iter().map(|j| j.to_string()));
    want.extend(joints.iter().map(|j| format!("{j}_cmd")));
    want.extend(["tracking_error".to_string(), "behind".to_string()]);
    assert_eq!(header, want);
    let last = rows.last().unwrap();
    let end = (0..6)
        .map(|j| (last[2 + j] - goal()[j]).abs())
        .fold(0.0, f64::max);
    assert!(end < 0.02, "{end}");
    let err = column(&header, "tracking_error");
    let after = rows
        .iter()
        .filter(|r| r[0] > 2.6)
        .map(|r| r[err])
        .fold(0.0, f64::max);
    assert!(after < 0.01, "{after}");
    // Open loop the plan's setpoint after the push is refused: exit 1, the
    // run written up to it.
    let (o, dir) = run(&["--perturb", "2:elbow_joint:0.2", "--open-loop"]);
    let line = error_line(&o, 1);
    assert!(
        line.contains("joint `elbow_joint`: setpoint refused"),
        "{line}"
    );
    assert!(line.starts_with("error: tick "), "{line}");
    let (_, rows) = table(dir.path());
    assert!(
        rows.len() > 250 && rows.last().unwrap()[0] < 2.6,
        "{}",
        rows.len()
    );
}

#[test]
fn a_hold_makes_the_run_wait_and_still_reach_the_goal() {
    let (o, dir) = run(&["--hold", "1.5:2.5"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (header, rows) = table(dir.path());
    let last = rows.last().unwrap();
    assert!(last[0] > 4.9, "the run waited: {}", last[0]);
    let end = (0..6)
        .map(|j| (last[2 + j] - goal()[j]).abs())
        .fold(0.0, f64::max);
    assert!(end < 0.02, "{end}");
    let behind = column(&header, "behind");
    assert!(rows.iter().filter(|r| r[behind] == 1.0).count() > 100);
    // Without phase stopping the phase runs through the hold.
    let (o, dir) = run(&["--hold", "1.5:2.5", "--no-phase-stop"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (_, rows) = table(dir.path());
    assert!(rows.last().unwrap()[0] < 4.5);
}

#[test]
fn each_sensor_fault_stops_the_run_with_one_line_and_exit_1() {
    for (args, needle, at) in [
        (
            vec!["--sim-fault", "nan:1:wrist_1_joint"],
            "tick 125 (t=1.000 s), joint `wrist_1_joint`: measured position is NaN",
            125,
        ),
        (
            vec!["--sim-fault", "freeze:1"],
            "tick 127 (t=1.016 s): no joint state for 3 ticks",
            127,
        ),
        (
            vec!["--perturb", "1:elbow_joint:0.1:0"],
            "tick 125 (t=1.000 s), joint `elbow_joint`: measured state jumped",
            125,
        ),
    ] {
        let (o, dir) = run(&args);
        let line = error_line(&o, 1);
        assert!(line.contains(needle), "{line}");
        let (_, rows) = table(dir.path());
        assert_eq!(rows.len(), at, "{line}");
    }
}

#[test]
fn in_real_time_a_model_too_slow_for_the_rate_overruns() {
    // A real-time run takes its duration on the wall clock (at 50 Hz a
    // tick would have to come 10 ms late five times in a row to fault).
    let t0 = std::time::Instant::now();
    let (o, _dir) = run(&["--realtime", "--duration", "1", "--rate", "50"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(t0.elapsed().as_secs_f64() >= 1.0);
    // A 1024-wide model at 2 kHz cannot keep a 0.5 ms period.
    let (o, _dir) = run_model(
        "wide.cnmp",
        &["--duration", "2", "--rate", "2000", "--realtime"],
    );
    let line = error_line(&o, 1);
    assert!(
        line.contains("ticks in a row overran the 0.500 ms period"),
        "{line}"
    );
}

#[test]
fn bad_input_is_refused_naming_the_flag_with_exit_2() {
    let updown = {
        let dir = models();
        let o = cnmp(
            dir,
            &[
                "train",
                "--dataset",
                "updown",
                "--steps",
                "1",
                "--width",
                "8",
                "-q",
                "--out",
                "updown.cnmp",
            ],
        );
        assert!(o.status.success());
        "updown.cnmp"
    };
    for (args, needle) in [
        (
            vec!["--goal", "1,2,3"],
            "--goal: 3 values, ur10 has 6 joints",
        ),
        (
            vec!["--perturb", "2:nope:0.1"],
            "--perturb: invalid setting `push`: no joint `nope`",
        ),
        (
            vec!["--perturb", "2:1"],
            "--perturb: invalid setting `push`",
        ),
        (vec!["--hold", "3:2"], "--hold: invalid setting `hold`"),
        (
            vec!["--sim-fault", "smoke:1"],
            "--sim-fault: invalid setting `fault`",
        ),
        (vec!["--rate", "0"], "--rate:"),
        (vec!["--speed", "20"], "--speed:"),
        (vec!["--via", "0.5,1,2"], "--via 1: 3 numbers, expected 7"),
        (
            vec!["--via", "0,0,0,0,0,0,0"],
            "--via: via-point at phase 0",
        ),
        (
            vec!["--goal", "9,0,0,0,0,0"],
            "--goal: goal: joint `shoulder_pan_joint` at 9",
        ),
        (vec!["--sim-start", "0,0,0"], "--sim-start: 3 values"),
        (vec!["--sim-lag", "-1"], "--sim-lag:"),
        (vec!["--duration", "-1"], "--duration:"),
        (vec!["--pass-through", "0"], "--pass-through:"),
        (vec!["--tp", "1"], "--tp:"),
        (vec!["--backend", "ros9"], "invalid value 'ros9'"),
        (
            vec!["--backend", "ros2", "--perturb", "1:0:0.1"],
            "--perturb: only with --backend sim",
        ),
        (
            vec!["--command-topic", "/x"],
            "--command-topic: only with --backend ros2",
        ),
    ] {
        let (o, _dir) = run(&args);
        let line = error_line(&o, 2);
        assert!(line.contains(needle), "{args:?}: {line}");
    }
    // A model of other values, and an output that cannot be written.
    let (o, _dir) = run_model(updown, &["--duration", "1"]);
    assert!(error_line(&o, 2).contains("are not the joints of ur10"));
    let (o, _dir) = run(&["--out", "missing/run.csv"]);
    assert!(error_line(&o, 2).contains("missing"));
}

#[test]
fn the_ros2_backend_is_refused_with_exit_2_when_built_without_it() {
    if cfg!(feature = "ros2") {
        return; // robots/ci/ros2_run_test.py runs it
    }
    let (o, _dir) = run(&["--backend", "ros2"]);
    let line = error_line(&o, 2);
    assert!(
        line.contains("this cnmp was built without ROS 2") && line.contains("--features ros2"),
        "{line}"
    );
}
