//! The `Robot` trait, a simulated arm and a wrapper enforcing limits.

use crate::arm::Arm;
use crate::error::{Error, Result};
use crate::recorder::Recording;
use crate::safety::SafetyCheck;
use crate::trajectory::{JointTrajectory, TrajPoint};

/// The state of an arm's joints at one time.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct JointState {
    /// Time of the reading (s; the backend's clock).
    pub time: f64,
    /// Joint names, in the order of the values.
    pub names: Vec<String>,
    /// Joint positions (rad).
    pub positions: Vec<f64>,
    /// Joint velocities (rad/s), when the backend reports them.
    pub velocities: Vec<f64>,
    /// Gripper position, when the backend has a gripper.
    pub gripper: Option<f64>,
}

/// Anything that executes a timed joint trajectory: the simulated arm, a
/// ROS bridge, or a wrapper around either.
///
/// Implementations run the [`SafetyCheck`] before moving (always on); a
/// refused trajectory is an [`Error::Unsafe`] and the arm does not move.
pub trait Robot: Send {
    /// Executes `traj` (times relative to its first point, joints in the
    /// arm's order; the gripper follows the points' gripper commands).
    /// Returns when the motion is done (or was handed to the controller).
    fn execute(&mut self, traj: &JointTrajectory) -> Result<()>;

    /// The current joint state.
    fn joint_state(&mut self) -> Result<JointState>;

    /// Stops any motion now, holding the current position.
    fn stop(&mut self) -> Result<()>;

    /// Runs [`SafetyCheck::approach`] from the current state, then executes:
    /// brings the arm slowly to the first point (at `fraction` of its limits)
    /// instead of refusing a far first point.
    fn execute_from_here(
        &mut self,
        check: &SafetyCheck,
        traj: &JointTrajectory,
        fraction: f64,
    ) -> Result<()> {
        let now = self.joint_state()?;
        let full = check.approach(&now.positions, traj, fraction)?;
        self.execute(&full)
    }
}

impl<R: Robot + ?Sized> Robot for Box<R> {
    fn execute(&mut self, traj: &JointTrajectory) -> Result<()> {
        (**self).execute(traj)
    }
    fn joint_state(&mut self) -> Result<JointState> {
        (**self).joint_state()
    }
    fn stop(&mut self) -> Result<()> {
        (**self).stop()
    }
}

/// A simulated arm: integrates commanded positions at the controller rate,
/// enforcing position, velocity and acceleration limits, and records every
/// controller tick it executed.
#[derive(Clone, Debug)]
pub struct SimArm {
    arm: Arm,
    check: SafetyCheck,
    rate_hz: f64,
    time: f64,
    q: Vec<f64>,
    v: Vec<f64>,
    gripper: Option<f64>,
    executed: JointTrajectory,
    commands: Vec<JointTrajectory>,
}

impl SimArm {
    /// UR10's controller rate (Hz).
    pub const UR10_RATE_HZ: f64 = 125.0;
    /// Baxter's joint command rate (Hz).
    pub const BAXTER_RATE_HZ: f64 = 100.0;

    /// A simulated `arm` at its home pose, at rest, with the controller
    /// running at `rate_hz`.
    pub fn new(arm: Arm, rate_hz: f64) -> Result<SimArm> {
        check_rate(rate_hz)?;
        let check = SafetyCheck::new(&arm);
        let q = arm.home().to_vec();
        let n = arm.dof();
        let executed = JointTrajectory {
            joint_names: arm.joint_names().to_vec(),
            points: vec![TrajPoint {
                time: 0.0,
                positions: q.clone(),
                gripper: None,
            }],
        };
        Ok(SimArm {
            arm,
            check,
            rate_hz,
            time: 0.0,
            q,
            v: vec![0.0; n],
            gripper: None,
            executed,
            commands: Vec::new(),
        })
    }

    /// The controller rate of an arm of a URDF file (Hz), when none is given.
    pub const DEFAULT_RATE_HZ: f64 = 100.0;

    /// The usual controller rate of `arm` (Hz): UR10 125, Baxter 100, an
    /// arm of a URDF file [`SimArm::DEFAULT_RATE_HZ`].
    pub fn rate_of(arm: &Arm) -> f64 {
        match arm.kind() {
            Some(crate::RobotKind::Ur10) => Self::UR10_RATE_HZ,
            Some(_) => Self::BAXTER_RATE_HZ,
            None => Self::DEFAULT_RATE_HZ,
        }
    }

    /// A simulated arm of `kind` at its controller's usual rate.
    pub fn of_kind(kind: crate::RobotKind) -> SimArm {
        let arm = kind.arm();
        let rate = Self::rate_of(&arm);
        // The rate is a positive constant, so this cannot fail.
        match SimArm::new(arm, rate) {
            Ok(s) => s,
            Err(_) => unreachable!("constant controller rates are valid"),
        }
    }

    /// The same simulator with another safety check (for instance one with
    /// tighter limits or another start distance).
    pub fn with_check(mut self, check: SafetyCheck) -> Result<SimArm> {
        self.check = check.for_arm(&self.arm)?;
        Ok(self)
    }

    /// Puts the arm at `q` at rest (as if it had been moved there by hand);
    /// the positions must be within limits.
    pub fn set_positions(&mut self, q: &[f64]) -> Result<()> {
        self.arm.check_len(q, "joint positions")?;
        if !self.arm.within_limits(q) {
            return Err(Error::InvalidSetting {
                name: "positions",
                reason: "outside the joint limits".into(),
            });
        }
        self.q = q.to_vec();
        self.v.iter_mut().for_each(|v| *v = 0.0);
        self.record();
        Ok(())
    }

    /// The arm model.
    pub fn arm(&self) -> &Arm {
        &self.arm
    }

    /// The safety check in force.
    pub fn check(&self) -> &SafetyCheck {
        &self.check
    }

    /// Controller rate (Hz).
    pub fn rate_hz(&self) -> f64 {
        self.rate_hz
    }

    /// Every controller tick executed so far (absolute simulator time, from 0).
    pub fn executed(&self) -> &JointTrajectory {
        &self.executed
    }

    /// The trajectories accepted by [`Robot::execute`], as they were sent.
    pub fn commands(&self) -> &[JointTrajectory] {
        &self.commands
    }

    /// What was executed, in the recorder layout (pose columns from FK).
    pub fn recording(&self) -> Result<Recording> {
        Recording::from_trajectory(&self.arm, &self.executed)
    }

    /// Records the state at the current time: a state at the time of the
    /// last one recorded (the arm put somewhere before it moved) replaces
    /// it, so the recording's times always increase.
    fn record(&mut self) {
        if let Some(last) = self.executed.points.last_mut() {
            if last.time >= self.time {
                last.positions.clone_from(&self.q);
                last.gripper = self.gripper;
                return;
            }
        }
        self.executed.points.push(TrajPoint {
            time: self.time,
            positions: self.q.clone(),
            gripper: self.gripper,
        });
    }

    /// One controller tick towards `target`.
    fn tick(&mut self, target: &[f64], dt: f64) {
        for (j, l) in self.arm.limits().iter().enumerate() {
            let want = (target[j] - self.q[j]) / dt;
            let dv = (want - self.v[j]).clamp(-l.acceleration * dt, l.acceleration * dt);
            let v = (self.v[j] + dv).clamp(-l.velocity, l.velocity);
            let q = l.clamp(self.q[j] + v * dt);
            self.v[j] = (q - self.q[j]) / dt;
            self.q[j] = q;
        }
        self.time += dt;
    }
}

impl Robot for SimArm {
    fn execute(&mut self, traj: &JointTrajectory) -> Result<()> {
        self.check.check(traj, Some(&self.q))?;
        let resampled = traj.resample(self.rate_hz)?;
        self.commands.push(traj.clone());
        let mut prev_t = resampled.points[0].time;
        for p in &resampled.points[1..] {
            let dt = p.time - prev_t;
            prev_t = p.time;
            if p.gripper.is_some() {
                self.gripper = p.gripper;
            }
            self.tick(&p.positions, dt);
            self.record();
        }
        Ok(())
    }

    fn joint_state(&mut self) -> Result<JointState> {
        Ok(JointState {
            time: self.time,
            names: self.arm.joint_names().to_vec(),
            positions: self.q.clone(),
            velocities: self.v.clone(),
            gripper: self.gripper,
        })
    }

    fn stop(&mut self) -> Result<()> {
        self.v.iter_mut().for_each(|v| *v = 0.0);
        Ok(())
    }
}

/// A wrapper that runs its own [`SafetyCheck`] (for instance with limits
/// scaled down from the manufacturer's) before handing a trajectory to the
/// robot it wraps.
#[derive(Debug)]
pub struct Limited<R> {
    inner: R,
    check: SafetyCheck,
}

impl<R: Robot> Limited<R> {
    /// Wraps `inner` with `check`.
    pub fn new(inner: R, check: SafetyCheck) -> Limited<R> {
        Limited { inner, check }
    }

    /// Wraps `inner` with the limits of `arm` with velocity and acceleration
    /// scaled by `factor` in (0, 1].
    pub fn scaled(inner: R, arm: &Arm, factor: f64) -> Result<Limited<R>> {
        if !(factor > 0.0 && factor <= 1.0) {
            return Err(Error::InvalidSetting {
                name: "factor",
                reason: format!("must be in (0, 1], got {factor}"),
            });
        }
        let limits = arm.limits().iter().map(|l| l.scaled(factor)).collect();
        Ok(Limited::new(
            inner,
            SafetyCheck::new(arm).with_limits(limits)?,
        ))
    }

    /// The wrapped robot.
    pub fn inner(&self) -> &R {
        &self.inner
    }

    /// The wrapped robot, mutably.
    pub fn inner_mut(&mut self) -> &mut R {
        &mut self.inner
    }

    /// Unwraps.
    pub fn into_inner(self) -> R {
        self.inner
    }
}

impl<R: Robot> Robot for Limited<R> {
    fn execute(&mut self, traj: &JointTrajectory) -> Result<()> {
        let now = self.inner.joint_state()?;
        self.check.check(traj, Some(&now.positions))?;
        self.inner.execute(traj)
    }

    fn joint_state(&mut self) -> Result<JointState> {
        self.inner.joint_state()
    }

    fn stop(&mut self) -> Result<()> {
        self.inner.stop()
    }
}

/// The fastest controller or recording rate accepted (Hz): ten times the
/// fastest arm controllers (1 kHz); a rate sets how many points are held.
pub const MAX_RATE_HZ: f64 = 10_000.0;

/// Checks a controller or recording rate: in (0, [`MAX_RATE_HZ`]] Hz.
pub fn check_rate(rate_hz: f64) -> Result<()> {
    if rate_hz > 0.0 && rate_hz <= MAX_RATE_HZ {
        Ok(())
    } else {
        Err(Error::InvalidSetting {
            name: "rate",
            reason: format!(
                "{rate_hz} Hz is outside (0, {MAX_RATE_HZ}] Hz (each tick is a point held in memory)"
            ),
        })
    }
}
