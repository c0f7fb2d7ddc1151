//! Schedules: how fast a transition moves from one skill to the next.

use std::fmt;
use std::str::FromStr;

use crate::error::{Error, Result};

/// Maps the phase `s` of a transition, in [0, 1], to a mix in [0, 1]: 0 at
/// `s = 0` (all of the first skill) and 1 at `s = 1` (all of the second).
///
/// One required method; any `Fn(f64) -> f64` is a schedule too. Blending
/// always goes through [`Schedule::mix_clamped`], so a closure that strays
/// outside [0, 1] cannot push the task parameters past the skills it mixes.
///
/// ```
/// use blend::{Linear, Schedule, Sigmoid};
///
/// assert_eq!(Linear.mix(0.25), 0.25);
/// let s = Sigmoid::new(10.0)?;
/// assert_eq!(s.mix(0.0), 0.0);
/// assert!((s.mix(1.0) - 1.0).abs() < 1e-12);
/// let quadratic = |s: f64| s * s;
/// assert_eq!(quadratic.mix(0.5), 0.25);
/// # Ok::<(), blend::Error>(())
/// ```
pub trait Schedule: Send + Sync {
    /// The mix at phase `s` in [0, 1].
    fn mix(&self, s: f64) -> f64;

    /// [`Schedule::mix`] with `s` clamped to [0, 1] and the result clamped
    /// to [0, 1] (a NaN result counts as 0).
    fn mix_clamped(&self, s: f64) -> f64 {
        let m = self.mix(s.clamp(0.0, 1.0));
        if m.is_nan() {
            0.0
        } else {
            m.clamp(0.0, 1.0)
        }
    }
}

impl<F: Fn(f64) -> f64 + Send + Sync> Schedule for F {
    fn mix(&self, s: f64) -> f64 {
        self(s)
    }
}

impl Schedule for Box<dyn Schedule> {
    fn mix(&self, s: f64) -> f64 {
        (**self).mix(s)
    }
}

/// `mix = s`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Linear;

impl Schedule for Linear {
    fn mix(&self, s: f64) -> f64 {
        s
    }
}

/// A logistic curve of steepness `k` centred at `s = 0.5`, rescaled so that
/// it is exactly 0 at `s = 0` and 1 at `s = 1`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sigmoid {
    k: f64,
    lo: f64,
    span: f64,
}

impl Sigmoid {
    /// A sigmoid of steepness `k` (finite, positive; 10 is a sharp but
    /// smooth switch).
    pub fn new(k: f64) -> Result<Self> {
        if !(k.is_finite() && k > 0.0) {
            return Err(Error::InvalidSchedule {
                reason: format!("sigmoid steepness must be finite and positive, got {k}"),
            });
        }
        let lo = logistic(-0.5 * k);
        let span = logistic(0.5 * k) - lo;
        if span.is_nan() || span <= 0.0 {
            // A k too large for f64 never reaches here (logistic saturates to 1 - 0).
            return Err(Error::InvalidSchedule {
                reason: format!("sigmoid steepness {k} is out of range"),
            });
        }
        Ok(Sigmoid { k, lo, span })
    }

    /// The steepness.
    pub fn k(&self) -> f64 {
        self.k
    }
}

fn logistic(x: f64) -> f64 {
    if x >= 0.0 {
        1.0 / (1.0 + (-x).exp())
    } else {
        let e = x.exp();
        e / (1.0 + e)
    }
}

impl Schedule for Sigmoid {
    fn mix(&self, s: f64) -> f64 {
        if s <= 0.0 {
            return 0.0;
        }
        if s >= 1.0 {
            return 1.0;
        }
        ((logistic(self.k * (s - 0.5)) - self.lo) / self.span).clamp(0.0, 1.0)
    }
}

/// Switches at once: 0 before `at`, 1 from `at` on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step {
    at: f64,
}

impl Step {
    /// A step at phase `at` in (0, 1] (at 0 the mix would not start at 0).
    pub fn new(at: f64) -> Result<Self> {
        if !(at > 0.0 && at <= 1.0) {
            return Err(Error::InvalidSchedule {
                reason: format!("step position must be in (0, 1], got {at}"),
            });
        }
        Ok(Step { at })
    }

    /// Where the step happens.
    pub fn at(&self) -> f64 {
        self.at
    }
}

impl Schedule for Step {
    fn mix(&self, s: f64) -> f64 {
        if s >= self.at {
            1.0
        } else {
            0.0
        }
    }
}

/// `mix = log10(1 + 9 s)`: fast at first, then settling.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Logarithmic;

impl Schedule for Logarithmic {
    fn mix(&self, s: f64) -> f64 {
        if s >= 1.0 {
            return 1.0;
        }
        (1.0 + 9.0 * s.max(0.0)).log10()
    }
}

/// The minimum-jerk profile `10 s³ - 15 s⁴ + 6 s⁵` (quintic smoothstep):
/// zero velocity and acceleration at both ends.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MinimumJerk;

impl Schedule for MinimumJerk {
    fn mix(&self, s: f64) -> f64 {
        let s = s.clamp(0.0, 1.0);
        s * s * s * (10.0 + s * (-15.0 + 6.0 * s))
    }
}

/// The built-in schedules by name, as the command line writes them:
/// `linear`, `sigmoid:K`, `step:S`, `log`, `minjerk`.
///
/// ```
/// use blend::{Schedule, ScheduleKind};
///
/// let s: ScheduleKind = "sigmoid:12".parse()?;
/// assert_eq!(s.to_string(), "sigmoid:12");
/// assert!((s.mix(0.5) - 0.5).abs() < 1e-12);
/// assert!("cubic".parse::<ScheduleKind>().is_err());
/// # Ok::<(), blend::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum ScheduleKind {
    /// [`Linear`].
    Linear(Linear),
    /// [`Sigmoid`].
    Sigmoid(Sigmoid),
    /// [`Step`].
    Step(Step),
    /// [`Logarithmic`].
    Logarithmic(Logarithmic),
    /// [`MinimumJerk`].
    MinimumJerk(MinimumJerk),
}

impl Default for ScheduleKind {
    fn default() -> Self {
        ScheduleKind::Linear(Linear)
    }
}

impl Schedule for ScheduleKind {
    fn mix(&self, s: f64) -> f64 {
        match self {
            ScheduleKind::Linear(x) => x.mix(s),
            ScheduleKind::Sigmoid(x) => x.mix(s),
            ScheduleKind::Step(x) => x.mix(s),
            ScheduleKind::Logarithmic(x) => x.mix(s),
            ScheduleKind::MinimumJerk(x) => x.mix(s),
        }
    }
}

impl FromStr for ScheduleKind {
    type Err = Error;

    fn from_str(text: &str) -> Result<Self> {
        let text = text.trim();
        let (name, arg) = match text.split_once(':') {
            Some((n, a)) => (n.trim(), Some(a.trim())),
            None => (text, None),
        };
        let unknown = || Error::UnknownSchedule {
            name: text.to_string(),
        };
        let number = |a: Option<&str>, what: &str| -> Result<f64> {
            let a = a.ok_or_else(|| Error::InvalidSchedule {
                reason: format!(
                    "`{name}` needs {what}, as in `{name}:{}`",
                    default_arg(name)
                ),
            })?;
            a.parse::<f64>().map_err(|_| Error::InvalidSchedule {
                reason: format!("`{a}` is not a number ({what} of `{name}`)"),
            })
        };
        let no_arg = |k: ScheduleKind| match arg {
            None => Ok(k),
            Some(_) => Err(Error::InvalidSchedule {
                reason: format!("`{name}` takes no argument"),
            }),
        };
        match name {
            "linear" => no_arg(ScheduleKind::Linear(Linear)),
            "log" | "logarithmic" => no_arg(ScheduleKind::Logarithmic(Logarithmic)),
            "minjerk" | "minimum-jerk" | "smoothstep" => {
                no_arg(ScheduleKind::MinimumJerk(MinimumJerk))
            }
            "sigmoid" => Ok(ScheduleKind::Sigmoid(Sigmoid::new(number(
                arg,
                "a steepness",
            )?)?)),
            "step" => Ok(ScheduleKind::Step(Step::new(number(arg, "a position")?)?)),
            _ => Err(unknown()),
        }
    }
}

fn default_arg(name: &str) -> &'static str {
    if name == "sigmoid" {
        "10"
    } else {
        "0.5"
    }
}

impl fmt::Display for ScheduleKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ScheduleKind::Linear(_) => f.write_str("linear"),
            ScheduleKind::Sigmoid(s) => write!(f, "sigmoid:{}", s.k()),
            ScheduleKind::Step(s) => write!(f, "step:{}", s.at()),
            ScheduleKind::Logarithmic(_) => f.write_str("log"),
            ScheduleKind::MinimumJerk(_) => f.write_str("minjerk"),
        }
    }
}

/// Mixes two task-parameter vectors: `out = (1 - mix) a + mix b`. Works the
/// same for a scalar task parameter (vectors of one) and for one-hot skills.
///
/// ```
/// let mut tp = [0.0; 3];
/// blend::mix_tp(&[1.0, 0.0, 0.0], &[0.0, 1.0, 0.0], 0.25, &mut tp)?;
/// assert_eq!(tp, [0.75, 0.25, 0.0]);
/// # Ok::<(), blend::Error>(())
/// ```
pub fn mix_tp(a: &[f64], b: &[f64], mix: f64, out: &mut [f64]) -> Result<()> {
    crate::error::same_len("task parameters of the second skill", a.len(), b.len())?;
    crate::error::same_len("task-parameter output", a.len(), out.len())?;
    lerp_into(a, b, mix, out);
    Ok(())
}

/// `out = (1 - m) a + m b`, exact at m = 0 and m = 1. Lengths are checked by callers.
pub(crate) fn lerp_into(a: &[f64], b: &[f64], m: f64, out: &mut [f64]) {
    for ((o, &x), &y) in out.iter_mut().zip(a).zip(b) {
        *o = lerp(x, y, m);
    }
}

/// `(1 - m) a + m b`, exact at both ends.
pub(crate) fn lerp(a: f64, b: f64, m: f64) -> f64 {
    if m <= 0.0 {
        a
    } else if m >= 1.0 {
        b
    } else {
        (1.0 - m) * a + m * b
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_round_trips() {
        for s in ["linear", "sigmoid:10", "step:0.5", "log", "minjerk"] {
            let k: ScheduleKind = s.parse().unwrap();
            assert_eq!(k.to_string(), s);
        }
    }

    #[test]
    fn bad_schedules_are_errors() {
        for s in [
            "cubic",
            "sigmoid",
            "sigmoid:x",
            "sigmoid:-1",
            "sigmoid:NaN",
            "step:0",
            "step:1.5",
            "linear:3",
        ] {
            assert!(s.parse::<ScheduleKind>().is_err(), "{s}");
        }
        assert!(matches!(
            "cubic".parse::<ScheduleKind>(),
            Err(Error::UnknownSchedule { .. })
        ));
    }

    #[test]
    fn mix_clamped_tames_closures() {
        let wild = |s: f64| 3.0 * s - 1.0;
        assert_eq!(wild.mix_clamped(0.0), 0.0);
        assert_eq!(wild.mix_clamped(1.0), 1.0);
        assert_eq!((|_s: f64| f64::NAN).mix_clamped(0.5), 0.0);
    }

    #[test]
    fn steep_sigmoid_stays_finite() {
        let s = Sigmoid::new(1e6).unwrap();
        assert_eq!(s.mix(0.0), 0.0);
        assert_eq!(s.mix(1.0), 1.0);
        assert!(s.mix(0.4) < 1e-9 && s.mix(0.6) > 1.0 - 1e-9);
    }
}
