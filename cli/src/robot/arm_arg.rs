//! `--robot NAME|FILE.urdf [--base LINK] [--tip LINK] [--acceleration A]`:
//! the arm every robot command works on, a built-in one or any serial
//! chain of a URDF file.

use robots::Arm;

use crate::error::{CliError, CliResult};

/// The arm flags shared by the robot commands.
#[derive(clap::Args, Debug, Clone)]
pub(crate) struct ArmArgs {
    /// The robot: ur10, baxter-left, baxter-right, or a URDF file
    /// (`panda.urdf`) whose chain --base and --tip choose.
    #[arg(long)]
    pub(crate) robot: String,
    /// URDF: the chain's base link; poses are in its frame (default: the
    /// URDF's root link).
    #[arg(long)]
    pub(crate) base: Option<String>,
    /// URDF: the chain's tip link, whose pose FK gives (default: the one
    /// leaf reached through the most movable joints; a tie is an error
    /// listing the leaves).
    #[arg(long)]
    pub(crate) tip: Option<String>,
    /// Acceleration limit of every joint (rad/s^2). URDF has none: the
    /// default is the built-in arm's (UR10 8, Baxter 4 / 8) or, for a URDF
    /// file, twice each joint's velocity limit per second.
    #[arg(long)]
    pub(crate) acceleration: Option<f64>,
}

impl ArmArgs {
    /// The arm, with each untrusted URDF velocity limit reported on stderr.
    pub(crate) fn arm(&self) -> CliResult<Arm> {
        load_arm(
            &self.robot,
            self.base.as_deref(),
            self.tip.as_deref(),
            self.acceleration,
        )
    }
}

/// [`Arm::load`] with the CLI's flag names in its errors, `--acceleration`
/// applied and the limit notes printed as warnings.
pub(crate) fn load_arm(
    robot: &str,
    base: Option<&str>,
    tip: Option<&str>,
    acceleration: Option<f64>,
) -> CliResult<Arm> {
    let flagged = |e: robots::Error| match &e {
        robots::Error::InvalidSetting { name, .. } => CliError::input(format!(
            "--{name}: {}",
            e.to_string()
                .replacen(&format!("invalid setting `{name}`: "), "", 1)
        )),
        robots::Error::Urdf { .. } => CliError::input(e),
        _ => CliError::input(format!("--robot: {e}")),
    };
    let mut arm = Arm::load(robot, base, tip).map_err(flagged)?;
    if let Some(a) = acceleration {
        arm = arm.with_acceleration(a).map_err(flagged)?;
    }
    for n in arm.limit_notes() {
        eprintln!("warning: {}: {n}", arm.name());
    }
    Ok(arm)
}
