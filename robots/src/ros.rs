//! The ROS 1 bridge (feature `ros`), on rosrust.
//!
//! - UR10: joint trajectories go to `/scaled_pos_joint_traj_controller/command`
//!   (trajectory_msgs/JointTrajectory); the state comes from `/joint_states`.
//! - Baxter: the trajectory is resampled to 100 Hz and streamed, one
//!   baxter_core_msgs/JointCommand (position mode) per tick, to
//!   `/robot/limb/<side>/joint_command`; the state comes from
//!   `/robot/joint_states`.
//!
//! [`RosArm`] is a [`Robot`]; [`SimNode`] is the other end, a simulated arm
//! that listens where the real one does and publishes its joint states.
//! rosrust allows one node per process: [`init`] it once.

use std::sync::{Arc, Mutex};
use std::time::{Duration as StdDuration, Instant};

use crate::arm::{Arm, RobotKind};
use crate::error::{Error, Result};
use crate::recorder::{Recording, Sample};
use crate::robot::{JointState, Robot, SimArm};
use crate::safety::SafetyCheck;
use crate::trajectory::{JointTrajectory, TrajPoint};

/// Generated ROS message types.
#[allow(
    missing_docs,
    missing_debug_implementations,
    unreachable_pub,
    clippy::all
)]
pub mod msg {
    rosrust::rosmsg_include!(
        trajectory_msgs / JointTrajectory,
        sensor_msgs / JointState,
        baxter_core_msgs / JointCommand
    );
}

use msg::baxter_core_msgs::JointCommand;
use msg::sensor_msgs::JointState as JointStateMsg;
use msg::trajectory_msgs::{JointTrajectory as TrajectoryMsg, JointTrajectoryPoint};

fn backend(reason: impl std::fmt::Display) -> Error {
    Error::Backend {
        reason: reason.to_string(),
    }
}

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

fn duration_of(seconds: f64) -> rosrust::Duration {
    rosrust::Duration::from_nanos((seconds * 1e9).round() as i64)
}

/// A trajectory as a trajectory_msgs/JointTrajectory (times from its first
/// point, nanosecond resolution).
pub fn to_trajectory_msg(traj: &JointTrajectory) -> TrajectoryMsg {
    let t0 = traj.points.first().map_or(0.0, |p| p.time);
    TrajectoryMsg {
        joint_names: traj.joint_names.clone(),
        points: traj
            .points
            .iter()
            .map(|p| JointTrajectoryPoint {
                positions: p.positions.clone(),
                time_from_start: duration_of(p.time - t0),
                ..Default::default()
            })
            .collect(),
        ..Default::default()
    }
}

/// The inverse of [`to_trajectory_msg`].
pub fn from_trajectory_msg(m: &TrajectoryMsg) -> JointTrajectory {
    JointTrajectory {
        joint_names: m.joint_names.clone(),
        points: m
            .points
            .iter()
            .map(|p| TrajPoint {
                time: p.time_from_start.nanos() as f64 / 1e9,
                positions: p.positions.clone(),
                gripper: None,
            })
            .collect(),
    }
}

/// The positions of `names` in a joint-state message (which may hold more
/// joints, in any order); `None` when one is missing.
fn pick(m: &JointStateMsg, names: &[String]) -> Option<(Vec<f64>, Vec<f64>)> {
    crate::trajectory::pick_joints(&m.name, &m.position, &m.velocity, names)
}

/// The latest state seen on a joint-state topic, with its header stamp.
type Latest = Arc<Mutex<Option<(rosrust::Time, JointState)>>>;

enum Sender {
    Trajectory(rosrust::Publisher<TrajectoryMsg>),
    Baxter(rosrust::Publisher<JointCommand>),
}

/// A real (or ROS-simulated) arm behind ROS topics. Every trajectory passes
/// the [`SafetyCheck`] against the last joint state first.
pub struct RosArm {
    arm: Arm,
    check: SafetyCheck,
    sender: Sender,
    latest: Latest,
    _state: rosrust::Subscriber,
    /// Streaming rate of Baxter joint commands (Hz).
    baxter_rate_hz: f64,
}

impl std::fmt::Debug for RosArm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RosArm")
            .field("arm", &self.arm.name())
            .field("check", &self.check)
            .finish_non_exhaustive()
    }
}

impl RosArm {
    /// Connects to a robot of `kind` (call [`init`] first): publishes on its
    /// command topic, listens to its joint states, and waits up to
    /// `timeout` for the command topic's subscriber and a first state.
    pub fn connect(kind: RobotKind, timeout: StdDuration) -> Result<RosArm> {
        if !rosrust::is_initialized() {
            return Err(backend("ROS node not started (call robots::ros::init)"));
        }
        let arm = kind.arm();
        let names = arm.joint_names().to_vec();
        let latest: Latest = Arc::new(Mutex::new(None));
        let sink = latest.clone();
        let state = rosrust::subscribe(state_topic(kind), 10, move |m: JointStateMsg| {
            if let Some((positions, velocities)) = pick(&m, &names) {
                let js = JointState {
                    time: m.header.stamp.seconds(),
                    names: names.clone(),
                    positions,
                    velocities,
                    gripper: None,
                };
                if let Ok(mut l) = sink.lock() {
                    *l = Some((m.header.stamp, js));
                }
            }
        })
        .map_err(|e| backend(format!("cannot subscribe to {}: {e}", state_topic(kind))))?;
        let topic = command_topic(kind);
        let sender = match kind {
            RobotKind::Ur10 => Sender::Trajectory(
                rosrust::publish(topic, 10)
                    .map_err(|e| backend(format!("cannot publish {topic}: {e}")))?,
            ),
            _ => Sender::Baxter(
                rosrust::publish(topic, 100)
                    .map_err(|e| backend(format!("cannot publish {topic}: {e}")))?,
            ),
        };
        let r = RosArm {
            check: SafetyCheck::new(&arm),
            arm,
            sender,
            latest,
            _state: state,
            baxter_rate_hz: SimArm::BAXTER_RATE_HZ,
        };
        let deadline = Instant::now() + timeout;
        loop {
            let subscribed = match &r.sender {
                Sender::Trajectory(p) => p.subscriber_count() > 0,
                Sender::Baxter(p) => p.subscriber_count() > 0,
            };
            let has_state = r.latest.lock().map(|l| l.is_some()).unwrap_or(false);
            if subscribed && has_state {
                return Ok(r);
            }
            if Instant::now() > deadline {
                return Err(backend(format!(
                    "no robot at {}: {} within {:?}",
                    topic,
                    if subscribed {
                        "no joint state"
                    } else {
                        "no subscriber"
                    },
                    timeout
                )));
            }
            std::thread::sleep(StdDuration::from_millis(20));
        }
    }

    /// The same bridge with another safety check.
    pub fn with_check(mut self, check: SafetyCheck) -> RosArm {
        self.check = check;
        self
    }

    /// The same bridge streaming Baxter joint commands at `rate_hz`
    /// (default 100 Hz; the UR10 takes whole trajectories).
    pub fn with_rate(mut self, rate_hz: f64) -> Result<RosArm> {
        crate::robot::check_rate(rate_hz)?;
        self.baxter_rate_hz = rate_hz;
        Ok(self)
    }

    /// The arm model.
    pub fn arm(&self) -> &Arm {
        &self.arm
    }

    fn latest(&self) -> Result<(rosrust::Time, JointState)> {
        self.latest
            .lock()
            .map_err(|_| backend("joint state lock poisoned"))?
            .clone()
            .ok_or_else(|| {
                backend(format!(
                    "no joint state on {}",
                    self.arm.kind().map_or("the joint-state topic", state_topic)
                ))
            })
    }

    /// Records the joint states at `rate_hz` for `duration_s` seconds, in
    /// the recorder layout (poses by FK, ROS time from the messages).
    pub fn record(&mut self, rate_hz: f64, duration_s: f64) -> Result<Recording> {
        crate::robot::check_rate(rate_hz)?;
        if !(duration_s > 0.0 && rate_hz * duration_s <= 1e7) {
            return Err(Error::InvalidSetting {
                name: "rate",
                reason: format!(
                    "duration must be positive and rate x duration at most 1e7 samples, got {rate_hz} Hz, {duration_s} s"
                ),
            });
        }
        let n = (rate_hz * duration_s).round().max(1.0) as usize;
        let rate = rosrust::rate(rate_hz);
        let mut samples = Vec::with_capacity(n);
        let mut first: Option<i64> = None;
        for _ in 0..n {
            let (stamp, js) = self.latest()?;
            let ns = stamp.nanos();
            let t0 = *first.get_or_insert(ns);
            samples.push(Sample::joint_state(
                &self.arm,
                ns - t0,
                i64::from(stamp.sec),
                i64::from(stamp.nsec),
                js.positions,
            )?);
            rate.sleep();
        }
        Ok(Recording::of_joint_states(&self.arm, samples))
    }
}

impl Robot for RosArm {
    fn execute(&mut self, traj: &JointTrajectory) -> Result<()> {
        let (_, now) = self.latest()?;
        self.check.check(traj, Some(&now.positions))?;
        match &self.sender {
            Sender::Trajectory(p) => {
                let mut m = to_trajectory_msg(traj);
                m.joint_names = self.arm.joint_names().to_vec();
                p.send(m)
                    .map_err(|e| backend(format!("cannot send trajectory: {e}")))
            }
            Sender::Baxter(p) => {
                let r = traj.resample(self.baxter_rate_hz)?;
                let rate = rosrust::rate(self.baxter_rate_hz);
                for pt in &r.points {
                    p.send(JointCommand {
                        mode: JointCommand::POSITION_MODE,
                        command: pt.positions.clone(),
                        names: self.arm.joint_names().to_vec(),
                    })
                    .map_err(|e| backend(format!("cannot send joint command: {e}")))?;
                    rate.sleep();
                }
                Ok(())
            }
        }
    }

    fn joint_state(&mut self) -> Result<JointState> {
        Ok(self.latest()?.1)
    }

    fn stop(&mut self) -> Result<()> {
        match &self.sender {
            // An empty trajectory stops a joint_trajectory_controller.
            Sender::Trajectory(p) => p
                .send(TrajectoryMsg {
                    joint_names: self.arm.joint_names().to_vec(),
                    ..Default::default()
                })
                .map_err(|e| backend(format!("cannot send stop: {e}"))),
            Sender::Baxter(p) => {
                let (_, now) = self.latest()?;
                p.send(JointCommand {
                    mode: JointCommand::POSITION_MODE,
                    command: now.positions,
                    names: self.arm.joint_names().to_vec(),
                })
                .map_err(|e| backend(format!("cannot send stop: {e}")))
            }
        }
    }
}

/// A simulated robot node: listens where a robot of `kind` takes commands,
/// executes them on a [`SimArm`] (safety check included) and publishes its
/// joint states at a fixed rate. Keeps every command as received.
pub struct SimNode {
    sim: Arc<Mutex<SimArm>>,
    received: Arc<Mutex<Vec<JointTrajectory>>>,
    refused: Arc<Mutex<Vec<String>>>,
    _sub: rosrust::Subscriber,
    stop: Arc<std::sync::atomic::AtomicBool>,
    publisher: Option<std::thread::JoinHandle<()>>,
}

impl std::fmt::Debug for SimNode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimNode").finish_non_exhaustive()
    }
}

impl SimNode {
    /// Starts the node's topics (call [`init`] first); joint states at
    /// `state_rate_hz`.
    pub fn start(sim: SimArm, state_rate_hz: f64) -> Result<SimNode> {
        if !rosrust::is_initialized() {
            return Err(backend("ROS node not started (call robots::ros::init)"));
        }
        let Some(kind) = sim.arm().kind() else {
            return Err(Error::InvalidSetting {
                name: "arm",
                reason: format!(
                    "the ROS 1 simulated node serves the built-in arms, not {}",
                    sim.arm()
                ),
            });
        };
        let names = sim.arm().joint_names().to_vec();
        let sim = Arc::new(Mutex::new(sim));
        let received = Arc::new(Mutex::new(Vec::new()));
        let refused = Arc::new(Mutex::new(Vec::new()));
        let (s2, r2, f2) = (sim.clone(), received.clone(), refused.clone());
        let run = move |traj: JointTrajectory| {
            if let Ok(mut r) = r2.lock() {
                r.push(traj.clone());
            }
            if let Ok(mut s) = s2.lock() {
                if let Err(e) = s.execute(&traj) {
                    if let Ok(mut f) = f2.lock() {
                        f.push(e.to_string());
                    }
                }
            }
        };
        let topic = command_topic(kind);
        let sub = match kind {
            RobotKind::Ur10 => rosrust::subscribe(topic, 10, move |m: TrajectoryMsg| {
                if !m.points.is_empty() {
                    run(from_trajectory_msg(&m));
                }
            }),
            _ => {
                let sim = sim.clone();
                let names = names.clone();
                rosrust::subscribe(topic, 1000, move |m: JointCommand| {
                    if m.mode != JointCommand::POSITION_MODE || m.names != names {
                        return;
                    }
                    // One streamed position: a one-tick move from now.
                    let (now, dt) = match sim.lock() {
                        Ok(s) => (
                            s.executed().points.last().map(|p| p.positions.clone()),
                            1.0 / s.rate_hz(),
                        ),
                        Err(_) => return,
                    };
                    let Some(now) = now else { return };
                    run(JointTrajectory {
                        joint_names: names.clone(),
                        points: vec![
                            TrajPoint {
                                time: 0.0,
                                positions: now,
                                gripper: None,
                            },
                            TrajPoint {
                                time: dt,
                                positions: m.command,
                                gripper: None,
                            },
                        ],
                    });
                })
            }
        }
        .map_err(|e| backend(format!("cannot subscribe to {topic}: {e}")))?;
        let state_pub: rosrust::Publisher<JointStateMsg> = rosrust::publish(state_topic(kind), 10)
            .map_err(|e| backend(format!("cannot publish joint states: {e}")))?;
        let stop = Arc::new(std::sync::atomic::AtomicBool::new(false));
        let (s3, stop2) = (sim.clone(), stop.clone());
        let publisher = std::thread::spawn(move || {
            let rate = rosrust::rate(state_rate_hz);
            while rosrust::is_ok() && !stop2.load(std::sync::atomic::Ordering::Relaxed) {
                let js = match s3.lock() {
                    Ok(mut s) => s.joint_state().ok(),
                    Err(_) => None,
                };
                if let Some(js) = js {
                    let m = JointStateMsg {
                        name: js.names,
                        position: js.positions,
                        velocity: js.velocities,
                        ..Default::default()
                    };
                    let _ = state_pub.send(m);
                }
                rate.sleep();
            }
        });
        Ok(SimNode {
            sim,
            received,
            refused,
            _sub: sub,
            stop,
            publisher: Some(publisher),
        })
    }

    /// Every command received so far, as received.
    pub fn received(&self) -> Vec<JointTrajectory> {
        self.received.lock().map(|r| r.clone()).unwrap_or_default()
    }

    /// The safety refusals of received commands, as messages.
    pub fn refused(&self) -> Vec<String> {
        self.refused.lock().map(|r| r.clone()).unwrap_or_default()
    }

    /// The simulated arm.
    pub fn sim(&self) -> Arc<Mutex<SimArm>> {
        self.sim.clone()
    }
}

impl Drop for SimNode {
    fn drop(&mut self) {
        self.stop.store(true, std::sync::atomic::Ordering::Relaxed);
        if let Some(h) = self.publisher.take() {
            let _ = h.join();
        }
    }
}
