//! The pose benchmark's claims (issue: skills in task space): held-out
//! orientation error below Markley's mean and a ProMP on the same
//! quaternion columns, and sign flips that change nothing for a model with
//! orientation groups but hurt one that learns the four numbers. The
//! `shared_*` tests read the real UR10 recordings and the LASA shapes in
//! `../shared/data` and are ignored, with that reason, when it is absent.

use std::path::{Path, PathBuf};

use cnmp_bench::poses::{self, flip_signs, lasa_poses, mean_angles, PoseConfig};
use cnmp_train::{Dataset, Demo, TrainConfig};

fn config(steps: u64, plain: bool) -> PoseConfig {
    PoseConfig {
        train: TrainConfig {
            steps,
            validate_every: (steps / 3).max(1),
            ..TrainConfig::default()
        },
        plain,
        ..PoseConfig::default()
    }
}

fn shared(rel: &str) -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/data")
        .join(rel);
    assert!(p.is_dir(), "{} is missing", p.display());
    p
}

/// Four noisy planar arcs of different radius and sweep (60 to 90 rows),
/// made a pose set by [`lasa_poses`].
fn arcs() -> Dataset {
    let demos = (0..4)
        .map(|k| {
            let n = 60 + 10 * k;
            let (r, sweep) = (1.0 + 0.15 * k as f64, 2.0 + 0.3 * k as f64);
            let values = (0..n)
                .flat_map(|i| {
                    let s = i as f64 / (n - 1) as f64;
                    let a = sweep * s * s * (3.0 - 2.0 * s);
                    [r * a.cos() + 0.02 * (7.0 * s).sin(), r * a.sin()]
                })
                .collect();
            let phase = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
            Demo::new(format!("arc{k}"), phase, values)
        })
        .collect();
    lasa_poses(&Dataset {
        value_names: vec!["x".into(), "y".into()],
        demos,
        ..Default::default()
    })
    .unwrap()
}

#[test]
fn sign_flips_leave_a_pose_model_alone_and_hurt_a_four_number_model() {
    let data = arcs();
    let groups = data.orientations.clone();
    let clean = poses::run(&data, &groups, &config(1500, false)).unwrap();
    let (raw, negated) = flip_signs(&data, &groups, 3);
    assert!(negated > 0);
    let mut aligned = raw.clone();
    aligned.set_orientations(groups.clone()).unwrap();
    assert_eq!(aligned.flipped, negated);
    let flipped = poses::run(&aligned, &groups, &config(1500, false)).unwrap();
    let plain = poses::run(&raw, &groups, &config(1500, true)).unwrap();
    let (c, markley, _) = mean_angles(&clean, 0);
    let (f, _, _) = mean_angles(&flipped, 0);
    let (p, _, _) = mean_angles(&plain, 0);
    eprintln!("clean {c:.4}, flipped {f:.4}, plain on flips {p:.4}, Markley {markley:.4}");
    assert!((c - f).abs() <= 0.05 * c, "clean {c}, flipped {f}");
    assert!(
        c < markley && f < markley,
        "clean {c}, flipped {f}, Markley {markley}"
    );
    assert!(p > 1.5 * c, "plain {p}, groups {c}");
    // Every fold meets the start orientation.
    for fold in clean.iter().chain(&flipped) {
        assert!(fold.cnmp_start_angle[0] < 1e-9);
    }
}

#[test]
#[cfg_attr(no_shared, ignore = "needs ../shared/data beside the repository")]
fn shared_ur10_held_out_orientation_is_level_with_markley_and_promp() {
    let data = Dataset::from_dir(&shared("ur10"), None).unwrap();
    // The recorder layout's quaternion is one group; jump.csv flips sign.
    assert_eq!(data.orientations.len(), 1);
    assert!(data.flipped > 0, "{}", data.flipped);
    // Each fold trains on one recording of the other task, so Markley's
    // mean and the ProMP are that recording, and the CNMP can only bend
    // it through the held-out start. With a fixed chart the thesis's ReLU
    // network beat both by 12 % (0.772 rad against 0.882 at 2000 steps);
    // with the chart's reference following the training demo along the
    // phase it is level with them (0.8814 against 0.8820 and 0.8818), as
    // the smooth default was with either chart (docs/RESULTS.md, "The
    // chart follows the demos"): too close to tell apart across
    // instruction sets, so this checks it is no worse than either by 1 %.
    let mut c = config(2000, false);
    c.train.net = cnmp_core::CnmpConfig::default();
    let folds = poses::run(&data, &data.orientations, &c).unwrap();
    let (c, m, p) = mean_angles(&folds, 0);
    eprintln!("UR10: CNMP {c:.4} rad, Markley {m:.4}, ProMP {p:.4}");
    assert!(
        c < 1.01 * m && c < 1.01 * p,
        "CNMP {c}, Markley {m}, ProMP {p}"
    );
}

/// The realistic set (`data/baxter-boxes` in the repository: three skills
/// of six synthetic demos each, with the noise, timing and sign flips of
/// real recordings): one network learns all three skills, as the planner
/// uses it, each demo is held out in turn, and each skill's baselines see
/// only its own other demos. Over the set the CNMP's held-out orientation
/// is below both; per skill it is below the ProMP on all three and below
/// Markley's mean on two (`over_blue` is 3 % above it: docs/RESULTS.md,
/// "One network on the realistic set").
#[test]
fn one_network_on_the_boxes_set_beats_markley_and_promp_held_out() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/baxter-boxes");
    let data = Dataset::from_dir(&dir, None).unwrap();
    assert_eq!(data.d_tp(), 3);
    let folds = poses::run(&data, &data.orientations, &config(4000, false)).unwrap();
    assert_eq!(folds.len(), 18);
    let (c, m, p) = mean_angles(&folds, 0);
    eprintln!("boxes: CNMP {c:.4} rad, Markley {m:.4}, ProMP {p:.4}");
    assert!(
        c < 0.9 * m && c < 0.9 * p,
        "CNMP {c}, Markley {m}, ProMP {p}"
    );
    let skills = poses::by_skill(&folds);
    let names: Vec<_> = skills.iter().map(|s| s.skill.clone().unwrap()).collect();
    assert_eq!(names, ["table_to_green", "green_to_yellow", "over_blue"]);
    for s in &skills {
        let (c, m, p) = s.angles[0];
        eprintln!("  {:?}: CNMP {c:.4}, Markley {m:.4}, ProMP {p:.4}", s.skill);
        assert_eq!(s.folds, 6);
        assert!(c < p, "{:?}: CNMP {c}, ProMP {p}", s.skill);
        if s.skill.as_deref() != Some("over_blue") {
            assert!(c < m, "{:?}: CNMP {c}, Markley {m}", s.skill);
        }
    }
}

#[test]
fn a_skill_with_one_demo_cannot_be_held_out() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/baxter-boxes");
    let mut data = Dataset::from_dir(&dir, None).unwrap();
    // Keep one demo of `over_blue` (the last six are its).
    data.demos.truncate(13);
    let e = poses::run_fold(&data, &data.orientations.clone(), 12, &config(10, false))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("over_blue_1") && e.contains("only one of its skill `over_blue`"),
        "{e}"
    );
}
