//! One robot bridge over any transport: read the arm's state, run the
//! safety check, send, record.
//!
//! A [`Bridge`] is a [`Robot`] made of an [`Arm`], its [`SafetyCheck`], a
//! [`StateFeed`] of joint states and a [`Transport`] that delivers
//! trajectories. The ROS 1 and ROS 2 backends (features `ros1`, `ros2`) are
//! transports and nothing more: each subscribes to its joint-state topic and
//! pushes every message into the feed ([`StateFeed::push`]), and sends what
//! the bridge gives it. Everything else is here, once, for both:
//!
//! - every joint state is checked as it arrives: a message whose arrays do
//!   not match its names, that names one of the arm's joints twice, lacks
//!   some of them, or holds a NaN or infinite position or velocity for one
//!   is refused; one with none of the arm's joints (another publisher on
//!   the same topic) is ignored;
//! - before every motion the bridge takes the arm's current state: the
//!   latest message with the arm's joints, once [`STATE_SETTLE`] has passed
//!   since the first (a publisher's replayed history has gone by then); if
//!   that message was refused, the motion is refused with its reason, and
//!   an accepted state must be at most the state timeout old (the bridge
//!   waits up to that long for one). It runs the [`SafetyCheck`] from that
//!   state, and only then hands the trajectory, with the arm's joint names,
//!   to the transport; a refusal sends nothing;
//! - [`Bridge::record`] keeps every state accepted for a duration (or one
//!   per tick of a given rate) in the recorder layout, and fails on a
//!   refused message rather than leave a hole.
//!
//! A transport of one's own (a vendor SDK, a fieldbus) gets all of this by
//! implementing [`Transport`]'s two methods.
//!
//! ```
//! use std::time::Duration;
//! use robots::bridge::{Bridge, StateFeed, StateMsg, Transport};
//! use robots::{Arm, JointTrajectory, Robot};
//!
//! /// Keeps what it is sent.
//! struct Keep(Vec<JointTrajectory>);
//! impl Transport for Keep {
//!     fn send(&mut self, traj: &JointTrajectory) -> robots::Result<()> {
//!         self.0.push(traj.clone());
//!         Ok(())
//!     }
//!     fn stop(&mut self, _now: Option<&[f64]>) -> robots::Result<()> {
//!         Ok(())
//!     }
//! }
//!
//! let arm = Arm::ur10();
//! let feed = StateFeed::new(&arm, "/joint_states");
//! let mut bridge = Bridge::from_parts(arm.clone(), feed.clone(), Duration::from_secs(1), Keep(vec![]));
//! // What a subscriber does with each message:
//! let names = arm.joint_names().to_vec();
//! let mut bad = arm.home().to_vec();
//! bad[2] = f64::NAN;
//! feed.push(StateMsg { stamp_ns: 0, names: &names, positions: &bad, velocities: &[] });
//! let hold = JointTrajectory::new(names.clone(), &[0.0, 1.0], vec![arm.home().to_vec(); 2])?;
//! let e = bridge.execute(&hold).unwrap_err();
//! assert!(e.to_string().contains("position of `elbow_joint` is NaN"), "{e}");
//! assert!(bridge.transport().0.is_empty());
//! feed.push(StateMsg { stamp_ns: 0, names: &names, positions: arm.home(), velocities: &[] });
//! bridge.execute(&hold)?;
//! assert_eq!(bridge.transport().0.len(), 1);
//! # Ok::<(), robots::Error>(())
//! ```

use std::time::Duration;

use crate::arm::Arm;
use crate::error::{Error, Result};
use crate::recorder::{Recording, Sample};
use crate::robot::{JointState, Robot};
use crate::safety::SafetyCheck;
use crate::trajectory::JointTrajectory;

mod state;

use state::arm_name;
#[cfg(any(feature = "ros1", feature = "ros2"))]
pub(crate) use state::backend;
pub use state::{StateFeed, StateMsg, STATE_SETTLE};

/// How trajectories reach a robot: what each backend of a [`Bridge`]
/// implements.
pub trait Transport: Send {
    /// Delivers `traj`, which passed the safety check and carries the
    /// arm's joint names (times from its first point); returns when it was
    /// delivered (a topic) or done (an action). Waits for a peer first, up
    /// to the transport's own timeout.
    fn send(&mut self, traj: &JointTrajectory) -> Result<()>;

    /// Stops any motion, holding the current position; `now` is the arm's
    /// latest accepted state, when there is one.
    fn stop(&mut self, now: Option<&[f64]>) -> Result<()>;

    /// Where the transport is, ending the bridge's messages about missing
    /// states ("domain 3"); empty by default.
    fn context(&self) -> String {
        String::new()
    }
}

/// A [`Robot`] over a [`Transport`]: every trajectory passes the
/// [`SafetyCheck`] against a joint state read just before, and nothing is
/// sent when it fails. See the [module docs](self).
pub struct Bridge<T> {
    arm: Arm,
    check: SafetyCheck,
    state: StateFeed,
    state_timeout: Duration,
    transport: T,
}

impl<T> std::fmt::Debug for Bridge<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Bridge")
            .field("arm", &arm_name(&self.arm))
            .field("state_topic", &self.state.topic())
            .field("check", &self.check)
            .finish_non_exhaustive()
    }
}

impl<T: Transport> Bridge<T> {
    /// A bridge for `arm` reading `state` (which the transport feeds),
    /// waiting up to `state_timeout` for a state and taking none older,
    /// sending through `transport`, with the arm's own [`SafetyCheck`].
    pub fn from_parts(
        arm: Arm,
        state: StateFeed,
        state_timeout: Duration,
        transport: T,
    ) -> Bridge<T> {
        Bridge {
            check: SafetyCheck::new(&arm),
            arm,
            state,
            state_timeout,
            transport,
        }
    }

    /// The same bridge with another safety check (one for this arm's
    /// joints).
    pub fn with_check(mut self, check: SafetyCheck) -> Result<Bridge<T>> {
        self.check = check.for_arm(&self.arm)?;
        Ok(self)
    }

    /// The arm model.
    pub fn arm(&self) -> &Arm {
        &self.arm
    }

    /// The safety check in force.
    pub fn check(&self) -> &SafetyCheck {
        &self.check
    }

    /// The joint-state feed.
    pub fn state_feed(&self) -> &StateFeed {
        &self.state
    }

    /// The transport.
    pub fn transport(&self) -> &T {
        &self.transport
    }

    /// The transport, to change.
    pub fn transport_mut(&mut self) -> &mut T {
        &mut self.transport
    }

    /// Records every joint state accepted for `duration` from the first
    /// one (waiting up to the state timeout for it) or, with `max_rate`,
    /// one per tick of a grid of that rate from the first state's stamp
    /// (the state nearest each tick, within half a period), in the
    /// recorder layout: `Time` in ms from the first
    /// state, `ROS secs` / `ROS nsecs` from the header stamps (the time of
    /// reception where a publisher leaves them zero), poses by FK, the
    /// arm's joints. The first rows may be states the publisher still held
    /// when the bridge joined (at most its history depth), with their own
    /// stamps. A message refused while recording ends it with an error.
    pub fn record(&mut self, duration: Duration, max_rate: Option<f64>) -> Result<Recording> {
        if duration.is_zero() {
            return Err(Error::InvalidSetting {
                name: "duration",
                reason: "must be positive".into(),
            });
        }
        if let Some(rate) = max_rate {
            crate::robot::check_rate(rate)?;
            if rate * duration.as_secs_f64() > 1e7 {
                return Err(Error::InvalidSetting {
                    name: "rate",
                    reason: format!(
                        "rate x duration must be at most 1e7 samples, got {rate} Hz, {} s",
                        duration.as_secs_f64()
                    ),
                });
            }
        }
        let got = self.state.record(
            duration,
            max_rate,
            self.state_timeout,
            &self.transport.context(),
        )?;
        let t0 = got.first().map_or(0, |r| r.stamp_ns);
        let samples = got
            .into_iter()
            .map(|r| {
                Sample::joint_state(
                    &self.arm,
                    r.stamp_ns - t0,
                    r.stamp_ns.div_euclid(1_000_000_000),
                    r.stamp_ns.rem_euclid(1_000_000_000),
                    r.positions,
                )
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Recording::of_joint_states(&self.arm, samples))
    }
}

impl<T: Transport> Robot for Bridge<T> {
    fn execute(&mut self, traj: &JointTrajectory) -> Result<()> {
        let now = self
            .state
            .current(self.state_timeout, &self.transport.context())?;
        self.check.check(traj, Some(&now.positions))?;
        if traj.joint_names == self.arm.joint_names() {
            self.transport.send(traj)
        } else {
            let mut named = traj.clone();
            named.joint_names = self.arm.joint_names().to_vec();
            self.transport.send(&named)
        }
    }

    fn joint_state(&mut self) -> Result<JointState> {
        let r = self
            .state
            .current(self.state_timeout, &self.transport.context())?;
        Ok(JointState {
            time: r.stamp_ns as f64 / 1e9,
            names: self.arm.joint_names().to_vec(),
            positions: r.positions,
            velocities: r.velocities,
            gripper: None,
        })
    }

    fn stop(&mut self) -> Result<()> {
        let now = self.state.latest_positions();
        self.transport.stop(now.as_deref())
    }
}
