//! A tour of the robots crate: FK, IK of a Cartesian line, the safety check
//! refusing a jump, and a simulated play written in the recorder layout.
//!
//! Run with `cargo run -p robots --example sim_play [OUT.csv]`.

use robots::{Arm, IkConfig, JointTrajectory, Pose, Robot, SafetyCheck, SimArm};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let arm = Arm::ur10();
    let home = arm.fk(arm.home())?;
    println!("UR10 home tool0: {:?}", home.position);

    // A 20 cm line down from a working pose, 2 s at 50 Hz, solved by IK
    // from the previous solution.
    let q0 = [0.3, -1.2, 1.4, -1.8, -1.57, 0.2];
    let start = arm.fk(&q0)?;
    let times: Vec<f64> = (0..=100).map(|i| i as f64 * 0.02).collect();
    let poses: Vec<Pose> = times
        .iter()
        .map(|t| {
            let mut p = start;
            p.position[2] -= 0.1 * t;
            p
        })
        .collect();
    let qs = arm.ik_path(&poses, &q0, &IkConfig::default())?;
    let worst = qs
        .iter()
        .zip(&poses)
        .map(|(q, p)| arm.fk(q).map(|f| f.position_distance(p)))
        .collect::<Result<Vec<_>, _>>()?
        .into_iter()
        .fold(0.0, f64::max);
    println!("IK along the line: worst position error {worst:.2e} m");
    let traj = JointTrajectory::new(arm.joint_names().to_vec(), &times, qs)?;

    // The safety check refuses a jump, naming the point and joint.
    let check = SafetyCheck::new(&arm);
    let mut bad = traj.clone();
    bad.points[40].positions[2] += 0.3;
    if let Err(e) = check.check(&bad, None) {
        println!("refused: {e}");
    }

    // The simulator starts at home, far from the line: approach slowly,
    // then play at the UR10's 125 Hz.
    let mut sim = SimArm::of_kind(robots::RobotKind::Ur10);
    if let Err(e) = sim.execute(&traj) {
        println!("refused: {e}");
    }
    sim.execute_from_here(&check, &traj, 0.3)?;
    let rec = sim.recording()?;
    println!(
        "executed {} controller ticks over {:.2} s",
        rec.samples.len(),
        sim.executed().duration()
    );
    match std::env::args().nth(1) {
        Some(path) => {
            rec.write(&path)?;
            println!("wrote {path}");
        }
        None => println!("(pass a file name to write the recording)"),
    }
    Ok(())
}
