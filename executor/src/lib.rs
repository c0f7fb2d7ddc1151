//! # executor
//!
//! Closed-loop execution of CNMP skills: the model is re-conditioned on
//! what the arm actually does at every control tick, so that a pushed,
//! held or slowed arm gets a motion that starts from where it is and
//! still reaches the goal (Seker et al.: a CNMP conditions the whole rest
//! of a motion on any observation, at any phase).
//!
//! - [`Executor`]: one run, tick by tick ([`Executor::start`],
//!   [`Executor::step`]): the measured state observed at the current phase
//!   (replacing the previous online observation; start, goal and
//!   via-points stay), the next setpoint and its velocity feed-forward
//!   predicted, limited to the joints' velocity and acceleration limits
//!   and checked by [`robots::StreamCheck`]; phase stopping
//!   ([`PhaseStop`]) and a speed factor the caller may change at any tick;
//!   faults ([`Fault`]: missing, non-finite or jumping states, refused
//!   setpoints, late ticks) that end the run naming tick, joint and reason;
//!   the log of what was commanded and measured ([`ExecLog`], a CSV).
//! - [`run`]: the control loop over a [`robots::JointStream`] (the
//!   simulated arm [`robots::SimStream`], a ROS 2 controller) on a
//!   [`Clock`] ([`WallClock`] for real time, [`SimClock`] for simulation),
//!   which stops the stream on a fault.
//! - [`ExecConfig`] -> [`ExecSettings`]: the settings, checked once;
//!   [`Conditions`]: task parameters, goal and via-points.
//!
//! It needs only [`cnmp_core::Predictor`] of the model and the arm's joint
//! names and limits (a [`robots::SafetyCheck`]).
//!
//! ```
//! use cnmp_core::{Cnmp, CnmpConfig};
//! use executor::{Conditions, ExecConfig, Executor};
//! use robots::{Arm, SafetyCheck};
//!
//! let arm = Arm::ur10();
//! let model = Cnmp::new(CnmpConfig { d_tp: 0, d_y: 6, ..Default::default() }, 1)?;
//! let settings = ExecConfig { duration: 1.0, ..ExecConfig::default() }.check()?;
//! let mut exec = Executor::new(&model, SafetyCheck::new(&arm), Conditions::default(), settings)?;
//! // The caller's own loop: start at the measured state, then one step per tick.
//! let mut q = arm.home().to_vec();
//! let mut t = 0.0;
//! let mut setpoint = exec.start(t, &q)?.clone();
//! while !exec.is_done() {
//!     q = setpoint.positions.clone(); // an ideal arm reaches each setpoint
//!     t = setpoint.time;
//!     setpoint = exec.step(t, Some(&q))?.clone();
//! }
//! assert_eq!(exec.phase(), 1.0);
//! # Ok::<(), executor::Error>(())
//! ```
//!
//! Example: `cargo run --release -p executor --example pushed` (a pushed
//! run on the simulated UR10, closed loop beside open loop).

mod bend;
mod conditions;
mod config;
mod error;
mod executor;
mod limiter;
mod log;
mod run;

pub use conditions::Conditions;
pub use config::{
    check_speed, ExecConfig, ExecSettings, PhaseStop, LATE_MARGIN, MAX_RUN_TICKS, MAX_SPEED,
};
pub use error::{Error, Fault, FaultReason, Result};
pub use executor::{Executor, NOMINAL_GRID};
pub use log::ExecLog;
pub use run::{run, Clock, SimClock, WallClock};
