//! The built-in arms' names ([`RobotKind`]) and Baxter's sides: what the
//! command line and Python name; the arms themselves are in `builtin`.

use std::fmt;
use std::str::FromStr;

use crate::error::{Error, Result};

/// The built-in arms, each a URDF file shipped with this crate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RobotKind {
    /// Universal Robots UR10 (CB3): ur_description's `base_link` to `tool0`.
    Ur10,
    /// Baxter's left arm: `base` to the electric gripper's endpoint.
    BaxterLeft,
    /// Baxter's right arm: `base` to the electric gripper's endpoint.
    BaxterRight,
}

impl RobotKind {
    /// Every kind, in the order of [`RobotKind::name`]s shown to users.
    pub const ALL: [RobotKind; 3] = [
        RobotKind::Ur10,
        RobotKind::BaxterLeft,
        RobotKind::BaxterRight,
    ];

    /// The name used on the command line: `ur10`, `baxter-left`, `baxter-right`.
    pub fn name(self) -> &'static str {
        match self {
            RobotKind::Ur10 => "ur10",
            RobotKind::BaxterLeft => "baxter-left",
            RobotKind::BaxterRight => "baxter-right",
        }
    }
}

impl fmt::Display for RobotKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for RobotKind {
    type Err = Error;
    fn from_str(s: &str) -> Result<RobotKind> {
        RobotKind::ALL
            .into_iter()
            .find(|k| k.name().eq_ignore_ascii_case(s))
            .ok_or_else(|| Error::UnknownRobot {
                name: s.to_string(),
                available: RobotKind::ALL.map(RobotKind::name).join(", "),
            })
    }
}

/// A side of Baxter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Side {
    /// The left arm (joint names `left_s0` ...).
    Left,
    /// The right arm (joint names `right_s0` ...).
    Right,
}

impl Side {
    /// `left` or `right`.
    pub fn name(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }
}
