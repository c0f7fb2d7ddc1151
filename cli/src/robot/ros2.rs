//! The ROS 2 backend of `cnmp robot play`, `record` and `run` (feature
//! `ros2`).

use robots::Arm;

use super::*;
use crate::error::{CliError, CliResult};

/// ROS 2 settings from the environment (ROS_DOMAIN_ID, ROS_LOCALHOST_ONLY).
pub(super) fn ros2_settings(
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

pub(super) fn play_ros2(p: &ToPlay) -> CliResult {
    let (a, arm, traj) = (p.args, &p.arm, &p.traj);
    use robots::ros2::{Ros2Arm, Ros2Target, UR_TRAJECTORY_TOPIC};
    let target = match (&a.topic, &a.action) {
        (_, Some(action)) => Ros2Target::Action(action.clone()),
        (Some(t), None) => Ros2Target::Topic(t.clone()),
        (None, None) => Ros2Target::Topic(UR_TRAJECTORY_TOPIC.into()),
    };
    let state_topic = a.state_topic.as_deref().unwrap_or("/joint_states");
    let mut settings = ros2_settings("cnmp_robot_play", state_topic, Some(target.clone()))?;
    settings.discovery_timeout = positive_seconds("--discovery-timeout", a.discovery_timeout)?;
    let mut last: Option<std::time::Instant> = None;
    let mut bridge = Ros2Arm::new(arm.clone(), settings)
        .and_then(|b| b.with_check(p.check.clone()))
        .map_err(robot_err(&a.input.traj))?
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
    p.execute_on(&mut bridge)?;
    match &target {
        Ros2Target::Topic(t) => println!(
            "sent {} points ({:.3} s) to {} on {t} over ROS 2 (domain {})",
            traj.len(),
            traj.duration(),
            arm,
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

pub(super) fn record_ros2(a: &RecordArgs) -> CliResult {
    let arm = a.robot.arm()?;
    let duration = positive_seconds("--duration", a.duration)?;
    let settings = ros2_settings(
        "cnmp_robot_record",
        a.topic.as_deref().unwrap_or("/joint_states"),
        None,
    )?;
    let mut bridge = robots::ros2::Ros2Arm::new(arm, settings).map_err(robot_err(&a.out))?;
    let rec = bridge.record(duration, None).map_err(robot_err(&a.out))?;
    let rows = write_recording(&rec, &a.out)?;
    eprintln!(
        "recorded {rows} joint states from {} to {}",
        a.topic.as_deref().unwrap_or("/joint_states"),
        a.out.display()
    );
    Ok(())
}

/// The stream of `cnmp robot run --backend ros2`, connected: its command
/// subscriber matched and a first joint state read. `topic` and
/// `state_topic` default to the command type's and `/joint_states`.
pub(super) fn run_stream(
    arm: &Arm,
    command: robots::ros2::CommandType,
    topic: Option<&str>,
    state_topic: Option<&str>,
    discovery_timeout: f64,
) -> CliResult<robots::ros2::Ros2Stream> {
    let wait = positive_seconds("--discovery-timeout", discovery_timeout)?;
    let topic = topic.unwrap_or(command.default_topic());
    let mut settings = ros2_settings(
        "cnmp_robot_run",
        state_topic.unwrap_or("/joint_states"),
        None,
    )?;
    settings.discovery_timeout = wait;
    settings.state_timeout = wait;
    robots::ros2::Ros2Stream::new(arm.clone(), settings, command, topic).map_err(|e| match e {
        robots::Error::InvalidSetting { name: "topic", .. } => {
            CliError::input(format!("--command-topic: {e}"))
        }
        e @ robots::Error::InvalidSetting { .. } => CliError::input(crate::error::worded(&e)),
        e => CliError::failure(format!("ROS 2: {e}")),
    })
}

/// A stream that Ctrl-C interrupts: once the flag is raised the next read
/// fails, and the run stops the arm (the last setpoint held) and exits 1
/// naming the tick.
pub(super) struct Interruptible<S> {
    stream: S,
    flag: std::sync::Arc<std::sync::atomic::AtomicBool>,
}

impl<S> Interruptible<S> {
    /// `stream`, interrupted by Ctrl-C from now on.
    pub(super) fn on_ctrl_c(stream: S) -> Interruptible<S> {
        let flag = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let raised = flag.clone();
        let _ = ctrlc::set_handler(move || {
            raised.store(true, std::sync::atomic::Ordering::SeqCst);
        });
        Interruptible { stream, flag }
    }

    /// The stream inside.
    pub(super) fn inner(&self) -> &S {
        &self.stream
    }
}

impl<S: robots::JointStream> robots::JointStream for Interruptible<S> {
    fn joint_names(&self) -> &[String] {
        self.stream.joint_names()
    }
    fn read(&mut self, time: f64) -> robots::Result<Option<robots::JointState>> {
        if self.flag.load(std::sync::atomic::Ordering::SeqCst) {
            return Err(robots::Error::Backend {
                reason: "interrupted (Ctrl-C)".into(),
            });
        }
        self.stream.read(time)
    }
    fn write(&mut self, setpoint: &robots::Setpoint) -> robots::Result<()> {
        self.stream.write(setpoint)
    }
    fn stop(&mut self) -> robots::Result<()> {
        self.stream.stop()
    }
}
