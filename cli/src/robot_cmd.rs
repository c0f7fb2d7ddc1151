//! `cnmp robot check|fk|ik|play|record`: trajectories on the UR10 and
//! Baxter, in the recorder CSV layout.

use std::path::{Path, PathBuf};

use clap::{Subcommand, ValueEnum};
use robots::{Arm, IkConfig, Recording, Robot, RobotKind, SafetyCheck, SimArm};

use crate::error::{CliError, CliResult};
use crate::util::parse_f64_list;

/// Check, convert, play and record robot trajectories.
#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    #[command(subcommand)]
    command: RobotCommand,
}

#[derive(Subcommand, Debug)]
enum RobotCommand {
    /// Run the safety check on a trajectory: exit 0 if safe, else 1 naming
    /// the first offending point and joint.
    Check(CheckArgs),
    /// Compute the pose columns of a recorder file from its joints.
    Fk(ConvertArgs),
    /// Compute the joint columns of a recorder file from its pose columns.
    Ik(IkArgs),
    /// Play a trajectory on the simulated arm or through ROS.
    Play(PlayArgs),
    /// Record the joint states of a robot through ROS.
    Record(RecordArgs),
}

/// Where motion goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Backend {
    /// The simulated arm of the robots crate.
    Sim,
    /// ROS 1 topics (needs a cnmp built with `--features ros`).
    Ros,
    /// ROS 2 over DDS (needs a cnmp built with `--features ros2`); the
    /// domain comes from ROS_DOMAIN_ID, ROS_LOCALHOST_ONLY=1 keeps it on
    /// this machine.
    Ros2,
}

/// Where the simulated arm starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum SimStart {
    /// At the trajectory's first point.
    First,
    /// At the robot's home pose (use --approach to get to the first point).
    Home,
}

#[derive(clap::Args, Debug)]
struct RobotArg {
    /// The robot: ur10, baxter-left or baxter-right.
    #[arg(long)]
    robot: String,
    /// Which arm of the file (0-based) when its joint names do not say.
    #[arg(long)]
    arm: Option<usize>,
}

#[derive(clap::Args, Debug)]
struct CheckArgs {
    #[command(flatten)]
    robot: RobotArg,
    /// Recorder CSV (`Time` in ms, joint columns by name).
    #[arg(long)]
    traj: PathBuf,
    /// The arm's current joint positions `q1,q2,...`; the first point must
    /// then be near them.
    #[arg(long)]
    current: Option<String>,
    /// Largest change of one joint between two points (rad).
    #[arg(long, default_value_t = SafetyCheck::DEFAULT_MAX_STEP)]
    max_step: f64,
    /// Print the result as one JSON object.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args, Debug)]
struct ConvertArgs {
    #[command(flatten)]
    robot: RobotArg,
    /// Recorder CSV to read.
    #[arg(long)]
    traj: PathBuf,
    /// Recorder CSV to write.
    #[arg(long)]
    out: PathBuf,
}

#[derive(clap::Args, Debug)]
struct IkArgs {
    #[command(flatten)]
    convert: ConvertArgs,
    /// Joint positions `q1,q2,...` to seed the first row (default: home).
    #[arg(long)]
    seed: Option<String>,
}

#[derive(clap::Args, Debug)]
struct PlayArgs {
    #[command(flatten)]
    robot: RobotArg,
    /// Recorder CSV with the joint trajectory.
    #[arg(long)]
    traj: PathBuf,
    /// Where the motion goes.
    #[arg(long, value_enum, default_value_t = Backend::Sim)]
    backend: Backend,
    /// Controller rate (Hz, at most 10000); default the robot's (UR10 125, Baxter 100).
    #[arg(long)]
    rate: Option<f64>,
    /// Bring the arm to the first point first, at this fraction of its
    /// velocity and acceleration limits (else a far first point is refused).
    #[arg(long)]
    approach: Option<f64>,
    /// Where the simulated arm starts.
    #[arg(long, value_enum, default_value_t = SimStart::First)]
    start: SimStart,
    /// Write what the simulated arm executed here (recorder CSV).
    #[arg(long)]
    out: Option<PathBuf>,
    /// ROS 2: publish one trajectory_msgs/JointTrajectory on this topic
    /// (default /scaled_joint_trajectory_controller/joint_trajectory).
    #[arg(long, conflicts_with = "action")]
    topic: Option<String>,
    /// ROS 2: send a control_msgs/action/FollowJointTrajectory goal to this
    /// action instead (the UR driver's is
    /// /scaled_joint_trajectory_controller/follow_joint_trajectory) and wait
    /// for its result; Ctrl-C cancels it.
    #[arg(long)]
    action: Option<String>,
    /// ROS 2: the joint-state topic read before moving.
    #[arg(long, default_value = "/joint_states")]
    state_topic: String,
    /// ROS 2: how long to wait for the subscriber or action server (s).
    #[arg(long, default_value_t = 10.0)]
    discovery_timeout: f64,
}

#[derive(clap::Args, Debug)]
struct RecordArgs {
    /// The robot: ur10, baxter-left or baxter-right.
    #[arg(long)]
    robot: String,
    /// Where the joint states come from (`ros` or `ros2`).
    #[arg(long, value_enum, default_value_t = Backend::Ros)]
    backend: Backend,
    /// ROS 2: the sensor_msgs/JointState topic.
    #[arg(long, default_value = "/joint_states")]
    topic: String,
    /// Recorder CSV to write.
    #[arg(long)]
    out: PathBuf,
    /// Sampling rate (Hz, at most 10000) of `ros`; `ros2` records every
    /// message.
    #[arg(long, default_value_t = 100.0)]
    rate: f64,
    /// How long to record (s).
    #[arg(long, default_value_t = 10.0)]
    duration: f64,
}

/// A robots error as a CLI error: an unsafe trajectory or a backend failure
/// is a failure (exit 1), anything else bad input (exit 2).
pub(crate) fn robot_err(context: &Path) -> impl Fn(robots::Error) -> CliError + '_ {
    move |e| match e {
        robots::Error::Unsafe { point, .. } => CliError::failure(format!(
            "{}: {e} (CSV line {})",
            context.display(),
            point + 2
        )),
        robots::Error::Backend { .. } | robots::Error::IkFailed { .. } => {
            CliError::failure(format!("{}: {e}", context.display()))
        }
        robots::Error::Csv { .. } | robots::Error::Io { .. } => CliError::input(e),
        robots::Error::Train(e) => CliError::from(e),
        e => CliError::input(format!("{}: {e}", context.display())),
    }
}

fn kind_of(name: &str) -> CliResult<RobotKind> {
    name.parse::<RobotKind>()
        .map_err(|e| CliError::input(format!("--robot: {e}")))
}

/// The index of `arm`'s columns in `rec`: by joint names, else `--arm`,
/// else the only arm.
fn arm_index(rec: &Recording, arm: &Arm, explicit: Option<usize>, path: &Path) -> CliResult<usize> {
    if let Some(i) = explicit {
        if i >= rec.arms.len() {
            return Err(CliError::input(format!(
                "{}: --arm {i}, but the file has {} arm(s)",
                path.display(),
                rec.arms.len()
            )));
        }
        return Ok(i);
    }
    if let Some(i) = rec.find_arm(arm) {
        return Ok(i);
    }
    if rec.arms.len() == 1 {
        return Ok(0);
    }
    Err(CliError::input(format!(
        "{}: no arm with the joints of {} ({}); pick one with --arm",
        path.display(),
        arm.kind(),
        arm.joint_names().join(", ")
    )))
}

fn joints_of(s: &str, arm: &Arm, what: &str) -> CliResult<Vec<f64>> {
    let v = parse_f64_list(s, what)?;
    if v.len() != arm.dof() {
        return Err(CliError::input(format!(
            "{what}: {} values, {} has {} joints",
            v.len(),
            arm.kind(),
            arm.dof()
        )));
    }
    Ok(v)
}

/// Runs `cnmp robot ...`.
pub(crate) fn run(args: Args) -> CliResult {
    match args.command {
        RobotCommand::Check(a) => check(a),
        RobotCommand::Fk(a) => fk(a),
        RobotCommand::Ik(a) => ik(a),
        RobotCommand::Play(a) => play(a),
        RobotCommand::Record(a) => record(a),
    }
}

fn load(robot: &RobotArg, path: &Path) -> CliResult<(Arm, Recording, usize)> {
    let arm = kind_of(&robot.robot)?.arm();
    let rec = Recording::read(path).map_err(robot_err(path))?;
    let index = arm_index(&rec, &arm, robot.arm, path)?;
    Ok((arm, rec, index))
}

fn trajectory(
    rec: &Recording,
    index: usize,
    arm: &Arm,
    path: &Path,
) -> CliResult<robots::JointTrajectory> {
    let traj = rec.joint_trajectory(index).map_err(robot_err(path))?;
    if traj.joint_names != arm.joint_names() {
        return Err(CliError::input(format!(
            "{}: joints [{}] are not those of {} [{}]",
            path.display(),
            traj.joint_names.join(", "),
            arm.kind(),
            arm.joint_names().join(", ")
        )));
    }
    Ok(traj)
}

fn check(a: CheckArgs) -> CliResult {
    let (arm, rec, index) = load(&a.robot, &a.traj)?;
    let traj = trajectory(&rec, index, &arm, &a.traj)?;
    let current = a
        .current
        .as_deref()
        .map(|s| joints_of(s, &arm, "--current"))
        .transpose()?;
    let check = SafetyCheck::new(&arm)
        .with_max_step(a.max_step)
        .map_err(robot_err(&a.traj))?;
    match check.check(&traj, current.as_deref()) {
        Ok(()) => {
            if a.json {
                println!(
                    "{}",
                    serde_json::json!({"safe": true, "points": traj.len(), "duration_s": traj.duration(), "robot": arm.kind().name()})
                );
            } else {
                println!(
                    "safe: {} points over {:.3} s for {}",
                    traj.len(),
                    traj.duration(),
                    arm.kind()
                );
            }
            Ok(())
        }
        Err(e) => {
            if a.json {
                if let robots::Error::Unsafe {
                    point,
                    joint,
                    fault,
                } = &e
                {
                    println!(
                        "{}",
                        serde_json::json!({"safe": false, "point": point, "joint": joint, "reason": fault.to_string()})
                    );
                }
            }
            Err(robot_err(&a.traj)(e))
        }
    }
}

fn fk(a: ConvertArgs) -> CliResult {
    let (arm, mut rec, index) = load(&a.robot, &a.traj)?;
    rec.compute_arm_poses(index, &arm)
        .map_err(robot_err(&a.traj))?;
    rec.write(&a.out).map_err(robot_err(&a.out))?;
    eprintln!(
        "wrote {} rows with poses to {}",
        rec.samples.len(),
        a.out.display()
    );
    Ok(())
}

fn ik(a: IkArgs) -> CliResult {
    let c = &a.convert;
    let (arm, mut rec, index) = load(&c.robot, &c.traj)?;
    let seed = match &a.seed {
        Some(s) => joints_of(s, &arm, "--seed")?,
        None => arm.home().to_vec(),
    };
    rec.compute_arm_joints(index, &arm, &seed, &IkConfig::default())
        .map_err(robot_err(&c.traj))?;
    rec.write(&c.out).map_err(robot_err(&c.out))?;
    eprintln!(
        "wrote {} rows with joints to {}",
        rec.samples.len(),
        c.out.display()
    );
    Ok(())
}

fn play(a: PlayArgs) -> CliResult {
    if let Some(r) = a.rate {
        robots::check_rate(r).map_err(|e| CliError::input(format!("--rate: {e}")))?;
    }
    let (arm, rec, index) = load(&a.robot, &a.traj)?;
    let traj = trajectory(&rec, index, &arm, &a.traj)?;
    let check = SafetyCheck::new(&arm);
    // Refuse before anything starts, whatever the backend.
    check.check(&traj, None).map_err(robot_err(&a.traj))?;
    match a.backend {
        Backend::Sim => {
            let rate = a.rate.unwrap_or(match arm.kind() {
                RobotKind::Ur10 => SimArm::UR10_RATE_HZ,
                _ => SimArm::BAXTER_RATE_HZ,
            });
            let mut sim = SimArm::new(arm.clone(), rate).map_err(robot_err(&a.traj))?;
            if a.start == SimStart::First {
                sim.set_positions(&traj.points[0].positions)
                    .map_err(robot_err(&a.traj))?;
            }
            match a.approach {
                Some(f) => sim.execute_from_here(&check, &traj, f),
                None => sim.execute(&traj),
            }
            .map_err(robot_err(&a.traj))?;
            println!(
                "played {} points ({:.3} s) on the simulated {} at {rate} Hz: {} controller ticks",
                traj.len(),
                traj.duration(),
                arm.kind(),
                sim.executed().len()
            );
            if let Some(out) = &a.out {
                let r = sim.recording().map_err(robot_err(out))?;
                r.write(out).map_err(robot_err(out))?;
                eprintln!("wrote what was executed to {}", out.display());
            }
            Ok(())
        }
        Backend::Ros => play_ros(&a, &arm, &check, &traj),
        Backend::Ros2 => play_ros2(&a, &arm, &check, &traj),
    }
}

/// ROS 2 settings from the environment (ROS_DOMAIN_ID, ROS_LOCALHOST_ONLY).
#[cfg(feature = "ros2")]
fn ros2_settings(
    node: &str,
    state_topic: &str,
    target: Option<robots::ros2::Ros2Target>,
) -> CliResult<robots::ros2::Ros2Settings> {
    let domain_id = match std::env::var("ROS_DOMAIN_ID") {
        Ok(s) if !s.trim().is_empty() => s.trim().parse::<u16>().map_err(|_| {
            CliError::input(format!("ROS_DOMAIN_ID: `{s}` is not a domain id (0..=232)"))
        })?,
        _ => 0,
    };
    let s = robots::ros2::Ros2Settings {
        domain_id,
        localhost_only: std::env::var("ROS_LOCALHOST_ONLY").is_ok_and(|v| v.trim() == "1"),
        node_name: node.into(),
        state_topic: state_topic.into(),
        target,
        ..Default::default()
    };
    s.validate()
        .map_err(|e| CliError::input(format!("ROS 2: {e}")))?;
    Ok(s)
}

#[cfg(feature = "ros2")]
fn play_ros2(
    a: &PlayArgs,
    arm: &Arm,
    check: &SafetyCheck,
    traj: &robots::JointTrajectory,
) -> CliResult {
    use robots::ros2::{Ros2Arm, Ros2Target, UR_TRAJECTORY_TOPIC};
    let target = match (&a.topic, &a.action) {
        (_, Some(action)) => Ros2Target::Action(action.clone()),
        (Some(t), None) => Ros2Target::Topic(t.clone()),
        (None, None) => Ros2Target::Topic(UR_TRAJECTORY_TOPIC.into()),
    };
    let mut settings = ros2_settings("cnmp_robot_play", &a.state_topic, Some(target.clone()))?;
    if !(a.discovery_timeout > 0.0 && a.discovery_timeout.is_finite()) {
        return Err(CliError::input(format!(
            "--discovery-timeout: must be positive, got {}",
            a.discovery_timeout
        )));
    }
    settings.discovery_timeout = std::time::Duration::from_secs_f64(a.discovery_timeout);
    let mut last: Option<std::time::Instant> = None;
    let mut bridge = Ros2Arm::new(arm.kind(), settings)
        .and_then(|b| b.with_check(check.clone()))
        .map_err(robot_err(&a.traj))?
        .on_feedback(move |f| {
            // At most two lines a second.
            if last.is_none_or(|t| t.elapsed().as_secs_f64() >= 0.5) {
                eprintln!(
                    "feedback: {:.2} of {:.2} s, largest joint error {:.4} rad",
                    f.time_from_start, f.duration, f.max_error
                );
                last = Some(std::time::Instant::now());
            }
        });
    let flag = bridge.cancel_flag();
    // Ctrl-C cancels a running goal; the result then ends the command.
    let _ = ctrlc::set_handler(move || {
        eprintln!("cancelling the goal (Ctrl-C)");
        flag.store(true, std::sync::atomic::Ordering::SeqCst);
    });
    match a.approach {
        Some(f) => bridge.execute_from_here(check, traj, f),
        None => bridge.execute(traj),
    }
    .map_err(robot_err(&a.traj))?;
    match &target {
        Ros2Target::Topic(t) => println!(
            "sent {} points ({:.3} s) to {} on {t} over ROS 2 (domain {})",
            traj.len(),
            traj.duration(),
            arm.kind(),
            bridge.settings().domain_id
        ),
        Ros2Target::Action(act) => println!(
            "goal of {} points ({:.3} s) succeeded on {act} (error_code 0)",
            traj.len(),
            traj.duration()
        ),
    }
    Ok(())
}

#[cfg(not(feature = "ros2"))]
fn play_ros2(a: &PlayArgs, _: &Arm, _: &SafetyCheck, _: &robots::JointTrajectory) -> CliResult {
    Err(no_ros2(&a.traj))
}

#[cfg(not(feature = "ros2"))]
fn no_ros2(path: &Path) -> CliError {
    CliError::input(format!(
        "{}: this cnmp was built without ROS 2; rebuild with `cargo build -p cnmp-cli --features ros2`",
        path.display()
    ))
}

#[cfg(feature = "ros2")]
fn record_ros2(a: &RecordArgs) -> CliResult {
    let kind = kind_of(&a.robot)?;
    if !(a.duration > 0.0 && a.duration.is_finite()) {
        return Err(CliError::input(format!(
            "--duration: must be positive, got {}",
            a.duration
        )));
    }
    let settings = ros2_settings("cnmp_robot_record", &a.topic, None)?;
    let mut bridge = robots::ros2::Ros2Arm::new(kind, settings).map_err(robot_err(&a.out))?;
    let rec = bridge
        .record(std::time::Duration::from_secs_f64(a.duration))
        .map_err(robot_err(&a.out))?;
    rec.write(&a.out).map_err(robot_err(&a.out))?;
    eprintln!(
        "recorded {} joint states from {} to {}",
        rec.samples.len(),
        a.topic,
        a.out.display()
    );
    Ok(())
}

#[cfg(not(feature = "ros2"))]
fn record_ros2(a: &RecordArgs) -> CliResult {
    kind_of(&a.robot)?;
    Err(no_ros2(&a.out))
}

#[cfg(feature = "ros")]
fn play_ros(
    a: &PlayArgs,
    arm: &Arm,
    check: &SafetyCheck,
    traj: &robots::JointTrajectory,
) -> CliResult {
    use robots::ros;
    ros::init("cnmp_robot_play").map_err(robot_err(&a.traj))?;
    let mut bridge = ros::RosArm::connect(arm.kind(), std::time::Duration::from_secs(10))
        .map_err(robot_err(&a.traj))?;
    if let Some(rate) = a.rate {
        bridge = bridge.with_rate(rate).map_err(robot_err(&a.traj))?;
    }
    match a.approach {
        Some(f) => bridge.execute_from_here(check, traj, f),
        None => bridge.execute(traj),
    }
    .map_err(robot_err(&a.traj))?;
    println!(
        "sent {} points ({:.3} s) to {} over ROS",
        traj.len(),
        traj.duration(),
        arm.kind()
    );
    Ok(())
}

#[cfg(not(feature = "ros"))]
fn play_ros(a: &PlayArgs, _: &Arm, _: &SafetyCheck, _: &robots::JointTrajectory) -> CliResult {
    Err(no_ros(&a.traj))
}

#[cfg(not(feature = "ros"))]
fn no_ros(path: &Path) -> CliError {
    CliError::input(format!(
        "{}: this cnmp was built without ROS; rebuild with `cargo build -p cnmp-cli --features ros`",
        path.display()
    ))
}

#[cfg(feature = "ros")]
fn record(a: RecordArgs) -> CliResult {
    use robots::ros;
    let kind = kind_of(&a.robot)?;
    match a.backend {
        Backend::Ros2 => return record_ros2(&a),
        Backend::Sim => {
            return Err(CliError::input(
                "record: only --backend ros or ros2 records",
            ))
        }
        Backend::Ros => {}
    }
    robots::check_rate(a.rate).map_err(|e| CliError::input(format!("--rate: {e}")))?;
    ros::init("cnmp_robot_record").map_err(robot_err(&a.out))?;
    let mut bridge = ros::RosArm::connect(kind, std::time::Duration::from_secs(10))
        .map_err(robot_err(&a.out))?;
    let rec = bridge
        .record(a.rate, a.duration)
        .map_err(robot_err(&a.out))?;
    rec.write(&a.out).map_err(robot_err(&a.out))?;
    eprintln!("recorded {} rows to {}", rec.samples.len(), a.out.display());
    Ok(())
}

#[cfg(not(feature = "ros"))]
fn record(a: RecordArgs) -> CliResult {
    kind_of(&a.robot)?;
    match a.backend {
        Backend::Ros2 => record_ros2(&a),
        Backend::Sim => Err(CliError::input(
            "record: only --backend ros or ros2 records",
        )),
        Backend::Ros => Err(no_ros(&a.out)),
    }
}
