//! Forward kinematics on hand-derived poses, and the IK round trip.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use robots::{Arm, IkConfig, Pose, Side};

fn pos_err(p: &Pose, want: [f64; 3]) -> f64 {
    let d: Vec<f64> = p.position.iter().zip(want).map(|(a, b)| a - b).collect();
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
}

/// Rotation angle between a pose's orientation and a matrix given by its
/// columns (the images of the base x, y, z axes).
fn rot_err(p: &Pose, cols: [[f64; 3]; 3]) -> f64 {
    // Quaternion to matrix, compared column by column: max column error is
    // a fine proxy for the angle at small errors.
    let [x, y, z, w] = p.orientation;
    let m = [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - z * w),
            2.0 * (x * z + y * w),
        ],
        [
            2.0 * (x * y + z * w),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - x * w),
        ],
        [
            2.0 * (x * z - y * w),
            2.0 * (y * z + x * w),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ];
    let mut worst: f64 = 0.0;
    for (c, col) in cols.iter().enumerate() {
        let d: f64 = (0..3)
            .map(|r| (m[r][c] - col[r]).powi(2))
            .sum::<f64>()
            .sqrt();
        worst = worst.max(d);
    }
    worst
}

// UR10 by hand from the DH table: at q = 0 every link lies along the DH
// base's x axis: x = a2 + a3 = -1.1843, y = -(d4 + d6) = -0.256141,
// z = d1 - d5 = 0.0116; ur_description's base_link is the DH base turned by
// pi about z, so tool0 is at (1.1843, 0.256141, 0.0116). The rotation is
// Rz(pi) * Rx(alpha1 + alpha4 + alpha5 = pi/2): tool x = -base x,
// tool y = -base z... see the columns below.
#[test]
fn ur10_zero_pose() {
    let arm = Arm::ur10();
    let p = arm.fk(&[0.0; 6]).unwrap();
    let e = pos_err(&p, [1.1843, 0.256141, 0.0116]);
    println!("UR10 zero pose FK error: {:.3e} m", e);
    assert!(e < 2e-3, "{p:?}");
    // Rz(pi) Rx(pi/2): x -> -x, y -> -z ... columns: R e_x = (-1,0,0),
    // R e_y = Rz(pi)(0,0,1) = (0,0,1), R e_z = Rz(pi)(0,-1,0) = (0,1,0).
    assert!(rot_err(&p, [[-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]]) < 1e-9);
}

// Home (upright): q = (0, -pi/2, 0, -pi/2, 0, 0). Shoulder and elbow links
// stand straight up (|a2| + |a3|), the wrist_2 offset d5 continues up, d4
// and d6 point along -y of the DH base: (0, -0.256141, d1 + 0.612 + 0.5723 +
// d5 = 1.4273) there, (0, 0.256141, 1.4273) in base_link.
#[test]
fn ur10_home_pose() {
    let arm = Arm::ur10();
    let p = arm
        .fk(&[0.0, -FRAC_PI_2, 0.0, -FRAC_PI_2, 0.0, 0.0])
        .unwrap();
    let e = pos_err(&p, [0.0, 0.256141, 1.4273]);
    println!("UR10 home pose FK error: {:.3e} m", e);
    assert!(e < 2e-3, "{p:?}");
    // Turning the pan joint by pi/2 turns the whole arm about z.
    let p = arm
        .fk(&[FRAC_PI_2, -FRAC_PI_2, 0.0, -FRAC_PI_2, 0.0, 0.0])
        .unwrap();
    assert!(pos_err(&p, [-0.256141, 0.0, 1.4273]) < 2e-3, "{p:?}");
}

// Baxter by hand from the URDF origins: at q = 0 each rpy(pi/2, 0, pi/2)
// maps the parent's (x, y, z) to (z, x, y) and each rpy(-pi/2, -pi/2, 0)
// back, so every link offset lies along the mount's x axis or z axis:
// x = 0.055695 + 0.069 + 0.102 + 0.26242 + 0.10359 + 0.2707 + 0.115975 +
// 0.11355 + 0.025 + 0.1327 = 1.25063, z = 0.011038 + 0.27035 - 0.069 - 0.01
// = 0.202388 in the mount frame; the mount is at (0.024645, -/+0.219645,
// 0.118588), turned by -/+pi/4 (the URDF says 0.7854 rad: 1.8e-6 rad more,
// up to 2.3e-6 m at the endpoint).
#[test]
fn baxter_zero_pose() {
    let r = 1.25063 * FRAC_PI_4.cos();
    for (side, s) in [(Side::Right, -1.0), (Side::Left, 1.0)] {
        let arm = Arm::baxter(side);
        let p = arm.fk(&[0.0; 7]).unwrap();
        let want = [0.024645 + r, s * (0.219645 + r), 0.118588 + 0.202388];
        let e = pos_err(&p, want);
        println!("Baxter {side:?} zero pose FK error: {:.3e} m", e);
        assert!(e < 2e-2, "{side:?}: {p:?}");
        assert!(e < 3e-6, "{side:?}: {p:?}");
        // Endpoint z axis along the mount's x axis.
        let zc = [FRAC_PI_4.cos(), s * FRAC_PI_4.sin(), 0.0];
        let cols_ok = {
            let [x, y, z, w] = p.orientation;
            let col_z = [
                2.0 * (x * z + y * w),
                2.0 * (y * z - x * w),
                1.0 - 2.0 * (x * x + y * y),
            ];
            (0..3).all(|k| (col_z[k] - zc[k]).abs() < 3e-6)
        };
        assert!(cols_ok, "{p:?}");
    }
}

// Turning the right s0 by +pi/4 points the arm along base x: the s0 axis
// sits at the mount plus 0.055695 along its x and 0.011038 up; the rest of
// the arm (1.25063 - 0.055695) then runs along base x.
#[test]
fn baxter_right_s0_quarter_turn() {
    let arm = Arm::baxter(Side::Right);
    let mut q = [0.0; 7];
    q[0] = FRAC_PI_4;
    let p = arm.fk(&q).unwrap();
    let c = FRAC_PI_4.cos();
    let s0 = [0.024645 + 0.055695 * c, -0.219645 - 0.055695 * c];
    let want = [s0[0] + 1.25063 - 0.055695, s0[1], 0.118588 + 0.202388];
    let e = pos_err(&p, want);
    println!("Baxter right s0=pi/4 FK error: {:.3e} m", e);
    assert!(e < 3e-6, "{p:?}");
}

fn ik_round_trip(arm: &Arm, cases: u32, seed_offset: f64) {
    let mut runner = TestRunner::new_with_rng(
        Config {
            cases,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::deterministic_rng(RngAlgorithm::ChaCha),
    );
    let limits = arm.limits().to_vec();
    let n = arm.dof();
    let joint = |i: usize| {
        let l = limits[i];
        // Random reachable poses: configurations within the limits (the
        // UR10's +-2pi range folded to +-pi, which reaches the same poses).
        (l.min.max(-PI)..l.max.min(PI)).boxed()
    };
    let strategy = (
        (0..n).map(joint).collect::<Vec<_>>(),
        proptest::collection::vec(-1.0f64..1.0, n),
    );
    let worst = std::cell::Cell::new((0.0f64, 0.0f64));
    runner
        .run(&strategy, |(q, noise)| {
            let target = arm.fk(&q).unwrap();
            // Seeded from a nearby configuration, as along a trajectory.
            let seed: Vec<f64> = q
                .iter()
                .zip(&noise)
                .zip(arm.limits())
                .map(|((v, e), l)| l.clamp(v + seed_offset * e))
                .collect();
            let sol = arm.ik(&target, &seed, &IkConfig::default()).unwrap();
            prop_assert!(arm.within_limits(&sol));
            let got = arm.fk(&sol).unwrap();
            let (pe, re) = (
                got.position_distance(&target),
                got.orientation_distance(&target),
            );
            let w = worst.get();
            worst.set((w.0.max(pe), w.1.max(re)));
            prop_assert!(pe < 1e-4, "position error {pe}");
            prop_assert!(re < 1e-3, "orientation error {re}");
            Ok(())
        })
        .unwrap();
    println!(
        "{}: IK round trip over {cases} poses (seed offset up to {seed_offset} rad): worst {:.3e} m, {:.3e} rad",
        arm,
        worst.get().0,
        worst.get().1
    );
}

#[test]
fn ur10_ik_round_trip() {
    ik_round_trip(&Arm::ur10(), 200, 0.3);
}

#[test]
fn baxter_ik_round_trip() {
    ik_round_trip(&Arm::baxter(Side::Left), 200, 0.3);
    ik_round_trip(&Arm::baxter(Side::Right), 100, 0.3);
}

#[test]
fn ur10_ik_from_home_with_restarts() {
    // Far seeds: the home pose for every target; restarts do the rest.
    let arm = Arm::ur10();
    let config = Config {
        cases: 50,
        failure_persistence: None,
        ..Config::default()
    };
    let mut runner =
        TestRunner::new_with_rng(config, TestRng::deterministic_rng(RngAlgorithm::ChaCha));
    runner
        .run(&proptest::collection::vec(-PI..PI, 6), |q| {
            let target = arm.fk(&q).unwrap();
            let sol = arm.ik(&target, arm.home(), &IkConfig::default()).unwrap();
            let got = arm.fk(&sol).unwrap();
            prop_assert!(got.position_distance(&target) < 1e-4);
            prop_assert!(got.orientation_distance(&target) < 1e-3);
            Ok(())
        })
        .unwrap();
}

#[test]
fn baxter_ik_from_home_with_restarts() {
    let arm = Arm::baxter(Side::Right);
    let config = Config {
        cases: 50,
        failure_persistence: None,
        ..Config::default()
    };
    let mut runner =
        TestRunner::new_with_rng(config, TestRng::deterministic_rng(RngAlgorithm::ChaCha));
    let strategy: Vec<_> = arm.limits().iter().map(|l| l.min..l.max).collect();
    runner
        .run(&strategy, |q| {
            let target = arm.fk(&q).unwrap();
            let sol = arm.ik(&target, arm.home(), &IkConfig::default()).unwrap();
            let got = arm.fk(&sol).unwrap();
            prop_assert!(arm.within_limits(&sol));
            prop_assert!(got.position_distance(&target) < 1e-4);
            prop_assert!(got.orientation_distance(&target) < 1e-3);
            Ok(())
        })
        .unwrap();
}

#[test]
fn ik_path_follows_a_line_seeded_from_the_previous_solution() {
    let arm = Arm::ur10();
    let start = arm.fk(&[0.3, -1.2, 1.4, -1.8, -1.57, 0.2]).unwrap();
    let poses: Vec<Pose> = (0..50)
        .map(|i| {
            let mut p = start;
            p.position[2] -= 0.004 * i as f64;
            p
        })
        .collect();
    let qs = arm
        .ik_path(
            &poses,
            &[0.3, -1.2, 1.4, -1.8, -1.57, 0.2],
            &IkConfig::default(),
        )
        .unwrap();
    for (q, p) in qs.iter().zip(&poses) {
        assert!(arm.fk(q).unwrap().position_distance(p) < 1e-6);
    }
    // Continuity: seeded from the previous solution, no branch jump.
    for w in qs.windows(2) {
        let d = w[0]
            .iter()
            .zip(&w[1])
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(d < 0.05, "joint jump {d}");
    }
}

#[test]
fn ik_refuses_unreachable() {
    let arm = Arm::ur10();
    let far = Pose::new([5.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]);
    let s = IkConfig {
        restarts: 2,
        ..IkConfig::default()
    };
    let e = arm.ik(&far, arm.home(), &s).unwrap_err();
    assert!(matches!(e, robots::Error::IkFailed { .. }), "{e}");
}
