//! `cnmp robot run`: a skill executed closed loop, re-conditioned on the
//! measured state at every tick.

use std::path::PathBuf;

use clap::ValueEnum;
use cnmp_core::{Batch, Cnmp, PassThroughSetting};
use executor::{Conditions, ExecConfig, Executor, SimClock, WallClock};
use robots::{Arm, Hold, Push, SafetyCheck, SimArm, SimFault, SimStream};

use super::{joints_of, ArmArgs};
use crate::args::named;
use crate::error::{CliError, CliResult};
use crate::util::parse_f64_list;

/// Where a closed-loop run goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub(super) enum RunBackend {
    /// The simulated arm of the robots crate (a first-order tracking lag).
    Sim,
    /// ROS 2 over DDS (needs a cnmp built with `--features ros2`): joint
    /// states from --state-topic, setpoints to --command-topic; the domain
    /// comes from ROS_DOMAIN_ID, ROS_LOCALHOST_ONLY=1 keeps it on this
    /// machine; real time; a fault or Ctrl-C holds the last setpoint.
    Ros2,
}

/// What `--backend ros2` sends each tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub(super) enum CommandTypeArg {
    /// std_msgs/Float64MultiArray of the positions, in the arm's joint
    /// order (ros2_controllers' forward_position_controller).
    Float64Array,
    /// A one-point trajectory_msgs/JointTrajectory (positions, velocities,
    /// time_from_start one period) for a joint_trajectory_controller.
    JointTrajectory,
}

#[derive(clap::Args, Debug)]
pub(super) struct RunArgs {
    /// Model file whose values are the robot's joints, in its order (train
    /// on the joint columns).
    #[arg(long)]
    model: PathBuf,
    #[command(flatten)]
    arm: ArmArgs,
    /// Duration of the motion at speed 1 (s).
    #[arg(long, allow_negative_numbers = true)]
    duration: f64,
    /// Task parameters `a,b,...` (or a skill's name stored in the model).
    #[arg(long)]
    tp: Option<String>,
    /// The joint positions at the end (phase 1): `q1,q2,...`.
    #[arg(long, allow_negative_numbers = true)]
    goal: Option<String>,
    /// A via-point `t,q1,q2,...` (phase in (0, 1], then the joints); repeat for more.
    #[arg(long, allow_negative_numbers = true)]
    via: Vec<String>,
    /// Control rate (Hz, at most 10000); default the robot's (UR10 125, Baxter 100, a URDF arm 100).
    #[arg(long, allow_negative_numbers = true)]
    rate: Option<f64>,
    /// Where the motion goes.
    #[arg(long, value_enum, default_value_t = RunBackend::Sim)]
    backend: RunBackend,
    /// ROS 2: the topic the setpoints go to; default
    /// /forward_position_controller/commands (float64-array) or
    /// /scaled_joint_trajectory_controller/joint_trajectory
    /// (joint-trajectory).
    #[arg(long)]
    command_topic: Option<String>,
    /// ROS 2: what each setpoint is sent as.
    #[arg(long, value_enum)]
    command_type: Option<CommandTypeArg>,
    /// ROS 2: the sensor_msgs/JointState topic (joints matched by name);
    /// default /joint_states.
    #[arg(long)]
    state_topic: Option<String>,
    /// ROS 2: how long to wait for the command topic's subscriber and the
    /// first joint state (s).
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    discovery_timeout: f64,
    /// Write the run here (CSV per tick: time, phase, the joints measured,
    /// `<joint>_cmd` the setpoints, tracking_error, behind), also when a
    /// fault stops it.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Speed factor (0 to 10; 2 runs the motion in half its duration).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    speed: f64,
    /// Play the plan of the start, goal and via-points open loop (never
    /// re-conditioned on the measured state), for comparison.
    #[arg(long)]
    open_loop: bool,
    /// No phase stopping: the phase runs on while the arm falls behind.
    #[arg(long)]
    no_phase_stop: bool,
    /// Kernel length (phase) with which predictions pass through their
    /// observations; default the length the model recorded at training.
    #[arg(long, allow_negative_numbers = true)]
    pass_through: Option<f64>,
    /// Simulated arm: where it starts, `q1,q2,...`; default the plan's
    /// first point (the prediction of the goal and via-points at phase 0).
    #[arg(long, allow_negative_numbers = true)]
    sim_start: Option<String>,
    /// Simulated arm: its first-order tracking lag (s, default 0.03; 0 is an ideal arm
    /// that is at each setpoint on time): dq/dt = v_ff + (r - q) / lag, r
    /// moving from the last setpoint to the new one over the tick.
    #[arg(long, allow_negative_numbers = true)]
    sim_lag: Option<f64>,
    /// Simulated arm: a push `T:JOINT:DELTA[:SECS]`: from time T (s) joint
    /// JOINT (a name or a 0-based index) is moved DELTA rad, along a
    /// minimum-jerk profile at half its limits (or in SECS s; 0: at once,
    /// a jump). Repeat for more.
    #[arg(long, allow_negative_numbers = true, value_parser = named::<Push>("--perturb"))]
    perturb: Vec<Push>,
    /// Simulated arm: a hold `T0:T1`: the arm does not move between T0 and
    /// T1 (s). Repeat for more.
    #[arg(long, value_parser = named::<Hold>("--hold"))]
    hold: Vec<Hold>,
    /// Simulated arm: a sensor fault, `nan:T:JOINT` (the joint reads NaN
    /// from T on) or `freeze:T` (no joint state from T on). Repeat for more.
    #[arg(long, value_parser = named::<SimFault>("--sim-fault"))]
    sim_fault: Vec<SimFault>,
    /// Simulated arm in real time (a wall clock, so that a tick that
    /// overruns its period counts); by default as fast as it computes.
    #[arg(long)]
    realtime: bool,
}

/// The flag of an executor setting, for its refusal.
fn flag(name: &str) -> String {
    match name {
        "pass_through" => "--pass-through".into(),
        "tp" | "goal" | "via" | "rate" | "duration" | "speed" => format!("--{name}"),
        other => other.replace('_', "-"),
    }
}

/// An executor error as a CLI error: a fault is a failure (exit 1), a
/// setting bad input (exit 2), naming its flag.
fn exec_err(e: executor::Error) -> CliError {
    match e {
        executor::Error::Fault(f) => CliError::failure(f),
        executor::Error::InvalidSetting { name, reason } => {
            CliError::input(format!("{}: {reason}", flag(name)))
        }
        executor::Error::DimensionMismatch {
            what: "task parameters",
            expected,
            found,
        } => CliError::input(format!(
            "--tp: {found} task parameters, the model has {expected}"
        )),
        executor::Error::Csv(e) => CliError::from(e),
        executor::Error::Core(e) => CliError::from(e),
        e => CliError::input(e),
    }
}

/// `--tp`: numbers, or the name of a skill of the model.
fn task_parameters(model: &Cnmp, tp: Option<&str>) -> CliResult<Vec<f64>> {
    let tp = match tp {
        None => Vec::new(),
        Some(s) => match model.info().skill(s.trim()) {
            Some(skill) => skill.tp.clone(),
            None => parse_f64_list(s, "--tp")?,
        },
    };
    crate::predict::check_tp(model, &tp, "--tp")?;
    Ok(tp)
}

/// The model's values must be the arm's joints, in order.
fn check_values(model: &Cnmp, arm: &Arm, path: &std::path::Path) -> CliResult {
    let values = &model.info().value_names;
    if values.as_slice() != arm.joint_names() {
        return Err(CliError::input(format!(
            "{}: the model's values [{}] are not the joints of {} [{}] in order (train it on the joint columns)",
            path.display(),
            values.join(", "),
            arm.name(),
            arm.joint_names().join(", ")
        )));
    }
    Ok(())
}

/// The plan's first point without a start: the prediction of the goal and
/// via-points at phase 0.
fn first_point(
    model: &Cnmp,
    tp: &[f64],
    conditions: &Conditions,
    length: f64,
) -> CliResult<Vec<f64>> {
    let obs = conditions.observations();
    if obs.is_empty() {
        return Err(CliError::input(
            "--sim-start: needed without --goal or --via (nothing to predict a first point from)",
        ));
    }
    let mut batch = Batch::new(tp.len(), cnmp_core::Predictor::d_y(&model));
    batch.push_trajectory(obs.iter().map(|(t, y)| (*t, y.as_slice())), tp, &[0.0])?;
    let setting = PassThroughSetting::from_length(length)?;
    Ok(setting.predict(model, &batch)?.mean(0).to_vec())
}

/// Refuses the flags of the other backend: the simulated arm's with
/// `--backend ros2`, the ROS 2 ones with `--backend sim`.
fn check_backend_flags(a: &RunArgs) -> CliResult {
    let (sim, ros2) = (
        [
            ("--sim-start", a.sim_start.is_some()),
            ("--sim-lag", a.sim_lag.is_some()),
            ("--perturb", !a.perturb.is_empty()),
            ("--hold", !a.hold.is_empty()),
            ("--sim-fault", !a.sim_fault.is_empty()),
            ("--realtime", a.realtime),
        ],
        [
            ("--command-topic", a.command_topic.is_some()),
            ("--command-type", a.command_type.is_some()),
            ("--state-topic", a.state_topic.is_some()),
        ],
    );
    let (wrong, backend): (&[(&str, bool)], &str) = match a.backend {
        RunBackend::Sim => (&ros2, "ros2"),
        RunBackend::Ros2 => (&sim, "sim"),
    };
    match wrong.iter().find(|(_, given)| *given) {
        Some((flag, _)) => Err(CliError::input(format!(
            "{flag}: only with --backend {backend}"
        ))),
        None => Ok(()),
    }
}

/// The simulated arm of `--backend sim`, with its pushes, holds and faults.
fn sim_stream(
    a: &RunArgs,
    arm: &Arm,
    model: &Cnmp,
    tp: &[f64],
    conditions: &Conditions,
    pass_through: f64,
) -> CliResult<SimStream> {
    let start = match &a.sim_start {
        Some(s) => joints_of(s, arm, "--sim-start")?,
        None => first_point(model, tp, conditions, pass_through)?,
    };
    let sim_err =
        |flag: &'static str| move |e: robots::Error| CliError::input(format!("{flag}: {e}"));
    let lag = a.sim_lag.unwrap_or(0.03);
    let mut sim = SimStream::new(arm.clone(), &start, lag).map_err(|e| match e {
        robots::Error::InvalidSetting {
            name: "lag",
            reason,
        } => CliError::input(format!("--sim-lag: {reason}")),
        e => CliError::input(format!(
            "--sim-start: {e}{}",
            if a.sim_start.is_none() {
                " (the plan's first point; give --sim-start)"
            } else {
                ""
            }
        )),
    })?;
    for p in &a.perturb {
        sim = sim.with_push(p).map_err(sim_err("--perturb"))?;
    }
    for h in &a.hold {
        sim = sim.with_hold(*h).map_err(sim_err("--hold"))?;
    }
    for f in &a.sim_fault {
        sim = sim.with_fault(f).map_err(sim_err("--sim-fault"))?;
    }
    Ok(sim)
}

pub(super) fn run(a: RunArgs) -> CliResult {
    check_backend_flags(&a)?;
    #[cfg(not(feature = "ros2"))]
    if a.backend == RunBackend::Ros2 {
        return Err(super::not_built(&a.model, "ROS 2", "ros2"));
    }
    let arm = a.arm.arm()?;
    let model = Cnmp::load(&a.model)?;
    check_values(&model, &arm, &a.model)?;
    if let Some(out) = &a.out {
        cnmp_core::check_writable(out)?;
    }
    let tp = task_parameters(&model, a.tp.as_deref())?;
    let mut conditions = Conditions::new(tp.clone());
    if let Some(g) = &a.goal {
        conditions = conditions.with_goal(joints_of(g, &arm, "--goal")?);
    }
    for (i, v) in a.via.iter().enumerate() {
        let what = format!("--via {}", i + 1);
        let mut values = parse_f64_list(v, &what)?;
        if values.len() != arm.dof() + 1 {
            return Err(CliError::input(format!(
                "{what}: {} numbers, expected {} (the phase and {} joints)",
                values.len(),
                arm.dof() + 1,
                arm.dof()
            )));
        }
        let t = values.remove(0);
        conditions = conditions.with_via(t, values);
    }
    let rate = a.rate.unwrap_or(SimArm::rate_of(&arm));
    let pass_through = a.pass_through.unwrap_or(model.info().pass_through_length());
    let settings = ExecConfig {
        duration: a.duration,
        rate,
        speed: a.speed,
        phase_stop: (!a.no_phase_stop).then(Default::default),
        closed_loop: !a.open_loop,
        pass_through,
        ..ExecConfig::default()
    }
    .check()
    .map_err(exec_err)?;
    let sim = match a.backend {
        RunBackend::Sim => Some(sim_stream(
            &a,
            &arm,
            &model,
            &tp,
            &conditions,
            pass_through,
        )?),
        RunBackend::Ros2 => None,
    };
    let mut exec =
        Executor::new(&model, SafetyCheck::new(&arm), conditions, settings).map_err(exec_err)?;
    let (outcome, place) = match sim {
        Some(mut sim) => {
            let outcome = if a.realtime {
                executor::run(&mut exec, &mut sim, &mut WallClock::default())
            } else {
                executor::run(&mut exec, &mut sim, &mut SimClock::default())
            };
            (outcome, format!("on the simulated {}", arm.name()))
        }
        None => ros2_run(&a, &arm, &mut exec)?,
    };
    let log = exec.log();
    if let Some(out) = &a.out {
        log.write(out).map_err(exec_err)?;
        eprintln!("wrote the run ({} ticks) to {}", log.len(), out.display());
    }
    outcome.map_err(exec_err)?;
    let last = log.len() - 1;
    let worst = (0..log.len())
        .map(|i| log.tracking_error(i))
        .fold(0.0, f64::max);
    let end = match &a.goal {
        Some(g) => {
            let goal = joints_of(g, &arm, "--goal")?;
            let miss = log
                .measured(last)
                .iter()
                .zip(&goal)
                .map(|(m, g)| (m - g).abs());
            format!(", {:.4} rad from the goal", miss.fold(0.0, f64::max))
        }
        None => String::new(),
    };
    println!(
        "ran {} ticks ({:.3} s) {} {place} at {rate} Hz: phase {}{end}, largest tracking error {:.4} rad",
        log.len(),
        log.time(last) - log.time(0),
        if a.open_loop { "open loop" } else { "closed loop" },
        log.phase(last),
        worst
    );
    Ok(())
}

/// `--backend ros2`: the run on a [`robots::ros2::Ros2Stream`] in real time;
/// the outcome and where it ran.
#[cfg(feature = "ros2")]
fn ros2_run(
    a: &RunArgs,
    arm: &Arm,
    exec: &mut Executor<&Cnmp>,
) -> CliResult<(executor::Result<()>, String)> {
    use robots::ros2::CommandType;
    let command = match a.command_type {
        None | Some(CommandTypeArg::Float64Array) => CommandType::Float64Array,
        Some(CommandTypeArg::JointTrajectory) => CommandType::JointTrajectory,
    };
    let stream = super::ros2::run_stream(
        arm,
        command,
        a.command_topic.as_deref(),
        a.state_topic.as_deref(),
        a.discovery_timeout,
    )?;
    let mut stream = super::ros2::Interruptible::on_ctrl_c(stream);
    let (kind, topic) = stream.inner().command();
    let place = format!(
        "on {} over ROS 2 ({kind} on {topic}, domain {})",
        arm.name(),
        stream.inner().settings().domain_id
    );
    let outcome = executor::run(exec, &mut stream, &mut WallClock::default());
    Ok((outcome, place))
}

#[cfg(not(feature = "ros2"))]
fn ros2_run(
    a: &RunArgs,
    _arm: &Arm,
    _exec: &mut Executor<&Cnmp>,
) -> CliResult<(executor::Result<()>, String)> {
    Err(super::not_built(&a.model, "ROS 2", "ros2"))
}
