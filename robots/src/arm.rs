//! Arm models: kinematic chains of the UR10 and both Baxter arms, their
//! joint limits, and forward kinematics.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
use std::fmt;
use std::str::FromStr;

use crate::error::{Error, Result};
use crate::math::{self, Iso};

/// The pose of an end effector: position (m) and orientation as a unit
/// quaternion `[x, y, z, w]`, in the robot's base frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Position `[x, y, z]` in metres.
    pub position: [f64; 3],
    /// Orientation quaternion `[x, y, z, w]`.
    pub orientation: [f64; 4],
}

impl Pose {
    /// A pose from a position and a quaternion `[x, y, z, w]` (normalised
    /// here, with `w >= 0`).
    pub fn new(position: [f64; 3], orientation: [f64; 4]) -> Pose {
        let r = math::mat_from_quat(&orientation);
        Pose {
            position,
            orientation: math::quat_from_mat(&r),
        }
    }

    /// Distance between the positions (m).
    pub fn position_distance(&self, other: &Pose) -> f64 {
        let d = [
            self.position[0] - other.position[0],
            self.position[1] - other.position[1],
            self.position[2] - other.position[2],
        ];
        math::norm(&d)
    }

    /// Angle of the rotation between the orientations (rad, in [0, pi]).
    pub fn orientation_distance(&self, other: &Pose) -> f64 {
        let a = math::mat_from_quat(&self.orientation);
        let b = math::mat_from_quat(&other.orientation);
        math::norm(&math::log_so3(&math::mat_mul(&a, &math::transpose(&b))))
    }

    /// The 7 values `p_x, p_y, p_z, q_x, q_y, q_z, q_w` of the recorder layout.
    pub fn to_array(&self) -> [f64; 7] {
        let (p, q) = (self.position, self.orientation);
        [p[0], p[1], p[2], q[0], q[1], q[2], q[3]]
    }

    /// The inverse of [`Pose::to_array`].
    pub fn from_array(v: [f64; 7]) -> Pose {
        Pose::new([v[0], v[1], v[2]], [v[3], v[4], v[5], v[6]])
    }

    pub(crate) fn iso(&self) -> Iso {
        Iso::new(self.position, math::mat_from_quat(&self.orientation))
    }

    pub(crate) fn from_iso(t: &Iso) -> Pose {
        Pose {
            position: t.trans,
            orientation: math::quat_from_mat(&t.rot),
        }
    }
}

/// Limits of one joint, from the manufacturer's specification.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimit {
    /// Lowest position (rad).
    pub min: f64,
    /// Highest position (rad).
    pub max: f64,
    /// Largest absolute velocity (rad/s).
    pub velocity: f64,
    /// Largest absolute acceleration (rad/s^2).
    pub acceleration: f64,
}

impl JointLimit {
    /// The same limit with velocity and acceleration scaled by `factor`
    /// (positions unchanged).
    pub fn scaled(self, factor: f64) -> JointLimit {
        JointLimit {
            velocity: self.velocity * factor,
            acceleration: self.acceleration * factor,
            ..self
        }
    }

    /// `q` clamped into `[min, max]`.
    pub fn clamp(&self, q: f64) -> f64 {
        q.clamp(self.min, self.max)
    }
}

/// The arms this crate models.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RobotKind {
    /// Universal Robots UR10 (CB3), tool0 in ur_description's `base_link`.
    Ur10,
    /// Baxter's left arm, electric-gripper endpoint in `base`.
    BaxterLeft,
    /// Baxter's right arm, electric-gripper endpoint in `base`.
    BaxterRight,
}

impl RobotKind {
    /// Every kind, in the order of [`RobotKind::name`]s shown to users.
    pub const ALL: [RobotKind; 3] = [
        RobotKind::Ur10,
        RobotKind::BaxterLeft,
        RobotKind::BaxterRight,
    ];

    /// The name used on the command line: `ur10`, `baxter-left`, `baxter-right`.
    pub fn name(self) -> &'static str {
        match self {
            RobotKind::Ur10 => "ur10",
            RobotKind::BaxterLeft => "baxter-left",
            RobotKind::BaxterRight => "baxter-right",
        }
    }

    /// The arm model of this kind.
    pub fn arm(self) -> Arm {
        match self {
            RobotKind::Ur10 => Arm::ur10(),
            RobotKind::BaxterLeft => Arm::baxter(Side::Left),
            RobotKind::BaxterRight => Arm::baxter(Side::Right),
        }
    }
}

impl fmt::Display for RobotKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for RobotKind {
    type Err = Error;
    fn from_str(s: &str) -> Result<RobotKind> {
        RobotKind::ALL
            .into_iter()
            .find(|k| k.name().eq_ignore_ascii_case(s))
            .ok_or_else(|| Error::UnknownRobot {
                name: s.to_string(),
                available: RobotKind::ALL.map(RobotKind::name).join(", "),
            })
    }
}

/// A side of Baxter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Side {
    /// The left arm (joint names `left_s0` ...).
    Left,
    /// The right arm (joint names `right_s0` ...).
    Right,
}

impl Side {
    /// `left` or `right`.
    pub fn name(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }
}

/// A serial arm of revolute joints, each turning about its own z axis:
/// `T(q) = F0 * Rz(q1) * F1 * Rz(q2) * ... * Rz(qn) * Fn`.
///
/// Both standard DH (UR10, `Fi = Tz(d) Tx(a) Rx(alpha)`) and URDF chains
/// (Baxter, `Fi` = the next joint's origin) take this form.
#[derive(Clone, Debug, PartialEq)]
pub struct Arm {
    kind: RobotKind,
    joint_names: Vec<String>,
    /// `F0 .. Fn`: `n + 1` fixed transforms.
    fixed: Vec<Iso>,
    limits: Vec<JointLimit>,
    home: Vec<f64>,
}

/// UR10 (CB3) standard DH parameters (Universal Robots).
const UR10_D: [f64; 6] = [0.1273, 0.0, 0.0, 0.163941, 0.1157, 0.0922];
const UR10_A: [f64; 6] = [0.0, -0.612, -0.5723, 0.0, 0.0, 0.0];
const UR10_ALPHA: [f64; 6] = [FRAC_PI_2, 0.0, 0.0, FRAC_PI_2, -FRAC_PI_2, 0.0];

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

impl Arm {
    /// The UR10 (CB3). Joint limits from the UR10 technical specification:
    /// every joint +-360 deg; base and shoulder 120 deg/s, elbow and wrists
    /// 180 deg/s. Universal Robots publish no joint acceleration limit (the
    /// controller limits torque); 8 rad/s^2 is used, a conservative value
    /// below what the arm reaches unloaded.
    pub fn ur10() -> Arm {
        let mut fixed = vec![Iso::rotation(math::rot_z(PI))];
        for i in 0..6 {
            fixed.push(Iso::dh(UR10_D[i], UR10_A[i], UR10_ALPHA[i]));
        }
        let v = [120.0, 120.0, 180.0, 180.0, 180.0, 180.0];
        let limits = v
            .iter()
            .map(|deg| JointLimit {
                min: -2.0 * PI,
                max: 2.0 * PI,
                velocity: f64::to_radians(*deg),
                acceleration: 8.0,
            })
            .collect();
        Arm {
            kind: RobotKind::Ur10,
            joint_names: UR10_JOINTS.iter().map(|s| s.to_string()).collect(),
            fixed,
            limits,
            home: vec![0.0, -FRAC_PI_2, 0.0, -FRAC_PI_2, 0.0, 0.0],
        }
    }

    /// One of Baxter's arms, from baxter_description: the endpoint of the
    /// electric gripper in `base`. Position and velocity limits are those of
    /// the URDF (Rethink Robotics); Rethink publish no acceleration limit,
    /// 4 rad/s^2 (shoulder, elbow) and 8 rad/s^2 (wrist) are used.
    pub fn baxter(side: Side) -> Arm {
        let sign = match side {
            Side::Left => 1.0,
            Side::Right => -1.0,
        };
        let mount = Iso::urdf(
            [0.024645, sign * 0.219645, 0.118588],
            [0.0, 0.0, sign * FRAC_PI_4],
        );
        let s0 = Iso::urdf([0.055695, 0.0, 0.011038], [0.0; 3]);
        let fixed = vec![
            mount * s0,
            Iso::urdf([0.069, 0.0, 0.27035], [-FRAC_PI_2, 0.0, 0.0]),
            Iso::urdf([0.102, 0.0, 0.0], [FRAC_PI_2, 0.0, FRAC_PI_2]),
            Iso::urdf([0.069, 0.0, 0.26242], [-FRAC_PI_2, -FRAC_PI_2, 0.0]),
            Iso::urdf([0.10359, 0.0, 0.0], [FRAC_PI_2, 0.0, FRAC_PI_2]),
            Iso::urdf([0.01, 0.0, 0.2707], [-FRAC_PI_2, -FRAC_PI_2, 0.0]),
            Iso::urdf([0.115975, 0.0, 0.0], [FRAC_PI_2, 0.0, FRAC_PI_2]),
            // hand, gripper base, electric-gripper endpoint: all along z.
            Iso::translation([0.0, 0.0, 0.11355 + 0.025 + 0.1327]),
        ];
        let lim = |min: f64, max: f64, velocity: f64, acceleration: f64| JointLimit {
            min,
            max,
            velocity,
            acceleration,
        };
        let limits = vec![
            lim(-1.70167993878, 1.70167993878, 1.5, 4.0),
            lim(-2.147, 1.047, 1.5, 4.0),
            lim(-3.05417993878, 3.05417993878, 1.5, 4.0),
            lim(-0.05, 2.618, 1.5, 4.0),
            lim(-3.059, 3.059, 4.0, 8.0),
            lim(-FRAC_PI_2, 2.094, 4.0, 8.0),
            lim(-3.059, 3.059, 4.0, 8.0),
        ];
        Arm {
            kind: match side {
                Side::Left => RobotKind::BaxterLeft,
                Side::Right => RobotKind::BaxterRight,
            },
            joint_names: BAXTER_JOINTS
                .iter()
                .map(|j| format!("{}_{j}", side.name()))
                .collect(),
            fixed,
            limits,
            // Baxter's "neutral" pose.
            home: vec![0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0],
        }
    }

    /// Which arm this is.
    pub fn kind(&self) -> RobotKind {
        self.kind
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.joint_names.len()
    }

    /// Joint names, in chain order.
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    /// `None` when `names` are this arm's joints in order, else what is
    /// wrong: `joints [a, b] are not those of UR10 [c, d]`.
    pub fn joints_mismatch(&self, names: &[String]) -> Option<String> {
        (names != self.joint_names).then(|| {
            format!(
                "joints [{}] are not those of {} [{}]",
                names.join(", "),
                self.kind,
                self.joint_names.join(", ")
            )
        })
    }

    /// Joint limits, in chain order.
    pub fn limits(&self) -> &[JointLimit] {
        &self.limits
    }

    /// The same arm with other limits (one per joint).
    pub fn with_limits(mut self, limits: Vec<JointLimit>) -> Result<Arm> {
        if limits.len() != self.dof() {
            return Err(Error::DimensionMismatch {
                expected: self.dof(),
                found: limits.len(),
                what: "joint limits",
            });
        }
        self.limits = limits;
        Ok(self)
    }

    /// A safe resting configuration (UR10: upright; Baxter: neutral).
    pub fn home(&self) -> &[f64] {
        &self.home
    }

    pub(crate) fn check_len(&self, q: &[f64], what: &'static str) -> Result<()> {
        if q.len() != self.dof() {
            return Err(Error::DimensionMismatch {
                expected: self.dof(),
                found: q.len(),
                what,
            });
        }
        Ok(())
    }

    /// Forward kinematics: the end-effector pose at joint positions `q`.
    pub fn fk(&self, q: &[f64]) -> Result<Pose> {
        self.check_len(q, "joint positions")?;
        Ok(Pose::from_iso(&self.fk_iso(q)))
    }

    pub(crate) fn fk_iso(&self, q: &[f64]) -> Iso {
        let mut t = self.fixed[0];
        for (qi, f) in q.iter().zip(&self.fixed[1..]) {
            t = t * Iso::rotation(math::rot_z(*qi)) * *f;
        }
        t
    }

    /// End pose and the 6 x n geometric Jacobian (rows: vx vy vz wx wy wz,
    /// row-major) at `q`.
    pub(crate) fn jacobian(&self, q: &[f64]) -> (Iso, Vec<f64>) {
        let n = q.len();
        let mut axes = Vec::with_capacity(n);
        let mut t = self.fixed[0];
        for (qi, f) in q.iter().zip(&self.fixed[1..]) {
            // Joint i turns about the z axis of frame t.
            axes.push(([t.rot[0][2], t.rot[1][2], t.rot[2][2]], t.trans));
            t = t * Iso::rotation(math::rot_z(*qi)) * *f;
        }
        let mut j = vec![0.0; 6 * n];
        for (i, (z, p)) in axes.iter().enumerate() {
            let r = [t.trans[0] - p[0], t.trans[1] - p[1], t.trans[2] - p[2]];
            let v = math::cross(z, &r);
            for k in 0..3 {
                j[k * n + i] = v[k];
                j[(k + 3) * n + i] = z[k];
            }
        }
        (t, j)
    }

    /// Whether every position of `q` is within its joint's limits.
    pub fn within_limits(&self, q: &[f64]) -> bool {
        q.len() == self.dof()
            && q.iter()
                .zip(&self.limits)
                .all(|(v, l)| *v >= l.min && *v <= l.max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_parse_and_print() {
        for k in RobotKind::ALL {
            assert_eq!(k.name().parse::<RobotKind>().unwrap(), k);
        }
        let e = "kuka".parse::<RobotKind>().unwrap_err().to_string();
        assert!(e.contains("ur10, baxter-left, baxter-right"), "{e}");
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        for arm in [Arm::ur10(), Arm::baxter(Side::Left)] {
            let q: Vec<f64> = (0..arm.dof()).map(|i| 0.3 + 0.17 * i as f64).collect();
            let (_, j) = arm.jacobian(&q);
            let n = arm.dof();
            let h = 1e-6;
            for i in 0..n {
                let mut qp = q.clone();
                qp[i] += h;
                let mut qm = q.clone();
                qm[i] -= h;
                let (tp, tm) = (arm.fk_iso(&qp), arm.fk_iso(&qm));
                for k in 0..3 {
                    let fd = (tp.trans[k] - tm.trans[k]) / (2.0 * h);
                    assert!((fd - j[k * n + i]).abs() < 1e-6);
                }
                let w = math::log_so3(&math::mat_mul(&tp.rot, &math::transpose(&tm.rot)));
                for k in 0..3 {
                    assert!((w[k] / (2.0 * h) - j[(k + 3) * n + i]).abs() < 1e-6);
                }
            }
        }
    }
}
