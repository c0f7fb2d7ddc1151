//! The shared bridge over an in-process transport that keeps what it is
//! sent, fed joint states by the test as a subscriber would. The ROS
//! transports run the same bridge against their real peers in `ros1.rs`
//! (rosmaster) and `ros2.rs` / `robots/ci/ros2_cyclone_test.py` (DDS).

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use robots::bridge::{Bridge, StateFeed, StateMsg, Transport, STATE_SETTLE};
use robots::{Arm, Error, JointTrajectory, Robot, SafetyCheck};

/// Keeps every trajectory sent and every stop.
#[derive(Default, Clone)]
struct Keep {
    sent: Arc<Mutex<Vec<JointTrajectory>>>,
    stops: Arc<Mutex<Vec<Option<Vec<f64>>>>>,
}

impl Transport for Keep {
    fn send(&mut self, traj: &JointTrajectory) -> robots::Result<()> {
        self.sent.lock().unwrap().push(traj.clone());
        Ok(())
    }
    fn stop(&mut self, now: Option<&[f64]>) -> robots::Result<()> {
        self.stops.lock().unwrap().push(now.map(<[f64]>::to_vec));
        Ok(())
    }
    fn context(&self) -> String {
        "in-process".into()
    }
}

fn setup(timeout: Duration) -> (Arm, StateFeed, Keep, Bridge<Keep>) {
    let arm = Arm::ur10();
    let feed = StateFeed::new(&arm, "/joint_states");
    let keep = Keep::default();
    let bridge = Bridge::from_parts(arm.clone(), feed.clone(), timeout, keep.clone());
    (arm, feed, keep, bridge)
}

fn push(feed: &StateFeed, stamp_ns: i64, names: &[String], q: &[f64]) {
    feed.push(StateMsg {
        stamp_ns,
        names,
        positions: q,
        velocities: &[],
    });
}

fn hold(arm: &Arm, q: &[f64]) -> JointTrajectory {
    JointTrajectory::new(arm.joint_names().to_vec(), &[0.0, 1.0], vec![q.to_vec(); 2]).unwrap()
}

fn reason(e: Error) -> String {
    match e {
        Error::Backend { reason } => reason,
        e => panic!("expected a backend error, got {e}"),
    }
}

#[test]
fn a_refused_state_refuses_the_motion_and_sends_nothing() {
    let (arm, feed, keep, mut bridge) = setup(Duration::from_secs(5));
    let names = arm.joint_names().to_vec();
    let home = arm.home().to_vec();
    let mut nan = home.clone();
    nan[2] = f64::NAN;
    let mut inf_vel = vec![0.0; 6];
    inf_vel[4] = f64::NEG_INFINITY;
    let short: Vec<String> = names[..5].to_vec();
    let twice: Vec<String> = names.iter().chain(&names[..1]).cloned().collect();
    let seven = [home.clone(), vec![0.0]].concat();
    let cases: Vec<(StateMsg<'_>, &str)> = vec![
        (
            StateMsg {
                stamp_ns: 1,
                names: &names,
                positions: &nan,
                velocities: &[],
            },
            "position of `elbow_joint` is NaN",
        ),
        (
            StateMsg {
                stamp_ns: 1,
                names: &names,
                positions: &home,
                velocities: &inf_vel,
            },
            "velocity of `wrist_2_joint` is -inf",
        ),
        (
            StateMsg {
                stamp_ns: 1,
                names: &short,
                positions: &home[..5],
                velocities: &[],
            },
            "no `wrist_3_joint`",
        ),
        (
            StateMsg {
                stamp_ns: 1,
                names: &names,
                positions: &home[..4],
                velocities: &[],
            },
            "6 joint names but 4 positions",
        ),
        (
            StateMsg {
                stamp_ns: 1,
                names: &names,
                positions: &home,
                velocities: &[0.0; 3],
            },
            "6 joint names but 3 velocities",
        ),
        (
            StateMsg {
                stamp_ns: 1,
                names: &twice,
                positions: &seven,
                velocities: &[],
            },
            "joint `shoulder_pan_joint` named twice",
        ),
    ];
    for (m, why) in cases {
        // A good state, then the bad one: the latest decides.
        push(&feed, 1, &names, &home);
        feed.push(m);
        std::thread::sleep(STATE_SETTLE);
        let t0 = Instant::now();
        let e = reason(bridge.execute(&hold(&arm, &home)).unwrap_err());
        assert!(e.contains(why) && e.contains("refused"), "{why}: {e}");
        // At once, not after the state timeout.
        assert!(t0.elapsed() < Duration::from_secs(1), "{why}");
        assert!(reason(bridge.joint_state().unwrap_err()).contains(why));
    }
    assert!(keep.sent.lock().unwrap().is_empty());
    // The next good state is the arm's again.
    push(&feed, 1, &names, &home);
    bridge.execute(&hold(&arm, &home)).unwrap();
    assert_eq!(keep.sent.lock().unwrap().len(), 1);
}

#[test]
fn another_publishers_joints_are_ignored_and_named_when_alone() {
    let (arm, feed, keep, mut bridge) = setup(Duration::from_millis(300));
    let gripper = vec!["finger_joint".to_string()];
    for _ in 0..5 {
        push(&feed, 1, &gripper, &[f64::NAN]);
    }
    let e = reason(bridge.joint_state().unwrap_err());
    assert!(
        e.contains("5 joint states on /joint_states, none with all joints of ur10"),
        "{e}"
    );
    // With the arm's own states among them, the gripper's are no matter.
    let names = arm.joint_names().to_vec();
    push(&feed, 1, &names, arm.home());
    push(&feed, 1, &gripper, &[f64::NAN]);
    std::thread::sleep(STATE_SETTLE);
    bridge.execute(&hold(&arm, arm.home())).unwrap();
    assert_eq!(keep.sent.lock().unwrap().len(), 1);
}

#[test]
fn no_state_and_a_stale_state_time_out() {
    let (arm, feed, keep, mut bridge) = setup(Duration::from_millis(300));
    let e = reason(bridge.execute(&hold(&arm, arm.home())).unwrap_err());
    assert!(
        e.contains("no joint state on /joint_states within 0.3 s (in-process)"),
        "{e}"
    );
    push(&feed, 1, arm.joint_names(), arm.home());
    std::thread::sleep(Duration::from_millis(400));
    // The driver went quiet: its last state is no longer the arm's.
    let e = reason(bridge.execute(&hold(&arm, arm.home())).unwrap_err());
    assert!(e.contains("no joint state on /joint_states for"), "{e}");
    assert!(keep.sent.lock().unwrap().is_empty());
}

#[test]
fn the_check_runs_from_the_state_read_and_joint_names_are_the_arms() {
    let (arm, feed, keep, mut bridge) = setup(Duration::from_secs(5));
    let names = arm.joint_names().to_vec();
    // The message lists the joints in another order, with an extra one.
    let order = [5, 4, 3, 2, 1, 0];
    let mut m_names: Vec<String> = order.iter().map(|&j| names[j].clone()).collect();
    m_names.push("finger_joint".into());
    let mut q: Vec<f64> = order.iter().map(|&j| arm.home()[j]).collect();
    q.push(0.02);
    push(&feed, 1, &m_names, &q);
    std::thread::sleep(STATE_SETTLE);
    assert_eq!(bridge.joint_state().unwrap().positions, arm.home());
    let mut far = arm.home().to_vec();
    far[0] += 0.3;
    match bridge.execute(&hold(&arm, &far)) {
        Err(Error::Unsafe { point: 0, .. }) => {}
        r => panic!("expected a refusal at point 0, got {r:?}"),
    }
    let unnamed = JointTrajectory {
        joint_names: vec![],
        ..hold(&arm, arm.home())
    };
    bridge.execute(&unnamed).unwrap();
    let sent = keep.sent.lock().unwrap();
    assert_eq!(sent.len(), 1);
    assert_eq!(sent[0].joint_names, names);
    drop(sent);
    bridge.stop().unwrap();
    assert_eq!(
        keep.stops.lock().unwrap().as_slice(),
        &[Some(arm.home().to_vec())]
    );
    let other = SafetyCheck::new(&robots::RobotKind::BaxterLeft.arm());
    assert!(bridge.with_check(other).is_err());
}

#[test]
fn record_keeps_every_state_or_one_per_period_and_stops_at_a_refusal() {
    let (arm, feed, _, mut bridge) = setup(Duration::from_secs(5));
    let names = arm.joint_names().to_vec();
    let publisher = |feed: StateFeed, names: Vec<String>, q: Vec<f64>, bad_at: Option<usize>| {
        std::thread::spawn(move || {
            // 500 Hz of stamps on a 2 ms grid, for 0.6 s.
            let t0 = 1_700_000_000_000_000_000i64;
            for k in 0..300usize {
                let mut q = q.clone();
                q[0] += 1e-4 * k as f64;
                if bad_at == Some(k) {
                    q[1] = f64::NAN;
                }
                push(&feed, t0 + 2_000_000 * k as i64, &names, &q);
                std::thread::sleep(Duration::from_millis(2));
            }
        })
    };
    let p = publisher(feed.clone(), names.clone(), arm.home().to_vec(), None);
    let all = bridge.record(Duration::from_millis(200), None).unwrap();
    p.join().unwrap();
    assert!(all.samples.len() > 30, "{} rows", all.samples.len());
    let gaps: Vec<f64> = all
        .samples
        .windows(2)
        .map(|w| w[1].time_ms - w[0].time_ms)
        .collect();
    assert!(gaps.iter().all(|g| (g - 2.0).abs() < 1e-6), "{gaps:?}");
    assert_eq!(all.samples[0].ros_secs, 1_700_000_000);

    let p = publisher(feed.clone(), names.clone(), arm.home().to_vec(), None);
    let thin = bridge
        .record(Duration::from_millis(300), Some(100.0))
        .unwrap();
    p.join().unwrap();
    let gaps: Vec<f64> = thin
        .samples
        .windows(2)
        .map(|w| w[1].time_ms - w[0].time_ms)
        .collect();
    assert!(thin.samples.len() > 5, "{} rows", thin.samples.len());
    // One per tick: 10 ms apart, the last one the nearest its tick of those
    // recorded (within half a period).
    let (last, inner) = gaps.split_last().unwrap();
    assert!(inner.iter().all(|g| (g - 10.0).abs() < 1e-6), "{gaps:?}");
    assert!((5.0..=10.0).contains(last), "{gaps:?}");

    let p = publisher(feed.clone(), names.clone(), arm.home().to_vec(), Some(40));
    let e = reason(bridge.record(Duration::from_secs(2), None).unwrap_err());
    p.join().unwrap();
    assert!(
        e.contains("/joint_states: joint state")
            && e.contains("position of `shoulder_lift_joint` is NaN"),
        "{e}"
    );
    for bad in [0.0, f64::NAN, 1e9] {
        assert!(bridge
            .record(Duration::from_millis(100), Some(bad))
            .is_err());
    }
    assert!(bridge.record(Duration::ZERO, None).is_err());
}
