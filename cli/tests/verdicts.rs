//! Right verdicts and exit codes, one line every time: argument and
//! manifest errors, write failures (exit 1), and a recording with a gripper
//! force but no gripper position.

use std::path::Path;
use std::process::{Command, Output};

fn cnmp(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cnmp"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("runs")
}

fn one_line(o: &Output, code: i32, needle: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(code), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    assert!(err.contains(needle), "`{needle}` not in {err}");
}

#[test]
fn argument_errors_are_one_line_and_help_still_prints() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    one_line(&cnmp(d, &["train", "--bogus"]), 2, "--bogus");
    one_line(
        &cnmp(d, &["predict", "--model", "m"]),
        2,
        "error: missing --obs and --out (see cnmp predict --help)",
    );
    one_line(
        &cnmp(
            d,
            &["train", "--dataset", "updown", "--steps", "x", "--out", "m"],
        ),
        2,
        "x",
    );
    one_line(&cnmp(d, &["frobnicate"]), 2, "frobnicate");
    let o = cnmp(d, &["train", "--help"]);
    assert_eq!(o.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&o.stdout).contains("--checkpoint-every"));
}

#[test]
fn manifest_syntax_errors_are_one_line_with_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("a.csv"), "t,y\n0,0\n1,1\n").unwrap();
    for (text, needle) in [
        ("values = [\"y\"\n[[demo]]\nfile = \"a.csv\"\n", "line "),
        ("[[demo]]\nfile = 3\n", "line 2"),
        ("[[demo]\nfile = \"a.csv\"\n", "line 1"),
        ("time = \"t\"\ntime = \"t\"\n", "line 2"),
    ] {
        std::fs::write(d.join("dataset.toml"), text).unwrap();
        let o = cnmp(
            d,
            &[
                "train", "--data", ".", "--steps", "10", "--out", "m.cnmp", "-q",
            ],
        );
        one_line(&o, 2, needle);
        one_line(&o, 2, "dataset.toml");
    }
}

#[test]
#[cfg_attr(not(target_os = "linux"), ignore = "needs /dev/full (Linux)")]
fn a_full_disk_is_a_failure_exit_1() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let o = cnmp(
        d,
        &[
            "train",
            "--dataset",
            "updown",
            "--steps",
            "20",
            "--width",
            "8",
            "--out",
            "m.cnmp",
            "-q",
        ],
    );
    assert!(o.status.success());
    let o = cnmp(
        d,
        &[
            "predict",
            "--model",
            "m.cnmp",
            "--obs",
            "0,0.5",
            "--tp",
            "1",
            "--out",
            "/dev/full",
        ],
    );
    one_line(&o, 1, "write failed");
}

#[test]
fn gripper_force_without_position_is_checked_safe() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let arm = robots::Arm::ur10();
    let times: Vec<f64> = (0..=50).map(|i| i as f64 * 0.02).collect();
    let rows = times.iter().map(|_| arm.home().to_vec()).collect();
    let mut tr = robots::JointTrajectory::new(arm.joint_names().to_vec(), &times, rows).unwrap();
    for p in &mut tr.points {
        p.gripper = Some(0.05);
    }
    let full = d.join("full.csv");
    robots::Recording::from_trajectory(&arm, &tr)
        .unwrap()
        .write(&full)
        .unwrap();
    // Drop the gripper_position column, keep gripper_force.
    let text = std::fs::read_to_string(&full).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let k = header
        .iter()
        .position(|h| *h == "gripper_position")
        .unwrap();
    let cut: String = text
        .lines()
        .map(|l| {
            let mut f: Vec<&str> = l.split(',').collect();
            f.remove(k);
            f.join(",") + "\n"
        })
        .collect();
    assert!(cut.contains("gripper_force") && !cut.contains("gripper_position"));
    std::fs::write(d.join("force.csv"), cut).unwrap();
    for file in ["full.csv", "force.csv"] {
        let o = cnmp(d, &["robot", "check", "--robot", "ur10", "--traj", file]);
        assert!(
            o.status.success(),
            "{file}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(String::from_utf8_lossy(&o.stdout).contains("safe"));
    }
}

#[test]
fn manifest_files_outside_the_folder_need_allow_outside() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir(d.join("data")).unwrap();
    std::fs::write(d.join("up.csv"), "t,y\n0,0\n0.5,0.5\n1,1\n").unwrap();
    std::fs::write(
        d.join("data/dataset.toml"),
        "[[demo]]\nfile = \"../up.csv\"\n",
    )
    .unwrap();
    let args = [
        "train", "--data", "data", "--steps", "10", "--width", "8", "--out", "m.cnmp", "-q",
    ];
    one_line(&cnmp(d, &args), 2, "--allow-outside");
    let mut ok = args.to_vec();
    ok.push("--allow-outside");
    let o = cnmp(d, &ok);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn silent_garbage_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for (sub, header) in [("xy", "t,x,y"), ("yx", "t,y,x")] {
        std::fs::create_dir(d.join(sub)).unwrap();
        std::fs::write(
            d.join(sub).join("a.csv"),
            format!("{header}\n0,0,1\n0.5,0.5,0.5\n1,1,0\n"),
        )
        .unwrap();
    }
    let o = cnmp(
        d,
        &[
            "train", "--data", "xy", "--steps", "10", "--width", "8", "--out", "m.cnmp", "-q",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // eval matches dimensions by name
    let o = cnmp(d, &["eval", "--model", "m.cnmp", "--data", "xy"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    one_line(
        &cnmp(d, &["eval", "--model", "m.cnmp", "--data", "yx"]),
        2,
        "[x, y]",
    );
    // --manifest does not go with --dataset
    std::fs::write(d.join("m.toml"), "[[demo]]\nfile = \"a.csv\"\n").unwrap();
    one_line(
        &cnmp(
            d,
            &[
                "train",
                "--dataset",
                "updown",
                "--manifest",
                "m.toml",
                "--out",
                "u.cnmp",
            ],
        ),
        2,
        "--data",
    );
    // a blend needs two conditions
    let o = cnmp(
        d,
        &[
            "train",
            "--dataset",
            "updown",
            "--steps",
            "10",
            "--width",
            "8",
            "--out",
            "u.cnmp",
            "-q",
        ],
    );
    assert!(o.status.success());
    one_line(
        &cnmp(
            d,
            &[
                "blend",
                "--model",
                "u.cnmp",
                "--cond",
                "t=0;tp=1;y=0",
                "--out",
                "b.csv",
            ],
        ),
        2,
        "two or more",
    );
    // values near 1e300 on the command line
    for obs in ["0,1e300", "0.5,-1e200"] {
        one_line(
            &cnmp(
                d,
                &[
                    "predict", "--model", "u.cnmp", "--obs", obs, "--tp", "1", "--out", "p.csv",
                ],
            ),
            2,
            "beyond",
        );
    }
    one_line(
        &cnmp(
            d,
            &[
                "predict", "--model", "u.cnmp", "--obs", "0,0", "--tp", "1e300", "--out", "p.csv",
            ],
        ),
        2,
        "beyond",
    );
}
