//! The built-in arms: URDF files shipped in `robots/urdf/` (licences in
//! `robots/urdf/LICENSES.md`), read once, like any user's file, plus what
//! URDF does not hold: a home pose and acceleration limits.

use std::sync::OnceLock;

use crate::arm::{Arm, RobotKind};

/// ur_description's UR10 with the specification's limits.
pub(crate) const UR10_URDF: &str = include_str!("../urdf/ur10.urdf");
/// Rethink's Baxter with the electric grippers' endpoints.
pub(crate) const BAXTER_URDF: &str = include_str!("../urdf/baxter.urdf");

/// UR10 joint names as in ur_description.
pub const UR10_JOINTS: [&str; 6] = [
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
];

/// Baxter joint names without the side prefix.
pub const BAXTER_JOINTS: [&str; 7] = ["s0", "s1", "e0", "e1", "w0", "w1", "w2"];

fn build(kind: RobotKind) -> Arm {
    use std::f64::consts::FRAC_PI_2;
    let (text, file, base, tip, home, acc): (_, _, _, _, &[f64], &[f64]) = match kind {
        RobotKind::Ur10 => (
            UR10_URDF,
            "ur10.urdf (built in)",
            "base_link",
            "tool0",
            &[0.0, -FRAC_PI_2, 0.0, -FRAC_PI_2, 0.0, 0.0],
            &[8.0; 6],
        ),
        RobotKind::BaxterLeft | RobotKind::BaxterRight => (
            BAXTER_URDF,
            "baxter.urdf (built in)",
            "base",
            if kind == RobotKind::BaxterLeft {
                "left_electric_gripper_endpoint"
            } else {
                "right_electric_gripper_endpoint"
            },
            // Baxter's "neutral" pose.
            &[0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0],
            &[4.0, 4.0, 4.0, 4.0, 8.0, 8.0, 8.0],
        ),
    };
    match Arm::from_urdf_str(text, file, Some(base), Some(tip)) {
        Ok(arm) => arm.into_builtin(kind, home, acc),
        // The shipped files are tested (`builtin_arms_load`); a broken one
        // is a bug of this crate, not an input error.
        Err(e) => panic!("built-in {kind}: {e}"),
    }
}

/// The built-in arm `kind` (parsed on first use).
pub(crate) fn arm(kind: RobotKind) -> Arm {
    static ARMS: OnceLock<[Arm; 3]> = OnceLock::new();
    let arms = ARMS.get_or_init(|| RobotKind::ALL.map(build));
    let i = RobotKind::ALL.iter().position(|k| *k == kind).unwrap_or(0);
    arms[i].clone()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_arms_load() {
        for kind in RobotKind::ALL {
            let arm = kind.arm();
            assert!(
                arm.limit_notes().is_empty(),
                "{kind}: {:?}",
                arm.limit_notes()
            );
            assert!(arm.within_limits(arm.home()), "{kind}");
        }
        assert_eq!(Arm::ur10().joint_names(), UR10_JOINTS);
        let right: Vec<String> = BAXTER_JOINTS.iter().map(|j| format!("right_{j}")).collect();
        assert_eq!(RobotKind::BaxterRight.arm().joint_names(), right);
    }
}
