//! The thesis's two-arm example through the public API: the plan on the
//! analytic model, the same with BFS and A*, and the plan invariants as
//! property tests.

use concat_planner::{Goal, Junction, Plan, Planner, Strategy as Search};
use env_state::{Constraint, DimGoal, TransitionModel, World, WorldJump};
use proptest::prelude::*;

const EXPECTED: [&str; 4] = [
    "left-pick-place-to-centre",
    "left-move-to-side",
    "right-move-to-centre",
    "right-pick-place-to-side",
];

fn plan_with(
    model: &TransitionModel,
    strategy: Search,
    depth: usize,
    theta: f64,
    constraint: Constraint,
    goal: &str,
    start: &[f64],
) -> Plan {
    let world = World::two_arms();
    Planner::new(model, model.skills())
        .unwrap()
        .with_names(world.names())
        .unwrap()
        .prune(Junction::new(theta).unwrap())
        .prune(WorldJump::new(&world, theta).unwrap())
        .prune(constraint)
        .goal(DimGoal::parse(&world, goal, 0.1).unwrap())
        .strategy(strategy)
        .depth(depth)
        .plan(start)
        .unwrap()
}

fn both_centre() -> Constraint {
    Constraint::parse(&World::two_arms(), "left_arm=1 & right_arm=1").unwrap()
}

#[test]
fn four_step_plan_with_bfs_and_astar() {
    let model = TransitionModel::new(&cnmp_train::TWO_ARMS_SKILLS);
    for strategy in [Search::Bfs, Search::AStar] {
        let plan = plan_with(
            &model,
            strategy,
            6,
            0.2,
            both_centre(),
            "object=2",
            &[0.0, 0.0, 2.0],
        );
        assert!(plan.found, "{strategy}");
        assert_eq!(plan.skills, EXPECTED, "{strategy}");
    }
    // No shorter plan: to depth 3 there is none.
    for strategy in [Search::Bfs, Search::AStar, Search::Exhaustive] {
        let plan = plan_with(
            &model,
            strategy,
            3,
            0.2,
            both_centre(),
            "object=2",
            &[0.0, 0.0, 2.0],
        );
        assert!(!plan.found, "{strategy}: {:?}", plan.skills);
    }
}

#[test]
fn the_constraint_prunes_both_arms_in_the_centre() {
    // A model that generalises too far (large spread) would let the right arm
    // move to the centre while the left arm is there; the constraint cuts it.
    let model = TransitionModel::new(&cnmp_train::TWO_ARMS_SKILLS).with_spread(1.5);
    let plan = plan_with(
        &model,
        Search::Bfs,
        4,
        2.0,
        both_centre(),
        "object=2",
        &[0.0, 0.0, 2.0],
    );
    let world = World::two_arms();
    assert!(
        plan.stats
            .prune_counts
            .get("constraint")
            .copied()
            .unwrap_or(0)
            > 0
    );
    for id in plan.best.map(|b| plan.tree.path(b)).unwrap_or_default() {
        let s = world.read(&plan.tree.node(id).state);
        assert!(!(s[0] == 1.0 && s[2] == 1.0), "{s:?}");
    }
}

/// The states the skills connect.
const STATES: [[f64; 3]; 5] = [
    [0.0, 0.0, 2.0],
    [1.0, 1.0, 2.0],
    [0.0, 1.0, 2.0],
    [0.0, 1.0, 1.0],
    [0.0, 2.0, 2.0],
];

fn clause() -> impl Strategy<Value = String> {
    (
        prop::sample::select(vec!["left_arm", "object", "right_arm"]),
        prop::sample::select(vec!["=", "!="]),
        0..3u8,
    )
        .prop_map(|(n, op, v)| format!("{n}{op}{v}"))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn plans_keep_constraints_and_junctions(
        start in 0..STATES.len(),
        object in 0..3u8,
        clauses in prop::collection::vec(clause(), 1..3),
        theta in 0.06f64..1.5,
        spread in 0.0f64..1.5,
        segment in any::<bool>(),
        astar in any::<bool>(),
    ) {
        let world = World::two_arms();
        let text = clauses.join(" & ");
        let mut c = Constraint::parse(&world, &text).unwrap();
        if segment {
            c = c.along_segment();
        }
        let model = TransitionModel::new(&cnmp_train::TWO_ARMS_SKILLS).with_spread(spread);
        let strategy = if astar { Search::AStar } else { Search::Bfs };
        let goal = format!("object={object}");
        let plan = plan_with(&model, strategy, 4, theta, c.clone(), &goal, &STATES[start]);
        if let Some(best) = plan.best {
            let path = plan.tree.path(best);
            let last = plan.tree.node(best);
            prop_assert!(DimGoal::parse(&world, &goal, 0.1).unwrap().reached(&last.state));
            for w in path.windows(2) {
                let (parent, child) = (plan.tree.node(w[0]), plan.tree.node(w[1]));
                // Starts where the previous ended, in every dimension.
                for (s, p) in child.start_mean.iter().zip(&parent.state) {
                    prop_assert!((s - p).abs() <= theta + 1e-12, "{s} vs {p}");
                }
                prop_assert!(!c.forbids(&child.start_mean), "{text}");
                prop_assert!(!c.forbids(&child.state), "{text}");
            }
            if segment {
                for i in 0..plan.trajectory.len() {
                    prop_assert!(!c.forbids(plan.trajectory.mean(i)), "{text}");
                }
            }
            for j in plan.trajectory.junction_jumps() {
                prop_assert!(j <= theta + 1e-12);
            }
        }
    }
}

#[test]
fn a_goal_naming_a_dimension_twice_is_an_error() {
    let world = env_state::World::two_arms();
    for text in [
        "object=2,object=0",
        "object=2, object =2",
        "left_arm=0,object=1,left_arm=1",
    ] {
        let e = DimGoal::parse(&world, text, 0.1).unwrap_err().to_string();
        assert!(e.contains("named twice"), "{text}: {e}");
    }
    assert!(DimGoal::parse(&world, "object=2,left_arm=0", 0.1).is_ok());
}

/// A model that follows any world it is conditioned on (as a smooth
/// network can) never jumps, so the world-jump pruner alone keeps skills
/// in worlds their demos never showed (picking the object where it is
/// not); with where the demos start recorded (`ModelInfo::starts`) it
/// refuses them: every skill of the plan starts with the object where its
/// demos had it.
#[test]
fn recorded_demo_starts_refuse_skills_in_worlds_their_demos_never_showed() {
    type Starts = std::collections::BTreeMap<String, Vec<[f64; 2]>>;
    let table = &cnmp_train::TWO_ARMS_SKILLS;
    let model = TransitionModel::new(table).with_spread(10.0);
    let world = World::two_arms();
    let starts: Starts = table
        .iter()
        .map(|(n, from, _)| {
            (
                n.to_string(),
                from.iter().map(|&v| [v - 0.05, v + 0.05]).collect(),
            )
        })
        .collect();
    let plan = |strategy: Search, starts: Option<&Starts>| {
        let mut jump = WorldJump::new(&world, 0.2).unwrap();
        if let Some(s) = starts {
            jump = jump.with_starts(s.clone());
        }
        Planner::new(&model, model.skills())
            .unwrap()
            .with_names(world.names())
            .unwrap()
            .prune(Junction::new(0.2).unwrap())
            .prune(jump)
            .prune(both_centre())
            .goal(DimGoal::parse(&world, "object=2", 0.1).unwrap())
            .strategy(strategy)
            .depth(6)
            .plan(&[0.0, 0.0, 2.0])
            .unwrap()
    };
    // The skills of a plan that start with the object away from where
    // their demos had it (the model shifts each skill by its start's
    // offset, so a skill moves the state by its demos' change).
    let wrong_world = |skills: &[String]| -> Vec<String> {
        let mut state = [0.0, 0.0, 2.0];
        let mut wrong = Vec::new();
        for name in skills {
            let (_, from, to) = table.iter().find(|(n, _, _)| n == name).unwrap();
            if (state[1] - from[1]).abs() > 0.25 {
                wrong.push(name.clone());
            }
            for k in 0..3 {
                state[k] += to[k] - from[k];
            }
        }
        wrong
    };
    for strategy in [Search::Bfs, Search::AStar] {
        let without = plan(strategy, None);
        assert!(without.found, "{strategy}");
        assert!(
            !wrong_world(&without.skills).is_empty(),
            "{strategy}: {:?}",
            without.skills
        );
        let with = plan(strategy, Some(&starts));
        assert!(with.found, "{strategy}");
        assert_eq!(
            wrong_world(&with.skills),
            Vec::<String>::new(),
            "{strategy}: {:?}",
            with.skills
        );
    }
}
