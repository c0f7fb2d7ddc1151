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
