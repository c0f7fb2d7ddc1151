//! # robots
//!
//! Run what the CNMP toolkit synthesises on a real arm, safely, and turn
//! recordings into training data.
//!
//! - [`Arm`]: kinematic models of the UR10 (CB3) and both Baxter arms, with
//!   forward kinematics ([`Arm::fk`]), damped-least-squares inverse
//!   kinematics within the joint limits ([`Arm::ik`], [`Arm::ik_path`]
//!   seeded from the previous solution; in closed form for a chain with
//!   the geometry of a Universal Robots arm, [`Arm::has_closed_form_ik`])
//!   and the manufacturers' joint limits ([`JointLimit`]).
//! - [`SafetyCheck`]: the check every motion passes first: joint limits,
//!   velocity, acceleration, the largest per-step change, NaN, time order
//!   and the distance of the first point from the current state. A refusal
//!   ([`Error::Unsafe`]) names the first offending point and joint.
//! - [`Robot`]: anything that executes a timed [`JointTrajectory`]. The
//!   [`SimArm`] integrates commands at the controller rate, enforces its
//!   limits and records what it executed; [`Limited`] wraps any robot with
//!   tighter limits.
//! - [`JointStream`]: a robot driven one setpoint per control tick (read
//!   the measured state, send the next [`Setpoint`]), for closed-loop
//!   execution; [`StreamCheck`] checks every setpoint (the safety check's
//!   limits over the last setpoints and the distance from the measured
//!   state); [`SimStream`] is a simulated arm with a first-order tracking
//!   lag that tests push ([`Push`]), hold ([`Hold`]) and break
//!   ([`SimFault`]).
//! - [`Recording`]: the recorder CSV layout of the UR10 and Baxter
//!   (`Time`, `ROS secs`, `ROS nsecs`, `________p_x________` ...,
//!   `gripper_position`, `gripper_force`, joints by name), read, written,
//!   turned into rows of named columns ([`Recording::table`]) and built
//!   from named rows in joint or Cartesian space ([`Recording::from_phases`],
//!   [`Recording::from_named_rows`]); a recording read from a file keeps
//!   each row's line in it ([`Recording::line`]). The file rules (lines
//!   counted as in the file, every cell a finite number, one atomic writer) are those of
//!   the `csv-table` crate, which `cnmp-train` reads recordings with too:
//!   `Dataset::from_dir` on a folder of recordings gives training demos.
//!
//! - [`bridge::Bridge`]: a [`Robot`] over any [`bridge::Transport`]: it
//!   checks every joint state it receives (NaN, missing joints, arrays of the
//!   wrong length are refused), runs the [`SafetyCheck`] from the arm's
//!   current state before every motion, sends through the transport and
//!   records. Both ROS bridges are this bridge over their transport.
//!
//! With the cargo feature `ros1`, the module `ros1` bridges to ROS 1 through
//! rosrust: `ros1::Ros1Arm` publishes where a UR10
//! (`/scaled_pos_joint_traj_controller/command`) or a Baxter
//! (`/robot/limb/<side>/joint_command`) listens, reads their joint states
//! and records them; `ros1::SimNode` is a simulated robot at the other end.
//! It builds against the message files of Debian's `ros-*-msgs` packages
//! (`ROSRUST_MSG_PATH`, set by the build script to this crate's `msg/` and
//! `/usr/share`); `robots/ci/ros1-test.sh` installs them, starts a master
//! and runs its tests.
//!
//! With the cargo feature `ros2`, the module `ros2` is a ROS 2 node in pure
//! Rust (ros2-client on RustDDS, no ROS 2 install): `ros2::Ros2Arm`
//! publishes a `trajectory_msgs/JointTrajectory` or sends a
//! `control_msgs/action/FollowJointTrajectory` goal (the UR ROS 2 driver's
//! `/scaled_joint_trajectory_controller/...`), reads `sensor_msgs/JointState`
//! before moving and records it; `robots/ci/ros2-test.sh` tests it against
//! Cyclone DDS in a private network namespace. Both are made the same way:
//! `Ros1Arm::new(arm, Ros1Settings)`, `Ros2Arm::new(arm, Ros2Settings)`.
//! `ros2::Ros2Stream` is the [`JointStream`] of a ROS 2 arm for closed-loop
//! execution: joint states read as they come, one setpoint per tick as a
//! `std_msgs/Float64MultiArray` (a forward position controller) or a
//! one-point `trajectory_msgs/JointTrajectory` (a trajectory controller).
//!
//! Kinematics are a small module of this crate (3x3 rotations, rigid
//! transforms, a 6x6 Cholesky solve) rather than a dependency: two fixed
//! chains need neither URDF parsing nor a general linear-algebra library.
//!
//! ```
//! use robots::{Arm, IkConfig, JointTrajectory, Robot, SafetyCheck, SimArm};
//!
//! let arm = Arm::ur10();
//! // FK of the upright home pose, then IK back from a nearby seed.
//! let pose = arm.fk(arm.home())?;
//! assert!((pose.position[2] - 1.4273).abs() < 1e-9);
//! let seed: Vec<f64> = arm.home().iter().map(|q| q + 0.05).collect();
//! let q = arm.ik(&pose, &seed, &IkConfig::default())?;
//! assert!(arm.fk(&q)?.position_distance(&pose) < 1e-6);
//!
//! // A slow move of the first joint, checked and played on the simulator.
//! let times: Vec<f64> = (0..=20).map(|i| i as f64 * 0.1).collect();
//! let rows = times
//!     .iter()
//!     .map(|t| {
//!         let mut q = arm.home().to_vec();
//!         q[0] = 0.2 * t;
//!         q
//!     })
//!     .collect();
//! let traj = JointTrajectory::new(arm.joint_names().to_vec(), &times, rows)?;
//! SafetyCheck::new(&arm).check(&traj, Some(arm.home()))?;
//! let mut sim = SimArm::new(arm, 125.0)?;
//! sim.execute(&traj)?;
//! assert!((sim.joint_state()?.positions[0] - 0.4).abs() < 1e-9);
//! # Ok::<(), robots::Error>(())
//! ```
//!
//! Run `cargo run -p robots --example sim_play` for a tour: FK, IK of a
//! Cartesian line, the safety check refusing a jump, and a simulated play
//! written in the recorder layout.

mod arm;
pub mod bridge;
mod builtin;
mod closed_form;
mod error;
mod ik;
mod kind;
mod kinematics;
mod recorder;
mod robot;
#[cfg(feature = "ros1")]
pub mod ros1;
#[cfg(feature = "ros2")]
pub mod ros2;
mod safety;
mod stream;
mod trajectory;
mod urdf;

pub use arm::{Arm, JointLimit, LimitNote, Pose};
pub use builtin::{BAXTER_JOINTS, UR10_JOINTS};
pub use error::{Error, Fault, Result};
pub use ik::IkConfig;
pub use kind::{RobotKind, Side};
pub use recorder::{
    check_duration, ArmColumns, ArmSample, Recording, Sample, Table, GRIPPER_FORCE_COLUMN,
    GRIPPER_POSITION_COLUMN, MAX_RECORDING_SECONDS, POSE_COLUMNS, ROS_NSECS_COLUMN,
    ROS_SECS_COLUMN, TIME_COLUMN,
};
pub use robot::{check_rate, JointState, Limited, Robot, SimArm, MAX_RATE_HZ};
pub use safety::SafetyCheck;
pub use stream::{
    Hold, JointStream, Push, Setpoint, SimFault, SimStream, StreamCheck, PUSH_FRACTION,
};
pub use trajectory::{JointTrajectory, TrajPoint, MAX_TICKS};
pub use urdf::{JointType, MAX_URDF_BYTES};
