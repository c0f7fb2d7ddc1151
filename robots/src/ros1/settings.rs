//! The ROS 1 bridge's settings: topics, timeouts, the node's name.

use std::time::Duration;

use crate::arm::Arm;
use crate::error::{Error, Result};
use crate::kind::RobotKind;
use crate::robot::SimArm;

/// The topic a robot of `kind` takes commands on.
pub fn command_topic(kind: RobotKind) -> &'static str {
    match kind {
        RobotKind::Ur10 => "/scaled_pos_joint_traj_controller/command",
        RobotKind::BaxterLeft => "/robot/limb/left/joint_command",
        RobotKind::BaxterRight => "/robot/limb/right/joint_command",
    }
}

/// The topic a robot of `kind` publishes its joint states on.
pub fn state_topic(kind: RobotKind) -> &'static str {
    match kind {
        RobotKind::Ur10 => "/joint_states",
        RobotKind::BaxterLeft | RobotKind::BaxterRight => "/robot/joint_states",
    }
}

/// Where [`Ros1Arm`](super::Ros1Arm) sends trajectories.
#[derive(Clone, Debug, PartialEq)]
pub enum Ros1Target {
    /// One trajectory_msgs/JointTrajectory per trajectory on this topic (a
    /// joint_trajectory_controller's `command`).
    Trajectory(String),
    /// The trajectory resampled to `rate_hz` and streamed as one
    /// baxter_core_msgs/JointCommand (position mode) per tick on `topic`.
    JointCommand {
        /// The command topic.
        topic: String,
        /// Ticks per second.
        rate_hz: f64,
    },
}

impl Ros1Target {
    /// The topic commands go to.
    pub fn topic(&self) -> &str {
        match self {
            Ros1Target::Trajectory(t) | Ros1Target::JointCommand { topic: t, .. } => t,
        }
    }
}

/// Settings of a [`Ros1Arm`](super::Ros1Arm). `Default` is the UR10's topics
/// ([`Ros1Settings::for_kind`]).
#[derive(Clone, Debug)]
pub struct Ros1Settings {
    /// The node's name, if this process has no node yet (rosrust allows
    /// one per process; `ROS_MASTER_URI` says where the master is).
    pub node_name: String,
    /// Where the joint states come from.
    pub state_topic: String,
    /// Where trajectories go; `None` for a node that only reads and records.
    pub target: Option<Ros1Target>,
    /// How long to wait for a subscriber of the command topic.
    pub discovery_timeout: Duration,
    /// How long to wait for a joint state (and the oldest state used).
    pub state_timeout: Duration,
}

impl Ros1Settings {
    /// The settings of `arm`: a built-in arm's topics
    /// ([`Ros1Settings::for_kind`]); for an arm from a URDF file, joint
    /// states on `/joint_states` (the joint_state_controller's) and no
    /// command topic, since a joint_trajectory_controller's `command` topic
    /// carries the controller's name (set `target` to
    /// [`Ros1Target::Trajectory`] with it).
    pub fn for_arm(arm: &Arm) -> Ros1Settings {
        match arm.kind() {
            Some(kind) => Ros1Settings::for_kind(kind),
            None => Ros1Settings {
                state_topic: "/joint_states".into(),
                target: None,
                ..Ros1Settings::for_kind(RobotKind::Ur10)
            },
        }
    }

    /// The topics of a robot of `kind` ([`command_topic`], [`state_topic`];
    /// Baxter streams at [`SimArm::BAXTER_RATE_HZ`]).
    pub fn for_kind(kind: RobotKind) -> Ros1Settings {
        let topic = command_topic(kind).to_string();
        Ros1Settings {
            node_name: "cnmp".into(),
            state_topic: state_topic(kind).into(),
            target: Some(match kind {
                RobotKind::Ur10 => Ros1Target::Trajectory(topic),
                RobotKind::BaxterLeft | RobotKind::BaxterRight => Ros1Target::JointCommand {
                    topic,
                    rate_hz: SimArm::BAXTER_RATE_HZ,
                },
            }),
            discovery_timeout: Duration::from_secs(10),
            state_timeout: Duration::from_secs(5),
        }
    }

    /// Checks the settings: names and the streaming rate.
    pub fn validate(&self) -> Result<()> {
        for (what, name) in [("node_name", &self.node_name), ("topic", &self.state_topic)] {
            if name.is_empty() || name.chars().any(char::is_whitespace) {
                return Err(Error::InvalidSetting {
                    name: what,
                    reason: format!("`{name}` is not a ROS name"),
                });
            }
        }
        match &self.target {
            Some(Ros1Target::JointCommand { rate_hz, .. }) => crate::robot::check_rate(*rate_hz),
            _ => Ok(()),
        }
    }
}

impl Default for Ros1Settings {
    fn default() -> Self {
        Ros1Settings::for_kind(RobotKind::Ur10)
    }
}
