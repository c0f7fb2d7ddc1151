//! The two-arm part of `cnmp demo` (thesis table 4.4).

use std::path::Path;

use cnmp_core::{Cnmp, Precision};
use concat_planner::{Junction, Planner, Strategy};

use crate::error::CliResult;
use crate::report::{summary, trajectory_table};

/// The thesis's two-arm example (table 4.4) on a model trained on
/// `two-arms`: from [0, 0, 2] to the object at 2, with both arms in the
/// centre forbidden, by BFS and A*. Writes the plan's CSV and a PNG of the
/// world state over time along it into `out_dir`, and returns a summary.
pub(crate) fn two_arms_demo(model: &Cnmp, out_dir: &Path) -> CliResult<serde_json::Value> {
    const THETA: f64 = 0.2;
    std::fs::create_dir_all(out_dir).map_err(crate::error::io_err(out_dir))?;
    let world = env_state::World::two_arms();
    let start = [0.0, 0.0, 2.0];
    let mut runs = serde_json::Map::new();
    let mut drawn = None;
    for strategy in [Strategy::Bfs, Strategy::AStar] {
        let planner = Planner::for_model(model, Precision::F32)?
            .prune(Junction::new(THETA)?)
            .prune(env_state::WorldJump::for_model(
                &world,
                model.info(),
                THETA,
            )?)
            .prune(env_state::Constraint::parse(
                &world,
                "left_arm=1 & right_arm=1",
            )?)
            .goal(env_state::DimGoal::parse(&world, "object=2", 0.1)?)
            .strategy(strategy)
            .depth(6);
        let plan = planner.plan(&start)?;
        println!(
            "two-arms {strategy}: {} (expanded {}, pruned {})",
            if plan.found {
                plan.skills.join(" -> ")
            } else {
                "(none)".into()
            },
            plan.stats.expanded,
            plan.stats.pruned
        );
        runs.insert(strategy.to_string(), summary(&plan, 0.0));
        if plan.found && drawn.is_none() {
            drawn = Some((plan, planner.skills().to_vec()));
        }
    }
    if let Some((plan, skills)) = drawn {
        let names = world.names();
        trajectory_table(&plan.trajectory, &skills, &names, None)
            .write(&out_dir.join("two_arms_plan.csv"))?;
        let tr = &plan.trajectory;
        let series = (0..names.len())
            .map(|k| {
                crate::plot::Series::line(
                    names[k].clone(),
                    (0..tr.len()).map(|i| (tr.t[i], tr.mean(i)[k])).collect(),
                    crate::plot::PALETTE[k],
                )
            })
            .collect();
        let title = format!("two-arms plan: {}", plan.skills.join(", "));
        crate::plot::line_panels(
            &out_dir.join("two_arms_world.png"),
            &[(
                title,
                "t (one unit per skill)".into(),
                "position (0 left, 1 centre, 2 right)".into(),
                series,
            )],
            (1100, 500),
        )?;
    }
    Ok(serde_json::Value::Object(runs))
}
