//! The simulated arm of a stream: a first-order tracking lag within the
//! arm's limits, with pushes, holds and sensor faults.

use crate::arm::Arm;
use crate::error::{Error, Result};
use crate::robot::JointState;
use crate::safety::SafetyCheck;

use super::check::StreamCheck;
use super::events::{
    joint_index, min_jerk, min_jerk_duration, Hold, Push, SimFault, PUSH_FRACTION,
};
use super::{JointStream, Setpoint};

/// The longest tracking lag accepted (s).
const MAX_LAG: f64 = 10.0;

/// Times closer than this count as one (s).
const EPS: f64 = 1e-12;

/// A push resolved against the arm.
#[derive(Clone, Debug)]
struct ArmPush {
    time: f64,
    joint: usize,
    delta: f64,
    duration: f64,
    /// Whether an instant push (duration 0) has been applied.
    applied: bool,
}

impl ArmPush {
    fn end(&self) -> f64 {
        self.time + self.duration
    }

    /// The displacement `t` seconds into the push.
    fn offset(&self, t: f64) -> f64 {
        self.delta * min_jerk((t - self.time) / self.duration)
    }
}

/// A sensor fault resolved against the arm.
#[derive(Clone, Copy, Debug)]
enum ArmFault {
    Nan { time: f64, joint: usize },
    Freeze { time: f64 },
}

/// A simulated arm driven one setpoint per tick ([`JointStream`]).
///
/// **The plant.** Each joint follows a reference that moves linearly from
/// where it stood when a setpoint arrived to the setpoint, reaching it at
/// the setpoint's time, and holds there afterwards (the interpolation of a
/// position controller between setpoints); the joint tracks it with a
/// first-order lag `tau` plus the setpoint's velocity feed-forward `u`:
///
/// `dq/dt = u + (r(t) - q) / tau`
///
/// solved exactly over each interval, then held within the arm's velocity
/// and acceleration limits (the acceleration from one interval to the next)
/// and its position limits. With `tau = 0` the arm is ideal: it is at each
/// setpoint at its time (as long as the setpoints stay within the limits).
/// A tracking error `e` decays as `exp(-t / tau)`.
///
/// **What tests do to it**: [`Push`] (the pushed joint yields to a
/// minimum-jerk displacement, then tracks again from there), [`Hold`] (no
/// joint moves), [`SimFault`] (a joint reads NaN, or no state arrives).
///
/// Every setpoint passes a [`StreamCheck`] against the last state read
/// before it moves the arm; a refused setpoint is an [`Error::Unsafe`] and
/// changes nothing.
///
/// ```
/// use robots::{Arm, JointStream, Setpoint, SimStream};
///
/// let arm = Arm::ur10();
/// let mut sim = SimStream::new(arm.clone(), arm.home(), 0.0)?;
/// let state = sim.read(0.0)?.expect("a first state");
/// let mut q = state.positions.clone();
/// q[0] += 0.0002; // 3 rad/s^2 from rest over 8 ms
/// sim.write(&Setpoint { time: 0.008, positions: q.clone(), velocities: vec![0.0; 6] })?;
/// let next = sim.read(0.008)?.expect("a new state");
/// assert!((next.positions[0] - q[0]).abs() < 1e-12); // the ideal arm is there
/// # Ok::<(), robots::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct SimStream {
    arm: Arm,
    lag: f64,
    check: StreamCheck,
    time: f64,
    q: Vec<f64>,
    v: Vec<f64>,
    /// The reference: linear from `from` at `from_time` to `to` at
    /// `to_time`, with the feed-forward `ff` until `to_time`.
    from_time: f64,
    from: Vec<f64>,
    to_time: f64,
    to: Vec<f64>,
    ff: Vec<f64>,
    pushes: Vec<ArmPush>,
    holds: Vec<Hold>,
    faults: Vec<ArmFault>,
    /// The last state a read returned (what setpoints are checked against).
    last: Option<JointState>,
    /// The check (re)starts at the next state read: before the first read
    /// and after a stop.
    restart: bool,
}

impl SimStream {
    /// `arm` at rest at `start` (within its limits) at time 0, tracking
    /// with the lag `tau` (s, in [0, 10]; 0: an ideal arm), checked by the
    /// arm's [`SafetyCheck`].
    pub fn new(arm: Arm, start: &[f64], tau: f64) -> Result<SimStream> {
        Self::with_safety(arm.clone(), start, tau, SafetyCheck::new(&arm))
    }

    /// [`SimStream::new`] with another safety check for `arm`.
    pub fn with_safety(arm: Arm, start: &[f64], tau: f64, check: SafetyCheck) -> Result<SimStream> {
        let check = check.for_arm(&arm)?;
        arm.check_len(start, "start joint positions")?;
        if !(start.iter().all(|q| q.is_finite()) && arm.within_limits(start)) {
            return Err(Error::InvalidSetting {
                name: "start",
                reason: format!("[{}] is not within the joint limits", fmt_list(start)),
            });
        }
        if !(0.0..=MAX_LAG).contains(&tau) {
            return Err(Error::InvalidSetting {
                name: "lag",
                reason: format!("{tau} s is outside [0, {MAX_LAG}] s"),
            });
        }
        // The check starts at the first state read: the stream starts
        // then, from rest.
        let check = StreamCheck::new(check);
        let n = arm.dof();
        Ok(SimStream {
            arm,
            lag: tau,
            check,
            time: 0.0,
            q: start.to_vec(),
            v: vec![0.0; n],
            from_time: 0.0,
            from: start.to_vec(),
            to_time: 0.0,
            to: start.to_vec(),
            ff: vec![0.0; n],
            pushes: Vec::new(),
            holds: Vec::new(),
            faults: Vec::new(),
            last: None,
            restart: true,
        })
    }

    /// The same arm with `push` applied (its joint named or indexed on the
    /// arm).
    pub fn with_push(mut self, push: &Push) -> Result<SimStream> {
        let joint = joint_index(self.arm.joint_names(), &push.joint, "push")?;
        let l = self.arm.limits()[joint];
        if !(push.time.is_finite() && push.time >= 0.0 && push.delta.is_finite()) {
            return Err(Error::InvalidSetting {
                name: "push",
                reason: format!("{push:?} needs a time >= 0 and a finite displacement"),
            });
        }
        let duration = match push.duration {
            Some(d) if d.is_finite() && d >= 0.0 => d,
            Some(d) => {
                return Err(Error::InvalidSetting {
                    name: "push",
                    reason: format!("duration {d} s is not >= 0"),
                })
            }
            None => min_jerk_duration(
                push.delta,
                PUSH_FRACTION * l.velocity,
                PUSH_FRACTION * l.acceleration,
            ),
        };
        self.pushes.push(ArmPush {
            time: push.time,
            joint,
            delta: push.delta,
            duration,
            applied: false,
        });
        Ok(self)
    }

    /// The same arm held still during `hold`.
    pub fn with_hold(mut self, hold: Hold) -> Result<SimStream> {
        if !(hold.from.is_finite()
            && hold.from >= 0.0
            && hold.to.is_finite()
            && hold.to > hold.from)
        {
            return Err(Error::InvalidSetting {
                name: "hold",
                reason: format!("{hold:?} needs 0 <= from < to"),
            });
        }
        self.holds.push(hold);
        Ok(self)
    }

    /// The same arm with the sensor fault `fault`.
    pub fn with_fault(mut self, fault: &SimFault) -> Result<SimStream> {
        self.faults.push(match fault {
            SimFault::Nan { time, joint } => ArmFault::Nan {
                time: *time,
                joint: joint_index(self.arm.joint_names(), joint, "fault")?,
            },
            SimFault::Freeze { time } => ArmFault::Freeze { time: *time },
        });
        Ok(self)
    }

    /// The arm model.
    pub fn arm(&self) -> &Arm {
        &self.arm
    }

    /// The tracking lag (s).
    pub fn lag(&self) -> f64 {
        self.lag
    }

    /// The simulated time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The true joint positions now (whatever a fault makes the states read).
    pub fn positions(&self) -> &[f64] {
        &self.q
    }

    /// The push durations (s), in the order the pushes were added.
    pub fn push_durations(&self) -> Vec<f64> {
        self.pushes.iter().map(|p| p.duration).collect()
    }

    /// The reference at `t` (within the current interval): position,
    /// slope and feed-forward of joint `j`.
    fn reference(&self, j: usize, t: f64) -> (f64, f64, f64) {
        if t >= self.to_time - EPS {
            return (self.to[j], 0.0, 0.0);
        }
        let span = self.to_time - self.from_time;
        let slope = (self.to[j] - self.from[j]) / span;
        (
            self.from[j] + slope * (t - self.from_time),
            slope,
            self.ff[j],
        )
    }

    fn held(&self, t: f64) -> bool {
        self.holds.iter().any(|h| h.from <= t && t < h.to)
    }

    fn apply_instant_pushes(&mut self) {
        for p in &mut self.pushes {
            if p.duration == 0.0 && !p.applied && p.time <= self.time + EPS {
                p.applied = true;
                let l = self.arm.limits()[p.joint];
                self.q[p.joint] = l.clamp(self.q[p.joint] + p.delta);
            }
        }
    }

    /// Moves the arm from its time to `to`, interval by interval between
    /// the events (the reference's end, holds, pushes).
    fn advance(&mut self, to: f64) {
        self.apply_instant_pushes();
        while self.time < to - EPS {
            let a = self.time;
            let mut b = to;
            let events = std::iter::once(self.to_time)
                .chain(self.holds.iter().flat_map(|h| [h.from, h.to]))
                .chain(self.pushes.iter().flat_map(|p| [p.time, p.end()]));
            for e in events {
                if e > a + EPS && e < b {
                    b = e;
                }
            }
            self.interval(a, b);
            self.time = b;
            self.apply_instant_pushes();
        }
    }

    /// One interval `[a, b]` with no event inside.
    fn interval(&mut self, a: f64, b: f64) {
        let h = b - a;
        let mid = 0.5 * (a + b);
        let held = self.held(mid);
        for j in 0..self.arm.dof() {
            let l = self.arm.limits()[j];
            if held {
                self.v[j] = 0.0;
                continue;
            }
            let push = self
                .pushes
                .iter()
                .find(|p| p.joint == j && p.duration > 0.0 && p.time <= mid && mid < p.end());
            if let Some(p) = push {
                let q = l.clamp(self.q[j] + p.offset(b) - p.offset(a));
                self.v[j] = (q - self.q[j]) / h;
                self.q[j] = q;
                continue;
            }
            let (r_a, slope, u) = self.reference(j, a);
            let r_b = r_a + slope * h;
            let target = if self.lag == 0.0 {
                r_b
            } else {
                // e = r - q obeys de/dt = slope - u - e / tau.
                let c = self.lag * (slope - u);
                let e_b = c + (r_a - self.q[j] - c) * (-h / self.lag).exp();
                r_b - e_b
            };
            let want = (target - self.q[j]) / h;
            let v = want
                .clamp(
                    self.v[j] - l.acceleration * h,
                    self.v[j] + l.acceleration * h,
                )
                .clamp(-l.velocity, l.velocity);
            let q = l.clamp(self.q[j] + v * h);
            self.v[j] = (q - self.q[j]) / h;
            self.q[j] = q;
        }
    }
}

fn fmt_list(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x}"))
        .collect::<Vec<_>>()
        .join(", ")
}

impl JointStream for SimStream {
    fn joint_names(&self) -> &[String] {
        self.arm.joint_names()
    }

    fn read(&mut self, time: f64) -> Result<Option<JointState>> {
        if !time.is_finite() || time < self.time - 1e-9 {
            return Err(Error::Backend {
                reason: format!(
                    "simulated arm: read at {time} s, before its time {} s",
                    self.time
                ),
            });
        }
        self.advance(time);
        let frozen = self
            .faults
            .iter()
            .any(|f| matches!(f, ArmFault::Freeze { time: t } if *t <= time));
        let seen = self.last.as_ref().is_some_and(|s| s.time >= time);
        if frozen || seen {
            return Ok(None);
        }
        let mut positions = self.q.clone();
        for f in &self.faults {
            if let ArmFault::Nan { time: t, joint } = *f {
                if t <= time {
                    positions[joint] = f64::NAN;
                }
            }
        }
        let state = JointState {
            time,
            names: self.arm.joint_names().to_vec(),
            positions,
            velocities: self.v.clone(),
            gripper: None,
        };
        if self.restart {
            self.restart = false;
            self.check.start(time, &state.positions)?;
        }
        self.last = Some(state.clone());
        Ok(Some(state))
    }

    fn write(&mut self, setpoint: &Setpoint) -> Result<()> {
        let Some(last) = &self.last else {
            return Err(Error::Backend {
                reason: "simulated arm: a setpoint before any state was read".into(),
            });
        };
        self.check.check(setpoint, &last.positions, last.time)?;
        for j in 0..self.arm.dof() {
            let (r, _, _) = self.reference(j, self.time);
            self.from[j] = r;
        }
        self.from_time = self.time;
        self.to_time = setpoint.time;
        self.to.clone_from(&setpoint.positions);
        self.ff.clone_from(&setpoint.velocities);
        Ok(())
    }

    fn stop(&mut self) -> Result<()> {
        self.from.clone_from(&self.q);
        self.to.clone_from(&self.q);
        self.from_time = self.time;
        self.to_time = self.time;
        self.ff.iter_mut().for_each(|u| *u = 0.0);
        self.restart = true;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Streams a constant-acceleration ramp on joint 2 for `ticks`, then
    /// holds the last setpoint; returns the states read.
    fn ramp(sim: &mut SimStream, ticks: usize, dt: f64) -> Vec<JointState> {
        let mut states = vec![sim.read(0.0).unwrap().unwrap()];
        let mut q = states[0].positions.clone();
        let mut v = 0.0;
        for k in 1..=ticks {
            v += 2.0 * dt;
            q[2] += v * dt;
            let mut ff = vec![0.0; q.len()];
            ff[2] = v;
            sim.write(&Setpoint {
                time: k as f64 * dt,
                positions: q.clone(),
                velocities: ff,
            })
            .unwrap();
            states.push(sim.read(k as f64 * dt).unwrap().unwrap());
        }
        states
    }

    #[test]
    fn the_ideal_arm_is_at_each_setpoint_and_the_lagging_one_follows() {
        let arm = Arm::ur10();
        let dt = 0.008;
        let mut ideal = SimStream::new(arm.clone(), arm.home(), 0.0).unwrap();
        let s = ramp(&mut ideal, 100, dt);
        let mut v = 0.0;
        let mut q = arm.home()[2];
        for st in &s[1..] {
            v += 2.0 * dt;
            q += v * dt;
            assert!((st.positions[2] - q).abs() < 1e-12);
        }
        // A lagging arm with the feed-forward stays within a hair of it.
        let mut lagging = SimStream::new(arm.clone(), arm.home(), 0.05).unwrap();
        let l = ramp(&mut lagging, 100, dt);
        let worst = s
            .iter()
            .zip(&l)
            .map(|(a, b)| (a.positions[2] - b.positions[2]).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-3, "{worst}");
        // Without new setpoints it settles on the last one.
        let last = s.last().unwrap().positions[2];
        let later = lagging.read(100.0 * dt + 1.0).unwrap().unwrap();
        assert!((later.positions[2] - last).abs() < 1e-6);
        assert!(
            lagging.read(100.0 * dt + 1.0).unwrap().is_none(),
            "no new state"
        );
    }

    #[test]
    fn pushes_holds_and_faults_act_when_they_are_due() {
        let arm = Arm::ur10();
        let home = arm.home().to_vec();
        let push: Push = "0.1:elbow_joint:0.2".parse().unwrap();
        let mut sim = SimStream::new(arm.clone(), &home, 0.02)
            .unwrap()
            .with_push(&push)
            .unwrap()
            .with_hold("2:3".parse().unwrap())
            .unwrap()
            .with_fault(&"nan:4:1".parse().unwrap())
            .unwrap()
            .with_fault(&"freeze:5".parse().unwrap())
            .unwrap();
        let duration = sim.push_durations()[0];
        assert!((duration - 0.537).abs() < 1e-3, "{duration}");
        sim.read(0.0).unwrap();
        // Within the push the elbow goes where it is pushed, whatever the
        // setpoints (here: stay at home), at no more than half its limits.
        let mut prev = sim.read(0.1).unwrap().unwrap();
        let mut peak: f64 = 0.0;
        let mut t = 0.1;
        while t < 0.1 + duration {
            sim.write(&Setpoint {
                time: t + 0.008,
                positions: prev.positions.clone(),
                velocities: vec![0.0; 6],
            })
            .unwrap();
            t += 0.008;
            let s = sim.read(t).unwrap().unwrap();
            peak = peak.max((s.positions[2] - prev.positions[2]).abs() / 0.008);
            prev = s;
        }
        assert!((prev.positions[2] - home[2] - 0.2).abs() < 2e-3);
        assert!(peak <= 0.5 * arm.limits()[2].velocity + 1e-9, "{peak}");
        // Held: nothing moves whatever the setpoint.
        let before = sim.read(2.0).unwrap().unwrap();
        let during = sim.read(2.5).unwrap().unwrap();
        assert_eq!(before.positions, during.positions);
        assert!(sim.read(4.0).unwrap().unwrap().positions[1].is_nan());
        assert!(sim.read(5.0).unwrap().is_none());
        assert!(sim.read(6.0).unwrap().is_none());
        assert!(sim.read(1.0).is_err(), "time never goes back");
    }

    #[test]
    fn an_instant_push_jumps_and_a_refused_setpoint_moves_nothing() {
        let arm = Arm::ur10();
        let mut sim = SimStream::new(arm.clone(), arm.home(), 0.0)
            .unwrap()
            .with_push(&"0.5:0:0.3:0".parse().unwrap())
            .unwrap();
        let s0 = sim.read(0.5).unwrap().unwrap();
        assert!((s0.positions[0] - 0.3).abs() < 1e-12);
        let mut untouched = sim.clone();
        let mut far = s0.positions.clone();
        far[3] += 0.5;
        let e = sim
            .write(&Setpoint {
                time: 0.508,
                positions: far,
                velocities: vec![0.0; 6],
            })
            .unwrap_err();
        assert!(matches!(e, Error::Unsafe { .. }), "{e}");
        // The arm's controller brings the pushed joint back to where its
        // reference stands; the refused setpoint changed nothing of that.
        let s1 = sim.read(0.6).unwrap().unwrap();
        assert_eq!(s1, untouched.read(0.6).unwrap().unwrap());
        assert!(s1.positions[0] < 0.3 && s1.positions[3] == s0.positions[3]);
        for bad in [
            SimStream::new(arm.clone(), &[0.0; 5], 0.0).err(),
            SimStream::new(arm.clone(), arm.home(), -1.0).err(),
            SimStream::new(arm.clone(), &[9.0; 6], 0.0).err(),
            SimStream::new(arm.clone(), arm.home(), 0.0)
                .unwrap()
                .with_push(&"1:nope:0.1".parse().unwrap())
                .err(),
        ] {
            assert!(bad.is_some());
        }
    }
}
