//! Joint states as a bridge receives them: checked against the arm, kept
//! as the arm's current state, recorded.
//!
//! A transport hands every message of its joint-state topic to
//! [`StateFeed::push`] (from its subscriber's thread); the bridge reads the
//! current state from the feed before every motion and records from it.

use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use crate::arm::Arm;
use crate::error::{Error, Result};

/// A backend failure (connection, topic, timeout), as one line.
pub(crate) fn backend(reason: impl std::fmt::Display) -> Error {
    Error::Backend {
        reason: reason.to_string(),
    }
}

/// The arm's name in messages.
pub(crate) fn arm_name(arm: &Arm) -> String {
    arm.name().to_string()
}

/// How long after the first joint state a bridge waits before taking the
/// latest as the arm's current state, so that the history a publisher
/// replays to a new subscriber (up to its depth, written before the bridge
/// joined) has passed.
pub const STATE_SETTLE: Duration = Duration::from_millis(100);

/// One joint-state message as a transport received it (the fields of
/// `sensor_msgs/JointState` in ROS 1 and ROS 2).
#[derive(Clone, Copy, Debug)]
pub struct StateMsg<'a> {
    /// The header stamp (ns since the epoch); 0 when the publisher left it
    /// empty, and the time of reception is taken instead.
    pub stamp_ns: i64,
    /// Joint names, in the order of the values.
    pub names: &'a [String],
    /// Joint positions (rad), one per name.
    pub positions: &'a [f64],
    /// Joint velocities (rad/s), one per name or none.
    pub velocities: &'a [f64],
}

/// A joint state of the arm, as accepted.
#[derive(Clone, Debug)]
pub(crate) struct Received {
    /// The header stamp (or the time of reception), ns since the epoch.
    pub(crate) stamp_ns: i64,
    /// The arm's joint positions, in its order.
    pub(crate) positions: Vec<f64>,
    /// Their velocities (0 where the message has none).
    pub(crate) velocities: Vec<f64>,
    /// When it arrived.
    at: Instant,
    /// Its place among the messages with the arm's joints.
    seq: u64,
}

impl Received {
    /// How long ago it arrived.
    #[cfg_attr(not(feature = "ros2"), allow(dead_code))]
    pub(crate) fn age(&self) -> Duration {
        self.at.elapsed()
    }
}

/// What a message says about the arm.
#[derive(Debug, PartialEq)]
enum Verdict {
    /// The arm's state: positions and velocities in the arm's order.
    Arm(Vec<f64>, Vec<f64>),
    /// None of the arm's joints: another publisher's message on the same
    /// topic (a gripper, the other arm); ignored.
    Foreign,
    /// Unusable as the arm's state, and why.
    Refused(String),
}

/// Checks a joint-state message against the arm's joint `names`: every
/// array as long as the names (velocities may be empty), no joint of the
/// arm named twice, all of the arm's joints or none, and every position
/// and velocity of the arm's joints finite (what [`StateFeed::push`]
/// judges, in two steps).
#[cfg(test)]
fn verdict(m: &StateMsg<'_>, names: &[String]) -> Verdict {
    match arrange(m, names) {
        Verdict::Arm(positions, velocities) => match not_finite(names, &positions, &velocities) {
            Some(reason) => Verdict::Refused(reason),
            None => Verdict::Arm(positions, velocities),
        },
        v => v,
    }
}

/// Why the arm's `positions` or `velocities` are unusable: the first that
/// is NaN or infinite, by joint.
fn not_finite(names: &[String], positions: &[f64], velocities: &[f64]) -> Option<String> {
    for (j, n) in names.iter().enumerate() {
        for (what, v) in [("position", positions[j]), ("velocity", velocities[j])] {
            if !v.is_finite() {
                return Some(format!("{what} of `{n}` is {v}"));
            }
        }
    }
    None
}

/// [`verdict`]'s checks of the message's structure alone (its values are
/// passed through as they are, NaN included): the arm's positions and
/// velocities in its order, a foreign message, or why it is unusable.
fn arrange(m: &StateMsg<'_>, names: &[String]) -> Verdict {
    if m.positions.len() != m.names.len() {
        return Verdict::Refused(format!(
            "{} joint names but {} positions",
            m.names.len(),
            m.positions.len()
        ));
    }
    if !m.velocities.is_empty() && m.velocities.len() != m.names.len() {
        return Verdict::Refused(format!(
            "{} joint names but {} velocities",
            m.names.len(),
            m.velocities.len()
        ));
    }
    let mut at = Vec::with_capacity(names.len());
    let mut missing = Vec::new();
    for n in names {
        let mut found = m.names.iter().enumerate().filter(|(_, x)| *x == n);
        match (found.next(), found.next()) {
            (Some((k, _)), None) => at.push(k),
            (Some(_), Some(_)) => return Verdict::Refused(format!("joint `{n}` named twice")),
            (None, _) => missing.push(n.as_str()),
        }
    }
    if at.is_empty() {
        return Verdict::Foreign;
    }
    if !missing.is_empty() {
        return Verdict::Refused(format!("no `{}`", missing.join("`, `")));
    }
    let positions: Vec<f64> = at.iter().map(|&k| m.positions[k]).collect();
    let velocities: Vec<f64> = at
        .iter()
        .map(|&k| m.velocities.get(k).copied().unwrap_or(0.0))
        .collect();
    Verdict::Arm(positions, velocities)
}

/// A refused message: why, and when it came.
#[derive(Clone, Debug)]
struct Refusal {
    reason: String,
    seq: u64,
}

#[derive(Debug, Default)]
struct Buf {
    latest: Option<Received>,
    /// When the first message with the arm's joints arrived.
    first_at: Option<Instant>,
    /// The last refused message.
    refusal: Option<Refusal>,
    refused: usize,
    accepted: usize,
    /// Messages with the arm's joints so far.
    seq: u64,
    /// Messages with none of the arm's joints.
    foreign: usize,
    /// States kept while recording, and the first refusal among them.
    recording: Option<(Vec<Received>, Option<String>)>,
    /// The newest message with the arm's joints not yet taken
    /// ([`StateFeed::take_newest`]): its values as measured, or why its
    /// structure is unusable.
    newest: Option<std::result::Result<Received, String>>,
}

/// The joint states of one arm on one topic: what a transport pushes, what
/// the bridge reads. Cloning gives another handle to the same feed.
#[derive(Clone, Debug)]
pub struct StateFeed {
    names: Arc<[String]>,
    arm: Arc<str>,
    topic: Arc<str>,
    buf: Arc<Mutex<Buf>>,
}

impl StateFeed {
    /// An empty feed for `arm`'s joints from `topic` (the name used in
    /// messages).
    pub fn new(arm: &Arm, topic: &str) -> StateFeed {
        StateFeed {
            names: arm.joint_names().into(),
            arm: arm_name(arm).into(),
            topic: topic.into(),
            buf: Arc::new(Mutex::new(Buf::default())),
        }
    }

    /// The topic the states come from.
    pub fn topic(&self) -> &str {
        &self.topic
    }

    /// Takes one message: the arm's state when it holds all of the arm's
    /// joints with finite values, else refused (and counted) or, with
    /// none of the arm's joints, ignored.
    pub fn push(&self, m: StateMsg<'_>) {
        let arranged = arrange(&m, &self.names);
        let Ok(mut b) = self.buf.lock() else { return };
        let now = Instant::now();
        if !matches!(arranged, Verdict::Foreign) {
            b.seq += 1;
        }
        let seq = b.seq;
        let stamp_ns = if m.stamp_ns == 0 {
            now_ns()
        } else {
            m.stamp_ns
        };
        let v = match arranged {
            Verdict::Arm(positions, velocities) => {
                let reason = not_finite(&self.names, &positions, &velocities);
                b.newest = Some(Ok(Received {
                    stamp_ns,
                    positions: positions.clone(),
                    velocities: velocities.clone(),
                    at: now,
                    seq,
                }));
                match reason {
                    Some(reason) => Verdict::Refused(reason),
                    None => Verdict::Arm(positions, velocities),
                }
            }
            Verdict::Refused(reason) => {
                b.newest = Some(Err(reason.clone()));
                Verdict::Refused(reason)
            }
            Verdict::Foreign => Verdict::Foreign,
        };
        match v {
            Verdict::Arm(positions, velocities) => {
                let r = Received {
                    stamp_ns,
                    positions,
                    velocities,
                    at: now,
                    seq,
                };
                if let Some((rec, _)) = b.recording.as_mut() {
                    rec.push(r.clone());
                }
                b.latest = Some(r);
                b.accepted += 1;
                b.first_at.get_or_insert(now);
            }
            Verdict::Foreign => b.foreign += 1,
            Verdict::Refused(reason) => {
                b.refused += 1;
                if let Some((rec, first)) = b.recording.as_mut() {
                    first.get_or_insert_with(|| {
                        format!("joint state {} of the recording: {reason}", rec.len() + 1)
                    });
                }
                b.refusal = Some(Refusal { reason, seq });
                b.first_at.get_or_insert(now);
            }
        }
    }

    /// The newest message with the arm's joints since the last call, for a
    /// stream read once per control tick: `None` when none arrived, its
    /// positions and velocities as measured (a NaN or infinite value
    /// passed through: judging it, by tick and joint, is the stream's
    /// caller's job), an error when its structure is unusable (a missing
    /// joint, one named twice, arrays of the wrong length).
    #[cfg_attr(not(feature = "ros2"), allow(dead_code))]
    pub(crate) fn take_newest(&self) -> Result<Option<Received>> {
        match self.lock()?.newest.take() {
            None => Ok(None),
            Some(Ok(r)) => Ok(Some(r)),
            Some(Err(reason)) => Err(backend(format!(
                "joint state on {} refused: {reason}",
                self.topic
            ))),
        }
    }

    /// The positions of the latest accepted state, however old.
    pub(crate) fn latest_positions(&self) -> Option<Vec<f64>> {
        self.buf
            .lock()
            .ok()?
            .latest
            .as_ref()
            .map(|r| r.positions.clone())
    }

    fn lock(&self) -> Result<MutexGuard<'_, Buf>> {
        self.buf
            .lock()
            .map_err(|_| backend("joint state lock poisoned"))
    }

    /// The arm's current state: once [`STATE_SETTLE`] has passed since the
    /// first message with the arm's joints, the latest such message, if it
    /// was accepted and is at most `timeout` old; a refused one is an error
    /// at once. Waits up to `timeout` for a state; `context` (say
    /// "domain 3") ends the messages.
    pub(crate) fn current(&self, timeout: Duration, context: &str) -> Result<Received> {
        let deadline = Instant::now() + timeout;
        loop {
            {
                let b = self.lock()?;
                if b.first_at.is_some_and(|t| t.elapsed() >= STATE_SETTLE) {
                    match (&b.latest, &b.refusal) {
                        (_, Some(f)) if b.latest.as_ref().is_none_or(|r| r.seq < f.seq) => {
                            return Err(self.refused(&b, f));
                        }
                        (Some(r), _) if r.at.elapsed() <= timeout => return Ok(r.clone()),
                        _ => {}
                    }
                }
                if Instant::now() > deadline {
                    return Err(self.no_state(&b, timeout, context));
                }
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    fn refused(&self, b: &Buf, f: &Refusal) -> Error {
        backend(format!(
            "joint state on {} refused: {} ({} of {} with the joints of {} refused)",
            self.topic,
            f.reason,
            b.refused,
            b.refused + b.accepted,
            self.arm
        ))
    }

    fn no_state(&self, b: &Buf, timeout: Duration, context: &str) -> Error {
        let topic = &self.topic;
        let within = format!("{:.1} s", timeout.as_secs_f64());
        let context = if context.is_empty() {
            String::new()
        } else {
            format!(" ({context})")
        };
        if let Some(f) = &b.refusal {
            if b.latest.as_ref().is_none_or(|r| r.seq < f.seq) {
                return self.refused(b, f);
            }
        }
        if let Some(r) = &b.latest {
            return backend(format!(
                "no joint state on {topic} for {:.1} s (the state must be at most {within} old){context}",
                r.at.elapsed().as_secs_f64()
            ));
        }
        if b.foreign > 0 {
            return backend(format!(
                "{} joint states on {topic}, none with all joints of {} ({})",
                b.foreign,
                self.arm,
                self.names.join(", ")
            ));
        }
        backend(format!(
            "no joint state on {topic} within {within}{context}"
        ))
    }

    /// Every state accepted for `duration` from the first one (waiting up
    /// to `timeout` for it); one per tick of `max_rate` when a rate is
    /// given ([`thin`]). Fails on the first message refused while
    /// recording.
    pub(crate) fn record(
        &self,
        duration: Duration,
        max_rate: Option<f64>,
        timeout: Duration,
        context: &str,
    ) -> Result<Vec<Received>> {
        let recorded = self.record_all(duration, timeout, context);
        // Whatever happened, stop keeping states.
        let leftover = self.lock()?.recording.take();
        drop(leftover);
        let got = recorded?;
        Ok(match max_rate {
            Some(rate) => thin(got, rate),
            None => got,
        })
    }

    fn record_all(
        &self,
        duration: Duration,
        timeout: Duration,
        context: &str,
    ) -> Result<Vec<Received>> {
        self.lock()?.recording = Some((Vec::new(), None));
        let deadline = Instant::now() + timeout;
        let mut end: Option<Instant> = None;
        loop {
            {
                let mut b = self.lock()?;
                let Some((rec, refused)) = b.recording.as_mut() else {
                    return Err(backend("recording stopped"));
                };
                if let Some(reason) = refused.take() {
                    return Err(backend(format!("{}: {reason}", self.topic)));
                }
                if end.is_none() && !rec.is_empty() {
                    end = Some(Instant::now() + duration);
                }
                match end {
                    Some(t) if Instant::now() >= t => {
                        return Ok(std::mem::take(rec));
                    }
                    None if Instant::now() > deadline => {
                        return Err(self.no_state(&b, timeout, context));
                    }
                    _ => {}
                }
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }
}

/// One state per tick of a grid at `rate` from the first state's stamp: of
/// the states whose stamps round to the same tick, the one nearest it (so
/// that a publisher at the rate keeps every state despite jitter, and a
/// faster one gives states one period apart; the last may be up to half a
/// period early).
fn thin(got: Vec<Received>, rate: f64) -> Vec<Received> {
    let period = 1e9 / rate;
    let Some(t0) = got.first().map(|r| r.stamp_ns) else {
        return got;
    };
    let mut kept: Vec<(i64, f64, Received)> = Vec::new();
    for r in got {
        let ticks = (r.stamp_ns - t0) as f64 / period;
        let (k, off) = (ticks.round() as i64, (ticks - ticks.round()).abs());
        match kept.last_mut() {
            Some((last, best, keep)) if *last == k => {
                if off < *best {
                    (*best, *keep) = (off, r);
                }
            }
            Some((last, ..)) if *last > k => {} // out of order: dropped
            _ => kept.push((k, off, r)),
        }
    }
    kept.into_iter().map(|(.., r)| r).collect()
}

fn now_ns() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as i64)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    fn msg<'a>(n: &'a [String], p: &'a [f64], v: &'a [f64]) -> StateMsg<'a> {
        StateMsg {
            stamp_ns: 1,
            names: n,
            positions: p,
            velocities: v,
        }
    }

    #[test]
    fn verdicts() {
        let arm = names(&["a", "b"]);
        let n = names(&["x", "b", "a"]);
        assert_eq!(
            verdict(&msg(&n, &[9.0, 2.0, 1.0], &[]), &arm),
            Verdict::Arm(vec![1.0, 2.0], vec![0.0, 0.0])
        );
        assert_eq!(
            verdict(&msg(&n, &[9.0, 2.0, 1.0], &[0.0, 0.2, 0.1]), &arm),
            Verdict::Arm(vec![1.0, 2.0], vec![0.1, 0.2])
        );
        // Another publisher's joints: not the arm's business.
        assert_eq!(
            verdict(&msg(&names(&["gripper"]), &[0.1], &[]), &arm),
            Verdict::Foreign
        );
        // NaN of a joint the arm does not have is not the arm's either.
        assert!(matches!(
            verdict(&msg(&n, &[f64::NAN, 2.0, 1.0], &[]), &arm),
            Verdict::Arm(..)
        ));
        let refused = |m: StateMsg<'_>| match verdict(&m, &arm) {
            Verdict::Refused(r) => r,
            v => panic!("{v:?}"),
        };
        assert_eq!(
            refused(msg(&n, &[9.0, f64::NAN, 1.0], &[])),
            "position of `b` is NaN"
        );
        assert_eq!(
            refused(msg(&n, &[9.0, 2.0, 1.0], &[0.0, 0.0, f64::INFINITY])),
            "velocity of `a` is inf"
        );
        assert_eq!(
            refused(msg(&n, &[9.0, 2.0], &[])),
            "3 joint names but 2 positions"
        );
        assert_eq!(
            refused(msg(&n, &[9.0, 2.0, 1.0], &[0.0])),
            "3 joint names but 1 velocities"
        );
        assert_eq!(refused(msg(&names(&["a"]), &[1.0], &[])), "no `b`");
        assert_eq!(
            refused(msg(&names(&["a", "b", "a"]), &[1.0, 2.0, 3.0], &[])),
            "joint `a` named twice"
        );
    }

    #[test]
    fn a_stream_takes_the_newest_state_as_measured() {
        let arm = Arm::ur10();
        let feed = StateFeed::new(&arm, "/joint_states");
        let names = arm.joint_names().to_vec();
        assert!(feed.take_newest().unwrap().is_none());
        let mut q = arm.home().to_vec();
        for k in 0..3 {
            q[0] = 0.1 * k as f64;
            feed.push(msg(&names, &q, &[]));
        }
        // Foreign messages change nothing.
        feed.push(msg(&names[..0], &[], &[]));
        let r = feed.take_newest().unwrap().unwrap();
        assert_eq!(r.positions[0], 0.2);
        assert!(feed.take_newest().unwrap().is_none(), "taken once");
        // A NaN is passed through (the bridge's own state refuses it).
        q[3] = f64::NAN;
        feed.push(msg(&names, &q, &[]));
        let r = feed.take_newest().unwrap().unwrap();
        assert!(r.positions[3].is_nan());
        let e = feed.current(Duration::from_millis(1), "").unwrap_err();
        assert!(
            e.to_string().contains("position of `wrist_1_joint` is NaN"),
            "{e}"
        );
        // A message of the wrong structure is an error naming it.
        feed.push(msg(&names[..5], &q[..5], &[]));
        let e = feed.take_newest().unwrap_err().to_string();
        assert!(
            e.contains("joint state on /joint_states refused: no `wrist_3_joint`"),
            "{e}"
        );
        assert!(feed.take_newest().unwrap().is_none());
    }

    #[test]
    fn thinning_keeps_one_per_period_despite_jitter() {
        let at = Instant::now();
        let states = |stamps: &[i64]| -> Vec<Received> {
            stamps
                .iter()
                .map(|&s| Received {
                    stamp_ns: s,
                    positions: vec![],
                    velocities: vec![],
                    at,
                    seq: 0,
                })
                .collect()
        };
        let ms = 1_000_000;
        // 50 Hz publisher with +-2 ms jitter, thinned to 50 Hz: all kept.
        let jittery: Vec<i64> = (0..50)
            .map(|k| 20 * ms * k + if k % 2 == 0 { 2 * ms } else { -2 * ms })
            .collect();
        assert_eq!(thin(states(&jittery), 50.0).len(), 50);
        // 1 kHz thinned to 100 Hz: every tenth.
        let fast: Vec<i64> = (0..=1000).map(|k| k * ms).collect();
        let kept = thin(states(&fast), 100.0);
        assert_eq!(kept.len(), 101);
        assert!(kept
            .windows(2)
            .all(|w| w[1].stamp_ns - w[0].stamp_ns == 10 * ms));
    }
}
