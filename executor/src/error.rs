//! The crate's errors: settings refused before a run, and the faults that
//! stop one.

use std::fmt;

/// Why a run stopped: what was wrong at one tick.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum FaultReason {
    /// No joint state arrived for `ticks` ticks in a row.
    Missing {
        /// Ticks without a state.
        ticks: usize,
    },
    /// A measured position is NaN or infinite.
    NotFinite {
        /// The value read.
        value: f64,
    },
    /// A measured position is farther from the last one than the joint's
    /// velocity limit allows in the time between them.
    Jump {
        /// The change (rad).
        change: f64,
        /// The largest change allowed (rad).
        limit: f64,
    },
    /// The measured state has another number of joints than the arm.
    JointCount {
        /// Joints of the arm.
        expected: usize,
        /// Values read.
        found: usize,
    },
    /// The safety check refused the setpoint (it was not sent).
    Refused(robots::Fault),
    /// `count` ticks in a row came more than half a period late.
    Late {
        /// Late ticks in a row.
        count: usize,
        /// The last interval between ticks (s).
        interval: f64,
        /// The control period (s).
        period: f64,
    },
    /// A tick's time is not after the previous tick's.
    TimeNotIncreasing {
        /// The previous tick's time (s).
        previous: f64,
        /// This tick's time (s).
        this: f64,
    },
    /// The model's prediction failed (for instance a non-finite mean).
    Prediction(String),
    /// The robot backend failed while reading or sending.
    Backend(String),
    /// The run went on for more ticks than its log holds.
    TooLong {
        /// The most ticks a run may last.
        ticks: usize,
    },
}

impl fmt::Display for FaultReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FaultReason::Missing { ticks } => write!(f, "no joint state for {ticks} ticks"),
            FaultReason::NotFinite { value } => write!(f, "measured position is {value}"),
            FaultReason::Jump { change, limit } => write!(
                f,
                "measured state jumped {change:.6} rad since the last one (the velocity limit allows {limit:.6})"
            ),
            FaultReason::JointCount { expected, found } => {
                write!(f, "joint state has {found} positions, the arm {expected} joints")
            }
            FaultReason::Refused(fault) => write!(f, "setpoint refused: {fault}"),
            FaultReason::Late {
                count,
                interval,
                period,
            } => write!(
                f,
                "{count} ticks in a row overran the {:.3} ms period (the last came {:.3} ms after the one before)",
                period * 1e3,
                interval * 1e3
            ),
            FaultReason::TimeNotIncreasing { previous, this } => {
                write!(f, "tick time {this} s is not after the previous tick's {previous} s")
            }
            FaultReason::Prediction(reason) => write!(f, "prediction failed: {reason}"),
            FaultReason::Backend(reason) => write!(f, "robot backend: {reason}"),
            FaultReason::TooLong { ticks } => {
                write!(f, "the run lasted {ticks} ticks, the most one may last")
            }
        }
    }
}

/// A fault that stopped a run: the tick (0 is the start), its time, the
/// joint when one joint is at fault, and the reason.
#[derive(Clone, Debug, PartialEq)]
pub struct Fault {
    /// The tick (0: the start).
    pub tick: usize,
    /// The tick's time (s, the run's clock).
    pub time: f64,
    /// The joint at fault, by name.
    pub joint: Option<String>,
    /// What was wrong.
    pub reason: FaultReason,
}

impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "tick {} (t={:.3} s)", self.tick, self.time)?;
        if let Some(j) = &self.joint {
            write!(f, ", joint `{j}`")?;
        }
        write!(f, ": {}", self.reason)
    }
}

/// Errors of the executor.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A fault stopped the run.
    #[error("{0}")]
    Fault(Box<Fault>),
    /// A setting is out of range.
    #[error("invalid setting `{name}`: {reason}")]
    InvalidSetting {
        /// The setting.
        name: &'static str,
        /// Why.
        reason: String,
    },
    /// Two things that must have the same size do not.
    #[error("{what}: expected {expected} values, found {found}")]
    DimensionMismatch {
        /// Expected size.
        expected: usize,
        /// Size found.
        found: usize,
        /// What was measured.
        what: &'static str,
    },
    /// The executor was used out of order (a step before the start, after the end).
    #[error("executor: {0}")]
    State(&'static str),
    /// The model refused a prediction before the run.
    #[error(transparent)]
    Core(#[from] cnmp_core::Error),
    /// The robots crate refused a setting or a state before the run.
    #[error(transparent)]
    Robot(#[from] robots::Error),
    /// Writing the log failed.
    #[error(transparent)]
    Csv(#[from] csv_table::Error),
}

impl Error {
    /// The fault, when a fault stopped the run.
    pub fn fault(&self) -> Option<&Fault> {
        match self {
            Error::Fault(f) => Some(f),
            _ => None,
        }
    }
}

impl From<Fault> for Error {
    fn from(f: Fault) -> Self {
        Error::Fault(Box::new(f))
    }
}

/// Result alias of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;
