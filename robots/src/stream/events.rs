//! What tests and demos do to the simulated arm of a stream: pushes,
//! holds and sensor faults, with their text forms.

use std::str::FromStr;

use crate::error::{Error, Result};

/// The fraction of a joint's velocity and acceleration limits at which a
/// [`Push`] without a duration moves it.
pub const PUSH_FRACTION: f64 = 0.5;

/// A push: from `time` (s), joint `joint` is moved by `delta` rad.
///
/// The arm yields to the push: while it lasts, the pushed joint goes where
/// the push takes it whatever it is commanded (the other joints keep
/// tracking), along a minimum-jerk profile; afterwards it tracks its
/// setpoints again from where it was left. A push without a `duration`
/// takes the shortest minimum-jerk time within [`PUSH_FRACTION`] of the
/// joint's velocity and acceleration limits (0.54 s for 0.2 rad on a
/// UR10's elbow); a `duration` of 0 displaces the joint at once, a jump no
/// arm can make (what a state-jump check is for).
///
/// Text form `T:JOINT:DELTA[:SECS]`, JOINT a joint name or a 0-based index:
///
/// ```
/// let p: robots::Push = "2.5:elbow_joint:-0.2".parse()?;
/// assert_eq!((p.time, p.joint.as_str(), p.delta, p.duration), (2.5, "elbow_joint", -0.2, None));
/// assert_eq!("1:3:0.1:0".parse::<robots::Push>()?.duration, Some(0.0));
/// assert!("1:3".parse::<robots::Push>().is_err());
/// # Ok::<(), robots::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Push {
    /// When the push starts (s, the stream's clock).
    pub time: f64,
    /// The joint: a name of the arm, or its 0-based index.
    pub joint: String,
    /// The displacement (rad).
    pub delta: f64,
    /// How long the push lasts (s); `None`: the shortest minimum-jerk time
    /// within [`PUSH_FRACTION`] of the joint's limits.
    pub duration: Option<f64>,
}

/// A hold: between `from` and `to` (s), the arm does not move.
///
/// Text form `T0:T1`:
///
/// ```
/// let h: robots::Hold = "2:3".parse()?;
/// assert_eq!((h.from, h.to), (2.0, 3.0));
/// assert!("3:2".parse::<robots::Hold>().is_err());
/// # Ok::<(), robots::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hold {
    /// Start (s).
    pub from: f64,
    /// End (s), after `from`.
    pub to: f64,
}

/// A sensor fault of the simulated arm's joint states.
///
/// Text forms `nan:T:JOINT` and `freeze:T`:
///
/// ```
/// use robots::SimFault;
/// assert_eq!("freeze:1.5".parse::<SimFault>()?, SimFault::Freeze { time: 1.5 });
/// let nan: SimFault = "nan:2:wrist_2_joint".parse()?;
/// assert_eq!(nan, SimFault::Nan { time: 2.0, joint: "wrist_2_joint".into() });
/// # Ok::<(), robots::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum SimFault {
    /// From `time` on, joint `joint` (a name or a 0-based index) reads NaN.
    Nan {
        /// When the fault starts (s).
        time: f64,
        /// The joint: a name of the arm, or its 0-based index.
        joint: String,
    },
    /// From `time` on, no joint state arrives (a frozen stream).
    Freeze {
        /// When the stream freezes (s).
        time: f64,
    },
}

fn bad(name: &'static str, reason: String) -> Error {
    Error::InvalidSetting { name, reason }
}

/// A time of `what`: a finite number at least 0.
fn time(text: &str, name: &'static str, what: &str) -> Result<f64> {
    match text.trim().parse::<f64>() {
        Ok(t) if t.is_finite() && t >= 0.0 => Ok(t),
        _ => Err(bad(
            name,
            format!("{what} `{}` is not a time in seconds >= 0", text.trim()),
        )),
    }
}

impl FromStr for Push {
    type Err = Error;

    fn from_str(s: &str) -> Result<Push> {
        let parts: Vec<&str> = s.split(':').collect();
        if !(3..=4).contains(&parts.len()) || parts[1].trim().is_empty() {
            return Err(bad(
                "push",
                format!("`{}` is not T:JOINT:DELTA[:SECS]", s.trim()),
            ));
        }
        let delta = match parts[2].trim().parse::<f64>() {
            Ok(d) if d.is_finite() && d.abs() <= 2.0 * std::f64::consts::TAU => d,
            _ => {
                return Err(bad(
                    "push",
                    format!(
                        "displacement `{}` is not a number of radians within +-4 pi",
                        parts[2].trim()
                    ),
                ))
            }
        };
        Ok(Push {
            time: time(parts[0], "push", "start")?,
            joint: parts[1].trim().to_string(),
            delta,
            duration: parts
                .get(3)
                .map(|d| time(d, "push", "duration"))
                .transpose()?,
        })
    }
}

impl FromStr for Hold {
    type Err = Error;

    fn from_str(s: &str) -> Result<Hold> {
        let Some((a, b)) = s.split_once(':') else {
            return Err(bad("hold", format!("`{}` is not T0:T1", s.trim())));
        };
        let (from, to) = (time(a, "hold", "start")?, time(b, "hold", "end")?);
        if to <= from {
            return Err(bad(
                "hold",
                format!("ends at {to} s, not after its start at {from} s"),
            ));
        }
        Ok(Hold { from, to })
    }
}

impl FromStr for SimFault {
    type Err = Error;

    fn from_str(s: &str) -> Result<SimFault> {
        let parts: Vec<&str> = s.split(':').map(str::trim).collect();
        match parts.as_slice() {
            ["nan", t, joint] if !joint.is_empty() => Ok(SimFault::Nan {
                time: time(t, "fault", "start")?,
                joint: joint.to_string(),
            }),
            ["freeze", t] => Ok(SimFault::Freeze {
                time: time(t, "fault", "start")?,
            }),
            _ => Err(bad(
                "fault",
                format!("`{}` is not nan:T:JOINT or freeze:T", s.trim()),
            )),
        }
    }
}

/// The index of `joint` (a name, else a 0-based index) among `names`.
pub(crate) fn joint_index(names: &[String], joint: &str, name: &'static str) -> Result<usize> {
    if let Some(i) = names.iter().position(|n| n == joint) {
        return Ok(i);
    }
    match joint.parse::<usize>() {
        Ok(i) if i < names.len() => Ok(i),
        _ => Err(bad(
            name,
            format!(
                "no joint `{joint}` (the arm's joints: {}, or their indices 0 to {})",
                names.join(", "),
                names.len().saturating_sub(1)
            ),
        )),
    }
}

/// Position of the minimum-jerk profile from 0 to 1 at `x` in [0, 1].
pub(crate) fn min_jerk(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * x * (10.0 - 15.0 * x + 6.0 * x * x)
}

/// The shortest duration of a minimum-jerk move of `delta` within
/// `velocity` and `acceleration`: peak velocity 1.875 D / T, peak
/// acceleration 10 / sqrt(3) D / T^2.
pub(crate) fn min_jerk_duration(delta: f64, velocity: f64, acceleration: f64) -> f64 {
    let d = delta.abs();
    (1.875 * d / velocity).max((10.0 / 3f64.sqrt() * d / acceleration).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_bad_text_is_refused_with_one_line() {
        for bad in [
            "",
            "1",
            "1:2",
            "a:0:0.1",
            "-1:0:0.1",
            "1::0.1",
            "1:0:x",
            "1:0:inf",
            "1:0:100",
            "1:0:0.1:-1",
            "1:0:0.1:2:3",
        ] {
            let e = bad.parse::<Push>().unwrap_err().to_string();
            assert!(e.starts_with("invalid setting `push`"), "{bad}: {e}");
            assert_eq!(e.lines().count(), 1);
        }
        for bad in ["", "1", "1:1", "2:1", "x:1", "1:nan", "-1:2"] {
            assert!(bad.parse::<Hold>().is_err(), "{bad}");
        }
        for bad in [
            "", "nan:1", "nan:1:", "freeze", "freeze:x", "jump:1:0", "nan:-1:0",
        ] {
            assert!(bad.parse::<SimFault>().is_err(), "{bad}");
        }
    }

    #[test]
    fn joints_resolve_by_name_or_index() {
        let names: Vec<String> = ["a", "b", "c"].iter().map(|s| s.to_string()).collect();
        assert_eq!(joint_index(&names, "b", "push").unwrap(), 1);
        assert_eq!(joint_index(&names, "2", "push").unwrap(), 2);
        let e = joint_index(&names, "3", "push").unwrap_err().to_string();
        assert!(e.contains("a, b, c") && e.contains("0 to 2"), "{e}");
    }

    #[test]
    fn the_push_profile_stays_within_its_limits() {
        let (d, v, a) = (0.2, 3.0, 8.0);
        let t = min_jerk_duration(d, v, a);
        let n = 10_000;
        let h = t / n as f64;
        let x: Vec<f64> = (0..=n).map(|i| d * min_jerk(i as f64 / n as f64)).collect();
        let vmax = x.windows(2).map(|w| (w[1] - w[0]) / h).fold(0.0, f64::max);
        let amax = x
            .windows(3)
            .map(|w| ((w[2] - 2.0 * w[1] + w[0]) / (h * h)).abs())
            .fold(0.0, f64::max);
        assert!(vmax <= v * 1.0001 && amax <= a * 1.001, "{vmax} {amax}");
        assert!(
            amax > 0.99 * a,
            "the acceleration bound is the one that binds"
        );
        assert_eq!((min_jerk(0.0), min_jerk(1.0)), (0.0, 1.0));
    }
}
