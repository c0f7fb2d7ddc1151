//! The safety check of a stream of setpoints.

use crate::error::{Error, Fault, Result};
use crate::safety::SafetyCheck;
use crate::trajectory::{JointTrajectory, TrajPoint};

use super::Setpoint;

/// Relative slack on the velocity limit of a feed-forward, as the
/// [`SafetyCheck`] allows on its limits.
const SLACK: f64 = 1e-9;

/// The safety check of every setpoint a stream sends: the
/// [`SafetyCheck`]'s limits (position, NaN, the largest step, velocity
/// and acceleration by finite differences) over the last three setpoints,
/// the feed-forward velocity within the velocity limit, and the distance
/// of each setpoint from the measured state it was computed from: at most
/// what the joint moves at its velocity limit until the setpoint's time,
/// plus the check's start distance ([`SafetyCheck::max_start_distance`],
/// room for a tracking lag). A setpoint that would ask the arm for a jump
/// is refused, and a refused setpoint is not remembered: the next one is
/// judged against the last accepted.
///
/// The stream starts at rest at the measured start state
/// ([`StreamCheck::start`]): the first setpoint's acceleration is judged
/// from standstill.
///
/// ```
/// use robots::{Arm, SafetyCheck, Setpoint, StreamCheck};
///
/// let arm = Arm::ur10();
/// let mut check = StreamCheck::new(SafetyCheck::new(&arm));
/// check.start(0.0, arm.home())?;
/// let mut q = arm.home().to_vec();
/// q[0] += 0.0004; // 0.05 rad/s after 8 ms: 6 rad/s^2 from rest
/// let sp = Setpoint { time: 0.008, positions: q.clone(), velocities: vec![0.0; 6] };
/// check.check(&sp, arm.home(), 0.0)?;
/// // From 0.05 rad/s to 1 rad/s in one tick is far above 8 rad/s^2.
/// q[0] += 0.008;
/// let jump = Setpoint { time: 0.016, positions: q, velocities: vec![0.0; 6] };
/// assert!(check.check(&jump, &sp.positions, 0.008).is_err());
/// # Ok::<(), robots::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct StreamCheck {
    check: SafetyCheck,
    /// The last accepted setpoints (the start state first), newest last,
    /// at most three.
    window: JointTrajectory,
    accepted: usize,
}

impl StreamCheck {
    /// The check of a stream with the limits of `check`.
    pub fn new(check: SafetyCheck) -> StreamCheck {
        let window = JointTrajectory {
            joint_names: check.joint_names().to_vec(),
            points: Vec::with_capacity(4),
        };
        StreamCheck {
            check,
            window,
            accepted: 0,
        }
    }

    /// The limits in force.
    pub fn safety(&self) -> &SafetyCheck {
        &self.check
    }

    /// Setpoints accepted since [`StreamCheck::start`].
    pub fn accepted(&self) -> usize {
        self.accepted
    }

    /// Starts a stream at the measured `positions` at `time`, at rest:
    /// the positions must be finite and within the limits.
    pub fn start(&mut self, time: f64, positions: &[f64]) -> Result<()> {
        let n = self.check.joint_names().len();
        if positions.len() != n {
            return Err(Error::DimensionMismatch {
                expected: n,
                found: positions.len(),
                what: "start joint state",
            });
        }
        if !time.is_finite() {
            return Err(Error::Unsafe {
                point: 0,
                joint: None,
                fault: Fault::NotFinite { value: time },
            });
        }
        let start = JointTrajectory {
            joint_names: Vec::new(),
            points: vec![TrajPoint {
                time,
                positions: positions.to_vec(),
                gripper: None,
            }],
        };
        self.check.check(&start, None)?;
        self.window.points = start.points;
        self.accepted = 0;
        Ok(())
    }

    /// The largest distance of joint `joint`'s setpoint from its measured
    /// position `ahead` seconds before the setpoint's time.
    pub fn max_distance(&self, joint: usize, ahead: f64) -> f64 {
        self.check.limits()[joint].velocity * ahead.max(0.0) + self.check.max_start_distance()
    }

    fn refuse(&self, joint: Option<usize>, fault: Fault) -> Error {
        Error::Unsafe {
            point: self.accepted,
            joint: joint.map(|j| self.check.joint_names()[j].clone()),
            fault,
        }
    }

    /// Checks `setpoint`, computed from the state `measured` at
    /// `measured_time`; accepted, it becomes the newest of the window the
    /// next setpoint's velocity and acceleration are judged against. The
    /// refusal ([`Error::Unsafe`]) names the setpoint (its index in the
    /// stream, from 0), the joint and the fault.
    pub fn check(
        &mut self,
        setpoint: &Setpoint,
        measured: &[f64],
        measured_time: f64,
    ) -> Result<()> {
        let names = self.check.joint_names();
        let n = names.len();
        if self.window.points.is_empty() {
            return Err(Error::InvalidSetting {
                name: "stream",
                reason: "the stream check was not started at a measured state".into(),
            });
        }
        for (found, what) in [
            (setpoint.positions.len(), "setpoint positions"),
            (setpoint.velocities.len(), "setpoint velocities"),
            (measured.len(), "measured joint state"),
        ] {
            if found != n {
                return Err(Error::DimensionMismatch {
                    expected: n,
                    found,
                    what,
                });
            }
        }
        let ahead = setpoint.time - measured_time;
        if ahead.is_nan() || ahead <= 0.0 {
            return Err(self.refuse(
                None,
                Fault::TimeNotIncreasing {
                    previous: measured_time,
                    this: setpoint.time,
                },
            ));
        }
        let limits = self.check.limits();
        for j in 0..n {
            let (v, m, x) = (setpoint.velocities[j], measured[j], setpoint.positions[j]);
            for value in [v, m, x] {
                if !value.is_finite() {
                    return Err(self.refuse(Some(j), Fault::NotFinite { value }));
                }
            }
            if v.abs() > limits[j].velocity * (1.0 + SLACK) {
                return Err(self.refuse(
                    Some(j),
                    Fault::Velocity {
                        value: v.abs(),
                        limit: limits[j].velocity,
                    },
                ));
            }
            let limit = self.max_distance(j, ahead);
            if (x - m).abs() > limit {
                return Err(self.refuse(
                    Some(j),
                    Fault::FarFromMeasured {
                        measured: m,
                        setpoint: x,
                        limit,
                    },
                ));
            }
        }
        // The first setpoint is judged from rest at the start state: a
        // point one tick before it, at the same position.
        if self.window.points.len() == 1 {
            let first = &self.window.points[0];
            let rest = TrajPoint {
                time: first.time - (setpoint.time - first.time),
                ..first.clone()
            };
            self.window.points.insert(0, rest);
        }
        self.window.points.push(TrajPoint {
            time: setpoint.time,
            positions: setpoint.positions.clone(),
            gripper: None,
        });
        if let Err(e) = self.check.check(&self.window, None) {
            self.window.points.pop();
            return Err(match e {
                Error::Unsafe { joint, fault, .. } => Error::Unsafe {
                    point: self.accepted,
                    joint,
                    fault,
                },
                e => e,
            });
        }
        if self.window.points.len() > 3 {
            self.window.points.remove(0);
        }
        self.accepted += 1;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::Arm;

    fn setpoint(time: f64, q: &[f64]) -> Setpoint {
        Setpoint {
            time,
            positions: q.to_vec(),
            velocities: vec![0.0; q.len()],
        }
    }

    #[test]
    fn a_steady_ramp_passes_and_each_fault_names_its_joint() {
        let arm = Arm::ur10();
        let home = arm.home().to_vec();
        let dt = 0.008;
        let mut check = StreamCheck::new(SafetyCheck::new(&arm));
        check.start(0.0, &home).unwrap();
        // Accelerate at 4 rad/s^2 on joint 2 for 50 ticks: accepted.
        let mut q = home.clone();
        let mut v = 0.0;
        for k in 1..=50 {
            let m = q.clone();
            v += 4.0 * dt;
            q[2] += v * dt;
            check
                .check(&setpoint(k as f64 * dt, &q), &m, (k - 1) as f64 * dt)
                .unwrap();
        }
        assert_eq!(check.accepted(), 50);
        let t = 51.0 * dt;
        let bad = |joint: usize, value: f64| {
            let mut p = q.clone();
            p[joint] = value;
            p
        };
        // (setpoint, measured, what the refusal says); the position limit
        // is judged with the arm measured there, so that it is the first
        // fault found.
        let refusals = [
            (bad(4, f64::NAN), q.clone(), "value is NaN"),
            (bad(2, q[2] + 0.4), q.clone(), "from the measured"),
            (bad(2, q[2] + (v + 0.5) * dt), q.clone(), "acceleration"),
            (bad(1, 7.0), bad(1, 7.0), "outside"),
        ];
        for (p, m, needle) in refusals {
            let e = check.check(&setpoint(t, &p), &m, t - dt).unwrap_err();
            let text = e.to_string();
            assert!(text.contains(needle), "{needle}: {text}");
            assert!(text.contains("point 50"), "{text}");
            assert!(text.contains("joint `"), "{text}");
        }
        // Refusals were not remembered: the steady next step still passes.
        let mut p = q.clone();
        p[2] += v * dt;
        check.check(&setpoint(t, &p), &q, t - dt).unwrap();
        // A NaN measured state and a feed-forward above the limit are refused too.
        let mut m = p.clone();
        m[0] = f64::NAN;
        assert!(check.check(&setpoint(t + dt, &p), &m, t).is_err());
        let mut fast = setpoint(t + dt, &p);
        fast.velocities[3] = 10.0;
        let e = check.check(&fast, &p, t).unwrap_err().to_string();
        assert!(e.contains("wrist_1_joint") && e.contains("velocity"), "{e}");
    }

    #[test]
    fn the_first_setpoint_is_judged_from_rest() {
        let arm = Arm::ur10();
        let home = arm.home().to_vec();
        let mut check = StreamCheck::new(SafetyCheck::new(&arm));
        assert!(check.check(&setpoint(0.01, &home), &home, 0.0).is_err());
        check.start(0.0, &home).unwrap();
        // 0.5 rad/s in the first 8 ms is 62 rad/s^2 from rest.
        let mut q = home.clone();
        q[0] += 0.004;
        let e = check.check(&setpoint(0.008, &q), &home, 0.0).unwrap_err();
        assert!(e.to_string().contains("acceleration"), "{e}");
        assert!(check.start(0.0, &[0.0; 5]).is_err());
        let mut far = home.clone();
        far[0] = 9.0;
        assert!(check.start(0.0, &far).is_err());
    }
}
