//! The thesis's two-arm example on the analytic model of its skills: plans
//! from [0, 0, 2] (object on the left) to the object on the right, with
//! both arms in the centre forbidden, by BFS and A*.
//!
//! `cargo run -p env-state --example two_arms`

use concat_planner::{Junction, Planner, Strategy};
use env_state::{Constraint, DimGoal, TransitionModel, World, WorldJump};

fn main() -> Result<(), env_state::Error> {
    let world = World::two_arms();
    let model = TransitionModel::new(&cnmp_train::TWO_ARMS_SKILLS);
    for strategy in [Strategy::Bfs, Strategy::AStar] {
        let planner = Planner::new(&model, model.skills())?
            .with_names(world.names())?
            .prune(Junction::new(0.2)?)
            .prune(WorldJump::new(&world, 0.2)?)
            .prune(Constraint::parse(&world, "left_arm=1 & right_arm=1")?)
            .goal(DimGoal::parse(&world, "object=2", 0.1)?)
            .strategy(strategy)
            .depth(6);
        let plan = planner.plan(&[0.0, 0.0, 2.0])?;
        println!(
            "{strategy}: {} (expanded {}, pruned {})",
            plan.skills.join(" -> "),
            plan.stats.expanded,
            plan.stats.pruned
        );
        for id in plan.best.map(|b| plan.tree.path(b)).unwrap_or_default() {
            println!("  {:?}", world.read(&plan.tree.node(id).state));
        }
    }
    Ok(())
}
