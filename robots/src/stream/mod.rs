//! Streaming: a robot driven one setpoint per control tick (read the
//! measured state, send the next setpoint), as ros2_control's
//! read/update/write cycle drives hardware, beside the whole-trajectory
//! [`crate::Robot`].
//!
//! - [`JointStream`]: the seam a backend implements (the simulated arm
//!   here, a ROS 2 controller in `ros2::Ros2Stream` with the feature
//!   `ros2`).
//! - [`StreamCheck`]: the safety check of every streamed setpoint (the
//!   [`crate::SafetyCheck`]'s limits over the last setpoints, and the
//!   distance from the measured state it was computed from).
//! - [`SimStream`]: a simulated arm with a first-order tracking lag, and
//!   the pushes ([`Push`]), holds ([`Hold`]) and sensor faults
//!   ([`SimFault`]) that tests and demos apply to it.

mod check;
mod events;
mod sim;

pub use check::StreamCheck;
pub use events::{Hold, Push, SimFault, PUSH_FRACTION};
pub use sim::SimStream;

use crate::error::Result;
use crate::robot::JointState;

/// One setpoint of a stream: where the joints should be at `time` and how
/// fast they should move there (the velocity feed-forward).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Setpoint {
    /// When the setpoint is to be reached (s, the stream's clock): the
    /// next control tick.
    pub time: f64,
    /// Joint positions (rad), in the stream's joint order.
    pub positions: Vec<f64>,
    /// Joint velocities at `time` (rad/s), the feed-forward.
    pub velocities: Vec<f64>,
}

/// A robot driven one setpoint per control tick: each tick reads the
/// newest measured joint state, then sends one setpoint to be reached at
/// the next tick.
///
/// Implementations pass every value through as measured (NaN included):
/// judging a state (missing, not finite, a jump) is the caller's job, as
/// is running the [`StreamCheck`] before [`JointStream::write`].
pub trait JointStream: Send {
    /// The joint names, in the order of every state and setpoint.
    fn joint_names(&self) -> &[String];

    /// The newest measured state at controller time `time` (s): `None`
    /// when no state has arrived since the last read. A simulated arm
    /// moves up to `time` first; a real one gives the state's own time of
    /// measurement on that clock (at most `time`), which the executor's
    /// state-jump check judges changes over.
    fn read(&mut self, time: f64) -> Result<Option<JointState>>;

    /// Sends one setpoint (to be reached at `setpoint.time`).
    fn write(&mut self, setpoint: &Setpoint) -> Result<()>;

    /// Stops the motion now: the backend's stop, holding the position.
    fn stop(&mut self) -> Result<()>;
}

/// A stream behind a box or a mutable reference is a stream: each method
/// forwards to the stream inside.
macro_rules! forward_joint_stream {
    ($($outer:ty),*) => {$(
        impl<S: JointStream + ?Sized> JointStream for $outer {
            fn joint_names(&self) -> &[String] {
                (**self).joint_names()
            }
            fn read(&mut self, time: f64) -> Result<Option<JointState>> {
                (**self).read(time)
            }
            fn write(&mut self, setpoint: &Setpoint) -> Result<()> {
                (**self).write(setpoint)
            }
            fn stop(&mut self) -> Result<()> {
                (**self).stop()
            }
        }
    )*};
}

forward_joint_stream!(Box<S>, &mut S);
