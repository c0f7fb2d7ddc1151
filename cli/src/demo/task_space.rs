//! The task-space part of `cnmp demo`: the thesis's Cartesian Baxter
//! experiment (section 6.2.2) on `data/baxter-boxes`. One model learns the
//! three pick-and-place skills (the gripper's position and unit
//! quaternion), the planner finds the sequence that takes the box from the
//! table to its new place, IK turns the planned poses into Baxter's left
//! arm's joints (warm-started, safety-checked), and the figure draws the
//! 3-D path with the tool's frames beside the joint panels.

use std::path::Path;

use cnmp_core::{Precision, Predictor, Settings};
use cnmp_train::{Dataset, TrainConfig};
use concat_planner::{pruners_from_specs, JunctionSource, Planner, StateGoal};
use robots::{RobotKind, SafetyCheck};
use serde_json::{json, Value};

use super::Args;
use crate::error::{CliError, CliResult};
use crate::plot::recorder::{draw_recording, Dims, RecorderArgs};
use crate::robot::ik::{pose_path_to_joints, PoseJoints};

/// The box on the table: x, y, z (m), then the gripper's quaternion x, y,
/// z, w (pointing down, turned about the vertical), where the demos of
/// `table_to_green` start (as in `examples/baxter-boxes/run.sh`).
const START: [f64; 7] = [0.60, 0.70, -0.15, 0.3153224, 0.9489846, 0.0, 0.0];
/// The box at its new place, where the demos of `over_blue` end.
const GOAL: [f64; 7] = [0.72, 0.02, -0.15, 0.1699671, 0.9854497, 0.0, 0.0];
/// Seconds per unit of phase of each skill on the arm: near the demos' own
/// pace (6 to 9 s a skill; the plan's junctions are closed, so nothing
/// but the skills' own motion sets it), with a margin for a model of a
/// short training budget.
const SECONDS_PER_PHASE: f64 = 10.0;

/// Trains on the pose skills in `dir`, plans from [`START`] to [`GOAL`],
/// converts the plan to joints and draws it into `a.out`; returns the
/// summary.
pub(super) fn demo(dir: &Path, a: &Args) -> CliResult<Value> {
    let data = Dataset::from_dir(dir, None)?;
    let config = TrainConfig {
        time_budget: Some(a.boxes_time_budget),
        seed: a.seed,
        checkpoint: None,
        ..crate::train::default_config()
    };
    let report = crate::train::train_with_progress(&data, &config.check()?, None, a.quiet)?;
    let model = report.model;
    model.save(a.out.join("boxes.cnmp"))?;
    let metric = model.info().pose_distance(None)?;
    let (pruners, junction) = pruners_from_specs::<&str>(&[], model.info(), &metric)?;
    // The box counts as placed where the plan ends as near the goal as a
    // junction may be to the next skill's start (the planner's default:
    // a tenth of the positions' spread in the demos, 8 cm and its turn
    // here): the demos themselves end up to 5 cm (pose distance) from
    // the goal, so a tighter goal refuses plans that end where a demo
    // does.
    let JunctionSource::DefaultPose { theta: tol, .. } = junction else {
        return Err(CliError::failure(format!(
            "{}: the demo's pose skills have no orientation group or no recorded ranges",
            dir.display()
        )));
    };
    let mut planner = Planner::for_model(&model, Precision::F64)?;
    for p in pruners {
        planner = planner.prune(p);
    }
    if planner.predictor().d_y() != START.len() {
        return Err(CliError::failure(format!(
            "{}: the demo's pose skills have {} values, not a position and a quaternion",
            dir.display(),
            planner.predictor().d_y()
        )));
    }
    let planner = planner
        .depth(3)
        .goal(StateGoal::pose(GOAL.to_vec(), metric.clone(), tol)?);
    let plan = planner.plan(&START)?;
    // A short training may leave no plan, or one the arm cannot follow:
    // the page then says so instead of the figure.
    let not_drawn = |why: String| {
        eprintln!("demo: no task-space figure: {why}");
        json!({"steps": report.steps, "seconds": report.seconds, "plan": null, "why": why})
    };
    if !plan.found {
        return Ok(not_drawn(format!(
            "no plan takes the box from the table to its new place within 3 skills after {} steps of training (expanded {}, pruned {}): train longer with --boxes-time-budget",
            report.steps, plan.stats.expanded, plan.stats.pruned
        )));
    }
    let tr = &plan.trajectory;
    let poses: Vec<[f64; 7]> = tr
        .mean
        .chunks_exact(tr.d_y)
        .map(|row| std::array::from_fn(|k| row[k]))
        .collect();
    let arm = RobotKind::BaxterLeft.arm();
    let joints = pose_path_to_joints(
        &arm,
        &tr.t,
        &poses,
        arm.home(),
        None,
        SECONDS_PER_PHASE,
        SafetyCheck::DEFAULT_MAX_STEP,
    );
    let PoseJoints {
        rec,
        position_error,
        orientation_error,
        ..
    } = match joints {
        Ok(j) => j,
        Err(e) => {
            return Ok(not_drawn(format!(
                "the plan {} does not go to {arm}'s joints after {} steps of training: {e}",
                plan.skills.join(" -> "),
                report.steps
            )))
        }
    };
    let csv = a.out.join("boxes_joints.csv");
    rec.write(&csv)
        .map_err(|e| CliError::failure(format!("{}: {e}", csv.display())))?;
    let png = a.out.join("boxes_joints.png");
    draw_recording(RecorderArgs {
        file: &csv,
        out: &png,
        robot: Some("baxter-left"),
        arm: 0,
        dims: Dims::Joint,
    })?;
    println!(
        "== baxter-boxes: plan {} ({} steps of training); {} joint points on {arm}, FK within {position_error:.1e} m and {orientation_error:.1e} rad of the plan",
        plan.skills.join(" -> "),
        report.steps,
        rec.samples.len()
    );
    Ok(json!({
        "steps": report.steps,
        "seconds": report.seconds,
        "plan": plan.skills,
        "rho": metric.rho(),
        "goal_tolerance": tol,
        "points": rec.samples.len(),
        "seconds_on_arm": rec.samples.last().map(|s| s.time_ms / 1000.0).unwrap_or(0.0),
        "fk_position_error_m": position_error,
        "fk_orientation_error_rad": orientation_error,
    }))
}
