//! Closed-form IK of the UR geometry: which chains are recognised, the
//! solution against forward kinematics (1e-9 m and rad) on random
//! reachable poses, the choice nearest the seed (the numerical solver's
//! own solution when seeded at it, no 2 pi jumps along a trajectory),
//! joint limits and unreachable poses.

use std::f64::consts::PI;
use std::path::PathBuf;

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use robots::{Arm, Error, IkConfig, JointLimit, Pose, Side};

fn runner(cases: u32) -> TestRunner {
    TestRunner::new_with_rng(
        Config {
            cases,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::deterministic_rng(RngAlgorithm::ChaCha),
    )
}

fn numerical() -> IkConfig {
    IkConfig {
        closed_form: false,
        ..IkConfig::default()
    }
}

/// Random configurations within the limits folded to +-pi (which reach
/// every pose of a +-2 pi joint).
fn configs(arm: &Arm) -> Vec<BoxedStrategy<f64>> {
    arm.limits()
        .iter()
        .map(|l| (l.min.max(-PI)..l.max.min(PI)).boxed())
        .collect()
}

/// A URDF of `../shared/urdf` (the tests that read one are ignored, with
/// that reason, when it is absent: robots/build.rs sets `no_shared`).
fn shared_urdf(name: &str) -> PathBuf {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/urdf")
        .join(name);
    assert!(
        p.exists(),
        "{} is absent (needs ../shared beside the repository)",
        p.display()
    );
    p
}

#[test]
fn only_ur_chains_are_solved_in_closed_form() {
    assert!(Arm::ur10().has_closed_form_ik());
    assert!(!Arm::baxter(Side::Left).has_closed_form_ik());
    let text = include_str!("../urdf/ur10.urdf");
    // The same file to wrist_3_link (six joints, no tool frame): a UR
    // chain; to wrist_2_link (five joints): not.
    let wrist3 = Arm::from_urdf_str(text, "ur10.urdf", None, Some("wrist_3_link")).unwrap();
    assert!(wrist3.has_closed_form_ik());
    let five = Arm::from_urdf_str(text, "ur10.urdf", None, Some("wrist_2_link")).unwrap();
    assert!(!five.has_closed_form_ik());
    // A forearm axis turned by 0.1 rad (the elbow no longer parallel to the
    // shoulder): the same names, a different geometry.
    let bent = text.replacen(
        r#"<origin rpy="0.0 0.0 0.0" xyz="0.0 -0.1719 0.612"/>"#,
        r#"<origin rpy="0.1 0.0 0.0" xyz="0.0 -0.1719 0.612"/>"#,
        1,
    );
    assert_ne!(bent, text);
    let arm = Arm::from_urdf_str(&bent, "bent.urdf", None, Some("tool0")).unwrap();
    assert!(!arm.has_closed_form_ik());
    // ... and its IK still works, numerically.
    let q = [0.3, -1.0, 1.2, -1.5, -1.2, 0.4];
    let target = arm.fk(&q).unwrap();
    let seed: Vec<f64> = q.iter().map(|v| v + 0.1).collect();
    let sol = arm.ik(&target, &seed, &IkConfig::default()).unwrap();
    assert!(arm.fk(&sol).unwrap().position_distance(&target) < 1e-9);
}

#[test]
#[cfg_attr(no_shared, ignore = "needs ../shared beside the repository")]
fn only_the_shared_ur_arms_are_solved_in_closed_form() {
    let expected = [
        ("ur10.urdf", "base_link", "tool0", true),
        ("ur5e.urdf", "base_link", "tool0", true),
        ("panda.urdf", "panda_link0", "panda_link8", false),
        ("lbr_iiwa_14_r820.urdf", "base_link", "tool0", false),
        ("kinova_gen3.urdf", "base_link", "EndEffector_Link", false),
        ("sawyer.urdf", "base", "right_hand", false),
        ("abb_irb120_3_58.urdf", "base_link", "tool0", false),
        ("fanuc_lrmate200ic.urdf", "base_link", "tool0", false),
    ];
    for (file, base, tip, ur) in expected {
        let arm = Arm::from_urdf_file(shared_urdf(file), Some(base), Some(tip)).unwrap();
        assert_eq!(arm.has_closed_form_ik(), ur, "{file}");
    }
}

/// IK of FK(q) from a seed up to `spread` rad away per joint: the closed
/// form's solution has FK equal to the target within 1e-9 m and 1e-9 rad,
/// within the limits; the worst errors are printed.
fn agrees_with_fk(arm: &Arm, cases: u32, spread: f64) {
    assert!(arm.has_closed_form_ik(), "{arm}");
    let strategy = (
        configs(arm),
        proptest::collection::vec(-spread..=spread, arm.dof()),
    );
    let worst = std::cell::Cell::new((0.0f64, 0.0f64));
    runner(cases)
        .run(&strategy, |(q, noise)| {
            let target = arm.fk(&q).unwrap();
            let seed: Vec<f64> = q
                .iter()
                .zip(&noise)
                .zip(arm.limits())
                .map(|((v, e), l)| l.clamp(v + e))
                .collect();
            let sol = arm.ik(&target, &seed, &IkConfig::default()).unwrap();
            prop_assert!(arm.within_limits(&sol), "{sol:?}");
            let got = arm.fk(&sol).unwrap();
            let (pe, re) = (
                got.position_distance(&target),
                got.orientation_distance(&target),
            );
            let w = worst.get();
            worst.set((w.0.max(pe), w.1.max(re)));
            prop_assert!(pe <= 1e-9, "position error {pe} at {q:?}");
            prop_assert!(re <= 1e-9, "orientation error {re} at {q:?}");
            Ok(())
        })
        .unwrap();
    println!(
        "{arm}: closed-form IK of {cases} random poses (seeds up to {spread} rad away): worst {:.2e} m, {:.2e} rad",
        worst.get().0,
        worst.get().1
    );
}

#[test]
fn closed_form_agrees_with_fk_on_random_poses() {
    let arm = Arm::ur10();
    agrees_with_fk(&arm, 1000, 0.3);
    // Any seed: the closest of the eight solutions is still exact.
    agrees_with_fk(&arm, 300, 3.0);
}

#[test]
#[cfg_attr(no_shared, ignore = "needs ../shared beside the repository")]
fn closed_form_agrees_with_fk_on_the_shared_ur_arms() {
    for file in ["ur10.urdf", "ur5e.urdf"] {
        let arm = Arm::from_urdf_file(shared_urdf(file), Some("base_link"), Some("tool0")).unwrap();
        agrees_with_fk(&arm, 500, 0.3);
    }
}

#[test]
fn a_nearly_ur_file_is_solved_in_closed_form_and_polished() {
    // The forearm axis tilted by 2e-7 rad: within the recognition
    // tolerance (1e-6), so the closed form runs, about 1e-7 m off; the
    // numerical iteration takes it to 1e-9.
    let text = include_str!("../urdf/ur10.urdf").replacen(
        r#"<origin rpy="0.0 0.0 0.0" xyz="0.0 -0.1719 0.612"/>"#,
        r#"<origin rpy="2e-7 0.0 0.0" xyz="0.0 -0.1719 0.612"/>"#,
        1,
    );
    let arm = Arm::from_urdf_str(&text, "tilted.urdf", None, Some("tool0")).unwrap();
    agrees_with_fk(&arm, 200, 0.3);
}

#[test]
fn seeded_at_the_numerical_solution_the_closed_form_returns_it() {
    let arm = Arm::ur10();
    let strategy = (
        configs(&arm),
        proptest::collection::vec(-0.3f64..=0.3, arm.dof()),
    );
    let worst = std::cell::Cell::new(0.0f64);
    runner(300)
        .run(&strategy, |(q, noise)| {
            let target = arm.fk(&q).unwrap();
            let seed: Vec<f64> = q.iter().zip(&noise).map(|(v, e)| v + e).collect();
            let num = arm.ik(&target, &seed, &numerical()).unwrap();
            let cf = arm.ik(&target, &num, &IkConfig::default()).unwrap();
            let d = num
                .iter()
                .zip(&cf)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            worst.set(worst.get().max(d));
            prop_assert!(d < 1e-6, "numerical {num:?}, closed form {cf:?}");
            Ok(())
        })
        .unwrap();
    println!(
        "closed form seeded at the numerical solution: largest joint difference {:.2e} rad",
        worst.get()
    );
}

#[test]
fn the_solution_nearest_the_seed_is_chosen() {
    // Seeded exactly at a configuration, the closed form returns it, also
    // beyond pi on a +-2 pi joint (no 2 pi jump towards (-pi, pi]).
    let arm = Arm::ur10();
    for q in [
        [0.3, -1.2, 1.4, -1.8, -1.57, 0.2],
        [4.0, -2.0, -1.0, 3.5, 1.0, -5.0],
        [-0.2, -0.5, 2.0, 0.1, 2.5, 6.0],
    ] {
        let target = arm.fk(&q).unwrap();
        let sol = arm.ik(&target, &q, &IkConfig::default()).unwrap();
        for (a, b) in sol.iter().zip(&q) {
            assert!((a - b).abs() < 1e-9, "{sol:?} vs {q:?}");
        }
    }
}

#[test]
fn a_warm_started_path_stays_on_its_branch_without_turn_jumps() {
    let arm = Arm::ur10();
    // Every joint swings; the first and last cross +-pi.
    let qs: Vec<Vec<f64>> = (0..200)
        .map(|i| {
            let t = i as f64 * 0.05;
            vec![
                2.6 + 0.4 * t * 0.2,
                -1.2 + 0.3 * (0.7 * t).sin(),
                1.4 + 0.3 * (0.5 * t).cos(),
                -1.8 + 0.2 * (0.9 * t).sin(),
                -1.57 + 0.3 * (0.4 * t).sin(),
                -2.8 - 0.1 * t,
            ]
        })
        .collect();
    let poses: Vec<Pose> = qs.iter().map(|q| arm.fk(q).unwrap()).collect();
    let sol = arm.ik_path(&poses, &qs[0], &IkConfig::default()).unwrap();
    for (i, (a, b)) in sol.iter().zip(&qs).enumerate() {
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() < 1e-8, "point {i}: {a:?} vs {b:?}");
        }
    }
    assert!(sol[199][0] > PI && sol[199][5] < -PI, "{:?}", sol[199]);
}

/// The UR10's wrist centre (where the last two axes meet, `d6` = 0.0922 m
/// back along the tool's z axis) at distance `d4` = 0.163941 m (the
/// shoulder offset) from the base axis: the shoulder singularity, where
/// the two shoulder branches of the closed form meet and `q1` is decided
/// by a square root of zero.
fn shoulder_clearance(p: &Pose) -> f64 {
    let [x, y, z, w] = p.orientation;
    let axis = [
        2.0 * (x * z + w * y),
        2.0 * (y * z - w * x),
        1.0 - 2.0 * (x * x + y * y),
    ];
    let c: Vec<f64> = (0..3).map(|i| p.position[i] - 0.0922 * axis[i]).collect();
    c[0].hypot(c[1]) - 0.163941
}

#[test]
fn through_the_shoulder_singularity_a_warm_started_path_stays_on_its_branch() {
    // The elbow swept so that the wrist centre crosses the shoulder
    // singularity at q3 = -0.195933 (the clearance is 0 to 1e-13 there).
    let arm = Arm::ur10();
    let crossing = -0.195_933_018_693_681_5;
    let qs: Vec<Vec<f64>> = (0..=200)
        .map(|i| vec![0.3, -1.5, crossing - 0.2 + 0.002 * i as f64, -1.2, 1.2, 0.2])
        .collect();
    let poses: Vec<Pose> = qs.iter().map(|q| arm.fk(q).unwrap()).collect();
    let closest = poses
        .iter()
        .map(|p| shoulder_clearance(p).abs())
        .fold(f64::INFINITY, f64::min);
    assert!(
        closest < 1e-12,
        "the path passes the singularity: {closest}"
    );
    for (what, config) in [
        ("closed form", IkConfig::default()),
        ("numerical", numerical()),
    ] {
        let sol = arm.ik_path(&poses, &qs[0], &config).unwrap();
        for (i, (q, target)) in sol.iter().zip(&poses).enumerate() {
            let got = arm.fk(q).unwrap();
            assert!(got.position_distance(target) <= 1e-9, "{what}, point {i}");
            assert!(
                got.orientation_distance(target) <= 1e-9,
                "{what}, point {i}"
            );
            // The same branch as the path (no flip of the shoulder, the
            // elbow or the wrist), at most a hair off it at the crossing.
            for (a, b) in q.iter().zip(&qs[i]) {
                assert!(
                    (a - b).abs() < 1e-3,
                    "{what}, point {i}: {q:?} vs {:?}",
                    qs[i]
                );
            }
        }
        for (i, w) in sol.windows(2).enumerate() {
            let step = w[0]
                .iter()
                .zip(&w[1])
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(step < 0.005, "{what}: a jump of {step} rad after point {i}");
        }
    }
}

#[test]
fn at_the_wrist_singularity_the_seed_keeps_its_wrist() {
    // q5 = 0 (and nearly): the fourth and sixth axes line up, only
    // q4 + q6 is fixed; the solution stays next to the seed.
    let arm = Arm::ur10();
    for q5 in [0.0, 1e-9, -3e-7, 1e-5] {
        let q = [0.3, -1.2, 1.4, -1.8, q5, 0.2];
        let target = arm.fk(&q).unwrap();
        let seed: Vec<f64> = q.iter().map(|v| v + 0.01).collect();
        let sol = arm.ik(&target, &seed, &IkConfig::default()).unwrap();
        let got = arm.fk(&sol).unwrap();
        assert!(got.position_distance(&target) <= 1e-9, "{q5}: {sol:?}");
        assert!(got.orientation_distance(&target) <= 1e-9, "{q5}: {sol:?}");
        for (a, b) in sol.iter().zip(&seed) {
            assert!((a - b).abs() < 0.05, "q5 = {q5}: {sol:?} far from {seed:?}");
        }
    }
}

#[test]
fn joint_limits_are_respected() {
    // Seeded at q, the closed form returns q; with the shoulder pan's
    // range cut to leave q[0] out, another of the solutions (the shoulder
    // on the other side), within the new range.
    let arm = Arm::ur10();
    let q = [0.5, -1.2, 1.4, -1.8, -1.57, 0.2];
    let target = arm.fk(&q).unwrap();
    let free = arm.ik(&target, &q, &IkConfig::default()).unwrap();
    assert!((free[0] - q[0]).abs() < 1e-9, "{free:?}");
    let mut limits = arm.limits().to_vec();
    limits[0] = JointLimit {
        min: q[0] + 0.5,
        max: q[0] + 2.0 * PI - 0.5,
        ..limits[0]
    };
    let tight = arm.clone().with_limits(limits).unwrap();
    let sol = tight.ik(&target, &q, &IkConfig::default()).unwrap();
    assert!(tight.within_limits(&sol), "{sol:?}");
    let got = tight.fk(&sol).unwrap();
    assert!(got.position_distance(&target) < 1e-9, "{sol:?}");
    assert!(got.orientation_distance(&target) < 1e-9, "{sol:?}");
    // The whole range of the elbow but one value cut away: no solution
    // within, the numerical solver reports the pose.
    let mut limits = arm.limits().to_vec();
    limits[2] = JointLimit {
        min: 2.5,
        max: 2.6,
        ..limits[2]
    };
    let none = arm.clone().with_limits(limits).unwrap();
    let settings = IkConfig {
        restarts: 2,
        ..IkConfig::default()
    };
    let e = none.ik(&target, &q, &settings).unwrap_err();
    assert!(matches!(e, Error::IkFailed { .. }), "{e}");
}

#[test]
fn an_unreachable_point_is_named_with_its_errors() {
    let arm = Arm::ur10();
    let near = arm.fk(&[0.3, -1.2, 1.4, -1.8, -1.57, 0.2]).unwrap();
    let far = Pose::new([3.0, 0.0, 0.5], [0.0, 0.0, 0.0, 1.0]);
    let settings = IkConfig {
        restarts: 2,
        ..IkConfig::default()
    };
    let e = arm
        .ik_path(
            &[near, near, far],
            &[0.3, -1.2, 1.4, -1.8, -1.57, 0.2],
            &settings,
        )
        .unwrap_err();
    match &e {
        Error::IkFailed {
            point,
            position_error,
            ..
        } => {
            assert_eq!(*point, Some(2));
            // The arm reaches about 1.3 m; the target is 3 m out.
            assert!(*position_error > 1.0, "{e}");
        }
        other => panic!("{other}"),
    }
    let msg = e.to_string();
    assert!(msg.contains("point 2"), "{msg}");
}
