//! The nine real arms of `../shared/urdf` (ignored, with that reason, when it is
//! absent): inverse-kinematics round trips from far seeds, warm-started
//! trajectories that never jump faster than the velocity limits, FK
//! against `k`'s own chain, and the safety check naming URDF joints.
//! Forward kinematics against Pinocchio is in the Python suite.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robots::{Arm, Error, IkConfig, JointTrajectory, Recording, SafetyCheck};

/// (file, base, tip) of each chain, as `../shared/urdf/README.md` names them.
const CHAINS: [(&str, &str, &str); 10] = [
    ("ur10.urdf", "base_link", "tool0"),
    ("ur5e.urdf", "base_link", "tool0"),
    ("panda.urdf", "panda_link0", "panda_link8"),
    ("lbr_iiwa_14_r820.urdf", "base_link", "tool0"),
    ("kinova_gen3.urdf", "base_link", "EndEffector_Link"),
    ("baxter.urdf", "base", "left_gripper"),
    ("baxter.urdf", "base", "right_gripper"),
    ("sawyer.urdf", "base", "right_hand"),
    ("abb_irb120_3_58.urdf", "base_link", "tool0"),
    ("fanuc_lrmate200ic.urdf", "base_link", "tool0"),
];

/// `../shared/urdf`; the tests that call this are ignored (build.rs's
/// `no_shared`) when it is absent.
fn shared() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/urdf");
    assert!(
        dir.is_dir(),
        "{} is absent (needs ../shared beside the repository)",
        dir.display()
    );
    dir
}

fn arms(dir: &Path) -> Vec<Arm> {
    CHAINS
        .iter()
        .map(|(f, b, t)| Arm::from_urdf_file(dir.join(f), Some(b), Some(t)).unwrap())
        .collect()
}

/// A configuration within limits (continuous joints and ranges beyond a
/// turn within +-pi, which reaches every pose).
fn random_q(arm: &Arm, rng: &mut ChaCha8Rng) -> Vec<f64> {
    arm.limits()
        .iter()
        .map(|l| rng.random_range(l.min.max(-PI)..=l.max.min(PI)))
        .collect()
}

/// A seed at least 0.3 rad from `q` in every joint, within limits.
fn far_seed(arm: &Arm, q: &[f64], rng: &mut ChaCha8Rng) -> Vec<f64> {
    q.iter()
        .zip(arm.limits())
        .map(|(v, l)| {
            let d = rng.random_range(0.3..0.5);
            let up = v + d;
            let down = v - d;
            let first = if rng.random_bool(0.5) { up } else { down };
            let other = if first == up { down } else { up };
            if first >= l.min && first <= l.max {
                first
            } else if other >= l.min && other <= l.max {
                other
            } else {
                l.clamp(first)
            }
        })
        .collect()
}

#[test]
#[cfg_attr(no_shared, ignore = "needs ../shared beside the repository")]
fn shared_ik_round_trips_from_far_seeds() {
    let dir = shared();
    let config = IkConfig::default();
    for arm in arms(&dir) {
        let mut rng = ChaCha8Rng::seed_from_u64(24);
        let (mut solved, mut iters_fail) = (0, Vec::new());
        let start = std::time::Instant::now();
        for i in 0..1000 {
            let q = random_q(&arm, &mut rng);
            let target = arm.fk(&q).unwrap();
            let seed = far_seed(&arm, &q, &mut rng);
            match arm.ik(&target, &seed, &config) {
                Ok(sol) => {
                    assert!(arm.within_limits(&sol), "{arm}: {sol:?} outside the limits");
                    let got = arm.fk(&sol).unwrap();
                    let (pe, re) = (
                        got.position_distance(&target),
                        got.orientation_distance(&target),
                    );
                    if pe <= 1e-6 && re <= 1e-6 {
                        solved += 1;
                    } else {
                        iters_fail.push((i, pe, re));
                    }
                }
                Err(_) => iters_fail.push((i, f64::NAN, f64::NAN)),
            }
        }
        println!(
            "{arm} {} -> {}: {solved}/1000 solved to 1e-6 m and rad from seeds >= 0.3 rad away per joint ({:.1} ms); failures {:?}",
            arm.base(),
            arm.tip(),
            start.elapsed().as_secs_f64() * 1e3,
            &iters_fail[..iters_fail.len().min(5)]
        );
        assert!(solved >= 995, "{arm}: {solved}/1000");
    }
}

/// `q(t)` of a smooth motion: every joint swings by up to 0.4 rad about a
/// random centre, at most half its velocity limit.
fn smooth_path(arm: &Arm, rng: &mut ChaCha8Rng, times: &[f64]) -> Vec<Vec<f64>> {
    let parts: Vec<(f64, f64, f64, f64)> = arm
        .limits()
        .iter()
        .map(|l| {
            let (lo, hi) = (l.min.max(-PI) + 0.45, l.max.min(PI) - 0.45);
            let centre = if lo < hi {
                rng.random_range(lo..hi)
            } else {
                l.clamp(0.0)
            };
            let amp = rng.random_range(0.1..0.4);
            let w = (0.5 * l.velocity / amp).min(rng.random_range(0.3..1.5));
            (centre, amp, w, rng.random_range(0.0..2.0 * PI))
        })
        .collect();
    times
        .iter()
        .map(|t| {
            parts
                .iter()
                .zip(arm.limits())
                .map(|((c, a, w, p), l)| l.clamp(c + a * (w * t + p).sin()))
                .collect()
        })
        .collect()
}

fn check_continuity(arm: &Arm, what: &str, times: &[f64], qs: &[Vec<f64>], poses: &[robots::Pose]) {
    let mut worst: f64 = 0.0;
    for i in 1..qs.len() {
        let dt = times[i] - times[i - 1];
        for (j, l) in arm.limits().iter().enumerate() {
            let v = (qs[i][j] - qs[i - 1][j]).abs() / dt;
            worst = worst.max(v / l.velocity);
            assert!(
                v <= l.velocity * (1.0 + 1e-9),
                "{arm} {what}: point {i}, joint `{}` moves at {v:.3} rad/s, limit {}",
                arm.joint_names()[j],
                l.velocity
            );
        }
    }
    for (q, p) in qs.iter().zip(poses) {
        let got = arm.fk(q).unwrap();
        assert!(got.position_distance(p) < 1e-6 && got.orientation_distance(p) < 1e-6);
    }
    println!(
        "{arm} {what}: {} points, fastest joint at {:.1} % of its velocity limit",
        qs.len(),
        worst * 100.0
    );
}

#[test]
#[cfg_attr(no_shared, ignore = "needs ../shared beside the repository")]
fn shared_warm_started_trajectories_stay_continuous() {
    let dir = shared();
    let config = IkConfig::default();
    let times: Vec<f64> = (0..200).map(|i| i as f64 * 0.05).collect();
    for arm in arms(&dir) {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let qs = smooth_path(&arm, &mut rng, &times);
        let poses: Vec<_> = qs.iter().map(|q| arm.fk(q).unwrap()).collect();
        // Seeded 0.3 rad away from the first point, then warm-started.
        let seed = far_seed(&arm, &qs[0], &mut rng);
        let first = arm.ik(&poses[0], &seed, &config).unwrap();
        let sol = arm.ik_path(&poses, &first, &config).unwrap();
        check_continuity(&arm, "smooth random path", &times, &sol, &poses);
    }
    // The real UR10 recordings, through the shared ur10.urdf.
    let rec_dir = dir.join("../data/ur10");
    // robots/build.rs ignores this test unless both shared folders are there.
    assert!(rec_dir.exists(), "{} is absent", rec_dir.display());
    let arm = Arm::from_urdf_file(dir.join("ur10.urdf"), None, Some("tool0")).unwrap();
    for name in ["jump.csv", "tunnel.csv"] {
        let rec = Recording::read(rec_dir.join(name)).unwrap();
        let traj = rec.joint_trajectory(0).unwrap();
        let times: Vec<f64> = traj.points.iter().map(|p| p.time).collect();
        let poses: Vec<_> = traj
            .points
            .iter()
            .map(|p| arm.fk(&p.positions).unwrap())
            .collect();
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let seed = far_seed(&arm, &traj.points[0].positions, &mut rng);
        let first = arm.ik(&poses[0], &seed, &config).unwrap();
        let sol = arm.ik_path(&poses, &first, &config).unwrap();
        check_continuity(&arm, name, &times, &sol, &poses);
    }
}

#[test]
#[cfg_attr(no_shared, ignore = "needs ../shared beside the repository")]
fn shared_fk_agrees_with_k() {
    let dir = shared();
    for ((file, _, tip), arm) in CHAINS.iter().zip(arms(&dir)) {
        let robot = urdf_rs::read_file(dir.join(file)).unwrap();
        let tree = k::Chain::<f64>::from(&robot);
        // k's chain from its root: the same base for every arm here but
        // Baxter's and Sawyer's, whose base is the root too.
        let serial = k::SerialChain::from_end(tree.find_link(tip).unwrap());
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut worst: f64 = 0.0;
        for _ in 0..200 {
            let q = random_q(&arm, &mut rng);
            // k's movable joints on the path are the arm's (no mimics here).
            serial.set_joint_positions_unchecked(&q);
            let want = robots::Pose::from_iso(&serial.end_transform());
            let got = arm.fk(&q).unwrap();
            worst = worst
                .max(got.position_distance(&want))
                .max(got.orientation_distance(&want));
        }
        println!("{arm} -> {tip}: FK vs k's chain, worst {worst:.2e}");
        assert!(worst < 1e-12, "{arm}: {worst}");
    }
}

#[test]
#[cfg_attr(no_shared, ignore = "needs ../shared beside the repository")]
fn shared_safety_check_names_urdf_joints() {
    let dir = shared();
    let arm = Arm::from_urdf_file(dir.join("panda.urdf"), None, Some("panda_link8")).unwrap();
    let times: Vec<f64> = (0..50).map(|i| i as f64 * 0.1).collect();
    let mut rows: Vec<Vec<f64>> = times.iter().map(|_| arm.home().to_vec()).collect();
    // panda_joint4 lies in [-3.0718, -0.0698]: drive it past its upper limit.
    for (i, r) in rows.iter_mut().enumerate() {
        r[3] = -0.5 + 0.01 * i as f64;
    }
    let traj = JointTrajectory::new(arm.joint_names().to_vec(), &times, rows).unwrap();
    let e = SafetyCheck::new(&arm).check(&traj, None).unwrap_err();
    match &e {
        Error::Unsafe { point, joint, .. } => {
            assert_eq!(joint.as_deref(), Some("panda_joint4"));
            assert_eq!(*point, 44);
        }
        _ => panic!("{e}"),
    }
    assert!(
        e.to_string().contains(
            "joint `panda_joint4`: position -0.060000 rad outside [-3.071800, -0.069800]"
        ),
        "{e}"
    );
}
