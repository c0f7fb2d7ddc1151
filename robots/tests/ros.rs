//! The ROS 1 bridge against a real master (start one with
//! `robots/ci/ros-test.sh`, which runs these tests). The simulated robot
//! node runs in a child process (rosrust allows one node per process): this
//! test binary started again with `sim_node_process` and an environment
//! variable saying which robot to simulate.
#![cfg(feature = "ros")]

use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use std::time::{Duration, Instant};

use robots::ros::{self, RosArm, SimNode};
use robots::{Arm, JointTrajectory, Recording, Robot, RobotKind, SimArm, Table};

const SIM_ENV: &str = "ROBOTS_ROS_SIM_NODE";

fn kind_of(name: &str) -> RobotKind {
    name.parse().unwrap()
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
    let kind = kind_of(kind);
    let dir = PathBuf::from(dir);
    ros::init(&format!("robots_sim_{}", kind.name().replace('-', "_"))).unwrap();
    let node = SimNode::start(SimArm::of_kind(kind), 50.0).unwrap();
    std::fs::write(dir.join("ready"), "").unwrap();
    let deadline = Instant::now() + Duration::from_secs(90);
    while !dir.join("stop").exists() && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(20));
    }
    let arm = kind.arm();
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
    fn start(kind: RobotKind) -> SimChild {
        let dir =
            std::env::temp_dir().join(format!("robots-ros-{}-{}", kind.name(), std::process::id()));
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
            .env(SIM_ENV, format!("{},{}", kind.name(), dir.display()))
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

fn wait_until_at(bridge: &mut RosArm, q: &[f64]) {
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

fn record_round_trip(bridge: &mut RosArm, at: &[f64], path: &Path) {
    let rec = bridge.record(50.0, 0.5).unwrap();
    assert_eq!(rec.samples.len(), 25);
    for s in &rec.samples {
        assert!(s.arms[0]
            .joints
            .iter()
            .zip(at)
            .all(|(a, b)| (a - b).abs() < 1e-9));
    }
    // Stamps from the node's messages, increasing.
    assert!(rec.samples.windows(2).all(|w| w[1].time_ms >= w[0].time_ms));
    assert!(rec.samples[0].ros_secs > 0);
    rec.write(path).unwrap();
    let back = Recording::read(path).unwrap();
    assert_eq!(back, rec);
    let _ = std::fs::remove_file(path);
}

#[test]
fn ur10_trajectory_arrives_unchanged_and_joint_states_record() {
    let sim = SimChild::start(RobotKind::Ur10);
    ros::init(&format!("robots_bridge_test_{}", std::process::id())).unwrap();
    let mut bridge = RosArm::connect(RobotKind::Ur10, Duration::from_secs(20)).unwrap();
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

#[test]
fn baxter_commands_stream_at_100_hz_unchanged() {
    let sim = SimChild::start(RobotKind::BaxterRight);
    ros::init(&format!("robots_bridge_test_{}", std::process::id())).unwrap();
    let mut bridge = RosArm::connect(RobotKind::BaxterRight, Duration::from_secs(20)).unwrap();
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
