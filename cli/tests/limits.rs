//! Size flags have documented ranges, checked before anything is allocated:
//! a value out of range is one line and exit 2, at once.

use std::path::Path;
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn cnmp(dir: &Path, args: &[&str]) -> (Output, Duration) {
    let t = Instant::now();
    let o = Command::new(env!("CARGO_BIN_EXE_cnmp"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("runs");
    (o, t.elapsed())
}

fn refused(dir: &Path, args: &[&str], needle: &str) {
    let (o, took) = cnmp(dir, args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
    assert!(err.contains(needle), "{args:?}: `{needle}` not in {err}");
    assert!(took < Duration::from_secs(20), "{args:?} took {took:?}");
}

#[test]
fn size_flags_out_of_range_are_refused_up_front() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (o, _) = cnmp(
        d,
        &[
            "train",
            "--dataset",
            "updown",
            "--steps",
            "30",
            "--width",
            "8",
            "--out",
            "m.cnmp",
            "-q",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let huge = "1000000000000";
    for steps in [huge, "1", "1000001"] {
        refused(
            d,
            &[
                "predict", "--model", "m.cnmp", "--obs", "0,0.5", "--tp", "1", "--steps", steps,
                "--out", "p.csv",
            ],
            "2..=1000000",
        );
    }
    refused(
        d,
        &[
            "blend",
            "--model",
            "m.cnmp",
            "--cond",
            "t=0;tp=1;y=0",
            "--cond",
            "t=1;tp=2;y=1",
            "--steps",
            huge,
            "--out",
            "b.csv",
        ],
        "2..=1000000",
    );
    let plan_memory: [&[&str]; 3] = [
        &[
            "--depth",
            "40",
            "--prune",
            "none",
            "--max-nodes",
            "18446744073709551615",
        ],
        &[
            "--depth",
            "1024",
            "--strategy",
            "beam:1000000000",
            "--max-nodes",
            "18446744073709551615",
        ],
        &[
            "--depth",
            "30",
            "--strategy",
            "bfs",
            "--goal",
            "5",
            "--max-nodes",
            "18446744073709551615",
        ],
    ];
    for extra in plan_memory {
        let mut args = vec![
            "plan", "--model", "m.cnmp", "--start", "0", "--out", "plan.csv",
        ];
        args.extend(extra);
        refused(d, &args, "MB of memory available");
    }
    for (flag, value, needle) in [
        ("--steps", huge, "2..=100000"),
        ("--depth", "18446744073709551615", "1..=1024"),
        ("--depth", "1025", "1..=1024"),
    ] {
        let mut args = vec![
            "plan", "--model", "m.cnmp", "--start", "0", "--out", "plan.csv",
        ];
        if flag != "--depth" {
            args.extend(["--depth", "2"]);
        }
        args.extend([flag, value]);
        refused(d, &args, needle);
    }
    for (flag, value, needle) in [
        ("--width", "1000000", "1..=16384"),
        ("--width", "10000", "weights"),
        ("--batch", "1000000000", "1..=1024"),
        ("--targets", "1000000000", "1..=1024"),
        ("--obs-max", "0", "1..=1024"),
    ] {
        refused(
            d,
            &[
                "train",
                "--dataset",
                "updown",
                "--out",
                "t.cnmp",
                "-q",
                flag,
                value,
            ],
            needle,
        );
    }
    assert!(!d.join("t.cnmp").exists() && !d.join("t.cnmp.ckpt").exists());
}

#[test]
fn robot_rates_out_of_range_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let arm = robots::Arm::ur10();
    let times = [0.0, 0.5, 1.0];
    let rows = times.iter().map(|_| arm.home().to_vec()).collect();
    let tr = robots::JointTrajectory::new(arm.joint_names().to_vec(), &times, rows).unwrap();
    robots::Recording::from_trajectory(&arm, &tr)
        .unwrap()
        .write(d.join("t.csv"))
        .unwrap();
    for rate in ["1e9", "0", "-5", "inf", "NaN"] {
        refused(
            d,
            &[
                "robot",
                "play",
                "--robot",
                "ur10",
                "--traj",
                "t.csv",
                &format!("--rate={rate}"),
            ],
            "--rate",
        );
    }
    // A slow trajectory is safe, but its controller ticks (duration x rate)
    // are bounded before they are allocated.
    for (end, rate) in [(1e9, "125"), (2000.0, "10000"), (1e300, "0.001")] {
        let times = [0.0, end];
        let rows = times.iter().map(|_| arm.home().to_vec()).collect();
        let tr = robots::JointTrajectory::new(arm.joint_names().to_vec(), &times, rows).unwrap();
        robots::Recording::from_trajectory(&arm, &tr)
            .unwrap()
            .write(d.join("slow.csv"))
            .unwrap();
        refused(
            d,
            &[
                "robot", "play", "--robot", "ur10", "--traj", "slow.csv", "--rate", rate,
            ],
            "controller ticks",
        );
    }
    let (o, _) = cnmp(
        d,
        &[
            "robot", "play", "--robot", "ur10", "--traj", "t.csv", "--rate", "500",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}
