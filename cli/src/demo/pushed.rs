//! The closed-loop part of `cnmp demo`: a reach pushed in the middle, run
//! closed loop and open loop on the simulated UR10.

use std::path::Path;

use cnmp_core::Cnmp;
use cnmp_train::Dataset;
use executor::{Conditions, ExecConfig, ExecLog, Executor, SimClock};
use robots::{Arm, Push, SafetyCheck, SimStream};
use serde_json::{json, Value};

use crate::error::{CliError, CliResult};

/// The push: 0.2 rad on the elbow 2 s into the 4 s reach.
const PUSH: &str = "2:elbow_joint:0.2";
/// The reach's duration (s): the demos' own.
const DURATION: f64 = 4.0;
/// The simulated arm's tracking lag (s): `cnmp robot run`'s default.
const LAG: f64 = 0.03;

/// One column of a run's log (the commanded or the measured joints).
type Column = fn(&ExecLog, usize) -> &[f64];

/// Runs `model` (trained on the built-in `reach`) from 0.05 rad off the
/// first demo's start to the demos' goal on the simulated UR10, pushed as
/// [`PUSH`], closed loop and open loop; draws the pushed joint's command
/// and measured angle of both runs into `pushed_run.png` and returns
/// their numbers.
pub(crate) fn demo(model: &Cnmp, out_dir: &Path) -> CliResult<Value> {
    let data = Dataset::builtin("reach")?;
    let first = &data.demos[0];
    let goal = first.row(first.len() - 1).to_vec();
    let start: Vec<f64> = first.row(0).iter().map(|q| q + 0.05).collect();
    let arm = Arm::ur10();
    let push: Push = PUSH.parse().map_err(CliError::failure)?;
    let joint = arm
        .joint_names()
        .iter()
        .position(|n| *n == push.joint)
        .expect("the elbow is a UR10 joint");
    let mut runs = serde_json::Map::new();
    let mut series = Vec::new();
    for (k, closed_loop) in [true, false].into_iter().enumerate() {
        let settings = ExecConfig {
            duration: DURATION,
            closed_loop,
            pass_through: model.info().pass_through_length(),
            ..ExecConfig::default()
        }
        .check()
        .map_err(CliError::failure)?;
        let conditions = Conditions::default().with_goal(goal.clone());
        let mut exec = Executor::new(model, SafetyCheck::new(&arm), conditions, settings)
            .map_err(CliError::failure)?;
        let mut sim = SimStream::new(arm.clone(), &start, LAG)
            .and_then(|s| s.with_push(&push))
            .map_err(CliError::failure)?;
        // Open loop the stream check refuses the setpoint that asks for
        // the whole push in one tick: that fault is the result shown.
        let outcome = executor::run(&mut exec, &mut sim, &mut SimClock::default());
        let log = exec.log();
        let last = log.len() - 1;
        let after = (0..log.len()).filter(|&i| log.time(i) >= push.time);
        let worst_after = after.map(|i| log.tracking_error(i)).fold(0.0, f64::max);
        let miss = log
            .measured(last)
            .iter()
            .zip(&goal)
            .map(|(m, g)| (m - g).abs())
            .fold(0.0, f64::max);
        let name = if closed_loop {
            "closed loop"
        } else {
            "open loop"
        };
        runs.insert(
            name.into(),
            json!({
                "ticks": log.len(),
                "end_from_goal_rad": miss,
                "largest_tracking_error_after_push_rad": worst_after,
                "fault": outcome.err().map(|e| e.to_string()),
            }),
        );
        let lines: [(&str, Column); 2] = [
            ("command", ExecLog::command),
            ("measured", ExecLog::measured),
        ];
        for (c, (what, column)) in lines.into_iter().enumerate() {
            series.push(crate::plot::Series::line(
                format!("{name}: {what}"),
                (0..log.len())
                    .map(|i| (log.time(i), column(log, i)[joint]))
                    .collect(),
                crate::plot::PALETTE[2 * k + c],
            ));
        }
    }
    crate::plot::line_panels(
        &out_dir.join("pushed_run.png"),
        &[(
            format!(
                "a reach pushed {} rad on the elbow at {} s",
                push.delta, push.time
            ),
            "t (s)".into(),
            "elbow_joint (rad)".into(),
            series,
        )],
        (1100, 500),
    )?;
    Ok(Value::Object(runs))
}
