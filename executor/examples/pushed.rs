//! A pushed run on the simulated UR10, closed loop beside open loop.
//!
//! Trains a small model on the built-in `reach` demos (a UR10 reaching one
//! goal from different starts), then runs it from a start none of the
//! demos had, with the elbow pushed by 0.2 rad in the middle of the
//! motion: closed loop (re-conditioned at every tick) and open loop (the
//! same prediction played), and prints how each ends.
//!
//! `cargo run --release -p executor --example pushed [STEPS]`

use cnmp_train::{train, Dataset, TrainConfig};
use executor::{Conditions, ExecConfig, Executor, SimClock};
use robots::{Arm, Push, SafetyCheck, SimStream};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let steps: u64 = std::env::args().nth(1).map_or(Ok(3000), |s| s.parse())?;
    let data = Dataset::builtin("reach")?;
    let config = TrainConfig {
        steps,
        validate_every: steps,
        seed: 1,
        ..TrainConfig::default()
    };
    let t0 = std::time::Instant::now();
    let model = train(&data, &config, &mut |_| {})?.model;
    println!(
        "trained {steps} steps in {:.1} s",
        t0.elapsed().as_secs_f64()
    );
    let arm = Arm::ur10();
    let goal = data.demos[0].row(data.demos[0].len() - 1).to_vec();
    let start: Vec<f64> = data.demos[0].row(0).iter().map(|q| q + 0.05).collect();
    let push: Push = "2:elbow_joint:0.2".parse()?;
    for closed_loop in [true, false] {
        let settings = ExecConfig {
            duration: 4.0,
            closed_loop,
            pass_through: model.info().pass_through_length(),
            ..ExecConfig::default()
        }
        .check()?;
        let check =
            SafetyCheck::new(&arm).with_max_start_distance(if closed_loop { 0.05 } else { 1.0 })?;
        let mut exec = Executor::new(
            &model,
            check.clone(),
            Conditions::default().with_goal(goal.clone()),
            settings,
        )?;
        let mut sim = SimStream::with_safety(arm.clone(), &start, 0.03, check)?.with_push(&push)?;
        let outcome = executor::run(&mut exec, &mut sim, &mut SimClock::default());
        let log = exec.log();
        let last = log.len() - 1;
        let end: f64 = log
            .measured(last)
            .iter()
            .zip(&goal)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let after = (0..log.len()).filter(|&i| log.time(i) > 2.0 + sim.push_durations()[0]);
        let worst_after = after
            .clone()
            .map(|i| log.tracking_error(i))
            .fold(0.0, f64::max);
        let first_after = after
            .clone()
            .next()
            .map(|i| log.tracking_error(i))
            .unwrap_or(f64::NAN);
        println!(
            "{}: {} ticks, ends {:.4} rad from the goal, tracking error after the push: first {:.4}, largest {:.4} rad ({})",
            if closed_loop { "closed loop" } else { "open loop" },
            log.len(),
            end,
            first_after,
            worst_after,
            match outcome {
                Ok(()) => "reached phase 1".to_string(),
                Err(e) => e.to_string(),
            }
        );
    }
    Ok(())
}
