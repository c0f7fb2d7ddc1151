//! The executor's settings, checked once ([`ExecConfig::check`]).

use crate::error::{Error, Result};

/// The most ticks a run may last (its log holds a row per tick).
pub const MAX_RUN_TICKS: usize = 2_000_000;

/// The largest speed factor.
pub const MAX_SPEED: f64 = 10.0;

/// A tick is late when it comes more than this fraction of a period after
/// the period ends.
pub const LATE_MARGIN: f64 = 0.5;

/// Phase stopping: while the arm falls behind its setpoints, the phase
/// advances at `creep` of its rate.
///
/// Re-conditioning puts every setpoint one step from the measured state,
/// so a held arm is never more than a step behind its command: what shows
/// a held or slowed arm is how much of that step it failed to make. The
/// arm falls behind at a tick when, with `s = a - from'` the step that the
/// setpoint before last `a` asked for from the state `from'` it was
/// computed from, either what it has made of it falls short, or it is off
/// the path from `a` to the last setpoint `b` (a pushed joint):
///
/// `max(|s| - (measured - from') . s / |s|, distance(measured, [a, b]))
///     > threshold * |s| + floor`
///
/// (Euclidean norms over the joints). The arm gets two ticks for each
/// step, so that one tick of transport delay (a joint state published
/// before the last setpoint reached the controller, as over ROS 2) is not
/// taken for a held arm; a held or pushed one still falls behind. While it does, the phase creeps, so that the
/// setpoints keep asking for a little motion and the executor sees the arm
/// move again (a setpoint that asked for none could not tell a free arm
/// from a held one); once it makes its steps again the phase runs at its
/// full rate. This is the DMP's phase stopping (Ijspeert et al. 2013,
/// section 3.3) with the error measured per step.
///
/// | setting | default | range |
/// |---|---|---|
/// | `threshold` | 0.5 | (0, 1] |
/// | `floor` | 1e-6 rad | [0, 0.1] (the sensor noise) |
/// | `creep` | 0.02 | (0, 1) |
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhaseStop {
    /// The fraction of the step asked for that the arm may miss.
    pub threshold: f64,
    /// The distance (rad) missed that always counts as following (sensor noise).
    pub floor: f64,
    /// The fraction of its rate the phase advances at while the arm falls behind.
    pub creep: f64,
}

impl Default for PhaseStop {
    fn default() -> Self {
        PhaseStop {
            threshold: 0.5,
            floor: 1e-6,
            creep: 0.02,
        }
    }
}

/// The settings of a run, as given; [`ExecConfig::check`] turns them into
/// [`ExecSettings`], which the executor takes.
///
/// | setting | default | range |
/// |---|---|---|
/// | `duration` | 5 s | (0, 86400] s: the motion from phase 0 to 1 at speed 1 |
/// | `rate` | 125 Hz | (0, 10000] Hz: the control rate |
/// | `speed` | 1 | [0, 10]: the time scale at the start (0 pauses) |
/// | `phase_stop` | on ([`PhaseStop::default`]) | `None`: the phase runs whatever the arm does |
/// | `closed_loop` | true | false: the prediction of the start, goal and via-points played as it is |
/// | `missing_ticks` | 3 | [1, 1000]: ticks without a joint state that stop the run |
/// | `late_ticks` | 5 | [1, 1000]: late ticks in a row that stop the run |
/// | `jump_margin` | 0.1 | [0, 10]: slack on the velocity limit of the state-jump check |
/// | `settle` | 1 s | [0, 60] s: how long after phase 1 the setpoints may take to come to rest on the end |
/// | `pass_through` | 0.1 | (0, 10]: the kernel length (phase) with which predictions pass through their observations; front ends give the model's own ([`cnmp_core::ModelInfo::pass_through_length`]) |
///
/// `duration * rate` may be at most [`MAX_RUN_TICKS`] / 2.
#[derive(Clone, Debug, PartialEq)]
pub struct ExecConfig {
    /// Duration of the motion at speed 1 (s).
    pub duration: f64,
    /// Control rate (Hz).
    pub rate: f64,
    /// Speed factor at the start.
    pub speed: f64,
    /// Phase stopping, or `None`.
    pub phase_stop: Option<PhaseStop>,
    /// Re-condition on the measured state at every tick.
    pub closed_loop: bool,
    /// Ticks without a joint state that stop the run.
    pub missing_ticks: usize,
    /// Late ticks in a row that stop the run.
    pub late_ticks: usize,
    /// Relative slack on the velocity limit of the state-jump check.
    pub jump_margin: f64,
    /// Longest time after phase 1 for the setpoints to come to rest (s).
    pub settle: f64,
    /// The pass-through kernel length (phase units).
    pub pass_through: f64,
}

impl Default for ExecConfig {
    fn default() -> Self {
        ExecConfig {
            duration: 5.0,
            rate: 125.0,
            speed: 1.0,
            phase_stop: Some(PhaseStop::default()),
            closed_loop: true,
            missing_ticks: 3,
            late_ticks: 5,
            jump_margin: 0.1,
            settle: 1.0,
            pass_through: cnmp_core::DEFAULT_PASS_THROUGH,
        }
    }
}

fn bad(name: &'static str, reason: String) -> Error {
    Error::InvalidSetting { name, reason }
}

/// Checks that `value` lies in `[lo, hi]` (and is a number).
fn within(name: &'static str, value: f64, lo: f64, hi: f64, unit: &str) -> Result<()> {
    if (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(bad(
            name,
            format!("{value}{unit} is outside [{lo}, {hi}]{unit}"),
        ))
    }
}

/// Checks a speed factor: in [0, [`MAX_SPEED`]].
pub fn check_speed(speed: f64) -> Result<()> {
    within("speed", speed, 0.0, MAX_SPEED, "")
}

impl ExecConfig {
    /// The settings, checked: each refusal names its setting and range.
    pub fn check(&self) -> Result<ExecSettings> {
        if !(self.duration > 0.0 && self.duration <= 86_400.0) {
            return Err(bad(
                "duration",
                format!("{} s is outside (0, 86400] s", self.duration),
            ));
        }
        robots::check_rate(self.rate).map_err(|e| match e {
            robots::Error::InvalidSetting { reason, .. } => bad("rate", reason),
            e => Error::Robot(e),
        })?;
        let ticks = self.duration * self.rate;
        if ticks > (MAX_RUN_TICKS / 2) as f64 {
            return Err(bad(
                "duration",
                format!(
                    "{} s at {} Hz is {ticks:.0} ticks, more than {} (each tick is a row of the log)",
                    self.duration,
                    self.rate,
                    MAX_RUN_TICKS / 2
                ),
            ));
        }
        check_speed(self.speed)?;
        if let Some(p) = &self.phase_stop {
            if !(p.threshold > 0.0 && p.threshold <= 1.0) {
                return Err(bad(
                    "phase_stop.threshold",
                    format!("{} is outside (0, 1]", p.threshold),
                ));
            }
            within("phase_stop.floor", p.floor, 0.0, 0.1, " rad")?;
            if !(p.creep > 0.0 && p.creep < 1.0) {
                return Err(bad(
                    "phase_stop.creep",
                    format!("{} is outside (0, 1)", p.creep),
                ));
            }
        }
        for (name, v) in [
            ("missing_ticks", self.missing_ticks),
            ("late_ticks", self.late_ticks),
        ] {
            if !(1..=1000).contains(&v) {
                return Err(bad(name, format!("{v} is outside [1, 1000]")));
            }
        }
        within("jump_margin", self.jump_margin, 0.0, 10.0, "")?;
        within("settle", self.settle, 0.0, 60.0, " s")?;
        if !(self.pass_through > 0.0 && self.pass_through <= 10.0) {
            return Err(bad(
                "pass_through",
                format!("{} is outside (0, 10]", self.pass_through),
            ));
        }
        Ok(ExecSettings {
            config: self.clone(),
        })
    }
}

/// Checked settings ([`ExecConfig::check`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ExecSettings {
    config: ExecConfig,
}

impl ExecSettings {
    /// The settings.
    pub fn config(&self) -> &ExecConfig {
        &self.config
    }

    /// The control period (s).
    pub fn period(&self) -> f64 {
        1.0 / self.config.rate
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_pass_and_each_bad_setting_is_named() {
        ExecConfig::default().check().unwrap();
        let d = ExecConfig::default;
        let cases: Vec<(ExecConfig, &str)> = vec![
            (
                ExecConfig {
                    duration: 0.0,
                    ..d()
                },
                "duration",
            ),
            (
                ExecConfig {
                    duration: f64::NAN,
                    ..d()
                },
                "duration",
            ),
            (ExecConfig { rate: 0.0, ..d() }, "rate"),
            (ExecConfig { rate: 1e5, ..d() }, "rate"),
            (
                ExecConfig {
                    duration: 1e5,
                    ..d()
                },
                "duration",
            ),
            (
                ExecConfig {
                    duration: 1000.0,
                    rate: 10_000.0,
                    ..d()
                },
                "ticks",
            ),
            (ExecConfig { speed: -1.0, ..d() }, "speed"),
            (
                ExecConfig {
                    speed: f64::NAN,
                    ..d()
                },
                "speed",
            ),
            (
                ExecConfig {
                    phase_stop: Some(PhaseStop {
                        threshold: 0.0,
                        ..Default::default()
                    }),
                    ..d()
                },
                "phase_stop.threshold",
            ),
            (
                ExecConfig {
                    phase_stop: Some(PhaseStop {
                        creep: 1.0,
                        ..Default::default()
                    }),
                    ..d()
                },
                "phase_stop.creep",
            ),
            (
                ExecConfig {
                    phase_stop: Some(PhaseStop {
                        floor: -1.0,
                        ..Default::default()
                    }),
                    ..d()
                },
                "phase_stop.floor",
            ),
            (
                ExecConfig {
                    missing_ticks: 0,
                    ..d()
                },
                "missing_ticks",
            ),
            (
                ExecConfig {
                    late_ticks: 5000,
                    ..d()
                },
                "late_ticks",
            ),
            (
                ExecConfig {
                    jump_margin: -0.1,
                    ..d()
                },
                "jump_margin",
            ),
            (
                ExecConfig {
                    settle: 100.0,
                    ..d()
                },
                "settle",
            ),
            (
                ExecConfig {
                    pass_through: 0.0,
                    ..d()
                },
                "pass_through",
            ),
        ];
        for (c, needle) in cases {
            let e = c.check().unwrap_err().to_string();
            assert!(e.contains(needle), "{needle}: {e}");
            assert_eq!(e.lines().count(), 1);
        }
    }
}
