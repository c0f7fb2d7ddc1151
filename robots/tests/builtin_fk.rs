//! The built-in arms, now read from their URDF files, against the
//! hand-written kinematics they replace (UR10: standard DH parameters;
//! Baxter: the URDF origins typed in by hand), kept here as the reference:
//! on random configurations and on the real UR10 recordings of
//! `../shared/data/ur10` (ignored, with that reason, when absent).

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
use std::path::Path;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use robots::{Arm, Pose, Recording, Side};

/// `F0 * Rz(q1) * F1 * ... * Rz(qn) * Fn`.
fn chain(fixed: &[Isometry3<f64>], q: &[f64]) -> Isometry3<f64> {
    let mut t = fixed[0];
    for (qi, f) in q.iter().zip(&fixed[1..]) {
        t = t * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), *qi) * f;
    }
    t
}

fn urdf(xyz: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

/// The UR10 (CB3) by its DH table, in ur_description's `base_link`.
fn ur10_dh(q: &[f64]) -> Isometry3<f64> {
    let d = [0.1273, 0.0, 0.0, 0.163941, 0.1157, 0.0922];
    let a = [0.0, -0.612, -0.5723, 0.0, 0.0, 0.0];
    let alpha = [FRAC_PI_2, 0.0, 0.0, FRAC_PI_2, -FRAC_PI_2, 0.0];
    let mut fixed = vec![Isometry3::rotation(Vector3::new(0.0, 0.0, PI))];
    for i in 0..6 {
        fixed.push(Isometry3::from_parts(
            Translation3::new(a[i], 0.0, d[i]),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), alpha[i]),
        ));
    }
    chain(&fixed, q)
}

/// Baxter's arm as it was typed in: the mount turned by exactly pi/4.
fn baxter_by_hand(side: Side, q: &[f64]) -> Isometry3<f64> {
    let s = if side == Side::Left { 1.0 } else { -1.0 };
    let mount = urdf(
        [0.024645, s * 0.219645, 0.118588],
        [0.0, 0.0, s * FRAC_PI_4],
    );
    let fixed = [
        mount * urdf([0.055695, 0.0, 0.011038], [0.0; 3]),
        urdf([0.069, 0.0, 0.27035], [-FRAC_PI_2, 0.0, 0.0]),
        urdf([0.102, 0.0, 0.0], [FRAC_PI_2, 0.0, FRAC_PI_2]),
        urdf([0.069, 0.0, 0.26242], [-FRAC_PI_2, -FRAC_PI_2, 0.0]),
        urdf([0.10359, 0.0, 0.0], [FRAC_PI_2, 0.0, FRAC_PI_2]),
        urdf([0.01, 0.0, 0.2707], [-FRAC_PI_2, -FRAC_PI_2, 0.0]),
        urdf([0.115975, 0.0, 0.0], [FRAC_PI_2, 0.0, FRAC_PI_2]),
        urdf([0.0, 0.0, 0.11355 + 0.025 + 0.1327], [0.0; 3]),
    ];
    chain(&fixed, q)
}

fn gaps(arm: &Arm, q: &[f64], reference: Isometry3<f64>) -> (f64, f64) {
    let got = arm.fk(q).unwrap();
    let want = Pose::from_iso(&reference);
    (
        got.position_distance(&want),
        got.orientation_distance(&want),
    )
}

fn random_configs(arm: &Arm, n: usize) -> Vec<Vec<f64>> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    (0..n)
        .map(|_| {
            arm.limits()
                .iter()
                .map(|l| rng.random_range(l.min.max(-2.0 * PI)..=l.max.min(2.0 * PI)))
                .collect()
        })
        .collect()
}

#[test]
fn ur10_urdf_equals_the_dh_model() {
    let arm = Arm::ur10();
    let mut worst = (0.0f64, 0.0f64);
    for q in random_configs(&arm, 2000) {
        let (p, r) = gaps(&arm, &q, ur10_dh(&q));
        worst = (worst.0.max(p), worst.1.max(r));
    }
    println!(
        "UR10 URDF vs DH over 2000 configurations: {:.2e} m, {:.2e} rad",
        worst.0, worst.1
    );
    assert!(worst.0 < 1e-9 && worst.1 < 1e-9, "{worst:?}");
}

#[test]
fn baxter_urdf_differs_from_the_hand_typed_model_only_by_the_mount_yaw() {
    for side in [Side::Left, Side::Right] {
        let arm = Arm::baxter(side);
        let mut worst = (0.0f64, 0.0f64);
        for q in random_configs(&arm, 2000) {
            let (p, r) = gaps(&arm, &q, baxter_by_hand(side, &q));
            worst = (worst.0.max(p), worst.1.max(r));
        }
        // The URDF turns the arm mount by 0.7854 rad, the hand-typed model
        // by pi/4 = 0.78539816...: 1.8e-6 rad about the vertical, at most
        // 1.8e-6 * 1.5 m of reach.
        println!(
            "Baxter {side:?} URDF vs hand-typed over 2000 configurations: {:.2e} m, {:.2e} rad",
            worst.0, worst.1
        );
        #[allow(clippy::approx_constant)] // the URDF's own literal
        let yaw = 0.7854 - FRAC_PI_4;
        assert!(worst.1 <= yaw + 1e-9 && worst.1 > yaw - 1e-9, "{worst:?}");
        assert!(worst.0 < yaw * 1.6, "{worst:?}");
        // With the mount's 0.7854 in the hand-typed model, they agree.
        let s = if side == Side::Left { 1.0 } else { -1.0 };
        let fix = urdf([0.0; 3], [0.0, 0.0, s * yaw]);
        let mount_pos = Vector3::new(0.024645, s * 0.219645, 0.118588);
        for q in random_configs(&arm, 200) {
            let t = baxter_by_hand(side, &q);
            let moved = Translation3::from(mount_pos) * fix * Translation3::from(-mount_pos) * t;
            let (p, r) = gaps(&arm, &q, moved);
            assert!(p < 1e-9 && r < 1e-9, "{p} {r}");
        }
    }
}

#[test]
#[cfg_attr(no_shared, ignore = "needs ../shared beside the repository")]
fn shared_ur10_recordings_fk_unchanged() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/ur10");
    assert!(
        dir.is_dir(),
        "{} is absent (needs ../shared beside the repository)",
        dir.display()
    );
    let arm = Arm::ur10();
    for name in ["jump.csv", "tunnel.csv"] {
        let rec = Recording::read(dir.join(name)).unwrap();
        let (mut worst, mut worst_r) = (0.0f64, 0.0f64);
        let (mut old_err, mut new_err) = (0.0f64, 0.0f64);
        for s in &rec.samples {
            let q = &s.arms[0].joints;
            let (p, r) = gaps(&arm, q, ur10_dh(q));
            worst = worst.max(p);
            worst_r = worst_r.max(r);
            // Against the pose the controller reported.
            let reported = Pose::from_array(s.arms[0].pose);
            old_err = old_err.max(Pose::from_iso(&ur10_dh(q)).position_distance(&reported));
            new_err = new_err.max(arm.fk(q).unwrap().position_distance(&reported));
        }
        println!(
            "{name}: URDF vs DH {worst:.2e} m {worst_r:.2e} rad; against the controller's poses: DH {old_err:.6e} m, URDF {new_err:.6e} m"
        );
        assert!(worst < 1e-9 && worst_r < 1e-9);
        assert!(new_err <= old_err + 1e-9);
    }
}
