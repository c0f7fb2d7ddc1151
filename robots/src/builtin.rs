//! The built-in arms: URDF files shipped in `robots/urdf/` (licences in
//! `robots/urdf/LICENSES.md`), read once, like any user's file, plus what
//! URDF does not hold: a home pose and acceleration limits.

use std::path::Path;
use std::sync::OnceLock;

use crate::arm::Arm;
use crate::error::{Error, Result};
use crate::kind::{RobotKind, Side};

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

impl RobotKind {
    /// The arm model of this kind (its URDF parsed on first use).
    pub fn arm(self) -> Arm {
        static ARMS: OnceLock<[Arm; 3]> = OnceLock::new();
        let arms = ARMS.get_or_init(|| RobotKind::ALL.map(build));
        let i = RobotKind::ALL.iter().position(|k| *k == self).unwrap_or(0);
        arms[i].clone()
    }
}

impl Arm {
    /// The UR10 (CB3), built in: ur_description's kinematics from
    /// `base_link` to `tool0`, joint limits from the UR10 technical
    /// specification (every joint +-360 deg; base and shoulder 120 deg/s,
    /// elbow and wrists 180 deg/s). Universal Robots publish no joint
    /// acceleration limit (the controller limits torque); 8 rad/s^2 is
    /// used, a conservative value below what the arm reaches unloaded.
    pub fn ur10() -> Arm {
        RobotKind::Ur10.arm()
    }

    /// One of Baxter's arms, built in: Rethink's baxter_description from
    /// `base` to the endpoint of the electric gripper. Position and
    /// velocity limits are the URDF's; Rethink publish no acceleration
    /// limit, 4 rad/s^2 (shoulder, elbow) and 8 rad/s^2 (wrist) are used.
    pub fn baxter(side: Side) -> Arm {
        match side {
            Side::Left => RobotKind::BaxterLeft.arm(),
            Side::Right => RobotKind::BaxterRight.arm(),
        }
    }

    /// A built-in arm by name (`ur10`, `baxter-left`, `baxter-right`) or
    /// the arm of a URDF file (see [`Arm::from_urdf_file`]): what the
    /// command line's `--robot` and Python's `robot` argument name.
    /// `base` and `tip` choose the chain of a file and are refused for a
    /// built-in arm.
    pub fn load(robot: &str, base: Option<&str>, tip: Option<&str>) -> Result<Arm> {
        if let Ok(kind) = robot.parse::<RobotKind>() {
            if let Some((name, link)) = [("base", base), ("tip", tip)]
                .into_iter()
                .find_map(|(n, l)| l.map(|l| (n, l)))
            {
                let arm = kind.arm();
                return Err(Error::InvalidSetting {
                    name,
                    reason: format!(
                        "`{link}`: the built-in {kind} is {} -> {}; a base or tip link chooses the chain of a URDF file",
                        arm.base(), arm.tip()
                    ),
                });
            }
            return Ok(kind.arm());
        }
        let path = Path::new(robot);
        let looks_like_file = path.exists()
            || path
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("urdf") || e.eq_ignore_ascii_case("xml"));
        if !looks_like_file {
            return Err(Error::UnknownRobot {
                name: robot.to_string(),
                available: format!(
                    "{}, or a URDF file",
                    RobotKind::ALL.map(RobotKind::name).join(", ")
                ),
            });
        }
        Arm::from_urdf_file(path, base, tip)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_parse_and_print() {
        for k in RobotKind::ALL {
            assert_eq!(k.name().parse::<RobotKind>().unwrap(), k);
            assert_eq!(k.arm().kind(), Some(k));
        }
        let e = "kuka".parse::<RobotKind>().unwrap_err().to_string();
        assert!(e.contains("ur10, baxter-left, baxter-right"), "{e}");
        let e = Arm::load("kuka", None, None).unwrap_err().to_string();
        assert!(
            e.contains("ur10, baxter-left, baxter-right, or a URDF file"),
            "{e}"
        );
        let e = Arm::load("ur10", None, Some("ee_link"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("the built-in ur10 is base_link -> tool0"), "{e}");
    }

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
