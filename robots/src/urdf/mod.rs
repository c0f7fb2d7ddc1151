//! Arms from URDF: the document read as hostile input ([`read`]), the
//! chain between a base and a tip link chosen on `k`'s kinematic tree, and
//! compiled into the flat [`Chain`] that forward kinematics, the Jacobian
//! and IK run on.

use nalgebra::Isometry3;

use crate::error::Result;
use crate::kinematics::{Chain, Step};

mod read;

pub(crate) use read::Document;
pub use read::MAX_URDF_BYTES;

/// How an arm joint moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum JointType {
    /// Turns within `<limit lower upper>` (rad).
    Revolute,
    /// Turns without a position limit (rad).
    Continuous,
    /// Slides within `<limit lower upper>` (m).
    Prismatic,
}

/// One arm joint as the URDF gives it.
#[derive(Clone, Debug)]
pub(crate) struct UrdfJoint {
    pub(crate) name: String,
    pub(crate) kind: JointType,
    /// Position limits (infinite for a continuous joint).
    pub(crate) lower: f64,
    pub(crate) upper: f64,
    /// `<limit velocity>`; `None` when the joint has no `<limit>`.
    pub(crate) velocity: Option<f64>,
}

/// A chain chosen in a URDF.
#[derive(Clone, Debug)]
pub(crate) struct UrdfChain {
    pub(crate) robot_name: String,
    pub(crate) base: String,
    pub(crate) tip: String,
    pub(crate) chain: Chain,
    pub(crate) joints: Vec<UrdfJoint>,
}

fn movable(j: &urdf_rs::Joint) -> bool {
    j.mimic.is_none()
        && matches!(
            j.joint_type,
            urdf_rs::JointType::Revolute
                | urdf_rs::JointType::Continuous
                | urdf_rs::JointType::Prismatic
        )
}

impl Document {
    /// The leaves below `base` with the number of arm joints on the way
    /// to each, in file order.
    fn leaves(&self, base: &str) -> Vec<(String, usize)> {
        let mut out = Vec::new();
        let mut stack = vec![(base.to_string(), 0usize)];
        while let Some((link, n)) = stack.pop() {
            match self.child_joints.get(&link) {
                None => out.push((link, n)),
                Some(children) => {
                    for &c in children.iter().rev() {
                        let j = &self.robot.joints[c];
                        stack.push((j.child.link.clone(), n + usize::from(movable(j))));
                    }
                }
            }
        }
        out
    }

    fn check_link(&self, name: &str, flag: &str) -> Result<()> {
        if self.robot.links.iter().any(|l| l.name == name) {
            return Ok(());
        }
        Err(self.robot_error(format!(
            "{flag} `{name}`: no such link (links: {})",
            read::list(self.robot.links.iter().map(|l| l.name.as_str()))
        )))
    }

    /// The chain from `base` (default: the root) to `tip` (default: the
    /// leaf below the base reached through the most arm joints; a tie is
    /// an error naming the tied leaves).
    pub(crate) fn chain(&self, base: Option<&str>, tip: Option<&str>) -> Result<UrdfChain> {
        let base = match base {
            Some(b) => {
                self.check_link(b, "base")?;
                b.to_string()
            }
            None => self.root.clone(),
        };
        let tip = match tip {
            Some(t) => {
                self.check_link(t, "tip")?;
                t.to_string()
            }
            None => {
                let leaves = self.leaves(&base);
                let most = leaves.iter().map(|(_, n)| *n).max().unwrap_or(0);
                if most == 0 {
                    return Err(self.link_error(&base, "no movable joint below this base link"));
                }
                let best: Vec<&str> = leaves
                    .iter()
                    .filter(|(_, n)| *n == most)
                    .map(|(l, _)| l.as_str())
                    .collect();
                if best.len() > 1 {
                    return Err(self.robot_error(format!(
                        "{} leaves below `{base}` tie at {most} movable joints: {}; name one with --tip (Python: tip=)",
                        best.len(),
                        read::list(best.iter().copied())
                    )));
                }
                best[0].to_string()
            }
        };
        // The URDF's joints between base and tip, tip first, on k's tree.
        let tree = k::Chain::<f64>::from(&self.robot);
        let (Some(tip_node), Some(base_node)) = (tree.find_link(&tip), tree.find_link(&base))
        else {
            return Err(self.robot_error(format!("no chain from `{base}` to `{tip}`")));
        };
        let mut nodes = Vec::new();
        let mut reached = false;
        for n in tip_node.iter_ancestors() {
            if n == *base_node {
                reached = true;
                break;
            }
            nodes.push(n);
        }
        if !reached {
            return Err(self.link_error(&tip, format!("not below the base link `{base}`")));
        }
        nodes.reverse();
        let names: Vec<String> = nodes.iter().map(|n| n.joint().name.clone()).collect();
        let mut joints = Vec::new();
        let mut steps = Vec::new();
        let mut pending = Isometry3::identity();
        for (node, name) in nodes.iter().zip(&names) {
            let j = &self.robot.joints[self.joint_index[name]];
            pending *= node.joint().origin();
            let (axis, prismatic) = match &node.joint().joint_type {
                k::JointType::Fixed => {
                    if matches!(
                        j.joint_type,
                        urdf_rs::JointType::Floating
                            | urdf_rs::JointType::Planar
                            | urdf_rs::JointType::Spherical
                    ) {
                        return Err(self.joint_error(
                            name,
                            format!(
                                "a {:?} joint between `{base}` and `{tip}`: an arm has revolute, continuous, prismatic and fixed joints",
                                j.joint_type
                            )
                            .to_lowercase(),
                        ));
                    }
                    continue;
                }
                k::JointType::Rotational { axis } => (*axis, false),
                k::JointType::Linear { axis } => (*axis, true),
            };
            let (var, multiplier, offset) = match &j.mimic {
                None => {
                    let kind = match j.joint_type {
                        urdf_rs::JointType::Continuous => JointType::Continuous,
                        urdf_rs::JointType::Prismatic => JointType::Prismatic,
                        _ => JointType::Revolute,
                    };
                    let (lower, upper) = match kind {
                        JointType::Continuous => (f64::NEG_INFINITY, f64::INFINITY),
                        _ => (j.limit.lower, j.limit.upper),
                    };
                    joints.push(UrdfJoint {
                        name: name.clone(),
                        kind,
                        lower,
                        upper,
                        velocity: self.has_limit(name).then_some(j.limit.velocity),
                    });
                    (joints.len() - 1, 1.0, 0.0)
                }
                Some(m) => {
                    let Some(var) = joints.iter().position(|a| a.name == m.joint) else {
                        return Err(self.joint_error(
                            name,
                            format!(
                                "mimics `{}`, which is not an arm joint before it between `{base}` and `{tip}`",
                                m.joint
                            ),
                        ));
                    };
                    (var, m.multiplier.unwrap_or(1.0), m.offset.unwrap_or(0.0))
                }
            };
            steps.push(Step {
                origin: pending,
                axis,
                prismatic,
                var,
                multiplier,
                offset,
            });
            pending = Isometry3::identity();
        }
        if joints.is_empty() {
            return Err(self.robot_error(format!("no movable joint between `{base}` and `{tip}`")));
        }
        Ok(UrdfChain {
            robot_name: self.robot.name.clone(),
            base,
            tip,
            chain: Chain {
                dof: joints.len(),
                steps,
                tail: pending,
            },
            joints,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // A tree: base -> j1 -> l1 -> {j2 -> l2 -> j3 -> tip, head -> h}, with
    // a mimic joint after j3 and a fixed tool.
    const TREE: &str = r#"<robot name="t">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="l3"/><link name="tip"/><link name="h"/><link name="f"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.3"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" velocity="1"/></joint>
  <joint name="head" type="revolute"><parent link="l1"/><child link="h"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" velocity="10000"/></joint>
  <joint name="j2" type="continuous"><parent link="l1"/><child link="l2"/><origin xyz="0.2 0 0" rpy="0 1.5 0"/><axis xyz="0 1 0"/><limit velocity="2"/></joint>
  <joint name="j3" type="prismatic"><parent link="l2"/><child link="l3"/><origin xyz="0 0 0.2"/><axis xyz="1 0 0"/><limit lower="0" upper="0.1" velocity="0.5"/></joint>
  <joint name="fin" type="revolute"><parent link="l3"/><child link="f"/><axis xyz="0 0 1"/><limit lower="0" upper="1" velocity="1"/><mimic joint="j2" multiplier="2" offset="0.1"/></joint>
  <joint name="tool" type="fixed"><parent link="f"/><child link="tip"/><origin xyz="0 0 0.1"/></joint>
</robot>"#;

    #[test]
    fn the_default_tip_is_the_leaf_through_most_arm_joints() {
        let d = Document::parse(TREE, "t.urdf").unwrap();
        let c = d.chain(None, None).unwrap();
        assert_eq!((c.base.as_str(), c.tip.as_str()), ("base", "tip"));
        let names: Vec<&str> = c.joints.iter().map(|j| j.name.as_str()).collect();
        assert_eq!(names, ["j1", "j2", "j3"]);
        assert_eq!(c.joints[1].kind, JointType::Continuous);
        assert!(c.joints[1].lower.is_infinite());
        assert_eq!(c.chain.steps.len(), 4);
        assert_eq!(c.chain.steps[3].var, 1);
        // FK agrees with k's own on the same tree.
        let q = [0.3, -0.4, 0.05];
        let tree = k::Chain::<f64>::from(&d.robot);
        let serial = k::SerialChain::from_end(tree.find_link("tip").unwrap());
        serial.set_joint_positions_unchecked(&[0.3, -0.4, 0.05, 2.0 * -0.4 + 0.1]);
        let want = serial.end_transform();
        let got = c.chain.fk(&q);
        assert!((want.translation.vector - got.translation.vector).norm() < 1e-14);
        assert!(want.rotation.angle_to(&got.rotation) < 1e-14);
    }

    #[test]
    fn chains_by_base_and_tip_and_their_errors() {
        let d = Document::parse(TREE, "t.urdf").unwrap();
        let c = d.chain(Some("l1"), Some("h")).unwrap();
        assert_eq!(c.joints.len(), 1);
        assert_eq!(c.joints[0].velocity, Some(10000.0));
        let e = d.chain(Some("l2"), Some("h")).unwrap_err().to_string();
        assert!(
            e.contains("t.urdf:2: link `h`: not below the base link `l2`"),
            "{e}"
        );
        let e = d.chain(Some("nope"), None).unwrap_err().to_string();
        assert!(
            e.starts_with("t.urdf: robot: base `nope`: no such link (links: `base`, `l1`"),
            "{e}"
        );
        let e = d.chain(Some("tip"), None).unwrap_err().to_string();
        assert!(e.contains("link `tip`: no movable joint below"), "{e}");
        let e = d.chain(Some("l3"), Some("tip")).unwrap_err().to_string();
        assert!(
            e.contains("joint `fin`: mimics `j2`, which is not an arm joint"),
            "{e}"
        );
        let tie = TREE.replace("velocity=\"10000\"/></joint>", "velocity=\"1\"/></joint>\n  <joint name=\"h2\" type=\"revolute\"><parent link=\"h\"/><child link=\"x\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" velocity=\"1\"/></joint>").replace("<link name=\"f\"/>", "<link name=\"f\"/><link name=\"x\"/>");
        let d = Document::parse(&tie, "t.urdf").unwrap();
        let e = d.chain(None, None).unwrap_err().to_string();
        assert!(
            e.contains("2 leaves below `base` tie at 3 movable joints: `x`, `tip`"),
            "{e}"
        );
    }
}
