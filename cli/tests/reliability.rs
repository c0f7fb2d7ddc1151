//! Reliability: every file the toolkit writes passes its own checks,
//! hostile files are read with a cap, outputs are checked before the work,
//! out-of-range settings are refused with their range, and errors blame
//! the right thing (one test or more per defect class).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use cnmp_core::{Cnmp, CnmpConfig, ModelInfo, Normaliser, Skill};

fn cnmp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cnmp"))
        .args(args)
        .output()
        .expect("runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// An untrained model over the UR10's six joints with two stored skills:
/// its predictions are smooth and within the joint limits, so a plan of
/// two skills is a trajectory the safety check accepts.
fn ur10_model(dir: &Path) -> PathBuf {
    let config = CnmpConfig {
        d_tp: 1,
        d_y: 6,
        encoder_hidden: vec![8],
        representation: 8,
        decoder_hidden: vec![8],
        ..Default::default()
    };
    let mut info = ModelInfo::unnamed(1, 6);
    info.value_names = robots::UR10_JOINTS.iter().map(|n| n.to_string()).collect();
    info.skills = ["out", "back"]
        .iter()
        .enumerate()
        .map(|(i, n)| Skill {
            name: n.to_string(),
            tp: vec![i as f64],
        })
        .collect();
    let path = dir.join("ur10.cnmp");
    // Small scales keep the untrained network's changes within the
    // velocity and acceleration limits at the junction of two skills.
    let norm = Normaliser {
        shift: vec![0.0; 6],
        scale: vec![1e-3; 6],
    };
    Cnmp::new(config, 3)
        .unwrap()
        .with_normaliser(norm)
        .unwrap()
        .with_info(info)
        .unwrap()
        .save(&path)
        .unwrap();
    path
}

/// Class 1: the documented plan -> robot pipeline. A plan of two skills
/// in the recorder layout repeated the junction's time stamp, and
/// `robot play --out` wrote the start state and the first point both at
/// time 0: each file failed `robot check`. Both writers now give files
/// that `robot check` and `robot play` accept.
#[test]
fn plan_and_play_outputs_pass_robot_check() {
    let dir = tempfile::tempdir().unwrap();
    let m = ur10_model(dir.path());
    let plan = dir.path().join("plan.csv");
    let o = cnmp(&[
        "plan",
        "--model",
        s(&m),
        "--start",
        "0,0,0,0,0,0",
        "--depth",
        "2",
        "--prune",
        "none",
        "--format",
        "recorder",
        "--robot",
        "ur10",
        "--out",
        s(&plan),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = cnmp(&["robot", "check", "--robot", "ur10", "--traj", s(&plan)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let played = dir.path().join("played.csv");
    for start in ["first", "home"] {
        let mut args = vec![
            "robot",
            "play",
            "--robot",
            "ur10",
            "--traj",
            s(&plan),
            "--backend",
            "sim",
            "--start",
            start,
            "--out",
            s(&played),
        ];
        if start == "home" {
            args.extend(["--approach", "0.5"]);
        }
        let o = cnmp(&args);
        assert!(o.status.success(), "{start}: {}", stderr(&o));
        let o = cnmp(&["robot", "check", "--robot", "ur10", "--traj", s(&played)]);
        assert!(o.status.success(), "{start}: {}", stderr(&o));
    }
}

/// Class 9: an approach so slow that its times saturate is the flag's
/// fault, named as `--approach` with its range, not a line of the file.
#[test]
fn a_useless_approach_names_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let m = ur10_model(dir.path());
    let plan = dir.path().join("plan.csv");
    let o = cnmp(&[
        "plan",
        "--model",
        s(&m),
        "--start",
        "0,0,0,0,0,0",
        "--depth",
        "1",
        "--prune",
        "none",
        "--format",
        "recorder",
        "--robot",
        "ur10",
        "--out",
        s(&plan),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = cnmp(&[
        "robot",
        "play",
        "--robot",
        "ur10",
        "--traj",
        s(&plan),
        "--backend",
        "sim",
        "--start",
        "home",
        "--approach",
        "1e-300",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.starts_with("error: --approach: "), "{e}");
    assert!(!e.contains("CSV line"), "{e}");
    assert_eq!(e.lines().count(), 1, "{e}");
}

/// Class 7: a recorder duration that saturates the ROS stamps is refused
/// with its range.
#[test]
fn seconds_per_phase_has_a_range() {
    let dir = tempfile::tempdir().unwrap();
    let m = ur10_model(dir.path());
    let plan = dir.path().join("plan.csv");
    let o = cnmp(&[
        "plan",
        "--model",
        s(&m),
        "--start",
        "0,0,0,0,0,0",
        "--depth",
        "1",
        "--prune",
        "none",
        "--format",
        "recorder",
        "--robot",
        "ur10",
        "--seconds-per-phase",
        "1e300",
        "--out",
        s(&plan),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("--seconds-per-phase: must be in (0, 1e6]"),
        "{}",
        stderr(&o)
    );
    assert!(!plan.exists());
}

/// A small training set of two demos of one value (a folder of CSVs).
fn data(dir: &Path) -> PathBuf {
    let d = dir.join("data");
    std::fs::create_dir_all(&d).unwrap();
    for (i, k) in [1.0, 1.2].iter().enumerate() {
        let rows: String = (0..20)
            .map(|j| {
                let t = j as f64 / 19.0;
                format!("{t},{}\n", k * t * t)
            })
            .collect();
        std::fs::write(d.join(format!("d{i}.csv")), format!("t,y\n{rows}")).unwrap();
    }
    d
}

/// Class 5: a checkpoint that cannot be written (a full disk, here
/// /dev/full) stopped training with exit 1 and kept nothing; now the best
/// model so far is written elsewhere and the error names where.
#[test]
fn a_failed_checkpoint_keeps_the_best_model() {
    if !Path::new("/dev/full").exists() {
        panic!("/dev/full is needed: Linux gives it to every process");
    }
    let dir = tempfile::tempdir().unwrap();
    let d = data(dir.path());
    let out = dir.path().join("m.cnmp");
    let o = cnmp(&[
        "train",
        "--data",
        s(&d),
        "--steps",
        "50",
        "--out",
        s(&out),
        "--checkpoint",
        "/dev/full",
        "--checkpoint-every",
        "0",
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(
        e.contains("/dev/full: checkpoint write failed at step"),
        "{e}"
    );
    let at = e
        .split("was written to ")
        .nth(1)
        .and_then(|r| r.strip_suffix(" instead\n"))
        .unwrap_or_else(|| panic!("no rescue named: {e}"));
    let model = Cnmp::load(at).unwrap();
    assert_eq!(model.info().value_names, ["y"]);
    std::fs::remove_file(at).unwrap();
}

/// Class 6: files the toolkit must not touch. A manifest's `root = "/"`
/// cannot authorise itself to read outside its folder; `--checkpoint`
/// equal to `--out` and a read-only model file are refused before
/// training; `--out nosuchdir/` is exit 2 before training.
#[test]
fn outputs_that_would_destroy_files_are_refused_first() {
    let dir = tempfile::tempdir().unwrap();
    let d = data(dir.path());
    let man = dir.path().join("man");
    std::fs::create_dir_all(&man).unwrap();
    std::fs::write(
        man.join("dataset.toml"),
        "root = \"/\"\nvalues = [\"a\"]\n[[demo]]\nfile = \"/etc/passwd\"\n",
    )
    .unwrap();
    let out = dir.path().join("m.cnmp");
    let o = cnmp(&[
        "train",
        "--data",
        s(&man),
        "--steps",
        "5",
        "--out",
        s(&out),
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("root `/` lies outside the manifest's folder"),
        "{e}"
    );
    assert!(!e.contains("root:x:0:0"), "{e}");

    let o = cnmp(&[
        "train",
        "--data",
        s(&d),
        "--steps",
        "5",
        "--out",
        s(&out),
        "--checkpoint",
        s(&out),
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("--out and --checkpoint name the same file"),
        "{}",
        stderr(&o)
    );
    assert!(!out.exists());

    std::fs::write(&out, b"the user's model").unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o444)).unwrap();
    let o = cnmp(&[
        "train",
        "--data",
        s(&d),
        "--steps",
        "5",
        "--out",
        s(&out),
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("read-only"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&out).unwrap(), b"the user's model");

    let o = Command::new(env!("CARGO_BIN_EXE_cnmp"))
        .current_dir(dir.path())
        .args([
            "train",
            "--data",
            s(&d),
            "--steps",
            "5",
            "--out",
            "nosuchdir/",
            "-q",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("names a folder"), "{}", stderr(&o));
    assert!(std::fs::read_dir(dir.path()).unwrap().all(|e| !e
        .unwrap()
        .file_name()
        .to_string_lossy()
        .contains("rescued")));
}

/// Class 3: a device (`/dev/zero`) or a FIFO given as a model, data,
/// trajectory or URDF file is refused unopened, exit 2, whatever reads it.
#[test]
fn devices_and_fifos_are_refused_by_every_reader() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("fifo");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let m = ur10_model(dir.path());
    for bad in ["/dev/zero", s(&fifo)] {
        for args in [
            vec![
                "predict",
                "--model",
                bad,
                "--obs",
                "0,1,1,1,1,1,1",
                "--out",
                "/dev/null",
            ],
            vec!["robot", "check", "--robot", "ur10", "--traj", bad],
            vec!["robot", "check", "--robot", bad, "--traj", s(&m)],
            vec!["plot", bad],
        ] {
            let o = cnmp(&args);
            assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
            let e = stderr(&o);
            assert!(e.contains("not a regular file"), "{args:?}: {e}");
            assert_eq!(e.lines().count(), 1, "{e}");
        }
    }
}
