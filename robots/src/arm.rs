//! Arms: a serial chain of a URDF between a base and a tip link, with the
//! joints' limits, forward kinematics and the Jacobian. The built-in UR10
//! and Baxter arms are URDF files shipped with the crate ([`RobotKind`]).

use std::fmt;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};

use crate::closed_form::UrGeometry;
use crate::error::{Error, Result};
use crate::kind::RobotKind;
use crate::kinematics::Chain;
use crate::urdf::{Document, JointType, UrdfChain};

/// The pose of an end effector: position (m) and orientation as a unit
/// quaternion `[x, y, z, w]`, in the arm's base frame.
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
        let [x, y, z, w] = orientation;
        let q = UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z));
        Pose::from_parts(position, &q)
    }

    fn from_parts(position: [f64; 3], q: &UnitQuaternion<f64>) -> Pose {
        let c = q.coords; // [x, y, z, w]
        let s = if c[3] < 0.0 { -1.0 } else { 1.0 };
        Pose {
            position,
            orientation: [s * c[0], s * c[1], s * c[2], s * c[3]],
        }
    }

    /// Distance between the positions (m).
    pub fn position_distance(&self, other: &Pose) -> f64 {
        let d: f64 = (0..3)
            .map(|k| (self.position[k] - other.position[k]).powi(2))
            .sum();
        d.sqrt()
    }

    /// Angle of the rotation between the orientations (rad, in [0, pi]):
    /// the geodesic distance, the same for `q` and `-q`.
    pub fn orientation_distance(&self, other: &Pose) -> f64 {
        self.iso().rotation.angle_to(&other.iso().rotation)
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

    /// The pose as an `nalgebra` isometry.
    pub fn iso(&self) -> Isometry3<f64> {
        let [x, y, z, w] = self.orientation;
        Isometry3::from_parts(
            Translation3::new(self.position[0], self.position[1], self.position[2]),
            UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)),
        )
    }

    /// The pose of an `nalgebra` isometry.
    pub fn from_iso(t: &Isometry3<f64>) -> Pose {
        let p = t.translation.vector;
        Pose::from_parts([p[0], p[1], p[2]], &t.rotation)
    }
}

/// Limits of one joint: positions from the URDF, velocity from the URDF
/// (or a stand-in reported in [`Arm::limit_notes`]), acceleration from the
/// arm's default or the user (URDF has none).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimit {
    /// Lowest position (rad, m for a prismatic joint; `-inf` for a
    /// continuous joint).
    pub min: f64,
    /// Highest position (`+inf` for a continuous joint).
    pub max: f64,
    /// Largest absolute velocity (rad/s or m/s).
    pub velocity: f64,
    /// Largest absolute acceleration (rad/s^2 or m/s^2).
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

    /// Whether the joint has no position limit (a continuous joint).
    pub fn is_continuous(&self) -> bool {
        self.min == f64::NEG_INFINITY && self.max == f64::INFINITY
    }
}

/// A velocity limit of the URDF that is not trusted: absent, zero or
/// beyond what any arm joint does, and the value used instead.
#[derive(Clone, Debug, PartialEq)]
pub struct LimitNote {
    /// The URDF joint.
    pub joint: String,
    /// The URDF's `<limit velocity>`; `None` when the joint has no `<limit>`.
    pub found: Option<f64>,
    /// The velocity limit used instead (the slowest trusted joint's of the
    /// same type, else [`Arm::FALLBACK_VELOCITY`]).
    pub used: f64,
}

impl fmt::Display for LimitNote {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let what = match self.found {
            None => "has no <limit velocity>".to_string(),
            Some(v) if v <= 0.0 => format!("has velocity limit {v}"),
            Some(v) => format!(
                "has velocity limit {v}, more than any arm joint moves ({} rad/s, {} m/s)",
                Arm::PLAUSIBLE_VELOCITY,
                Arm::PLAUSIBLE_LINEAR_VELOCITY
            ),
        };
        write!(
            f,
            "joint `{}` {what}; the safety check uses {} instead (set limits to change it)",
            self.joint, self.used
        )
    }
}

/// A serial arm: the chain of a URDF from a base link to a tip link, its
/// arm joints (revolute, continuous, prismatic; fixed and mimic joints
/// are not arm joints) in chain order with their limits.
#[derive(Clone, Debug, PartialEq)]
pub struct Arm {
    name: String,
    kind: Option<RobotKind>,
    file: Option<PathBuf>,
    robot_name: String,
    base: String,
    tip: String,
    joint_names: Vec<String>,
    joint_types: Vec<JointType>,
    chain: Chain,
    limits: Vec<JointLimit>,
    notes: Vec<LimitNote>,
    home: Vec<f64>,
    /// The chain's UR geometry when it has one: IK in closed form.
    ur: Option<UrGeometry>,
}

impl Arm {
    /// Velocity limits above this (rad/s) are not trusted: the fastest
    /// arm joints turn at about 12 rad/s (720 deg/s).
    pub const PLAUSIBLE_VELOCITY: f64 = 50.0;
    /// Velocity limits of prismatic joints above this (m/s) are not trusted.
    pub const PLAUSIBLE_LINEAR_VELOCITY: f64 = 10.0;
    /// The velocity limit of an untrusted joint when no joint of its type
    /// has a trusted one (rad/s; a quarter of it in m/s for a slider).
    pub const FALLBACK_VELOCITY: f64 = 1.0;
    /// URDF has no acceleration limit: an arm read from a URDF file gets,
    /// per joint, this many times its velocity limit per second (full
    /// speed in half a second), unless [`Arm::with_acceleration`] sets one.
    pub const DEFAULT_ACCELERATION_PER_VELOCITY: f64 = 2.0;

    /// The arm of the URDF file at `path`, from `base` (default: the
    /// URDF's root link) to `tip` (default: the one leaf reached through
    /// the most arm joints).
    pub fn from_urdf_file(
        path: impl AsRef<Path>,
        base: Option<&str>,
        tip: Option<&str>,
    ) -> Result<Arm> {
        let path = path.as_ref();
        let doc = Document::read_file(path)?;
        let mut arm = Arm::of_chain(doc.chain(base, tip)?, path.display().to_string());
        arm.file = Some(path.to_path_buf());
        Ok(arm)
    }

    /// The arm of URDF `text`; `file` names it in errors and messages.
    pub fn from_urdf_str(
        text: &str,
        file: &str,
        base: Option<&str>,
        tip: Option<&str>,
    ) -> Result<Arm> {
        let doc = Document::parse(text, file)?;
        Ok(Arm::of_chain(doc.chain(base, tip)?, file.to_string()))
    }

    pub(crate) fn of_chain(c: UrdfChain, name: String) -> Arm {
        let trusted = |kind: JointType, v: Option<f64>| {
            let bound = match kind {
                JointType::Prismatic => Arm::PLAUSIBLE_LINEAR_VELOCITY,
                _ => Arm::PLAUSIBLE_VELOCITY,
            };
            v.filter(|v| *v > 0.0 && *v <= bound)
        };
        let slowest = |linear: bool| {
            c.joints
                .iter()
                .filter(|j| (j.kind == JointType::Prismatic) == linear)
                .filter_map(|j| trusted(j.kind, j.velocity))
                .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.min(v))))
        };
        let mut notes = Vec::new();
        let limits = c
            .joints
            .iter()
            .map(|j| {
                let linear = j.kind == JointType::Prismatic;
                let velocity = trusted(j.kind, j.velocity).unwrap_or_else(|| {
                    let used = slowest(linear).unwrap_or(if linear {
                        Arm::FALLBACK_VELOCITY / 4.0
                    } else {
                        Arm::FALLBACK_VELOCITY
                    });
                    notes.push(LimitNote {
                        joint: j.name.clone(),
                        found: j.velocity,
                        used,
                    });
                    used
                });
                JointLimit {
                    min: j.lower,
                    max: j.upper,
                    velocity,
                    acceleration: Arm::DEFAULT_ACCELERATION_PER_VELOCITY * velocity,
                }
            })
            .collect::<Vec<_>>();
        let home = limits.iter().map(|l| l.clamp(0.0)).collect();
        let ur = UrGeometry::recognise(&c.chain);
        Arm {
            name,
            kind: None,
            file: None,
            robot_name: c.robot_name,
            base: c.base,
            tip: c.tip,
            joint_names: c.joints.iter().map(|j| j.name.clone()).collect(),
            joint_types: c.joints.iter().map(|j| j.kind).collect(),
            chain: c.chain,
            limits,
            notes,
            home,
            ur,
        }
    }

    /// Makes this arm the built-in `kind` with its home pose and its
    /// acceleration limits (one per joint).
    pub(crate) fn into_builtin(
        mut self,
        kind: RobotKind,
        home: &[f64],
        acceleration: &[f64],
    ) -> Arm {
        self.name = kind.name().to_string();
        self.kind = Some(kind);
        self.home = home.to_vec();
        for (l, a) in self.limits.iter_mut().zip(acceleration) {
            l.acceleration = *a;
        }
        self
    }

    /// The same arm with every joint's acceleration limit set to
    /// `acceleration` (rad/s^2, m/s^2 for a prismatic joint; positive and
    /// finite).
    pub fn with_acceleration(mut self, acceleration: f64) -> Result<Arm> {
        if !(acceleration > 0.0 && acceleration.is_finite()) {
            return Err(Error::InvalidSetting {
                name: "acceleration",
                reason: format!("must be positive and finite, got {acceleration}"),
            });
        }
        for l in &mut self.limits {
            l.acceleration = acceleration;
        }
        Ok(self)
    }

    /// The arm's name in messages: the built-in's name or the URDF file.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Which built-in arm this is (`None` for an arm of a user's URDF).
    pub fn kind(&self) -> Option<RobotKind> {
        self.kind
    }

    /// The URDF file read (`None` for a built-in arm or URDF text).
    pub fn file(&self) -> Option<&Path> {
        self.file.as_deref()
    }

    /// The `<robot name>` of the URDF.
    pub fn robot_name(&self) -> &str {
        &self.robot_name
    }

    /// The base link: poses are in its frame.
    pub fn base(&self) -> &str {
        &self.base
    }

    /// The tip link: the pose computed is its frame's.
    pub fn tip(&self) -> &str {
        &self.tip
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.joint_names.len()
    }

    /// Joint names (the URDF's), in chain order.
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    /// How each joint moves, in chain order.
    pub fn joint_types(&self) -> &[JointType] {
        &self.joint_types
    }

    /// The URDF velocity limits that were not trusted and what is used
    /// instead (empty when every joint has a plausible one).
    pub fn limit_notes(&self) -> &[LimitNote] {
        &self.notes
    }

    /// `None` when `names` are this arm's joints in order, else what is
    /// wrong: `joints [a, b] are not those of ur10 [c, d]`.
    pub fn joints_mismatch(&self, names: &[String]) -> Option<String> {
        (names != self.joint_names).then(|| {
            format!(
                "joints [{}] are not those of {} [{}]",
                names.join(", "),
                self.name,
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

    /// A safe resting configuration (UR10: upright; Baxter: neutral; an
    /// arm of a URDF file: every joint at 0, or at its nearest limit).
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

    /// Forward kinematics: the pose of the tip link in the base frame at
    /// joint positions `q`.
    pub fn fk(&self, q: &[f64]) -> Result<Pose> {
        self.check_len(q, "joint positions")?;
        Ok(Pose::from_iso(&self.chain.fk(q)))
    }

    /// Forward kinematics of many configurations, `q` row-major (`dof`
    /// values a row), into `out` (7 values a row: the recorder layout's
    /// `p_x .. q_w`).
    pub fn fk_many(&self, q: &[f64], out: &mut Vec<f64>) -> Result<()> {
        let n = self.dof();
        if !q.len().is_multiple_of(n) {
            return Err(Error::DimensionMismatch {
                expected: n * (q.len() / n + 1),
                found: q.len(),
                what: "joint positions (rows of the arm's joints)",
            });
        }
        out.clear();
        out.reserve(q.len() / n * 7);
        for row in q.chunks_exact(n) {
            out.extend(Pose::from_iso(&self.chain.fk(row)).to_array());
        }
        Ok(())
    }

    /// Whether [`Arm::ik`] solves this arm in closed form: its chain has
    /// the geometry of a Universal Robots arm (six revolute joints, the
    /// second, third and fourth axes parallel, the first perpendicular to
    /// them, the fifth perpendicular to the fourth and the sixth meeting
    /// the fifth at a right angle), read from the URDF's joint axes and
    /// offsets, not its name. Other arms use damped least squares.
    pub fn has_closed_form_ik(&self) -> bool {
        self.ur.is_some()
    }

    pub(crate) fn ur_geometry(&self) -> Option<&UrGeometry> {
        self.ur.as_ref()
    }

    /// The tip pose at `q` (`dof` values, unchecked).
    pub(crate) fn fk_iso(&self, q: &[f64]) -> Isometry3<f64> {
        self.chain.fk(q)
    }

    /// End pose and the 6 x n geometric Jacobian (rows: vx vy vz wx wy wz,
    /// row-major) at `q`, into `j`.
    pub(crate) fn jacobian(&self, q: &[f64], j: &mut Vec<f64>) -> Isometry3<f64> {
        self.chain.jacobian(q, j)
    }

    /// Whether every position of `q` is within its joint's limits.
    pub fn within_limits(&self, q: &[f64]) -> bool {
        q.len() == self.dof()
            && q.iter()
                .zip(&self.limits)
                .all(|(v, l)| *v >= l.min && *v <= l.max)
    }
}

impl fmt::Display for Arm {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn untrusted_velocities_are_reported_and_replaced() {
        let text = r#"<robot name="t"><link name="a"/><link name="b"/><link name="c"/><link name="d"/>
<joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="2.5"/></joint>
<joint name="j2" type="revolute"><parent link="b"/><child link="c"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="10000"/></joint>
<joint name="j3" type="continuous"><parent link="c"/><child link="d"/><axis xyz="0 0 1"/></joint></robot>"#;
        let arm = Arm::from_urdf_str(text, "t.urdf", None, None).unwrap();
        assert_eq!(arm.limits()[1].velocity, 2.5);
        assert_eq!(arm.limits()[2].velocity, 2.5);
        assert!(arm.limits()[2].is_continuous());
        assert_eq!(arm.limits()[0].acceleration, 5.0);
        let notes: Vec<String> = arm.limit_notes().iter().map(|n| n.to_string()).collect();
        assert_eq!(notes.len(), 2);
        assert!(
            notes[0].starts_with("joint `j2` has velocity limit 10000, more than any arm joint"),
            "{}",
            notes[0]
        );
        assert!(
            notes[1].starts_with("joint `j3` has no <limit velocity>; the safety check uses 2.5"),
            "{}",
            notes[1]
        );
        let arm = arm.with_acceleration(3.0).unwrap();
        assert!(arm.limits().iter().all(|l| l.acceleration == 3.0));
        assert!(Arm::from_urdf_str(text, "t.urdf", None, None)
            .unwrap()
            .with_acceleration(f64::NAN)
            .is_err());
    }
}
