//! The ROS 2 stream: one setpoint per control tick to a forward command
//! controller or a trajectory controller, the joint states read as they
//! come.

use std::fmt;
use std::str::FromStr;

use ros2_client::{Context, MessageTypeName, Node};

use super::endpoints::{read_states, start_node, wait_for_subscriber, writer, StateReader, Writer};
use super::msg;
use super::node::wait_until_announced;
use super::settings::{sensor_data_qos, Ros2Settings};
use crate::arm::Arm;
use crate::bridge::{backend, StateFeed};
use crate::error::{Error, Result};
use crate::robot::JointState;
use crate::safety::SafetyCheck;
use crate::stream::{JointStream, Setpoint, StreamCheck};

/// The command topic of ros2_controllers' `forward_position_controller`
/// (a `forward_command_controller` on the position interfaces).
pub const FORWARD_POSITION_TOPIC: &str = "/forward_position_controller/commands";

/// What a [`Ros2Stream`] sends each tick.
///
/// Text forms `float64-array`, `joint-trajectory`:
///
/// ```
/// use robots::ros2::CommandType;
/// assert_eq!("joint-trajectory".parse::<CommandType>()?, CommandType::JointTrajectory);
/// assert_eq!(CommandType::Float64Array.to_string(), "float64-array");
/// assert!("float32".parse::<CommandType>().is_err());
/// # Ok::<(), robots::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum CommandType {
    /// `std_msgs/Float64MultiArray`: the setpoint's positions, one per
    /// joint in the arm's order (the controller's `joints` parameter must
    /// list them in that order), what a forward position controller takes
    /// (default topic [`FORWARD_POSITION_TOPIC`]).
    #[default]
    Float64Array,
    /// A one-point `trajectory_msgs/JointTrajectory` with the arm's joint
    /// names, the setpoint's positions and velocities, and its
    /// `time_from_start` the time from the state it was computed from to
    /// the setpoint's time (one period), what a
    /// joint_trajectory_controller takes on its topic (default
    /// [`UR_TRAJECTORY_TOPIC`](super::UR_TRAJECTORY_TOPIC)).
    JointTrajectory,
}

impl CommandType {
    /// The topic its controller listens on by default.
    pub fn default_topic(self) -> &'static str {
        match self {
            CommandType::Float64Array => FORWARD_POSITION_TOPIC,
            CommandType::JointTrajectory => super::settings::UR_TRAJECTORY_TOPIC,
        }
    }

    /// The ROS 2 message type it sends.
    fn type_name(self) -> MessageTypeName {
        match self {
            CommandType::Float64Array => MessageTypeName::new("std_msgs", "Float64MultiArray"),
            CommandType::JointTrajectory => {
                MessageTypeName::new("trajectory_msgs", "JointTrajectory")
            }
        }
    }
}

impl fmt::Display for CommandType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            CommandType::Float64Array => "float64-array",
            CommandType::JointTrajectory => "joint-trajectory",
        })
    }
}

impl FromStr for CommandType {
    type Err = Error;

    fn from_str(s: &str) -> Result<CommandType> {
        match s.trim() {
            "float64-array" => Ok(CommandType::Float64Array),
            "joint-trajectory" => Ok(CommandType::JointTrajectory),
            other => Err(Error::InvalidSetting {
                name: "command_type",
                reason: format!("`{other}` is not float64-array or joint-trajectory"),
            }),
        }
    }
}

enum CommandWriter {
    Array(Box<Writer<msg::Float64MultiArray>>),
    Trajectory(Box<Writer<msg::JointTrajectory>>),
}

/// A ROS 2 arm driven one setpoint per control tick ([`JointStream`]):
/// `sensor_msgs/JointState` read on [`Ros2Settings::state_topic`] with the
/// sensor-data QoS ([`sensor_data_qos`](super::sensor_data_qos): a lost
/// state is skipped, not waited for), joints matched by name to the arm's
/// through the bridge's joint-state checks,
/// and each setpoint sent as a [`CommandType`] on its command topic (ROS 2
/// default QoS: reliable, as the controllers subscribe).
///
/// [`Ros2Stream::new`] starts the node and waits until the command topic's
/// subscriber has matched (up to the discovery timeout) and a first joint
/// state has arrived (up to the state timeout), so that the run starts
/// with both ends connected.
///
/// Every [`JointStream::read`] takes the newest state that arrived since
/// the last one (`None` when none did), its time the header stamp's on
/// the read's clock (so that the time between two states is the
/// publisher's, not the transport's; it may be a little after the read's
/// time when the first state came slower than this one), its values as
/// measured: a NaN
/// is passed through for the caller to judge by tick and joint, while a
/// message that lacks a joint of the arm, names one twice or has arrays of
/// the wrong length is an [`Error::Backend`] naming the topic and the
/// reason. Every setpoint passes a [`StreamCheck`] against the last state
/// read before it is sent, as the simulated arm's do; a refused one is an
/// [`Error::Unsafe`] and sends nothing. [`JointStream::stop`] sends the
/// last setpoint sent again (with zero velocity): the controller holds the
/// last safe command.
///
/// The settings' `target` must be `None` (the commands go to the command
/// topic given here).
///
/// ```no_run
/// use robots::ros2::{CommandType, Ros2Settings, Ros2Stream};
/// use robots::{Arm, JointStream};
///
/// let settings = Ros2Settings { target: None, ..Ros2Settings::default() };
/// let t = CommandType::Float64Array;
/// let mut stream = Ros2Stream::new(Arm::ur10(), settings, t, t.default_topic())?;
/// let state = stream.read(0.0)?.expect("a state arrived while connecting");
/// println!("{:?}", state.positions);
/// # Ok::<(), robots::Error>(())
/// ```
pub struct Ros2Stream {
    arm: Arm,
    settings: Ros2Settings,
    command: CommandType,
    topic: String,
    feed: StateFeed,
    check: StreamCheck,
    /// The last state read (what setpoints are checked against).
    last: Option<JointState>,
    /// The check (re)starts at the next finite state read: before the
    /// first and after a stop.
    restart: bool,
    /// The last setpoint sent, and how far ahead of its state it was (s).
    sent: Option<(Setpoint, f64)>,
    /// The read clock minus the stamps' clock (s), at the first state.
    offset: Option<f64>,
    writer: CommandWriter,
    _reader: StateReader,
    // Dropped last: the node and its context.
    node: Node,
    _context: Context,
}

impl fmt::Debug for Ros2Stream {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Ros2Stream")
            .field("arm", &self.arm.name())
            .field("command", &self.command)
            .field("topic", &self.topic)
            .field("settings", &self.settings)
            .finish_non_exhaustive()
    }
}

impl Ros2Stream {
    /// Starts a node for `arm` that sends `command`s on `topic` and reads
    /// the joint states of `settings`, checked by the arm's
    /// [`SafetyCheck`]; returns once the command subscriber has matched and
    /// a first joint state of the arm has arrived.
    pub fn new(
        arm: Arm,
        settings: Ros2Settings,
        command: CommandType,
        topic: &str,
    ) -> Result<Ros2Stream> {
        let check = SafetyCheck::new(&arm);
        Self::with_safety(arm, settings, command, topic, check)
    }

    /// [`Ros2Stream::new`] with another safety check for `arm`.
    pub fn with_safety(
        arm: Arm,
        settings: Ros2Settings,
        command: CommandType,
        topic: &str,
        check: SafetyCheck,
    ) -> Result<Ros2Stream> {
        let check = check.for_arm(&arm)?;
        if settings.target.is_some() {
            return Err(Error::InvalidSetting {
                name: "target",
                reason: "a stream sends to its command topic; leave the target unset".into(),
            });
        }
        super::settings::topic_name(topic)?;
        let (context, mut node) = start_node(&settings)?;
        let feed = StateFeed::new(&arm, &settings.state_topic);
        let reader = read_states(&mut node, &settings, feed.clone(), sensor_data_qos())?;
        let writer = match command {
            CommandType::Float64Array => CommandWriter::Array(Box::new(writer(
                &context,
                &node,
                topic,
                command.type_name(),
            )?)),
            CommandType::JointTrajectory => CommandWriter::Trajectory(Box::new(writer(
                &context,
                &node,
                topic,
                command.type_name(),
            )?)),
        };
        wait_until_announced(&context, settings.discovery_timeout)?;
        match &writer {
            CommandWriter::Array(w) => wait_for_subscriber(w, topic, &settings)?,
            CommandWriter::Trajectory(w) => wait_for_subscriber(w, topic, &settings)?,
        }
        let context_text = format!("domain {}", settings.domain_id);
        feed.current(settings.state_timeout, &context_text)?;
        Ok(Ros2Stream {
            check: StreamCheck::new(check),
            arm,
            settings,
            command,
            topic: topic.to_string(),
            feed,
            last: None,
            restart: true,
            sent: None,
            offset: None,
            writer,
            _reader: reader,
            node,
            _context: context,
        })
    }

    /// The arm model.
    pub fn arm(&self) -> &Arm {
        &self.arm
    }

    /// The settings.
    pub fn settings(&self) -> &Ros2Settings {
        &self.settings
    }

    /// What it sends, and where.
    pub fn command(&self) -> (CommandType, &str) {
        (self.command, &self.topic)
    }

    /// The last setpoint sent.
    pub fn last_sent(&self) -> Option<&Setpoint> {
        self.sent.as_ref().map(|(s, _)| s)
    }

    /// The node's fully qualified name (as `ros2 node list` shows it).
    pub fn node_name(&self) -> String {
        self.node.fully_qualified_name()
    }

    /// The time a state stamped `stamp_ns` (its header, or its arrival
    /// when the publisher left it zero), which arrived `age` ago, was
    /// measured, on the clock of the read at `time`: the stamp plus the
    /// offset between the two clocks at the first state's arrival, so that
    /// the time between two states is the publisher's, free of the
    /// transport's jitter (a later state that came faster than the first
    /// may be a little after `time`).
    fn measured_at(&mut self, stamp_ns: i64, age: std::time::Duration, time: f64) -> f64 {
        let stamp = stamp_ns as f64 / 1e9;
        let offset = *self.offset.get_or_insert(time - age.as_secs_f64() - stamp);
        stamp + offset
    }

    /// Sends `positions` and `velocities`, to be reached `ahead` seconds
    /// from now.
    fn send(&self, positions: &[f64], velocities: &[f64], ahead: f64) -> Result<()> {
        let topic = &self.topic;
        let failed =
            |e: &dyn fmt::Debug| backend(format!("cannot send the setpoint on {topic}: {e:?}"));
        match &self.writer {
            CommandWriter::Array(w) => w
                .write(
                    msg::Float64MultiArray {
                        layout: msg::MultiArrayLayout::default(),
                        data: positions.to_vec(),
                    },
                    None,
                )
                .map_err(|e| failed(&e)),
            CommandWriter::Trajectory(w) => w
                .write(
                    msg::JointTrajectory {
                        header: msg::Header::default(),
                        joint_names: self.arm.joint_names().to_vec(),
                        points: vec![msg::JointTrajectoryPoint {
                            positions: positions.to_vec(),
                            velocities: velocities.to_vec(),
                            time_from_start: msg::Duration::from_secs_f64(ahead),
                            ..Default::default()
                        }],
                    },
                    None,
                )
                .map_err(|e| failed(&e)),
        }
    }
}

impl JointStream for Ros2Stream {
    fn joint_names(&self) -> &[String] {
        self.arm.joint_names()
    }

    fn read(&mut self, time: f64) -> Result<Option<JointState>> {
        let Some(r) = self.feed.take_newest()? else {
            return Ok(None);
        };
        let state = JointState {
            time: self.measured_at(r.stamp_ns, r.age(), time),
            names: self.arm.joint_names().to_vec(),
            positions: r.positions,
            velocities: r.velocities,
            gripper: None,
        };
        if self.restart && state.positions.iter().all(|q| q.is_finite()) {
            self.check.start(time, &state.positions)?;
            self.restart = false;
        }
        self.last = Some(state.clone());
        Ok(Some(state))
    }

    fn write(&mut self, setpoint: &Setpoint) -> Result<()> {
        let Some(last) = &self.last else {
            return Err(backend(
                "ROS 2 stream: a setpoint before any state was read",
            ));
        };
        if self.restart {
            return Err(backend(
                "ROS 2 stream: a setpoint before a finite state was read",
            ));
        }
        self.check.check(setpoint, &last.positions, last.time)?;
        let ahead = (setpoint.time - last.time).max(0.0);
        self.send(&setpoint.positions, &setpoint.velocities, ahead)?;
        self.sent = Some((setpoint.clone(), ahead));
        Ok(())
    }

    fn stop(&mut self) -> Result<()> {
        self.restart = true;
        let Some((s, ahead)) = &self.sent else {
            return Ok(());
        };
        self.send(&s.positions, &vec![0.0; s.positions.len()], *ahead)?;
        // The hold must arrive before this process may end.
        let timeout = self.settings.answer_timeout;
        let acknowledged = match &self.writer {
            CommandWriter::Array(w) => w.wait_for_acknowledgments(timeout),
            CommandWriter::Trajectory(w) => w.wait_for_acknowledgments(timeout),
        };
        match acknowledged {
            Ok(true) => Ok(()),
            _ => Err(backend(format!(
                "the subscriber on {} did not acknowledge the stop within {:.1} s",
                self.topic,
                timeout.as_secs_f64()
            ))),
        }
    }
}

impl Drop for Ros2Stream {
    fn drop(&mut self) {
        self.node.stop_spinner();
    }
}
