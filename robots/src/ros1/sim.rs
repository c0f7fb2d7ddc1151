//! A simulated robot at the other end of the ROS 1 bridge.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use super::convert::from_trajectory_msg;
use super::msg::baxter_core_msgs::JointCommand;
use super::msg::sensor_msgs::JointState as JointStateMsg;
use super::msg::trajectory_msgs::JointTrajectory as TrajectoryMsg;
use super::settings::{Ros1Settings, Ros1Target};
use crate::bridge::backend;
use crate::error::Result;
use crate::robot::{Robot, SimArm};
use crate::trajectory::{JointTrajectory, TrajPoint};

/// A simulated robot node: listens where `settings` send commands,
/// executes them on a [`SimArm`] (safety check included) and publishes its
/// joint states on `settings.state_topic` at a fixed rate. Keeps every
/// command as received.
pub struct SimNode {
    sim: Arc<Mutex<SimArm>>,
    received: Arc<Mutex<Vec<JointTrajectory>>>,
    refused: Arc<Mutex<Vec<String>>>,
    _sub: Option<rosrust::Subscriber>,
    stop: Arc<AtomicBool>,
    publisher: Option<std::thread::JoinHandle<()>>,
}

impl std::fmt::Debug for SimNode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimNode").finish_non_exhaustive()
    }
}

impl SimNode {
    /// Starts the node's topics (call [`super::init`] first); joint states
    /// at `state_rate_hz`.
    pub fn start(sim: SimArm, settings: &Ros1Settings, state_rate_hz: f64) -> Result<SimNode> {
        if !rosrust::is_initialized() {
            return Err(backend("ROS node not started (call robots::ros1::init)"));
        }
        crate::robot::check_rate(state_rate_hz)?;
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
        let sub = match &settings.target {
            None => None,
            Some(Ros1Target::Trajectory(topic)) => Some(
                rosrust::subscribe(topic, 10, move |m: TrajectoryMsg| {
                    if !m.points.is_empty() {
                        run(from_trajectory_msg(&m));
                    }
                })
                .map_err(|e| backend(format!("cannot subscribe to {topic}: {e}")))?,
            ),
            Some(Ros1Target::JointCommand { topic, .. }) => {
                let sim = sim.clone();
                let names = names.clone();
                Some(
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
                    .map_err(|e| backend(format!("cannot subscribe to {topic}: {e}")))?,
                )
            }
        };
        let state_pub: rosrust::Publisher<JointStateMsg> =
            rosrust::publish(&settings.state_topic, 10)
                .map_err(|e| backend(format!("cannot publish joint states: {e}")))?;
        let stop = Arc::new(AtomicBool::new(false));
        let (s3, stop2) = (sim.clone(), stop.clone());
        let publisher = std::thread::spawn(move || {
            let rate = rosrust::rate(state_rate_hz);
            while rosrust::is_ok() && !stop2.load(Ordering::Relaxed) {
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
        self.stop.store(true, Ordering::Relaxed);
        if let Some(h) = self.publisher.take() {
            let _ = h.join();
        }
    }
}
