//! The ROS 2 bridge (feature `ros2`) against peers over real DDS traffic.
//!
//! The action tests run a FollowJointTrajectory server written for these
//! tests, over the same ros2-client/RustDDS stack as the bridge, in a child
//! process (this test binary run again with `CNMP_ROS2_FAKE_CONTROLLER`
//! set). It is **not** an independent implementation: it proves the goal,
//! feedback, result and cancel logic end to end, not wire compatibility
//! (robots/ci/ros2-test.sh checks that against Cyclone DDS).
//!
//! Each test uses its own DDS domain so that tests running at the same time
//! do not see each other. Run them on a private network (ros2-test.sh makes
//! a network namespace).
#![cfg(feature = "ros2")]

use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use robots::ros2::{msg, Ros2Arm, Ros2Settings, Ros2Target, UR_TRAJECTORY_ACTION};
use robots::{Arm, Error, JointTrajectory, Robot};

const CHILD_ENV: &str = "CNMP_ROS2_FAKE_CONTROLLER";

/// A slow move of the first two joints from `start`, `secs` long.
fn traj_from(start: &[f64], secs: f64) -> JointTrajectory {
    let arm = Arm::ur10();
    let n = 50;
    let times: Vec<f64> = (0..=n).map(|i| secs * i as f64 / n as f64).collect();
    let rows = times
        .iter()
        .map(|t| {
            let mut q = start.to_vec();
            q[0] += 0.1 * t / secs;
            q[1] -= 0.05 * t / secs;
            q
        })
        .collect();
    JointTrajectory::new(arm.joint_names().to_vec(), &times, rows).unwrap()
}

/// `ROS_LOCALHOST_ONLY=1`: unicast discovery on 127.0.0.1 (ros2-test.sh's
/// fallback when it cannot make a network namespace).
fn localhost_only() -> bool {
    std::env::var("ROS_LOCALHOST_ONLY").is_ok_and(|v| v == "1")
}

/// With `CNMP_ROS2_LOG=DIR`, RustDDS's and ros2-client's own log (level
/// from `CNMP_ROS2_LOG_LEVEL`, default `debug`) goes to
/// `DIR/ROLE-DOMAIN-PID.log`: what a failed discovery needs to be read.
fn log_to_file(role: &str, domain: u16) {
    static ONCE: std::sync::Once = std::sync::Once::new();
    let Some(dir) = std::env::var_os("CNMP_ROS2_LOG") else {
        return;
    };
    ONCE.call_once(|| {
        let path =
            std::path::Path::new(&dir).join(format!("{role}-{domain}-{}.log", std::process::id()));
        let file = std::fs::File::create(&path).unwrap();
        let level = std::env::var("CNMP_ROS2_LOG_LEVEL").unwrap_or_else(|_| "debug".into());
        env_logger::Builder::new()
            .parse_filters(&level)
            .format(|buf, record| {
                use std::io::Write;
                let t = std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .unwrap();
                writeln!(
                    buf,
                    "{}.{:06} {:?} {} {}: {}",
                    t.as_secs(),
                    t.subsec_micros(),
                    std::thread::current().id(),
                    record.level(),
                    record.target(),
                    record.args()
                )
            })
            .target(env_logger::Target::Pipe(Box::new(file)))
            .init();
    });
}

fn settings(domain: u16, target: Option<Ros2Target>) -> Ros2Settings {
    log_to_file("bridge", domain);
    Ros2Settings {
        domain_id: domain,
        localhost_only: localhost_only(),
        node_name: format!("cnmp_test_{domain}"),
        target,
        // Generous: a peer that is there is found as soon as it is (the
        // waits return then), and a loaded CI machine has taken over 10 s
        // to match a freshly started controller's five endpoints.
        discovery_timeout: Duration::from_secs(30),
        state_timeout: Duration::from_secs(30),
        answer_timeout: Duration::from_secs(3),
        result_margin: Duration::from_secs(3),
        ..Ros2Settings::default()
    }
}

fn action() -> Option<Ros2Target> {
    Some(Ros2Target::Action(UR_TRAJECTORY_ACTION.into()))
}

/// The fake controller in a child process; killed on drop.
struct FakeController(Child);

impl FakeController {
    fn start(mode: &str, domain: u16) -> FakeController {
        let exe = std::env::current_exe().unwrap();
        let child = Command::new(exe)
            .args(["--exact", "fake_controller_child", "--nocapture"])
            .env(CHILD_ENV, format!("{mode}:{domain}"))
            .stdout(Stdio::null())
            .spawn()
            .unwrap();
        FakeController(child)
    }
}

impl Drop for FakeController {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn backend_reason(e: Error) -> String {
    match e {
        Error::Backend { reason } => reason,
        e => panic!("expected a backend error, got {e}"),
    }
}

#[test]
fn action_goal_accepted_and_succeeded_with_feedback() {
    let _server = FakeController::start("succeed", 61);
    let feedback = Arc::new(Mutex::new(Vec::new()));
    let f2 = feedback.clone();
    let mut arm = Ros2Arm::new(Arm::ur10(), settings(61, action()))
        .unwrap()
        .on_feedback(move |f| f2.lock().unwrap().push(f.clone()));
    let now = arm.joint_state().unwrap().positions;
    let traj = traj_from(&now, 1.0);
    arm.execute(&traj).unwrap();
    let fb = feedback.lock().unwrap();
    assert!(fb.len() >= 5, "only {} feedback messages", fb.len());
    assert!(fb.iter().all(|f| (f.duration - 1.0).abs() < 1e-9));
    assert!(fb.last().unwrap().time_from_start > 0.5);
    // The controller followed the trajectory: its state is the last point.
    std::thread::sleep(Duration::from_millis(100));
    let end = arm.joint_state().unwrap().positions;
    let want = &traj.points.last().unwrap().positions;
    for (a, b) in end.iter().zip(want) {
        assert!((a - b).abs() < 1e-9, "{end:?} vs {want:?}");
    }
}

#[test]
fn action_goal_rejected_is_an_error() {
    let _server = FakeController::start("reject", 62);
    let mut arm = Ros2Arm::new(Arm::ur10(), settings(62, action())).unwrap();
    let now = arm.joint_state().unwrap().positions;
    let e = backend_reason(arm.execute(&traj_from(&now, 1.0)).unwrap_err());
    assert!(e.contains("goal rejected by"), "{e}");
}

#[test]
fn action_goal_aborted_carries_the_error_string() {
    let _server = FakeController::start("abort", 63);
    let mut arm = Ros2Arm::new(Arm::ur10(), settings(63, action())).unwrap();
    let now = arm.joint_state().unwrap().positions;
    let e = backend_reason(arm.execute(&traj_from(&now, 1.0)).unwrap_err());
    assert!(e.contains("goal aborted"), "{e}");
    assert!(e.contains("PATH_TOLERANCE_VIOLATED"), "{e}");
    assert!(e.contains("shoulder_lift_joint off the path"), "{e}");
}

#[test]
fn action_goal_cancelled_by_the_flag() {
    let _server = FakeController::start("succeed", 64);
    let mut arm = Ros2Arm::new(Arm::ur10(), settings(64, action())).unwrap();
    let now = arm.joint_state().unwrap().positions;
    let flag = arm.cancel_flag();
    let raiser = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(800));
        flag.store(true, std::sync::atomic::Ordering::SeqCst);
    });
    let t0 = Instant::now();
    let e = backend_reason(arm.execute(&traj_from(&now, 10.0)).unwrap_err());
    raiser.join().unwrap();
    assert!(e.contains("goal cancelled"), "{e}");
    assert!(t0.elapsed() < Duration::from_secs(5));
    // The arm stopped part way.
    std::thread::sleep(Duration::from_millis(100));
    let q = arm.joint_state().unwrap().positions;
    assert!(
        q[0] - now[0] > 1e-4 && q[0] - now[0] < 0.05,
        "{q:?} from {now:?}"
    );
}

#[test]
fn action_server_that_never_answers_times_out() {
    let _server = FakeController::start("silent", 65);
    let mut arm = Ros2Arm::new(Arm::ur10(), settings(65, action())).unwrap();
    let now = arm.joint_state().unwrap().positions;
    let t0 = Instant::now();
    let e = backend_reason(arm.execute(&traj_from(&now, 1.0)).unwrap_err());
    assert!(e.contains("no answer to the goal"), "{e}");
    assert!(t0.elapsed() < Duration::from_secs(15));
}

#[test]
fn action_result_that_never_comes_times_out_and_cancels() {
    let _server = FakeController::start("hang", 66);
    let mut arm = Ros2Arm::new(Arm::ur10(), settings(66, action())).unwrap();
    let now = arm.joint_state().unwrap().positions;
    let e = backend_reason(arm.execute(&traj_from(&now, 0.5)).unwrap_err());
    assert!(e.contains("no result from"), "{e}");
}

#[test]
fn no_action_server_times_out() {
    // Joint states but no action server.
    let _server = FakeController::start("none", 67);
    let mut s = settings(67, action());
    s.discovery_timeout = Duration::from_secs(2);
    let mut arm = Ros2Arm::new(Arm::ur10(), s).unwrap();
    let now = arm.joint_state().unwrap().positions;
    let e = backend_reason(arm.execute(&traj_from(&now, 1.0)).unwrap_err());
    assert!(e.contains("no action server at"), "{e}");
    // It names what it did not find.
    for what in [
        "goal service",
        "result service",
        "cancel service",
        "feedback topic",
        "status topic",
    ] {
        assert!(e.contains(what), "{e}");
    }
}

#[test]
fn far_first_point_is_refused_before_sending() {
    let _server = FakeController::start("succeed", 68);
    let mut arm = Ros2Arm::new(Arm::ur10(), settings(68, action())).unwrap();
    let mut now = arm.joint_state().unwrap().positions;
    now[0] += 0.5;
    match arm.execute(&traj_from(&now, 1.0)) {
        Err(Error::Unsafe { point: 0, .. }) => {}
        r => panic!("expected a refusal at point 0, got {r:?}"),
    }
}

#[test]
fn no_joint_state_times_out() {
    let mut s = settings(69, None);
    s.state_timeout = Duration::from_millis(500);
    let mut arm = Ros2Arm::new(Arm::ur10(), s).unwrap();
    let e = backend_reason(arm.joint_state().unwrap_err());
    assert!(e.contains("no joint state on /joint_states"), "{e}");
    let e = backend_reason(arm.record(Duration::from_secs(1), None).unwrap_err());
    assert!(e.contains("no joint state"), "{e}");
}

#[test]
fn no_trajectory_subscriber_times_out() {
    let _server = FakeController::start("none", 70);
    let mut s = settings(70, Some(Ros2Target::Topic("/nobody/listens".into())));
    s.discovery_timeout = Duration::from_secs(1);
    let mut arm = Ros2Arm::new(Arm::ur10(), s).unwrap();
    let now = arm.joint_state().unwrap().positions;
    let e = backend_reason(arm.execute(&traj_from(&now, 1.0)).unwrap_err());
    assert!(e.contains("no subscriber on /nobody/listens"), "{e}");
}

#[test]
fn record_gets_every_state_in_order() {
    let _server = FakeController::start("none", 71);
    let mut arm = Ros2Arm::new(Arm::ur10(), settings(71, None)).unwrap();
    let rec = arm.record(Duration::from_millis(800), None).unwrap();
    // The fake controller publishes at 100 Hz with stamps 10 ms apart.
    assert!(rec.samples.len() >= 60, "{} rows", rec.samples.len());
    for w in rec.samples.windows(2) {
        let dt = w[1].time_ms - w[0].time_ms;
        assert!((dt - 10.0).abs() < 1e-6, "gap of {dt} ms");
    }
    assert_eq!(rec.arms[0].joint_names, Arm::ur10().joint_names());
}

/// Joint states a driver must not send, from a publisher over DDS: each is
/// refused with its reason, by play (nothing sent) and by record.
#[test]
fn bad_joint_states_are_refused() {
    for (k, (mode, reason)) in [
        ("state-nan", "position of `elbow_joint` is NaN"),
        ("state-missing", "no `wrist_3_joint`"),
        ("state-short", "6 joint names but 5 positions"),
    ]
    .into_iter()
    .enumerate()
    {
        let domain = 72 + k as u16;
        let _server = FakeController::start(mode, domain);
        let target = Some(Ros2Target::Topic("/bad_state/joint_trajectory".into()));
        let mut arm = Ros2Arm::new(Arm::ur10(), settings(domain, target)).unwrap();
        let e = backend_reason(arm.joint_state().unwrap_err());
        assert!(e.contains(reason) && e.contains("refused"), "{mode}: {e}");
        let home = Arm::ur10().home().to_vec();
        let e = backend_reason(arm.execute(&traj_from(&home, 1.0)).unwrap_err());
        assert!(e.contains(reason), "{mode}: {e}");
        let e = backend_reason(arm.record(Duration::from_millis(300), None).unwrap_err());
        assert!(e.contains(reason), "{mode}: {e}");
    }
}

/// The closed-loop stream over DDS against a peer node: it connects (the
/// command subscriber matched, a first state), reads the newest state,
/// sends each setpoint as a Float64MultiArray in the arm's order, refuses a
/// far one (nothing sent), and its stop sends the last one again.
#[test]
fn stream_sends_setpoints_and_holds_the_last_on_stop() {
    use robots::ros2::ros2_client::{MessageTypeName, Name, NodeName, NodeOptions};
    use robots::ros2::{default_qos, CommandType, Ros2Stream, FORWARD_POSITION_TOPIC};
    use robots::{JointStream, Setpoint};
    let domain = 76;
    let arm = Arm::ur10();
    let context = robots::ros2::context(domain, localhost_only()).unwrap();
    let mut node = context
        .new_node(
            NodeName::new("/", "fake_forward_controller").unwrap(),
            NodeOptions::new().enable_rosout(false),
        )
        .unwrap();
    robots::ros2::spin_in_background(&mut node).unwrap();
    let topic = |name: &str, pkg: &str, ty: &str| {
        node.create_topic(
            &Name::parse(name).unwrap(),
            MessageTypeName::new(pkg, ty),
            &default_qos(10),
        )
        .unwrap()
    };
    let (states_topic, commands_topic) = (
        topic("/joint_states", "sensor_msgs", "JointState"),
        topic(FORWARD_POSITION_TOPIC, "std_msgs", "Float64MultiArray"),
    );
    let states = node
        .create_publisher::<msg::JointState>(&states_topic, None)
        .unwrap();
    let commands = node
        .create_subscription::<msg::Float64MultiArray>(&commands_topic, None)
        .unwrap();
    robots::ros2::wait_until_announced(&context, Duration::from_secs(30)).unwrap();
    let home = arm.home().to_vec();
    let stop = Arc::new(Mutex::new(false));
    let publisher = {
        let (stop, names, q) = (stop.clone(), arm.joint_names().to_vec(), home.clone());
        std::thread::spawn(move || {
            while !*stop.lock().unwrap() {
                let _ = states.publish(msg::JointState {
                    name: names.clone(),
                    position: q.clone(),
                    ..Default::default()
                });
                std::thread::sleep(Duration::from_millis(10));
            }
        })
    };
    let next_command = || {
        let deadline = Instant::now() + Duration::from_secs(10);
        while Instant::now() < deadline {
            if let Ok(Some((m, _))) = commands.take() {
                return Some(m.data);
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        None
    };
    let t = CommandType::Float64Array;
    let mut stream =
        Ros2Stream::new(arm.clone(), settings(domain, None), t, t.default_topic()).unwrap();
    let state = stream.read(0.0).unwrap().expect("a state while connecting");
    assert_eq!(state.positions, home);
    let mut q = home.clone();
    q[0] += 0.0002;
    let sp = |time: f64, positions: &[f64]| Setpoint {
        time,
        positions: positions.to_vec(),
        velocities: vec![0.0; 6],
    };
    stream.write(&sp(0.008, &q)).unwrap();
    assert_eq!(next_command().as_deref(), Some(&q[..]));
    let mut far = q.clone();
    far[1] += 0.5;
    match stream.write(&sp(0.016, &far)) {
        Err(Error::Unsafe { joint: Some(j), .. }) => assert_eq!(j, "shoulder_lift_joint"),
        r => panic!("expected a refusal, got {r:?}"),
    }
    stream.stop().unwrap();
    assert_eq!(
        next_command().as_deref(),
        Some(&q[..]),
        "the stop holds the last"
    );
    assert!(
        commands.take().unwrap().is_none(),
        "the far one was never sent"
    );
    *stop.lock().unwrap() = true;
    publisher.join().unwrap();
    // Not a command topic's name.
    let e = Ros2Stream::new(arm, settings(domain, None), t, "not a topic").unwrap_err();
    assert!(e.to_string().contains("not a ROS 2 name"), "{e}");
}

// ---------------------------------------------------------------------------
// The fake controller (child process).

/// Not a test: the fake controller's body, run in a child process by the
/// tests above (does nothing unless `CNMP_ROS2_FAKE_CONTROLLER` is set).
#[test]
fn fake_controller_child() {
    let Ok(spec) = std::env::var(CHILD_ENV) else {
        return;
    };
    let (mode, domain) = spec.split_once(':').unwrap();
    fake::run(mode, domain.parse().unwrap());
}

mod fake {
    use super::*;
    use robots::ros2::ros2_client::action::{
        ActionServerQosPolicies, GetResultResponse, SendGoalResponse,
    };
    use robots::ros2::ros2_client::action_msgs::{
        CancelGoalResponse, CancelGoalResponseEnum, GoalId, GoalInfo, GoalStatusEnum,
    };
    use robots::ros2::ros2_client::{
        builtin_interfaces, ActionTypeName, MessageTypeName, Name, NodeName, NodeOptions,
        ServiceMapping,
    };
    use robots::ros2::{action_status_qos, default_qos};

    struct Goal {
        id: GoalId,
        traj: msg::JointTrajectory,
        start: Instant,
        cancelled: bool,
        result: Option<(GoalStatusEnum, msg::FollowJointTrajectoryResult)>,
    }

    fn secs(d: &msg::Duration) -> f64 {
        d.secs_f64()
    }

    /// Positions of `traj` at `t` s from its start (linear between points).
    fn at(traj: &msg::JointTrajectory, t: f64) -> Vec<f64> {
        let p = &traj.points;
        if t <= secs(&p[0].time_from_start) {
            return p[0].positions.clone();
        }
        for w in p.windows(2) {
            let (a, b) = (secs(&w[0].time_from_start), secs(&w[1].time_from_start));
            if t <= b {
                let s = (t - a) / (b - a);
                return w[0]
                    .positions
                    .iter()
                    .zip(&w[1].positions)
                    .map(|(x, y)| x + s * (y - x))
                    .collect();
            }
        }
        p[p.len() - 1].positions.clone()
    }

    pub(super) fn run(mode: &str, domain: u16) {
        log_to_file("controller", domain);
        let arm = Arm::ur10();
        let context = robots::ros2::context(domain, localhost_only()).unwrap();
        // After each group of endpoints, as the bridge does: RustDDS drops
        // the announcements of endpoints made in too large a burst.
        let announced = || {
            robots::ros2::wait_until_announced(&context, Duration::from_secs(30)).unwrap();
        };
        announced();
        let mut node = context
            .new_node(
                NodeName::new("/", "fake_controller").unwrap(),
                NodeOptions::new().enable_rosout(false),
            )
            .unwrap();
        robots::ros2::spin_in_background(&mut node).unwrap();
        announced();
        let topic = node
            .create_topic(
                &Name::parse("/joint_states").unwrap(),
                MessageTypeName::new("sensor_msgs", "JointState"),
                &default_qos(10),
            )
            .unwrap();
        let states = node
            .create_publisher::<msg::JointState>(&topic, None)
            .unwrap();
        let server = (mode != "none" && !mode.starts_with("state-")).then(|| {
            let q = default_qos(10);
            node.create_action_server::<msg::FollowJointTrajectory>(
                ServiceMapping::Enhanced,
                &Name::parse(UR_TRAJECTORY_ACTION).unwrap(),
                &ActionTypeName::new("control_msgs", "FollowJointTrajectory"),
                ActionServerQosPolicies {
                    goal_service: q.clone(),
                    result_service: q.clone(),
                    cancel_service: q.clone(),
                    feedback_publisher: q,
                    status_publisher: action_status_qos(),
                },
            )
            .unwrap()
        });
        announced();
        let mut q = arm.home().to_vec();
        let mut goal: Option<Goal> = None;
        let mut result_requests = Vec::new();
        let t0 = Instant::now();
        let mut tick = 0u64;
        let period = Duration::from_millis(10);
        // Stamps on a 10 ms grid, so a recording can check for gaps.
        let stamp0 = msg::Time::now().nanos();
        while t0.elapsed() < Duration::from_secs(60) {
            if let Some(server) = &server {
                while let Ok(Some((req, g))) = server.receive_goal() {
                    let accept = match mode {
                        "silent" => continue,
                        "reject" => false,
                        _ => true,
                    };
                    server
                        .send_goal_response(
                            req,
                            SendGoalResponse {
                                accepted: accept,
                                stamp: builtin_interfaces::Time::ZERO,
                            },
                        )
                        .unwrap();
                    if accept {
                        goal = Some(Goal {
                            id: g.goal_id,
                            traj: g.goal.trajectory,
                            start: Instant::now(),
                            cancelled: false,
                            result: None,
                        });
                    }
                }
                while let Ok(Some((req, r))) = server.receive_result_request() {
                    result_requests.push((req, r.goal_id));
                }
                while let Ok(Some((req, _cancel))) = server.receive_cancel_request() {
                    let mut canceling = Vec::new();
                    if let Some(g) = goal.as_mut().filter(|g| g.result.is_none()) {
                        g.cancelled = true;
                        canceling.push(GoalInfo {
                            goal_id: g.id,
                            stamp: builtin_interfaces::Time::ZERO,
                        });
                    }
                    let code = if canceling.is_empty() {
                        CancelGoalResponseEnum::UnknownGoal
                    } else {
                        CancelGoalResponseEnum::None
                    };
                    server
                        .send_cancel_response(
                            req,
                            CancelGoalResponse {
                                return_code: code,
                                goals_canceling: canceling,
                            },
                        )
                        .unwrap();
                }
                if let Some(g) = goal.as_mut().filter(|g| g.result.is_none()) {
                    let t = g.start.elapsed().as_secs_f64();
                    let duration = secs(&g.traj.points.last().unwrap().time_from_start);
                    let desired = at(&g.traj, t);
                    if !g.cancelled {
                        q = desired.clone();
                    }
                    if tick.is_multiple_of(2) && !g.cancelled {
                        let fb = msg::FollowJointTrajectoryFeedback {
                            joint_names: g.traj.joint_names.clone(),
                            desired: msg::JointTrajectoryPoint {
                                positions: desired.clone(),
                                time_from_start: msg::Duration::from_secs_f64(t.min(duration)),
                                ..Default::default()
                            },
                            actual: msg::JointTrajectoryPoint {
                                positions: q.clone(),
                                ..Default::default()
                            },
                            error: msg::JointTrajectoryPoint {
                                positions: vec![0.0; q.len()],
                                ..Default::default()
                            },
                            ..Default::default()
                        };
                        server.send_feedback(g.id, fb).unwrap();
                    }
                    g.result = if g.cancelled {
                        Some((GoalStatusEnum::Canceled, Default::default()))
                    } else if mode == "abort" && t > 0.3 * duration {
                        Some((
                            GoalStatusEnum::Aborted,
                            msg::FollowJointTrajectoryResult {
                                error_code:
                                    msg::FollowJointTrajectoryResult::PATH_TOLERANCE_VIOLATED,
                                error_string: "shoulder_lift_joint off the path by 0.2 rad".into(),
                            },
                        ))
                    } else if mode != "hang" && t >= duration {
                        Some((GoalStatusEnum::Succeeded, Default::default()))
                    } else {
                        None
                    };
                }
                if let Some(g) = &goal {
                    if let Some((status, result)) = &g.result {
                        result_requests.retain(|(req, id)| {
                            if *id != g.id {
                                return true;
                            }
                            server
                                .send_result(
                                    *req,
                                    GetResultResponse {
                                        status: *status,
                                        result: result.clone(),
                                    },
                                )
                                .unwrap();
                            false
                        });
                    }
                }
            }
            let stamp = stamp0 + tick as i64 * 10_000_000;
            let mut state = msg::JointState {
                header: msg::Header {
                    stamp: msg::Time {
                        sec: (stamp / 1_000_000_000) as i32,
                        nanosec: (stamp % 1_000_000_000) as u32,
                    },
                    frame_id: String::new(),
                },
                name: arm.joint_names().to_vec(),
                position: q.clone(),
                velocity: vec![0.0; q.len()],
                effort: vec![],
            };
            // What a faulty driver sends.
            match mode {
                "state-nan" => state.position[2] = f64::NAN,
                "state-missing" => {
                    state.name.pop();
                    state.position.pop();
                    state.velocity.pop();
                }
                "state-short" => {
                    state.position.pop();
                }
                _ => {}
            }
            let _ = states.publish(state);
            tick += 1;
            let next = t0 + period * tick as u32;
            std::thread::sleep(next.saturating_duration_since(Instant::now()));
        }
    }
}
