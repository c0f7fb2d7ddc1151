//! The ROS 1 bridge (feature `ros1`), on rosrust.
//!
//! [`Ros1Arm`] is the shared [`Bridge`] over a ROS 1 transport: it reads
//! `sensor_msgs/JointState` on [`Ros1Settings::state_topic`], runs the
//! safety check from the arm's state before every motion, sends where
//! [`Ros1Settings::target`] says, and records
//! ([`Bridge::record`]). The defaults of [`Ros1Settings::for_kind`]:
//!
//! - UR10: joint trajectories go to `/scaled_pos_joint_traj_controller/command`
//!   (trajectory_msgs/JointTrajectory); the state comes from `/joint_states`.
//! - Baxter: the trajectory is resampled to 100 Hz and streamed, one
//!   baxter_core_msgs/JointCommand (position mode) per tick, to
//!   `/robot/limb/<side>/joint_command`; the state comes from
//!   `/robot/joint_states`.
//!
//! [`SimNode`] is the other end, a simulated arm that listens where the
//! real one does and publishes its joint states. rosrust allows one node
//! per process: the first [`Ros1Arm::new`] (or [`init`]) names it.
//!
//! ```no_run
//! use robots::ros1::{Ros1Arm, Ros1Settings};
//! use robots::{JointTrajectory, Robot, RobotKind};
//!
//! let mut arm = Ros1Arm::new(RobotKind::Ur10.arm(), Ros1Settings::for_kind(RobotKind::Ur10))?;
//! // Hold the current pose for two seconds.
//! let now = arm.joint_state()?.positions;
//! let names = arm.arm().joint_names().to_vec();
//! arm.execute(&JointTrajectory::new(names, &[0.0, 2.0], vec![now.clone(), now])?)?;
//! # Ok::<(), robots::Error>(())
//! ```

use std::time::{Duration, Instant};

use crate::arm::Arm;
use crate::bridge::{backend, Bridge, StateFeed, StateMsg, Transport};
use crate::error::Result;
use crate::trajectory::JointTrajectory;

mod convert;
pub mod msg;
mod settings;
mod sim;

pub use convert::{from_trajectory_msg, to_trajectory_msg};
pub use settings::{command_topic, state_topic, Ros1Settings, Ros1Target};
pub use sim::SimNode;

use msg::baxter_core_msgs::JointCommand;
use msg::sensor_msgs::JointState as JointStateMsg;
use msg::trajectory_msgs::JointTrajectory as TrajectoryMsg;

/// Starts this process's ROS node called `name` (once; later calls do
/// nothing). The master comes from `ROS_MASTER_URI`, the address from
/// `ROS_IP` / `ROS_HOSTNAME`.
pub fn init(name: &str) -> Result<()> {
    if rosrust::is_initialized() {
        return Ok(());
    }
    rosrust::try_init_with_options(name, false)
        .map_err(|e| backend(format!("cannot start ROS node `{name}`: {e}")))
}

enum Sender {
    Trajectory(rosrust::Publisher<TrajectoryMsg>),
    JointCommand(rosrust::Publisher<JointCommand>, f64),
}

/// The ROS 1 transport of a [`Ros1Arm`]: the joint-state subscriber that
/// feeds the bridge and the command publisher.
pub struct Ros1Link {
    names: Vec<String>,
    target: String,
    sender: Option<Sender>,
    discovery_timeout: Duration,
    _state: rosrust::Subscriber,
}

impl std::fmt::Debug for Ros1Link {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Ros1Link")
            .field("target", &self.target)
            .finish_non_exhaustive()
    }
}

/// An arm behind ROS 1 topics: the shared [`Bridge`] over [`Ros1Link`].
pub type Ros1Arm = Bridge<Ros1Link>;

impl Bridge<Ros1Link> {
    /// Starts the ROS node if this process has none ([`init`] with
    /// `settings.node_name`), subscribes to `arm`'s joint states and
    /// advertises its command topic. Does not wait for peers (the first
    /// [`Robot::execute`](crate::Robot::execute) or
    /// [`joint_state`](crate::Robot::joint_state) does).
    pub fn new(arm: Arm, settings: Ros1Settings) -> Result<Ros1Arm> {
        settings.validate()?;
        init(&settings.node_name)?;
        let feed = StateFeed::new(&arm, &settings.state_topic);
        let sink = feed.clone();
        let topic = settings.state_topic.clone();
        let state = rosrust::subscribe(&topic, 1000, move |m: JointStateMsg| {
            sink.push(StateMsg {
                stamp_ns: m.header.stamp.nanos(),
                names: &m.name,
                positions: &m.position,
                velocities: &m.velocity,
            });
        })
        .map_err(|e| backend(format!("cannot subscribe to {topic}: {e}")))?;
        let publish_err =
            |t: &str, e: rosrust::error::Error| backend(format!("cannot publish {t}: {e}"));
        let sender = match &settings.target {
            None => None,
            Some(Ros1Target::Trajectory(t)) => Some(Sender::Trajectory(
                rosrust::publish(t, 10).map_err(|e| publish_err(t, e))?,
            )),
            Some(Ros1Target::JointCommand { topic: t, rate_hz }) => Some(Sender::JointCommand(
                rosrust::publish(t, 100).map_err(|e| publish_err(t, e))?,
                *rate_hz,
            )),
        };
        let link = Ros1Link {
            names: arm.joint_names().to_vec(),
            target: settings
                .target
                .as_ref()
                .map_or(String::new(), |t| t.topic().to_string()),
            sender,
            discovery_timeout: settings.discovery_timeout,
            _state: state,
        };
        Ok(Bridge::from_parts(arm, feed, settings.state_timeout, link))
    }
}

impl Ros1Link {
    /// Waits up to the discovery timeout for a subscriber of the command
    /// topic (what is published before one connects is lost).
    fn wait_for_subscriber(&self, count: impl Fn() -> usize) -> Result<()> {
        let deadline = Instant::now() + self.discovery_timeout;
        while count() == 0 {
            if Instant::now() > deadline {
                return Err(backend(format!(
                    "no robot at {}: no subscriber within {:.1} s",
                    self.target,
                    self.discovery_timeout.as_secs_f64()
                )));
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        Ok(())
    }

    fn joint_command(&self, positions: Vec<f64>) -> JointCommand {
        JointCommand {
            mode: JointCommand::POSITION_MODE,
            command: positions,
            names: self.names.clone(),
        }
    }
}

impl Transport for Ros1Link {
    fn send(&mut self, traj: &JointTrajectory) -> Result<()> {
        match &self.sender {
            None => Err(backend("this ROS node has no command topic")),
            Some(Sender::Trajectory(p)) => {
                self.wait_for_subscriber(|| p.subscriber_count())?;
                p.send(to_trajectory_msg(traj))
                    .map_err(|e| backend(format!("cannot send trajectory: {e}")))
            }
            Some(Sender::JointCommand(p, rate_hz)) => {
                self.wait_for_subscriber(|| p.subscriber_count())?;
                let r = traj.resample(*rate_hz)?;
                let rate = rosrust::rate(*rate_hz);
                for pt in &r.points {
                    p.send(self.joint_command(pt.positions.clone()))
                        .map_err(|e| backend(format!("cannot send joint command: {e}")))?;
                    rate.sleep();
                }
                Ok(())
            }
        }
    }

    fn stop(&mut self, now: Option<&[f64]>) -> Result<()> {
        match &self.sender {
            None => Ok(()),
            // An empty trajectory stops a joint_trajectory_controller.
            Some(Sender::Trajectory(p)) => p
                .send(TrajectoryMsg {
                    joint_names: self.names.clone(),
                    ..Default::default()
                })
                .map_err(|e| backend(format!("cannot send stop: {e}"))),
            Some(Sender::JointCommand(p, _)) => {
                let now = now.ok_or_else(|| backend("cannot stop: no joint state to hold"))?;
                p.send(self.joint_command(now.to_vec()))
                    .map_err(|e| backend(format!("cannot send stop: {e}")))
            }
        }
    }

    fn context(&self) -> String {
        format!("master {}", rosrust::api::resolve::master())
    }
}
