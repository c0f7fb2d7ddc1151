//! The ROS 2 bridge (feature `ros2`): a pure-Rust ROS 2 node over DDS
//! (ros2-client on RustDDS), no ROS 2 installation needed.
//!
//! [`Ros2Arm`] is a [`Robot`] that a ROS 2 system sees as an ordinary node
//! (`/cnmp` unless [`Ros2Settings::node_name`] says otherwise):
//!
//! - it reads `sensor_msgs/JointState` on [`Ros2Settings::state_topic`]
//!   (default `/joint_states`) and records it ([`Ros2Arm::record`]);
//! - it sends a trajectory either as one `trajectory_msgs/JointTrajectory`
//!   on a topic ([`Ros2Target::Topic`], default
//!   `/scaled_joint_trajectory_controller/joint_trajectory`) or as a
//!   `control_msgs/action/FollowJointTrajectory` goal ([`Ros2Target::Action`],
//!   what the UR ROS 2 driver expects at
//!   `/scaled_joint_trajectory_controller/follow_joint_trajectory`), waiting
//!   for the result, reporting feedback to a callback and cancelling the goal
//!   when its cancel flag is raised.
//!
//! Before any motion it reads the current joint state and runs the
//! [`SafetyCheck`] from there, so a first point farther than the start
//! tolerance is refused ([`Error::Unsafe`]) and nothing is sent. Every wait
//! (for a peer, a state, an answer, a result) has a timeout in
//! [`Ros2Settings`] and ends in a one-line [`Error::Backend`].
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
//! let mut arm = Ros2Arm::new(RobotKind::Ur10, settings)?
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

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use ros2_client::action::ActionClientQosPolicies;
use ros2_client::action_msgs::GoalStatusEnum;
use ros2_client::rustdds::no_key::DataWriter;
use ros2_client::rustdds::policy::{Durability, History, Reliability};
use ros2_client::rustdds::serialization::CDRSerializerAdapter;
use ros2_client::rustdds::{
    DataWriterStatus, DomainParticipantBuilder, QosPolicies, QosPolicyBuilder, StatusEvented,
};
use ros2_client::{
    ActionTypeName, Context, MessageTypeName, Name, Node, NodeName, NodeOptions, ServiceMapping,
};

use crate::arm::{Arm, RobotKind};
use crate::error::{Error, Result};
use crate::recorder::{Recording, Sample};
use crate::robot::{JointState, Robot};
use crate::safety::SafetyCheck;
use crate::trajectory::JointTrajectory;

use msg::FollowJointTrajectory;

/// The UR ROS 2 driver's trajectory topic.
pub const UR_TRAJECTORY_TOPIC: &str = "/scaled_joint_trajectory_controller/joint_trajectory";
/// The UR ROS 2 driver's FollowJointTrajectory action.
pub const UR_TRAJECTORY_ACTION: &str =
    "/scaled_joint_trajectory_controller/follow_joint_trajectory";
/// The joint-state topic of ROS 2 robots (joint_state_broadcaster).
pub const JOINT_STATES_TOPIC: &str = "/joint_states";
/// How long after the first joint state [`Ros2Arm`] waits before taking the
/// latest as the arm's current state (so that history a publisher replays
/// to a new subscriber has passed).
pub const STATE_SETTLE: Duration = Duration::from_millis(100);

fn backend(reason: impl std::fmt::Display) -> Error {
    Error::Backend {
        reason: reason.to_string(),
    }
}

mod action;
mod convert;
mod node;
mod settings;

use convert::pick;
pub use convert::{point_velocities, to_trajectory_msg};
use node::block_on_timeout;
pub use node::{context, spin_in_background};
use settings::topic_name;
pub use settings::{action_status_qos, default_qos, Ros2Settings, Ros2Target};

/// One joint state as received: its stamp and the arm's joints.
#[derive(Clone, Debug)]
struct Received {
    stamp: msg::Time,
    positions: Vec<f64>,
    velocities: Vec<f64>,
}

#[derive(Debug, Default)]
struct StateBuf {
    latest: Option<Received>,
    /// When the first joint state arrived.
    first_at: Option<Instant>,
    /// Messages kept while recording.
    recording: Option<Vec<Received>>,
    /// Messages without all of the arm's joints.
    skipped: usize,
}

/// Progress of a FollowJointTrajectory goal, from the server's feedback.
#[derive(Clone, Debug, PartialEq)]
pub struct GoalFeedback {
    /// The desired point's time from the start (s).
    pub time_from_start: f64,
    /// The trajectory's duration (s).
    pub duration: f64,
    /// Largest joint position error the server reports (rad).
    pub max_error: f64,
}

type FeedbackFn = Box<dyn FnMut(&GoalFeedback) + Send>;

type TrajectoryWriter =
    DataWriter<msg::JointTrajectory, CDRSerializerAdapter<msg::JointTrajectory>>;

enum Sender {
    Topic(Box<TrajectoryWriter>),
    Action(Box<ros2_client::action::ActionClient<FollowJointTrajectory>>),
}

/// An arm behind ROS 2 topics or a FollowJointTrajectory action. Every
/// trajectory passes the [`SafetyCheck`] against a joint state read just
/// before, and nothing is sent when it fails.
pub struct Ros2Arm {
    arm: Arm,
    check: SafetyCheck,
    settings: Ros2Settings,
    state: Arc<Mutex<StateBuf>>,
    sender: Option<Sender>,
    feedback: Option<FeedbackFn>,
    cancel: Arc<AtomicBool>,
    stop_reader: Arc<AtomicBool>,
    reader: Option<std::thread::JoinHandle<()>>,
    // Dropped last: the node and its context.
    node: Node,
    _context: Context,
}

impl std::fmt::Debug for Ros2Arm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Ros2Arm")
            .field("arm", &self.arm.name())
            .field("settings", &self.settings)
            .finish_non_exhaustive()
    }
}

impl Ros2Arm {
    /// Starts a node for a robot of `kind`: subscribes to its joint states
    /// and creates the trajectory publisher or action client of
    /// `settings.target`. Does not wait for peers (the first
    /// [`Robot::execute`] or [`Ros2Arm::joint_state`] does).
    pub fn new(kind: RobotKind, settings: Ros2Settings) -> Result<Ros2Arm> {
        Ros2Arm::for_arm(kind.arm(), settings)
    }

    /// [`Ros2Arm::new`] for any arm (one of a URDF file): joint states and
    /// commands name its joints by their URDF names.
    pub fn for_arm(arm: Arm, settings: Ros2Settings) -> Result<Ros2Arm> {
        settings.validate()?;
        let context = context(settings.domain_id, settings.localhost_only)?;
        let node_name = NodeName::new(&settings.namespace, &settings.node_name).map_err(|e| {
            Error::InvalidSetting {
                name: "node_name",
                reason: e.to_string(),
            }
        })?;
        let mut node = context
            .new_node(node_name, NodeOptions::new().enable_rosout(false))
            .map_err(|e| backend(format!("cannot start ROS 2 node: {e:?}")))?;
        spin_in_background(&mut node)?;

        // Joint states: ROS 2 default QoS; a deep reader queue so that a
        // recording loses nothing while this process is busy.
        let state_topic = node
            .create_topic(
                &topic_name(&settings.state_topic)?,
                MessageTypeName::new("sensor_msgs", "JointState"),
                &default_qos(10),
            )
            .map_err(|e| {
                backend(format!(
                    "cannot create topic {}: {e:?}",
                    settings.state_topic
                ))
            })?;
        let sub = node
            .create_subscription::<msg::JointState>(&state_topic, Some(default_qos(10_000)))
            .map_err(|e| {
                backend(format!(
                    "cannot subscribe to {}: {e:?}",
                    settings.state_topic
                ))
            })?;
        let state = Arc::new(Mutex::new(StateBuf::default()));
        let stop_reader = Arc::new(AtomicBool::new(false));
        let (sink, stop, names) = (
            state.clone(),
            stop_reader.clone(),
            arm.joint_names().to_vec(),
        );
        let reader = std::thread::Builder::new()
            .name("ros2-joint-states".into())
            .spawn(move || {
                while !stop.load(Ordering::Relaxed) {
                    let mut got = false;
                    while let Ok(Some((m, _info))) = sub.take() {
                        got = true;
                        let stamp = if m.header.stamp == msg::Time::default() {
                            msg::Time::now()
                        } else {
                            m.header.stamp
                        };
                        let Ok(mut s) = sink.lock() else { return };
                        match pick(&m, &names) {
                            Some((positions, velocities)) => {
                                let r = Received {
                                    stamp,
                                    positions,
                                    velocities,
                                };
                                if let Some(rec) = s.recording.as_mut() {
                                    rec.push(r.clone());
                                }
                                s.latest = Some(r);
                                s.first_at.get_or_insert_with(Instant::now);
                            }
                            None => s.skipped += 1,
                        }
                    }
                    if !got {
                        std::thread::sleep(Duration::from_micros(500));
                    }
                }
            })
            .map_err(|e| backend(format!("cannot start joint-state reader: {e}")))?;

        let sender = match &settings.target {
            None => None,
            Some(Ros2Target::Topic(t)) => {
                let qos = default_qos(10);
                let topic = node
                    .create_topic(
                        &topic_name(t)?,
                        MessageTypeName::new("trajectory_msgs", "JointTrajectory"),
                        &qos,
                    )
                    .map_err(|e| backend(format!("cannot create topic {t}: {e:?}")))?;
                // A plain DDS writer (same topic, type and QoS as a ROS 2
                // publisher) because it can wait for the subscribers'
                // acknowledgments before this process exits.
                let w = context
                    .domain_participant()
                    .create_publisher(&qos)
                    .and_then(|p| p.create_datawriter_no_key_cdr(&topic, Some(qos)))
                    .map_err(|e| backend(format!("cannot publish {t}: {e:?}")))?;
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
        Ok(Ros2Arm {
            check: SafetyCheck::new(&arm),
            arm,
            settings,
            state,
            sender,
            feedback: None,
            cancel: Arc::new(AtomicBool::new(false)),
            stop_reader,
            reader: Some(reader),
            node,
            _context: context,
        })
    }

    /// The same bridge with another safety check.
    pub fn with_check(mut self, check: SafetyCheck) -> Result<Ros2Arm> {
        self.check = check.for_arm(&self.arm)?;
        Ok(self)
    }

    /// Calls `f` with each feedback of a FollowJointTrajectory goal.
    pub fn on_feedback(mut self, f: impl FnMut(&GoalFeedback) + Send + 'static) -> Ros2Arm {
        self.feedback = Some(Box::new(f));
        self
    }

    /// A flag that cancels the running goal when raised (say from a Ctrl-C
    /// handler); [`Robot::execute`] then ends with an error once the server
    /// confirms. It is lowered when a new goal starts.
    pub fn cancel_flag(&self) -> Arc<AtomicBool> {
        self.cancel.clone()
    }

    /// The arm model.
    pub fn arm(&self) -> &Arm {
        &self.arm
    }

    /// The settings.
    pub fn settings(&self) -> &Ros2Settings {
        &self.settings
    }

    /// The node's fully qualified name (as `ros2 node list` shows it).
    pub fn node_name(&self) -> String {
        self.node.fully_qualified_name()
    }

    /// Waits up to the state timeout for a joint state. The first messages
    /// after the subscription matched may be the publisher's history (up to
    /// its depth, written before this node joined), so the state is taken
    /// [`STATE_SETTLE`] after the first one arrived.
    fn wait_state(&self) -> Result<Received> {
        let deadline = Instant::now() + self.settings.state_timeout;
        loop {
            {
                let s = self
                    .state
                    .lock()
                    .map_err(|_| backend("joint state lock poisoned"))?;
                if let (Some(r), Some(t)) = (&s.latest, s.first_at) {
                    if t.elapsed() >= STATE_SETTLE {
                        return Ok(r.clone());
                    }
                }
                if Instant::now() > deadline {
                    return Err(self.no_state(s.skipped));
                }
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    fn no_state(&self, skipped: usize) -> Error {
        if skipped > 0 {
            backend(format!(
                "{} joint states on {}, none with all joints of {} ({})",
                skipped,
                self.settings.state_topic,
                self.arm,
                self.arm.joint_names().join(", ")
            ))
        } else {
            backend(format!(
                "no joint state on {} within {:.1} s (domain {})",
                self.settings.state_topic,
                self.settings.state_timeout.as_secs_f64(),
                self.settings.domain_id
            ))
        }
    }

    /// Records every joint state received for `duration` from the first
    /// one (waiting up to the state timeout for it), in the recorder
    /// layout: `Time` in ms from the first message, `ROS secs` / `ROS
    /// nsecs` from the header stamps (the time of reception where a
    /// publisher leaves them zero), poses by FK, the arm's joints. The
    /// first rows may be samples the publisher still held when this node
    /// joined (at most its history depth, 10 for the ROS 2 default), with
    /// their own stamps.
    pub fn record(&mut self, duration: Duration) -> Result<Recording> {
        if duration.is_zero() {
            return Err(Error::InvalidSetting {
                name: "duration",
                reason: "must be positive".into(),
            });
        }
        self.state
            .lock()
            .map_err(|_| backend("joint state lock poisoned"))?
            .recording = Some(Vec::new());
        let deadline = Instant::now() + self.settings.state_timeout;
        let started = loop {
            let (n, skipped) = {
                let s = self
                    .state
                    .lock()
                    .map_err(|_| backend("joint state lock poisoned"))?;
                (s.recording.as_ref().map_or(0, Vec::len), s.skipped)
            };
            if n > 0 {
                break Instant::now();
            }
            if Instant::now() > deadline {
                return Err(self.no_state(skipped));
            }
            std::thread::sleep(Duration::from_millis(1));
        };
        std::thread::sleep(duration.saturating_sub(started.elapsed()));
        let got = self
            .state
            .lock()
            .map_err(|_| backend("joint state lock poisoned"))?
            .recording
            .take()
            .unwrap_or_default();
        let t0 = got.first().map_or(0, |r| r.stamp.nanos());
        let samples = got
            .into_iter()
            .map(|r| {
                Sample::joint_state(
                    &self.arm,
                    r.stamp.nanos() - t0,
                    i64::from(r.stamp.sec),
                    i64::from(r.stamp.nanosec),
                    r.positions,
                )
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Recording::of_joint_states(&self.arm, samples))
    }

    fn target_name(&self) -> &str {
        match &self.settings.target {
            Some(Ros2Target::Topic(t)) | Some(Ros2Target::Action(t)) => t,
            None => "",
        }
    }

    fn publish(&self, w: &TrajectoryWriter, m: msg::JointTrajectory) -> Result<()> {
        let topic = self.target_name();
        let deadline = Instant::now() + self.settings.discovery_timeout;
        let mut matched = 0i32;
        while matched <= 0 {
            while let Some(st) = w.try_recv_status() {
                if let DataWriterStatus::PublicationMatched { current, .. } = st {
                    matched = current.count();
                }
            }
            if matched > 0 {
                break;
            }
            if Instant::now() > deadline {
                return Err(backend(format!(
                    "no subscriber on {topic} within {:.1} s (domain {})",
                    self.settings.discovery_timeout.as_secs_f64(),
                    self.settings.domain_id
                )));
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        // The subscriber must have matched this writer too (not only this
        // writer the subscriber), or it drops what is written before and
        // acknowledges it all the same, as a volatile reader does. A reader
        // proxy starts with nothing acknowledged; its first ACKNACK, sent
        // once it knows the writer, moves that on: wait for it.
        std::thread::sleep(Duration::from_millis(20));
        let left = deadline.saturating_duration_since(Instant::now());
        if !matches!(w.wait_for_acknowledgments(left), Ok(true)) {
            return Err(backend(format!(
                "the subscriber on {topic} never acknowledged this writer within {:.1} s",
                self.settings.discovery_timeout.as_secs_f64()
            )));
        }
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

impl Robot for Ros2Arm {
    fn execute(&mut self, traj: &JointTrajectory) -> Result<()> {
        if self.sender.is_none() {
            return Err(backend("this ROS 2 node has no trajectory topic or action"));
        }
        let now = self.wait_state()?;
        self.check.check(traj, Some(&now.positions))?;
        let mut m = to_trajectory_msg(traj);
        m.joint_names = self.arm.joint_names().to_vec();
        let sender = self.sender.take();
        let r = match &sender {
            Some(Sender::Topic(w)) => self.publish(w, m),
            Some(Sender::Action(c)) => self.send_goal(c, m, traj.duration()),
            None => Ok(()),
        };
        self.sender = sender;
        r
    }

    fn joint_state(&mut self) -> Result<JointState> {
        let r = self.wait_state()?;
        Ok(JointState {
            time: r.stamp.secs_f64(),
            names: self.arm.joint_names().to_vec(),
            positions: r.positions,
            velocities: r.velocities,
            gripper: None,
        })
    }

    fn stop(&mut self) -> Result<()> {
        match &self.sender {
            // An empty trajectory stops a joint_trajectory_controller.
            Some(Sender::Topic(w)) => w
                .write(
                    msg::JointTrajectory {
                        joint_names: self.arm.joint_names().to_vec(),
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
}

impl Drop for Ros2Arm {
    fn drop(&mut self) {
        self.stop_reader.store(true, Ordering::Relaxed);
        if let Some(h) = self.reader.take() {
            let _ = h.join();
        }
        self.node.stop_spinner();
    }
}
