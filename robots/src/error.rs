//! The crate's error type.

use std::fmt;

/// What is wrong with one point of a trajectory, as found by the safety
/// check ([`crate::SafetyCheck`]).
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Fault {
    /// A position (or the time) is NaN or infinite.
    NotFinite {
        /// The value found.
        value: f64,
    },
    /// A joint position outside its limits.
    Position {
        /// The commanded position (rad).
        value: f64,
        /// Lower limit (rad).
        min: f64,
        /// Upper limit (rad).
        max: f64,
    },
    /// A joint velocity (finite difference to the previous point) above
    /// its limit.
    Velocity {
        /// Absolute velocity (rad/s).
        value: f64,
        /// Limit (rad/s).
        limit: f64,
    },
    /// A joint acceleration (second difference around this point) above
    /// its limit.
    Acceleration {
        /// Absolute acceleration (rad/s^2).
        value: f64,
        /// Limit (rad/s^2).
        limit: f64,
    },
    /// A change from the previous point larger than the largest allowed
    /// per-step change, whatever the timing.
    Step {
        /// Absolute change (rad).
        change: f64,
        /// Limit (rad).
        limit: f64,
    },
    /// The time of this point is not after the time of the previous one.
    TimeNotIncreasing {
        /// Time of the previous point (s).
        previous: f64,
        /// Time of this point (s).
        this: f64,
    },
    /// The first point is farther from the arm's current state than allowed.
    FarFromCurrent {
        /// Current position (rad).
        current: f64,
        /// Commanded first position (rad).
        first: f64,
        /// Largest allowed distance (rad).
        limit: f64,
    },
    /// A value of the arm's current state (a joint position read from
    /// the robot) is NaN or infinite, so the first point's distance from it
    /// cannot be checked.
    CurrentNotFinite {
        /// The value read.
        value: f64,
    },
    /// A streamed setpoint is farther from the measured state it was
    /// computed from than the arm moves in one tick at its velocity limit
    /// plus the start distance ([`crate::StreamCheck`]).
    FarFromMeasured {
        /// Measured position (rad).
        measured: f64,
        /// Setpoint position (rad).
        setpoint: f64,
        /// Largest allowed distance (rad).
        limit: f64,
    },
    /// The point has a different number of joints than the arm.
    JointCount {
        /// Joints of the arm.
        expected: usize,
        /// Values in the point.
        found: usize,
    },
}

impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Fault::NotFinite { value } => write!(f, "value is {value}"),
            Fault::Position { value, min, max } => {
                write!(f, "position {value:.6} rad outside [{min:.6}, {max:.6}]")
            }
            Fault::Velocity { value, limit } => {
                write!(f, "velocity {value:.4} rad/s above limit {limit:.4}")
            }
            Fault::Acceleration { value, limit } => {
                write!(f, "acceleration {value:.4} rad/s^2 above limit {limit:.4}")
            }
            Fault::Step { change, limit } => {
                write!(f, "jump of {change:.6} rad in one step (largest allowed {limit:.6})")
            }
            Fault::TimeNotIncreasing { previous, this } => {
                write!(f, "time {this} s is not after the previous point's {previous} s")
            }
            Fault::FarFromCurrent {
                current,
                first,
                limit,
            } => write!(
                f,
                "first point {first:.6} rad is {:.6} rad from the current {current:.6} (allowed {limit:.6}); move there slowly first",
                (first - current).abs()
            ),
            Fault::CurrentNotFinite { value } => write!(
                f,
                "the current joint state is {value}, so the first point's distance from it cannot be checked"
            ),
            Fault::FarFromMeasured {
                measured,
                setpoint,
                limit,
            } => write!(
                f,
                "setpoint {setpoint:.6} rad is {:.6} rad from the measured {measured:.6} (allowed {limit:.6} in this tick)",
                (setpoint - measured).abs()
            ),
            Fault::JointCount { expected, found } => {
                write!(f, "{found} joint values, the arm has {expected}")
            }
        }
    }
}

csv_table::with_file_errors! {
    /// Errors of arm models, recordings, the safety check and robot backends.
    #[derive(Debug, thiserror::Error)]
    #[non_exhaustive]
    pub enum Error {
        /// The safety check refused a trajectory: the first offending point
        /// (0-based) and joint.
        #[error("unsafe trajectory at point {point}{}: {fault}", joint.as_ref().map(|j| format!(", joint `{j}`")).unwrap_or_default())]
        Unsafe {
            /// Index of the first offending point (0-based).
            point: usize,
            /// Name of the offending joint, when one joint is at fault.
            joint: Option<String>,
            /// What is wrong.
            fault: Fault,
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
        /// A robot name is unknown.
        #[error("unknown robot `{name}` (available: {available})")]
        UnknownRobot {
            /// The name asked for.
            name: String,
            /// The names that exist, comma-separated.
            available: String,
        },
        /// A URDF file that cannot make an arm: the file, the line when
        /// known, the element (`joint `j3``, `link `tool0``, `<!DOCTYPE>`,
        /// `robot`, `file`) and why.
        #[error("{}{}: {}: {}", one_line(file), line.map(|l| format!(":{l}")).unwrap_or_default(), one_line(element), one_line(reason))]
        Urdf {
            /// The file (or the name given to URDF text).
            file: String,
            /// The 1-based line, when known.
            line: Option<usize>,
            /// The element at fault.
            element: String,
            /// What is wrong.
            reason: String,
        },
        /// Inverse kinematics did not reach the pose within tolerance.
        #[error("inverse kinematics failed{}: position error {position_error:.3e} m, orientation error {orientation_error:.3e} rad after {iterations} iterations", point.map(|p| format!(" at point {p}")).unwrap_or_default())]
        IkFailed {
            /// The trajectory point, when solving along a trajectory.
            point: Option<usize>,
            /// Remaining position error (m).
            position_error: f64,
            /// Remaining orientation error (rad).
            orientation_error: f64,
            /// Iterations spent.
            iterations: usize,
        },
        /// A trajectory or recording is unusable as a whole.
        #[error("invalid trajectory: {reason}")]
        InvalidTrajectory {
            /// What is wrong.
            reason: String,
        },
        /// A setting is out of range.
        #[error("invalid setting `{name}`: {reason}")]
        InvalidSetting {
            /// The setting.
            name: &'static str,
            /// Why.
            reason: String,
        },
        /// A robot backend failed (connection, topic, timeout).
        #[error("robot backend: {reason}")]
        Backend {
            /// What went wrong.
            reason: String,
        },
        /// Writing a file failed ([`cnmp_core::write_atomic`]).
        #[error(transparent)]
        Core(#[from] cnmp_core::Error),
    }
    other => |e: csv_table::Error| Error::InvalidTrajectory {
        reason: e.to_string(),
    }
}

/// Result alias of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// `text` on one line: control characters (a newline inside a quoted name
/// of a hostile file) written as their escapes.
fn one_line(text: &str) -> String {
    text.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_default().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}

cnmp_core::impl_setting_error!(Error { InvalidSetting });
