//! The safety check every motion passes before it reaches an arm, and the
//! slow approach to a trajectory's first point.

use crate::arm::{Arm, JointLimit};
use crate::error::{Error, Fault, Result};
use crate::trajectory::{JointTrajectory, TrajPoint};
use cnmp_core::short_number;

/// Relative slack on velocity and acceleration limits, so that a trajectory
/// planned exactly at a limit is not refused for rounding.
const SLACK: f64 = 1e-9;

/// The always-on safety check: joint position, velocity and acceleration
/// limits, the largest per-step change, NaN, time order and the distance of
/// the first point from the arm's current state.
///
/// Velocities are finite differences between consecutive points,
/// accelerations second differences over three points (reported at the
/// last of the three). The first fault found, scanning points in order, is
/// returned as [`Error::Unsafe`] with the point and joint.
#[derive(Clone, Debug, PartialEq)]
pub struct SafetyCheck {
    names: Vec<String>,
    limits: Vec<JointLimit>,
    max_step: f64,
    max_start_distance: f64,
}

impl SafetyCheck {
    /// Default largest change of one joint between two points (rad).
    pub const DEFAULT_MAX_STEP: f64 = 0.15;
    /// Default largest distance of the first point from the current state (rad).
    pub const DEFAULT_MAX_START_DISTANCE: f64 = 0.05;

    /// The check for an arm, with its manufacturer's limits and the default
    /// step and start distances.
    pub fn new(arm: &Arm) -> SafetyCheck {
        SafetyCheck {
            names: arm.joint_names().to_vec(),
            limits: arm.limits().to_vec(),
            max_step: Self::DEFAULT_MAX_STEP,
            max_start_distance: Self::DEFAULT_MAX_START_DISTANCE,
        }
    }

    /// The same check with other limits (one per joint, e.g. scaled down).
    pub fn with_limits(mut self, limits: Vec<JointLimit>) -> Result<SafetyCheck> {
        if limits.len() != self.names.len() {
            return Err(Error::DimensionMismatch {
                expected: self.names.len(),
                found: limits.len(),
                what: "joint limits",
            });
        }
        check_limits(&self.names, &limits)?;
        self.limits = limits;
        Ok(self)
    }

    /// The same check with another largest per-step change (rad, > 0).
    pub fn with_max_step(mut self, rad: f64) -> Result<SafetyCheck> {
        if !(rad.is_finite() && rad > 0.0) {
            return Err(Error::InvalidSetting {
                name: "max_step",
                reason: format!("must be positive and finite, got {rad}"),
            });
        }
        self.max_step = rad;
        Ok(self)
    }

    /// The same check with another largest start distance (rad, >= 0).
    pub fn with_max_start_distance(mut self, rad: f64) -> Result<SafetyCheck> {
        if !(rad.is_finite() && rad >= 0.0) {
            return Err(Error::InvalidSetting {
                name: "max_start_distance",
                reason: format!("must be at least 0 and finite, got {rad}"),
            });
        }
        self.max_start_distance = rad;
        Ok(self)
    }

    /// This check, if it is one for `arm`'s joints: what every robot's
    /// `with_check` asks of the check it is given.
    pub(crate) fn for_arm(self, arm: &Arm) -> Result<SafetyCheck> {
        if self.joint_names() != arm.joint_names() {
            return Err(Error::InvalidSetting {
                name: "check",
                reason: "safety check is for another arm".into(),
            });
        }
        Ok(self)
    }

    /// The joint names checked, in order.
    pub fn joint_names(&self) -> &[String] {
        &self.names
    }

    /// The limits in force.
    pub fn limits(&self) -> &[JointLimit] {
        &self.limits
    }

    /// Largest per-step change (rad).
    pub fn max_step(&self) -> f64 {
        self.max_step
    }

    /// Largest distance of the first point from the current state (rad).
    pub fn max_start_distance(&self) -> f64 {
        self.max_start_distance
    }

    fn unsafe_at(&self, point: usize, joint: Option<usize>, fault: Fault) -> Error {
        Error::Unsafe {
            point,
            joint: joint.map(|j| self.names[j].clone()),
            fault,
        }
    }

    /// A refusal of `current` (the arm's state) unless all of it is finite.
    fn current_finite(&self, current: &[f64]) -> Result<()> {
        match current.iter().position(|v| !v.is_finite()) {
            Some(j) => {
                Err(self.unsafe_at(0, Some(j), Fault::CurrentNotFinite { value: current[j] }))
            }
            None => Ok(()),
        }
    }

    /// Checks `traj`; with `current` (the arm's joint positions now), also
    /// that the first point is near it. The limits in force and every value
    /// of `current` must be finite (a continuous joint's position bounds may
    /// be infinite), or the check refuses.
    pub fn check(&self, traj: &JointTrajectory, current: Option<&[f64]>) -> Result<()> {
        check_limits(&self.names, &self.limits)?;
        if !traj.joint_names.is_empty() && traj.joint_names != self.names {
            return Err(Error::InvalidTrajectory {
                reason: format!(
                    "joints [{}] do not match the arm's [{}]",
                    traj.joint_names.join(", "),
                    self.names.join(", ")
                ),
            });
        }
        if traj.points.is_empty() {
            return Err(Error::InvalidTrajectory {
                reason: "no point".into(),
            });
        }
        let n = self.names.len();
        if let Some(c) = current {
            if c.len() != n {
                return Err(Error::DimensionMismatch {
                    expected: n,
                    found: c.len(),
                    what: "current joint state",
                });
            }
            self.current_finite(c)?;
        }
        let mut prev_vel: Option<Vec<f64>> = None;
        for (i, p) in traj.points.iter().enumerate() {
            self.check_point(i, p)?;
            if i == 0 {
                if let Some(c) = current {
                    for (j, (q, now)) in p.positions.iter().zip(c).enumerate() {
                        if (q - now).abs() > self.max_start_distance {
                            return Err(self.unsafe_at(
                                0,
                                Some(j),
                                Fault::FarFromCurrent {
                                    current: *now,
                                    first: *q,
                                    limit: self.max_start_distance,
                                },
                            ));
                        }
                    }
                }
                continue;
            }
            let prev = &traj.points[i - 1];
            let dt = p.time - prev.time;
            if dt.is_nan() || dt <= 0.0 {
                return Err(self.unsafe_at(
                    i,
                    None,
                    Fault::TimeNotIncreasing {
                        previous: prev.time,
                        this: p.time,
                    },
                ));
            }
            let mut vel = Vec::with_capacity(n);
            for (j, ((q, q0), l)) in p
                .positions
                .iter()
                .zip(&prev.positions)
                .zip(&self.limits)
                .enumerate()
            {
                let change = (q - q0).abs();
                if change > self.max_step {
                    return Err(self.unsafe_at(
                        i,
                        Some(j),
                        Fault::Step {
                            change,
                            limit: self.max_step,
                        },
                    ));
                }
                let v = (q - q0) / dt;
                if v.abs() > l.velocity * (1.0 + SLACK) {
                    return Err(self.unsafe_at(
                        i,
                        Some(j),
                        Fault::Velocity {
                            value: v.abs(),
                            limit: l.velocity,
                        },
                    ));
                }
                vel.push(v);
            }
            if let Some(pv) = &prev_vel {
                let span = (p.time - traj.points[i - 2].time) / 2.0;
                for (j, ((v, v0), l)) in vel.iter().zip(pv).zip(&self.limits).enumerate() {
                    let a = ((v - v0) / span).abs();
                    if a > l.acceleration * (1.0 + SLACK) {
                        return Err(self.unsafe_at(
                            i,
                            Some(j),
                            Fault::Acceleration {
                                value: a,
                                limit: l.acceleration,
                            },
                        ));
                    }
                }
            }
            prev_vel = Some(vel);
        }
        Ok(())
    }

    fn check_point(&self, i: usize, p: &TrajPoint) -> Result<()> {
        if p.positions.len() != self.names.len() {
            return Err(self.unsafe_at(
                i,
                None,
                Fault::JointCount {
                    expected: self.names.len(),
                    found: p.positions.len(),
                },
            ));
        }
        if !p.time.is_finite() {
            return Err(self.unsafe_at(i, None, Fault::NotFinite { value: p.time }));
        }
        for (j, (q, l)) in p.positions.iter().zip(&self.limits).enumerate() {
            if !q.is_finite() {
                return Err(self.unsafe_at(i, Some(j), Fault::NotFinite { value: *q }));
            }
            if *q < l.min || *q > l.max {
                return Err(self.unsafe_at(
                    i,
                    Some(j),
                    Fault::Position {
                        value: *q,
                        min: l.min,
                        max: l.max,
                    },
                ));
            }
        }
        if let Some(g) = p.gripper {
            if !g.is_finite() {
                return Err(Error::Unsafe {
                    point: i,
                    joint: Some("gripper".into()),
                    fault: Fault::NotFinite { value: g },
                });
            }
        }
        Ok(())
    }

    /// `traj` preceded by a slow minimum-jerk move from `current` to its
    /// first point, at most `fraction` (in (0, 1]) of each joint's velocity
    /// and acceleration limit, sampled so that no step exceeds half the
    /// largest per-step change. The trajectory's own points are shifted to
    /// start when the approach ends. A first point already within the start
    /// distance gets no approach.
    pub fn approach(
        &self,
        current: &[f64],
        traj: &JointTrajectory,
        fraction: f64,
    ) -> Result<JointTrajectory> {
        if !(fraction > 0.0 && fraction <= 1.0) {
            return Err(Error::InvalidSetting {
                name: "approach",
                reason: format!("must be in (0, 1], got {}", short_number(fraction)),
            });
        }
        let Some(first) = traj.points.first() else {
            return Err(Error::InvalidTrajectory {
                reason: "no point".into(),
            });
        };
        if current.len() != self.names.len() || first.positions.len() != self.names.len() {
            return Err(Error::DimensionMismatch {
                expected: self.names.len(),
                found: current.len().min(first.positions.len()),
                what: "joint positions of the approach",
            });
        }
        self.current_finite(current)?;
        check_limits(&self.names, &self.limits)?;
        if let Some(j) = first.positions.iter().position(|v| !v.is_finite()) {
            return Err(self.unsafe_at(
                0,
                Some(j),
                Fault::NotFinite {
                    value: first.positions[j],
                },
            ));
        }
        let dist: Vec<f64> = first
            .positions
            .iter()
            .zip(current)
            .map(|(a, b)| (a - b).abs())
            .collect();
        if dist.iter().all(|d| *d <= self.max_start_distance) {
            return Ok(traj.clone());
        }
        // Minimum jerk: peak velocity 1.875 D / T, peak acceleration
        // 10 / sqrt(3) D / T^2.
        let mut duration: f64 = 0.0;
        for (d, l) in dist.iter().zip(&self.limits) {
            let v = fraction * l.velocity;
            let a = fraction * l.acceleration;
            duration = duration
                .max(1.875 * d / v)
                .max((10.0 / 3f64.sqrt() * d / a).sqrt());
        }
        let longest = crate::MAX_RECORDING_SECONDS;
        // NaN is refused too.
        if duration.is_nan() || duration > longest {
            return Err(Error::InvalidSetting {
                name: "approach",
                reason: format!(
                    "{} of the limits makes the move to the first point take {duration:.3e} s (at most {longest:e} s): raise it, within (0, 1]",
                    short_number(fraction)
                ),
            });
        }
        let max_d = dist.iter().cloned().fold(0.0, f64::max);
        // The largest step of a min-jerk profile is <= 1.875 D / steps.
        let steps = ((1.875 * max_d / (self.max_step / 2.0)).ceil() as usize).max(10);
        let mut points = Vec::with_capacity(steps + traj.len());
        for k in 0..steps {
            let tau = k as f64 / steps as f64;
            let s = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
            points.push(TrajPoint {
                time: tau * duration,
                positions: current
                    .iter()
                    .zip(&first.positions)
                    .map(|(a, b)| a + s * (b - a))
                    .collect(),
                gripper: first.gripper,
            });
        }
        let shift = duration - first.time;
        points.extend(traj.points.iter().map(|p| TrajPoint {
            time: p.time + shift,
            ..p.clone()
        }));
        let full = JointTrajectory {
            joint_names: traj.joint_names.clone(),
            points,
        };
        // A fault in the approach is the approach's, not a point of `traj`;
        // a fault after it is `traj`'s own point, numbered as in `traj`.
        match self.check(&full, Some(current)) {
            Err(Error::Unsafe { point, fault, .. }) if point < steps => Err(Error::InvalidSetting {
                name: "approach",
                reason: format!(
                    "the move to the first point at {} of the limits is unsafe at its step {point}: {fault}",
                    short_number(fraction)
                ),
            }),
            Err(Error::Unsafe {
                point,
                joint,
                fault,
            }) => Err(Error::Unsafe {
                point: point - steps,
                joint,
                fault,
            }),
            Err(e) => Err(e),
            Ok(()) => Ok(full),
        }
    }
}

/// Refuses limits that cannot bound a motion: a NaN bound, `min > max`, or a
/// velocity or acceleration limit that is not positive and finite. Infinite
/// position bounds are a continuous joint's.
fn check_limits(names: &[String], limits: &[JointLimit]) -> Result<()> {
    for (name, l) in names.iter().zip(limits) {
        let fine = l.min <= l.max
            && l.velocity.is_finite()
            && l.velocity > 0.0
            && l.acceleration.is_finite()
            && l.acceleration > 0.0;
        if !fine {
            return Err(Error::InvalidSetting {
                name: "limits",
                reason: format!(
                    "joint `{name}`: need min <= max (not NaN) and a positive, finite velocity and acceleration, got {l:?}"
                ),
            });
        }
    }
    Ok(())
}
