//! Output paths: folders refused before any work (exit 2), devices and
//! symlinks written through, checkpoints kept inside the output's folder.

use std::path::Path;
use std::process::{Command, Output};

fn cnmp_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cnmp"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn assert_code_one_line(o: &Output, code: i32, needle: &str) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(code), "stderr: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    assert!(err.contains(needle), "`{needle}` not in: {err}");
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn train(dir: &Path, out: &str, extra: &[&str]) -> Output {
    let mut args = vec![
        "train",
        "--dataset",
        "updown",
        "--steps",
        "50",
        "--width",
        "8",
        "--out",
        out,
        "-q",
    ];
    args.extend_from_slice(extra);
    cnmp_in(dir, &args)
}

#[test]
fn train_refuses_folders_before_training_and_writes_nothing_beside_them() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir(d.join("sub")).unwrap();
    let root_ckpt_before = Path::new("/.ckpt").exists();
    for out in [".", "..", "sub", "sub/", "sub/.", "/", "missing/m.cnmp"] {
        // A huge step count: the refusal must come before training.
        let o = cnmp_in(
            d,
            &[
                "train",
                "--dataset",
                "updown",
                "--steps",
                "100000000",
                "--out",
                out,
                "-q",
            ],
        );
        assert_code_one_line(&o, 2, "cannot write here");
    }
    assert_eq!(names(d), ["sub"]);
    assert!(names(&d.join("sub")).is_empty());
    assert_eq!(Path::new("/.ckpt").exists(), root_ckpt_before);
    // An explicit checkpoint in a folder that is missing is refused too.
    let o = train(d, "m.cnmp", &["--checkpoint", "nowhere/m.ckpt"]);
    assert_code_one_line(&o, 2, "nowhere");
    assert_eq!(names(d), ["sub"]);
}

#[test]
fn train_checkpoint_sits_beside_the_output_and_symlinks_are_followed() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir(d.join("models")).unwrap();
    std::fs::write(d.join("models/real.cnmp"), b"old").unwrap();
    std::os::unix::fs::symlink("models/real.cnmp", d.join("link.cnmp")).unwrap();
    let o = train(d, "link.cnmp", &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::symlink_metadata(d.join("link.cnmp"))
        .unwrap()
        .file_type()
        .is_symlink());
    assert!(std::fs::metadata(d.join("models/real.cnmp")).unwrap().len() > 100);
    assert_eq!(names(d), ["link.cnmp", "link.cnmp.ckpt", "models"]);
    // A device output: written through, no default checkpoint in /dev.
    let o = train(d, "/dev/null", &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!Path::new("/dev/null.ckpt").exists());
}

#[test]
fn figures_need_a_png_name_and_csv_outputs_go_through_devices() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let arm = robots::Arm::ur10();
    let times = [0.0, 0.5, 1.0];
    let rows = times.iter().map(|_| arm.home().to_vec()).collect();
    let tr = robots::JointTrajectory::new(arm.joint_names().to_vec(), &times, rows).unwrap();
    let traj = d.join("t.csv");
    robots::Recording::from_trajectory(&arm, &tr)
        .unwrap()
        .write(&traj)
        .unwrap();
    let t = traj.to_str().unwrap();
    for out in ["fig.jpg", "fig", "fig.png.txt"] {
        let o = cnmp_in(d, &["plot", t, "--out", out]);
        assert_code_one_line(&o, 2, ".png");
    }
    std::fs::create_dir(d.join("sub.png")).unwrap();
    let o = cnmp_in(d, &["plot", t, "--out", "sub.png"]);
    assert_code_one_line(&o, 2, "folder");
    std::fs::remove_dir(d.join("sub.png")).unwrap();
    let o = cnmp_in(d, &["plot", t, "--out", "fig.png"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let png = std::fs::read(d.join("fig.png")).unwrap();
    assert_eq!(&png[..4], b"\x89PNG");
    assert_eq!(names(d), ["fig.png", "t.csv"]);
}

#[test]
#[cfg_attr(not(target_os = "linux"), ignore = "needs /dev/full (Linux)")]
fn a_late_write_failure_rescues_the_model_and_exits_1() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let o = train(d, "/dev/full", &["--checkpoint", "m.ckpt"]);
    let err = stderr(&o);
    assert_code_one_line(&o, 1, "the trained model was written to ");
    let rescued = err
        .trim_end()
        .rsplit("written to ")
        .next()
        .unwrap()
        .trim_end_matches(" instead")
        .to_string();
    let model = cnmp_core::Cnmp::load(&rescued).unwrap();
    assert_eq!(model.info().skills.len(), 2);
    std::fs::remove_file(&rescued).unwrap();
}

#[test]
fn resume_takes_the_checkpoint_network_and_refuses_contradictions() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let o = train(d, "m.cnmp", &["--variant", "condition-only"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // No --variant, --width: the checkpoint's network is kept.
    let o = cnmp_in(
        d,
        &[
            "train",
            "--dataset",
            "updown",
            "--steps",
            "80",
            "--resume",
            "m.cnmp.ckpt",
            "--out",
            "m2.cnmp",
            "-q",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let m = cnmp_core::Cnmp::load(d.join("m2.cnmp")).unwrap();
    assert_eq!(m.config().variant, cnmp_core::Variant::ConditionOnly);
    assert_eq!(m.config().representation, 8);
    for (flag, value, needles) in [
        ("--variant", "both", ["condition-only", "both"]),
        ("--width", "16", ["[8, 8]", "[16, 16]"]),
    ] {
        let o = cnmp_in(
            d,
            &[
                "train",
                "--dataset",
                "updown",
                "--steps",
                "80",
                "--resume",
                "m.cnmp.ckpt",
                "--out",
                "m3.cnmp",
                "-q",
                flag,
                value,
            ],
        );
        for n in needles {
            assert_code_one_line(&o, 2, n);
        }
    }
    let o = cnmp_in(
        d,
        &[
            "train",
            "--dataset",
            "three-skills",
            "--steps",
            "80",
            "--resume",
            "m.cnmp.ckpt",
            "--out",
            "m3.cnmp",
            "-q",
        ],
    );
    assert_code_one_line(&o, 2, "cannot resume");
    assert!(!d.join("m3.cnmp").exists());
}
