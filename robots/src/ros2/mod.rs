//! The ROS 2 bridge (feature `ros2`): a pure-Rust ROS 2 node over DDS
//! (ros2-client on RustDDS), no ROS 2 installation needed.
//!
//! [`Ros2Arm`] is the shared [`Bridge`] over a ROS 2 transport
//! ([`Ros2Link`]), a [`Robot`](crate::Robot) that a ROS 2 system sees as an
//! ordinary node (`/cnmp` unless [`Ros2Settings::node_name`] says
//! otherwise):
//!
//! - it reads `sensor_msgs/JointState` on [`Ros2Settings::state_topic`]
//!   (default `/joint_states`) and records it ([`Bridge::record`]);
//! - it sends a trajectory either as one `trajectory_msgs/JointTrajectory`
//!   on a topic ([`Ros2Target::Topic`], default
//!   `/scaled_joint_trajectory_controller/joint_trajectory`) or as a
//!   `control_msgs/action/FollowJointTrajectory` goal ([`Ros2Target::Action`],
//!   what the UR ROS 2 driver expects at
//!   `/scaled_joint_trajectory_controller/follow_joint_trajectory`), waiting
//!   for the result, reporting feedback to a callback and cancelling the goal
//!   when its cancel flag is raised.
//!
//! Before any motion the bridge reads the current joint state and runs the
//! [`SafetyCheck`](crate::SafetyCheck) from there, so a first point farther
//! than the start tolerance is refused ([`Error::Unsafe`])
//! and nothing is sent; a joint state with a NaN, a missing joint or arrays
//! of the wrong length is refused (see [`crate::bridge`]). Every wait (for a
//! peer, a state, an answer, a result) has a timeout in [`Ros2Settings`] and
//! ends in a one-line [`Error::Backend`].
//!
//! On the wire it follows the ROS 2 conventions: DDS topics `rt/<name>`,
//! types `<pkg>::msg::dds_::<Type>_` in CDR (little endian, XCDR1), the ROS 2
//! default QoS (reliable, volatile, keep last 10) for topics and services,
//! transient-local for the action status, the "enhanced" request/reply
//! mapping of rmw_fastrtps (ROS 2's default middleware) for the action's
//! services, and the domain id of [`Ros2Settings::domain_id`]
//! (`ROS_DOMAIN_ID`).
//!
//! ```no_run
//! use robots::ros2::{Ros2Arm, Ros2Settings, Ros2Target, UR_TRAJECTORY_ACTION};
//! use robots::{JointTrajectory, Robot, RobotKind};
//!
//! let settings = Ros2Settings {
//!     target: Some(Ros2Target::Action(UR_TRAJECTORY_ACTION.into())),
//!     ..Ros2Settings::default()
//! };
//! let mut arm = Ros2Arm::new(RobotKind::Ur10.arm(), settings)?
//!     .on_feedback(|f| eprintln!("{:.1} of {:.1} s", f.time_from_start, f.duration));
//! // Hold the current pose for two seconds, as a FollowJointTrajectory goal.
//! let now = arm.joint_state()?.positions;
//! let names = arm.arm().joint_names().to_vec();
//! let hold = JointTrajectory::new(names, &[0.0, 2.0], vec![now.clone(), now])?;
//! arm.execute(&hold)?;
//! # Ok::<(), robots::Error>(())
//! ```

pub mod msg;

/// The ROS 2 client library the bridge is built on (for peers written
/// over the same stack, such as the tests' fake controller).
pub use ros2_client;

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use ros2_client::action::ActionClientQosPolicies;
use ros2_client::{ActionTypeName, Context, MessageTypeName, Node, ServiceMapping};

use crate::arm::Arm;
use crate::bridge::{backend, Bridge, StateFeed, Transport};
use crate::error::Result;
use crate::trajectory::JointTrajectory;

use msg::FollowJointTrajectory;

mod action;
mod convert;
mod endpoints;
mod node;
mod settings;
mod stream;

pub use action::GoalFeedback;
use action::{FeedbackFn, GoalClient};
pub use convert::{point_velocities, to_trajectory_msg};
use endpoints::{read_states, start_node, wait_for_subscriber, writer, StateReader, Writer};
pub use node::{context, spin_in_background, wait_until_announced};
use settings::topic_name;
pub use settings::{
    action_status_qos, default_qos, sensor_data_qos, Ros2Settings, Ros2Target, JOINT_STATES_TOPIC,
    UR_TRAJECTORY_ACTION, UR_TRAJECTORY_TOPIC,
};
pub use stream::{CommandType, Ros2Stream, FORWARD_POSITION_TOPIC};

type TrajectoryWriter = Writer<msg::JointTrajectory>;

enum Sender {
    Topic(Box<TrajectoryWriter>),
    Action(Box<ros2_client::action::ActionClient<FollowJointTrajectory>>),
}

/// The ROS 2 transport of a [`Ros2Arm`]: a node with the joint-state
/// subscription that feeds the bridge and the trajectory writer or
/// FollowJointTrajectory action client.
pub struct Ros2Link {
    settings: Ros2Settings,
    names: Vec<String>,
    sender: Option<Sender>,
    feedback: Option<FeedbackFn>,
    cancel: Arc<AtomicBool>,
    _reader: StateReader,
    // Dropped last: the node and its context.
    node: Node,
    _context: Context,
}

impl std::fmt::Debug for Ros2Link {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Ros2Link")
            .field("settings", &self.settings)
            .finish_non_exhaustive()
    }
}

/// An arm behind ROS 2 topics or a FollowJointTrajectory action: the
/// shared [`Bridge`] over [`Ros2Link`].
pub type Ros2Arm = Bridge<Ros2Link>;

impl Bridge<Ros2Link> {
    /// Starts a node for `arm`: subscribes to its joint states and creates
    /// the trajectory publisher or action client of `settings.target`.
    /// Does not wait for peers (the first
    /// [`Robot::execute`](crate::Robot::execute) or
    /// [`joint_state`](crate::Robot::joint_state) does).
    pub fn new(arm: Arm, settings: Ros2Settings) -> Result<Ros2Arm> {
        let (context, mut node) = start_node(&settings)?;
        let feed = StateFeed::new(&arm, &settings.state_topic);

        let sender = match &settings.target {
            None => None,
            Some(Ros2Target::Topic(t)) => {
                let w = writer(
                    &context,
                    &node,
                    t,
                    MessageTypeName::new("trajectory_msgs", "JointTrajectory"),
                )?;
                Some(Sender::Topic(Box::new(w)))
            }
            Some(Ros2Target::Action(a)) => {
                let q = default_qos(10);
                let qos = ActionClientQosPolicies {
                    goal_service: q.clone(),
                    result_service: q.clone(),
                    cancel_service: q.clone(),
                    feedback_subscription: q,
                    status_subscription: action_status_qos(),
                };
                let c = node
                    .create_action_client::<FollowJointTrajectory>(
                        ServiceMapping::Enhanced,
                        &topic_name(a)?,
                        &ActionTypeName::new("control_msgs", "FollowJointTrajectory"),
                        qos,
                    )
                    .map_err(|e| backend(format!("cannot create action client {a}: {e:?}")))?;
                Some(Sender::Action(Box::new(c)))
            }
        };
        // The joint-state reader is made last, after the action client's
        // readers. DDS matching is not symmetric: this node matching a
        // server's response writer says nothing of whether that writer has
        // matched this node's response reader, and a response written before
        // it has is lost (the writer is volatile). A participant matches
        // another's readers in the order they were announced (one reliable,
        // ordered discovery stream), so a joint state from the controller's
        // participant, which the bridge waits for before any goal, means it
        // has matched every reader made before this one: the goal, result
        // and cancel responses and the feedback reach this node. (ROS 2's
        // rmw layers check for the client's response reader before a server
        // answers; ros2-client's server does not.) This holds where the
        // joint states come from the server's own process, as the
        // controller manager's joint_state_broadcaster does.
        // ROS 2 default QoS with a deep reader queue, so that a recording
        // loses nothing while this process is busy.
        let reader = read_states(&mut node, &settings, feed.clone(), default_qos(10_000))?;
        wait_until_announced(&context, settings.discovery_timeout)?;
        let state_timeout = settings.state_timeout;
        let link = Ros2Link {
            settings,
            names: arm.joint_names().to_vec(),
            sender,
            feedback: None,
            cancel: Arc::new(AtomicBool::new(false)),
            _reader: reader,
            node,
            _context: context,
        };
        Ok(Bridge::from_parts(arm, feed, state_timeout, link))
    }

    /// Calls `f` with each feedback of a FollowJointTrajectory goal.
    pub fn on_feedback(mut self, f: impl FnMut(&GoalFeedback) + Send + 'static) -> Ros2Arm {
        self.transport_mut().feedback = Some(Box::new(f));
        self
    }

    /// A flag that cancels the running goal when raised (say from a Ctrl-C
    /// handler); [`Robot::execute`](crate::Robot::execute) then ends with an
    /// error once the server confirms. It is lowered when a new goal starts.
    pub fn cancel_flag(&self) -> Arc<AtomicBool> {
        self.transport().cancel.clone()
    }

    /// The settings.
    pub fn settings(&self) -> &Ros2Settings {
        &self.transport().settings
    }

    /// The node's fully qualified name (as `ros2 node list` shows it).
    pub fn node_name(&self) -> String {
        self.transport().node.fully_qualified_name()
    }
}

impl Ros2Link {
    fn publish(&self, w: &TrajectoryWriter, m: msg::JointTrajectory) -> Result<()> {
        let topic = self.settings.target_name();
        wait_for_subscriber(w, topic, &self.settings)?;
        w.write(m, Some(ros2_client::rustdds::Timestamp::now()))
            .map_err(|e| backend(format!("cannot send trajectory on {topic}: {e:?}")))?;
        match w.wait_for_acknowledgments(self.settings.answer_timeout) {
            Ok(true) => Ok(()),
            Ok(false) => Err(backend(format!(
                "the subscriber on {topic} did not acknowledge the trajectory within {:.1} s",
                self.settings.answer_timeout.as_secs_f64()
            ))),
            Err(e) => Err(backend(format!("cannot send trajectory on {topic}: {e:?}"))),
        }
    }
}

impl Transport for Ros2Link {
    fn send(&mut self, traj: &JointTrajectory) -> Result<()> {
        let m = to_trajectory_msg(traj);
        let sender = self.sender.take();
        let r = match &sender {
            Some(Sender::Topic(w)) => self.publish(w, m),
            Some(Sender::Action(c)) => GoalClient {
                client: c,
                node: &self.node,
                settings: &self.settings,
                action: self.settings.target_name(),
                feedback: self.feedback.as_mut(),
                cancel: &self.cancel,
            }
            .run(m, traj.duration()),
            None => Err(backend("this ROS 2 node has no trajectory topic or action")),
        };
        self.sender = sender;
        r
    }

    fn stop(&mut self, _now: Option<&[f64]>) -> Result<()> {
        match &self.sender {
            // An empty trajectory stops a joint_trajectory_controller.
            Some(Sender::Topic(w)) => w
                .write(
                    msg::JointTrajectory {
                        joint_names: self.names.clone(),
                        ..Default::default()
                    },
                    None,
                )
                .map_err(|e| backend(format!("cannot send stop: {e:?}"))),
            Some(Sender::Action(c)) => c
                .cancel_all_goals()
                .map(|_| ())
                .map_err(|e| backend(format!("cannot cancel goals: {e:?}"))),
            None => Ok(()),
        }
    }

    fn context(&self) -> String {
        format!("domain {}", self.settings.domain_id)
    }
}

impl Drop for Ros2Link {
    fn drop(&mut self) {
        self.node.stop_spinner();
    }
}
