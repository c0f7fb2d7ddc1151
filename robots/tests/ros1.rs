//! The ROS 1 bridge against a real master (start one with
//! `robots/ci/ros1-test.sh`, which runs these tests). The simulated robot
//! node runs in a child process (rosrust allows one node per process): this
//! test binary started again with `sim_node_process` and an environment
//! variable saying which robot to simulate.
#![cfg(feature = "ros1")]

use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use std::time::{Duration, Instant};

use robots::ros1::{self, msg, Ros1Arm, Ros1Settings, Ros1Target, SimNode};
use robots::{Arm, JointTrajectory, Recording, Robot, RobotKind, SimArm, Table};

const SIM_ENV: &str = "ROBOTS_ROS_SIM_NODE";

fn kind_of(name: &str) -> RobotKind {
    name.parse().unwrap()
}

/// A three-joint arm from a URDF (no built-in kind): what the bridge knows
/// of it is its joint names and limits.
const URDF_ARM: &str = r#"<robot name="lab_arm">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="tool"/>
  <joint name="lab_shoulder" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" velocity="2" effort="50"/></joint>
  <joint name="lab_elbow" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.4"/><axis xyz="0 1 0"/><limit lower="-2.5" upper="2.5" velocity="2" effort="50"/></joint>
  <joint name="lab_wrist" type="revolute"><parent link="l2"/><child link="tool"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 1 0"/><limit lower="-2.5" upper="2.5" velocity="3" effort="20"/></joint>
</robot>"#;
const URDF_STATE_TOPIC: &str = "/lab_arm/joint_states";
const URDF_COMMAND_TOPIC: &str = "/lab_arm/position_trajectory_controller/command";

fn urdf_arm() -> Arm {
    Arm::from_urdf_str(URDF_ARM, "lab_arm.urdf", None, None).unwrap()
}

/// The URDF arm's topics: a joint_trajectory_controller's `command`.
fn urdf_settings(node_name: String) -> Ros1Settings {
    Ros1Settings {
        node_name,
        state_topic: URDF_STATE_TOPIC.into(),
        target: Some(Ros1Target::Trajectory(URDF_COMMAND_TOPIC.into())),
        discovery_timeout: Duration::from_secs(20),
        state_timeout: Duration::from_secs(20),
    }
}

/// The child's body: a simulated robot node until `<dir>/stop` appears,
/// then every command it received written to `<dir>/received.csv`.
#[test]
#[ignore = "the simulated robot node, started by the other tests"]
fn sim_node_process() {
    let Ok(spec) = std::env::var(SIM_ENV) else {
        return;
    };
    let (kind, dir) = spec.split_once(',').unwrap();
    let dir = PathBuf::from(dir);
    let (arm, sim, settings) = if kind == "urdf" {
        let arm = urdf_arm();
        let sim = SimArm::new(arm.clone(), 100.0).unwrap();
        (arm, sim, urdf_settings(String::new()))
    } else {
        let kind = kind_of(kind);
        (
            kind.arm(),
            SimArm::of_kind(kind),
            Ros1Settings::for_kind(kind),
        )
    };
    ros1::init(&format!("robots_sim_{}", kind.replace('-', "_"))).unwrap();
    let node = SimNode::start(sim, &settings, 50.0).unwrap();
    std::fs::write(dir.join("ready"), "").unwrap();
    let deadline = Instant::now() + Duration::from_secs(90);
    while !dir.join("stop").exists() && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(20));
    }
    let mut t = Table {
        names: ["command", "time"]
            .iter()
            .map(|s| s.to_string())
            .chain(arm.joint_names().iter().cloned())
            .collect(),
        rows: Vec::new(),
    };
    for (k, tr) in node.received().iter().enumerate() {
        for p in &tr.points {
            let mut r = vec![k as f64, p.time];
            r.extend_from_slice(&p.positions);
            t.rows.push(r);
        }
    }
    let f = std::fs::File::create(dir.join("received.csv")).unwrap();
    t.write_csv(f).unwrap();
    std::fs::write(dir.join("refused.txt"), node.refused().join("\n")).unwrap();
    std::fs::write(dir.join("done"), "").unwrap();
}

struct SimChild {
    child: Child,
    dir: PathBuf,
}

impl SimChild {
    /// The simulated node of a built-in arm (`kind`'s name) or of the
    /// URDF arm (`urdf`).
    fn start(kind: &str) -> SimChild {
        let dir = std::env::temp_dir().join(format!("robots-ros-{kind}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let child = Command::new(std::env::current_exe().unwrap())
            .args([
                "--ignored",
                "--exact",
                "sim_node_process",
                "--nocapture",
                "--test-threads=1",
            ])
            .env(SIM_ENV, format!("{kind},{}", dir.display()))
            .stdout(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let deadline = Instant::now() + Duration::from_secs(30);
        while !dir.join("ready").exists() {
            assert!(
                Instant::now() < deadline,
                "simulated robot node did not start"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
        SimChild { child, dir }
    }

    /// Stops the node; returns the rows it received, as (command, time, positions).
    fn finish(mut self) -> (Vec<(usize, f64, Vec<f64>)>, String) {
        std::fs::write(self.dir.join("stop"), "").unwrap();
        let status = self.child.wait().unwrap();
        assert!(status.success());
        let rdr = std::fs::read_to_string(self.dir.join("received.csv")).unwrap();
        let mut rows = Vec::new();
        for line in rdr.lines().skip(1) {
            let v: Vec<f64> = line.split(',').map(|s| s.parse().unwrap()).collect();
            rows.push((v[0] as usize, v[1], v[2..].to_vec()));
        }
        let refused = std::fs::read_to_string(self.dir.join("refused.txt")).unwrap_or_default();
        let _ = std::fs::remove_dir_all(&self.dir);
        (rows, refused)
    }
}

impl Drop for SimChild {
    fn drop(&mut self) {
        if !self.dir.join("done").exists() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// A smooth 2 s trajectory from home, 50 Hz.
fn smooth(arm: &Arm) -> JointTrajectory {
    let times: Vec<f64> = (0..=100).map(|i| i as f64 * 0.02).collect();
    let rows = times
        .iter()
        .map(|t| {
            arm.home()
                .iter()
                .enumerate()
                .map(|(j, q)| {
                    let s = (std::f64::consts::PI * t / 2.0).sin();
                    q + 0.1 * (1.0 + 0.1 * j as f64) * s * s
                })
                .collect()
        })
        .collect();
    JointTrajectory::new(arm.joint_names().to_vec(), &times, rows).unwrap()
}

fn wait_until_at(bridge: &mut Ros1Arm, q: &[f64]) {
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        let now = bridge.joint_state().unwrap().positions;
        if now.iter().zip(q).all(|(a, b)| (a - b).abs() < 1e-9) {
            return;
        }
        assert!(
            Instant::now() < deadline,
            "arm did not arrive: {now:?} vs {q:?}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The bridge of this test process (one ROS node per process) for `kind`.
fn bridge(kind: RobotKind) -> Ros1Arm {
    let settings = Ros1Settings {
        node_name: format!("robots_bridge_test_{}", std::process::id()),
        discovery_timeout: Duration::from_secs(20),
        state_timeout: Duration::from_secs(20),
        ..Ros1Settings::for_kind(kind)
    };
    Ros1Arm::new(kind.arm(), settings).unwrap()
}

fn record_round_trip(bridge: &mut Ros1Arm, at: &[f64], path: &Path) {
    // The node publishes at 50 Hz: every state of 0.5 s, 50 Hz at most.
    // Its publishing thread falls behind on a loaded machine (20 states in
    // 0.5 s seen with both cores busy), so the floor is lower than 25.
    let rec = bridge
        .record(Duration::from_millis(500), Some(50.0))
        .unwrap();
    assert!(
        (12..=27).contains(&rec.samples.len()),
        "{} rows",
        rec.samples.len()
    );
    for s in &rec.samples {
        assert!(s.arms[0]
            .joints
            .iter()
            .zip(at)
            .all(|(a, b)| (a - b).abs() < 1e-9));
    }
    // Thinned to 50 Hz of stamps: never two rows within half a period.
    assert!(rec
        .samples
        .windows(2)
        .all(|w| w[1].time_ms - w[0].time_ms > 10.0));
    // Stamps from the node's messages, increasing.
    assert!(rec.samples[0].ros_secs > 0);
    rec.write(path).unwrap();
    let back = Recording::read(path).unwrap();
    assert_eq!(back, rec);
    let _ = std::fs::remove_file(path);
}

#[test]
fn ur10_trajectory_arrives_unchanged_and_joint_states_record() {
    let sim = SimChild::start(RobotKind::Ur10.name());
    let mut bridge = bridge(RobotKind::Ur10);
    let arm = bridge.arm().clone();
    let traj = smooth(&arm);
    bridge.execute(&traj).unwrap();
    let last = traj.points.last().unwrap().positions.clone();
    wait_until_at(&mut bridge, &last);
    record_round_trip(
        &mut bridge,
        &last,
        &std::env::temp_dir().join(format!("robots-ur10-rec-{}.csv", std::process::id())),
    );
    // A refused trajectory is never sent.
    let mut bad = smooth(&arm);
    bad.points[10].positions[1] = f64::NAN;
    assert!(bridge.execute(&bad).is_err());
    let (rows, refused) = sim.finish();
    assert!(refused.is_empty(), "{refused}");
    assert_eq!(
        rows.len(),
        traj.len(),
        "one command of {} points",
        traj.len()
    );
    for ((k, t, q), p) in rows.iter().zip(&traj.points) {
        assert_eq!(*k, 0);
        assert!((t - p.time).abs() < 1e-9, "time {t} vs {}", p.time);
        assert_eq!(q, &p.positions, "positions arrive unchanged");
    }
}

/// An arm from a URDF file over ROS 1: joint states and trajectories by
/// the URDF's joint names, on the topics its controllers use.
#[test]
fn urdf_arm_trajectory_arrives_unchanged_and_joint_states_record() {
    let sim = SimChild::start("urdf");
    let arm = urdf_arm();
    assert_eq!(arm.kind(), None);
    let mut bridge = Ros1Arm::new(
        arm.clone(),
        urdf_settings(format!("robots_bridge_test_{}", std::process::id())),
    )
    .unwrap();
    let traj = smooth(&arm);
    bridge.execute(&traj).unwrap();
    let last = traj.points.last().unwrap().positions.clone();
    wait_until_at(&mut bridge, &last);
    let path = std::env::temp_dir().join(format!("robots-urdf-rec-{}.csv", std::process::id()));
    record_round_trip(&mut bridge, &last, &path);
    let (rows, refused) = sim.finish();
    assert!(refused.is_empty(), "{refused}");
    assert_eq!(rows.len(), traj.len());
    for ((k, t, q), p) in rows.iter().zip(&traj.points) {
        assert_eq!(*k, 0);
        assert!((t - p.time).abs() < 1e-9, "time {t} vs {}", p.time);
        assert_eq!(q, &p.positions, "positions arrive unchanged");
    }
}

#[test]
fn baxter_commands_stream_at_100_hz_unchanged() {
    let sim = SimChild::start(RobotKind::BaxterRight.name());
    let mut bridge = bridge(RobotKind::BaxterRight);
    let arm = bridge.arm().clone();
    let traj = smooth(&arm);
    bridge.execute(&traj).unwrap();
    let last = traj.points.last().unwrap().positions.clone();
    wait_until_at(&mut bridge, &last);
    record_round_trip(
        &mut bridge,
        &last,
        &std::env::temp_dir().join(format!("robots-baxter-rec-{}.csv", std::process::id())),
    );
    let (rows, refused) = sim.finish();
    assert!(refused.is_empty(), "{refused}");
    let sent = traj.resample(100.0).unwrap();
    // Each streamed command is the second point of a one-tick move.
    let cmds: Vec<&Vec<f64>> = rows.iter().filter(|r| r.1 > 0.0).map(|r| &r.2).collect();
    assert_eq!(cmds.len(), sent.len());
    for (c, p) in cmds.iter().zip(&sent.points) {
        assert_eq!(*c, &p.positions);
    }
}

/// Joint states a driver must not send, through the real master from a
/// publisher of this process: each is refused with its reason by play
/// (nothing reaches the command topic) and by record; a good state after
/// them is accepted and the trajectory arrives.
#[test]
fn bad_joint_states_are_refused() {
    let arm = Arm::ur10();
    let names = arm.joint_names().to_vec();
    let state_topic = "/bad_state_test/joint_states";
    let command_topic = "/bad_state_test/command";
    let settings = Ros1Settings {
        node_name: format!("robots_bridge_test_{}", std::process::id()),
        state_topic: state_topic.into(),
        target: Some(Ros1Target::Trajectory(command_topic.into())),
        discovery_timeout: Duration::from_secs(20),
        state_timeout: Duration::from_secs(20),
    };
    let mut bridge = Ros1Arm::new(arm.clone(), settings).unwrap();
    let states = rosrust::publish::<msg::sensor_msgs::JointState>(state_topic, 10).unwrap();
    let got = std::sync::Arc::new(std::sync::Mutex::new(0usize));
    let seen = got.clone();
    let _commands = rosrust::subscribe(
        command_topic,
        10,
        move |_: msg::trajectory_msgs::JointTrajectory| *seen.lock().unwrap() += 1,
    )
    .unwrap();
    let home = arm.home().to_vec();
    let hold = JointTrajectory::new(names.clone(), &[0.0, 0.5], vec![home.clone(); 2]).unwrap();
    type Spoil = Box<dyn Fn(&mut msg::sensor_msgs::JointState) + Sync>;
    let cases: [(&str, Spoil); 4] = [
        (
            "position of `wrist_1_joint` is NaN",
            Box::new(|m| m.position[3] = f64::NAN),
        ),
        (
            "velocity of `shoulder_pan_joint` is inf",
            Box::new(|m| m.velocity[0] = f64::INFINITY),
        ),
        (
            "no `elbow_joint`",
            Box::new(|m| {
                m.name.remove(2);
                m.position.remove(2);
                m.velocity.remove(2);
            }),
        ),
        (
            "6 joint names but 7 positions",
            Box::new(|m| m.position.push(0.0)),
        ),
    ];
    let publish_for = |spoil: &(dyn Fn(&mut msg::sensor_msgs::JointState) + Sync), d: Duration| {
        let end = Instant::now() + d;
        while Instant::now() < end {
            let mut m = msg::sensor_msgs::JointState {
                name: names.clone(),
                position: home.clone(),
                velocity: vec![0.0; 6],
                ..Default::default()
            };
            spoil(&mut m);
            states.send(m).unwrap();
            std::thread::sleep(Duration::from_millis(10));
        }
    };
    // Until the master has connected the two ends.
    let deadline = Instant::now() + Duration::from_secs(20);
    while states.subscriber_count() == 0 {
        assert!(Instant::now() < deadline, "the bridge never subscribed");
        std::thread::sleep(Duration::from_millis(20));
    }
    for (reason, spoil) in &cases {
        let pub_thread = std::thread::scope(|s| {
            let h = s.spawn(|| publish_for(spoil.as_ref(), Duration::from_millis(600)));
            std::thread::sleep(Duration::from_millis(300));
            let e = bridge.execute(&hold).unwrap_err().to_string();
            assert!(e.contains(reason) && e.contains("refused"), "{reason}: {e}");
            let e = bridge.joint_state().unwrap_err().to_string();
            assert!(e.contains(reason), "{reason}: {e}");
            let e = bridge
                .record(Duration::from_millis(200), None)
                .unwrap_err()
                .to_string();
            assert!(e.contains(reason), "{reason}: {e}");
            h.join()
        });
        pub_thread.unwrap();
    }
    assert_eq!(
        *got.lock().unwrap(),
        0,
        "a refused state let a trajectory through"
    );
    std::thread::scope(|s| {
        s.spawn(|| publish_for(&|_| {}, Duration::from_secs(3)));
        std::thread::sleep(Duration::from_millis(300));
        bridge.execute(&hold).unwrap();
    });
    let deadline = Instant::now() + Duration::from_secs(10);
    while *got.lock().unwrap() == 0 {
        assert!(
            Instant::now() < deadline,
            "the good trajectory never arrived"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}
