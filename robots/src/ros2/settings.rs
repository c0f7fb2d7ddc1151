//! The bridge's settings and the ROS 2 QoS profiles it speaks.

use std::time::Duration;

use ros2_client::rustdds::policy::{Durability, History, Reliability};
use ros2_client::rustdds::{QosPolicies, QosPolicyBuilder};
use ros2_client::{Name, NodeName};

use crate::error::{Error, Result};

/// The UR ROS 2 driver's trajectory topic.
pub const UR_TRAJECTORY_TOPIC: &str = "/scaled_joint_trajectory_controller/joint_trajectory";
/// The UR ROS 2 driver's FollowJointTrajectory action.
pub const UR_TRAJECTORY_ACTION: &str =
    "/scaled_joint_trajectory_controller/follow_joint_trajectory";
/// The joint-state topic of ROS 2 robots (joint_state_broadcaster).
pub const JOINT_STATES_TOPIC: &str = "/joint_states";

/// The ROS 2 default QoS of topics and services (rmw_qos_profile_default):
/// reliable, volatile, keep last `depth` (10 by default).
pub fn default_qos(depth: i32) -> QosPolicies {
    QosPolicyBuilder::new()
        .reliability(Reliability::Reliable {
            max_blocking_time: ros2_client::rustdds::Duration::from_millis(100),
        })
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth })
        .build()
}

/// The ROS 2 sensor-data QoS (rmw_qos_profile_sensor_data): best effort,
/// volatile, keep last 5. A control loop reads joint states this way: a
/// lost sample is skipped instead of holding the ones after it until it is
/// sent again (a best-effort reader matches a reliable publisher).
pub fn sensor_data_qos() -> QosPolicies {
    QosPolicyBuilder::new()
        .reliability(Reliability::BestEffort)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 5 })
        .build()
}

/// The QoS of an action's status topic (rcl_action_qos_profile_status_default):
/// reliable, transient local, keep last 1.
pub fn action_status_qos() -> QosPolicies {
    QosPolicyBuilder::new()
        .reliability(Reliability::Reliable {
            max_blocking_time: ros2_client::rustdds::Duration::from_millis(100),
        })
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 1 })
        .build()
}

/// Where [`Ros2Arm`](super::Ros2Arm) sends trajectories.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Ros2Target {
    /// One trajectory_msgs/JointTrajectory on this topic.
    Topic(String),
    /// A control_msgs/action/FollowJointTrajectory goal to this action.
    Action(String),
}

impl Default for Ros2Target {
    fn default() -> Self {
        Ros2Target::Topic(UR_TRAJECTORY_TOPIC.to_string())
    }
}

/// Settings of a [`Ros2Arm`](super::Ros2Arm). `Default` is the UR ROS 2 driver's topics on
/// domain 0.
#[derive(Clone, Debug)]
pub struct Ros2Settings {
    /// DDS domain (`ROS_DOMAIN_ID`), 0..=232.
    pub domain_id: u16,
    /// Use only the loopback interface (`ROS_LOCALHOST_ONLY=1`).
    pub localhost_only: bool,
    /// The node's name (what `ros2 node list` shows, under `namespace`).
    pub node_name: String,
    /// The node's namespace (`/` for none).
    pub namespace: String,
    /// Where the joint states come from.
    pub state_topic: String,
    /// Where trajectories go; `None` for a node that only reads and records.
    pub target: Option<Ros2Target>,
    /// How long to wait for a peer (subscriber, action server).
    pub discovery_timeout: Duration,
    /// How long to wait for a joint state.
    pub state_timeout: Duration,
    /// How long to wait for an answer (goal accepted or rejected, cancel,
    /// the subscriber's acknowledgment of a trajectory).
    pub answer_timeout: Duration,
    /// How long after the trajectory's duration to wait for a goal's result.
    pub result_margin: Duration,
}

impl Default for Ros2Settings {
    fn default() -> Self {
        Ros2Settings {
            domain_id: 0,
            localhost_only: false,
            node_name: "cnmp".into(),
            namespace: "/".into(),
            state_topic: JOINT_STATES_TOPIC.into(),
            target: Some(Ros2Target::default()),
            discovery_timeout: Duration::from_secs(10),
            state_timeout: Duration::from_secs(5),
            answer_timeout: Duration::from_secs(5),
            result_margin: Duration::from_secs(10),
        }
    }
}

impl Ros2Settings {
    /// The topic or action trajectories go to ("" for none).
    pub(super) fn target_name(&self) -> &str {
        match &self.target {
            Some(Ros2Target::Topic(t)) | Some(Ros2Target::Action(t)) => t,
            None => "",
        }
    }

    /// Checks the settings: domain id and names.
    pub fn validate(&self) -> Result<()> {
        if self.domain_id > 232 {
            return Err(Error::InvalidSetting {
                name: "domain_id",
                reason: format!("must be in 0..=232, got {}", self.domain_id),
            });
        }
        NodeName::new(&self.namespace, &self.node_name).map_err(|e| Error::InvalidSetting {
            name: "node_name",
            reason: format!("`{}` in `{}`: {e}", self.node_name, self.namespace),
        })?;
        topic_name(&self.state_topic)?;
        match &self.target {
            Some(Ros2Target::Topic(t)) | Some(Ros2Target::Action(t)) => {
                topic_name(t)?;
            }
            None => {}
        }
        Ok(())
    }
}

pub(super) fn topic_name(s: &str) -> Result<Name> {
    Name::parse(s).map_err(|e| Error::InvalidSetting {
        name: "topic",
        reason: format!("`{s}` is not a ROS 2 name: {e}"),
    })
}
