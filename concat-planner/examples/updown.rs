//! Concatenates `up` and `down` from a start state, as in the thesis's
//! example, on an analytic stand-in for a model trained on `updown`: `up`
//! raises y by 0.5 and its demonstrations start in [-0.15, 0.05]; `down`
//! lowers y by 0.5 and starts in [0.45, 0.65]. Conditioned elsewhere, a
//! skill's predicted start jumps back to where it was demonstrated, which the
//! junction pruner catches. Prints the tree and the plans.
//!
//! `cargo run -p concat-planner --example updown`

use cnmp_core::Skill;
use concat_planner::{Junction, NodeStatus, Planner, ShiftModel, StateGoal, Strategy};

fn main() -> Result<(), concat_planner::Error> {
    let model = ShiftModel::new(1)
        .with_skill_box(vec![0.5], vec![-0.15], vec![0.05])
        .with_skill_box(vec![-0.5], vec![0.45], vec![0.65]);
    let skills = vec![
        Skill {
            name: "up".into(),
            tp: vec![0.5],
        },
        Skill {
            name: "down".into(),
            tp: vec![-0.5],
        },
    ];
    let all = Planner::new(&model, skills.clone())?
        .depth(4)
        .plan(&[0.0])?;
    println!(
        "all sequences: {} leaves from {} expansions",
        all.stats.leaves, all.stats.expanded
    );
    let planner = Planner::new(&model, skills.clone())?
        .prune(Junction::new(0.1)?)
        .depth(4);
    let kept = planner.plan(&[0.0])?;
    println!(
        "junction:0.1 keeps {} of {} sequences ({} expanded, {} pruned)",
        kept.stats.sequences_kept, kept.stats.leaves, kept.stats.expanded, kept.stats.pruned
    );
    for (id, node) in kept.tree.nodes().skip(1) {
        let names: Vec<&str> = kept
            .tree
            .skills_to(id)
            .iter()
            .map(|&i| skills[i].name.as_str())
            .collect();
        let what = match &node.status {
            NodeStatus::Pruned(r) => format!("pruned ({r})"),
            s => format!("{s:?}"),
        };
        println!(
            "  {:<20} y = {:+.3}  {what}",
            names.join(","),
            node.state[0]
        );
    }
    println!("plan: {:?}", kept.skills);
    let to_goal = Planner::new(&model, skills)?
        .prune(Junction::new(0.1)?)
        .goal(StateGoal::euclidean(vec![0.5], 0.05)?)
        .strategy(Strategy::AStar)
        .depth(5)
        .plan(&[0.0])?;
    println!("A* to y = 0.5: {:?}", to_goal.skills);
    Ok(())
}
