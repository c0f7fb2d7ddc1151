//! Plans on the analytic [`ShiftModel`], through the public API only.

use std::sync::atomic::{AtomicUsize, Ordering};

use cnmp_core::Skill;
use concat_planner::{
    all_of, any_of, parse_pruner, Bounds, Candidate, Decision, Error, Goal, Heuristic, Junction,
    NodeStatus, PlanConfig, Planner, Pruner, Sequence, ShiftModel, StateGoal, StdLimit,
    StepsToGoal, Strategy,
};
use proptest::prelude::*;

fn skill(name: &str, tp: &[f64]) -> Skill {
    Skill {
        name: name.into(),
        tp: tp.to_vec(),
    }
}

/// Three 1-D skills: up by 0.5, down by 0.5, and a small step up.
fn three() -> Vec<Skill> {
    vec![
        skill("up", &[0.5]),
        skill("down", &[-0.5]),
        skill("inch", &[0.1]),
    ]
}

/// Five 2-D moves: the four unit directions and a half diagonal.
fn moves() -> Vec<Skill> {
    vec![
        skill("e", &[1.0, 0.0]),
        skill("n", &[0.0, 1.0]),
        skill("w", &[-1.0, 0.0]),
        skill("s", &[0.0, -1.0]),
        skill("ne", &[0.5, 0.5]),
    ]
}

const EPS: f64 = 1e-9;

#[test]
fn exhaustive_counts_every_sequence() {
    let m = ShiftModel::new(1);
    let plan = Planner::new(&m, three()).unwrap().plan(&[0.5]).unwrap();
    assert_eq!(plan.stats.expanded, 3 + 9 + 27);
    assert_eq!(plan.stats.leaves, 27);
    assert_eq!(plan.stats.sequences_kept, 27);
    assert_eq!(plan.stats.pruned, 0);
    assert_eq!(plan.kept.len(), 27);
    assert!(plan.found);
    assert_eq!(plan.skills.len(), 3);
    // Two predictions per child, one call per frontier chunk: depth 3 here.
    assert_eq!(plan.stats.batches, 3);
    let tr = &plan.trajectory;
    assert_eq!(tr.len(), 3 * 200);
    assert_eq!(tr.junctions, [1.0, 2.0]);
    assert!((tr.t[tr.len() - 1] - 3.0).abs() < EPS);
    assert!(tr.junction_jumps().iter().all(|j| j.abs() < EPS));
    let lean = Planner::new(&m, three())
        .unwrap()
        .config(PlanConfig {
            trajectory: false,
            ..Default::default()
        })
        .plan(&[0.5])
        .unwrap();
    assert!(lean.found && lean.trajectory.is_empty());
    assert_eq!(lean.stats.batches, 3);
}

#[test]
fn junction_prunes_jumps_and_counts_their_subtrees() {
    // From outside [-0.2, 0.6] the predicted start jumps back into the box.
    let m = ShiftModel::new(1).with_box(vec![-0.2], vec![0.6]);
    let plan = Planner::new(&m, three())
        .unwrap()
        .prune(Junction::new(0.05).unwrap())
        .plan(&[0.0])
        .unwrap();
    assert_eq!(plan.stats.leaves, 27, "pruned subtrees still count");
    assert!(plan.stats.pruned > 0);
    assert_eq!(
        plan.stats.prune_counts.get("junction").copied(),
        Some(plan.stats.pruned)
    );
    for &k in &plan.kept {
        for id in plan.tree.path(k) {
            let n = plan.tree.node(id);
            assert!(n.junction_gap <= 0.05);
            assert!(!matches!(n.status, NodeStatus::Pruned(_)));
        }
    }
    let pruned: Vec<_> = plan.tree.pruned().collect();
    assert_eq!(pruned.len() as u64, plan.stats.pruned);
    assert!(pruned[0].1.to_string().starts_with("junction: start of"));
    // 0 -> down (-0.5) is outside the box: its children all jump.
    let down = plan.tree.children(plan.tree.root())[1];
    assert_eq!(plan.tree.node(down).status, NodeStatus::Expanded);
    assert!(plan
        .tree
        .children(down)
        .iter()
        .all(|&c| matches!(plan.tree.node(c).status, NodeStatus::Pruned(_))));
}

#[test]
fn sequence_filter_keeps_only_smooth_sequences() {
    let m = ShiftModel::new(1).with_box(vec![0.0], vec![0.6]);
    let planner = Planner::new(&m, three())
        .unwrap()
        .prune(Sequence::new(0.1).unwrap());
    let plan = planner.plan(&[0.5]).unwrap();
    assert_eq!(plan.stats.leaves, 27);
    assert!(plan.stats.sequences_kept < 27);
    assert!(plan.stats.sequences_kept > 0);
    for tr in planner.trajectories_of(&plan.tree, &plan.kept).unwrap() {
        assert!(tr.max_step() <= 0.1 + EPS);
    }
}

#[test]
fn bfs_finds_the_shortest_plan_and_astar_matches_it_with_fewer_expansions() {
    let m = ShiftModel::new(2);
    let goal = || StateGoal::euclidean(vec![3.0, 2.0], 0.05).unwrap();
    let run = |s: Strategy| {
        Planner::new(&m, moves())
            .unwrap()
            .goal(goal())
            .strategy(s)
            .depth(6)
            .plan(&[0.0, 0.0])
            .unwrap()
    };
    let bfs = run(Strategy::Bfs);
    let astar = run(Strategy::AStar);
    assert!(bfs.found && astar.found);
    assert_eq!(bfs.skills.len(), 5);
    assert_eq!(astar.skills.len(), bfs.skills.len());
    assert!(
        astar.stats.expanded * 5 < bfs.stats.expanded,
        "astar {} vs bfs {}",
        astar.stats.expanded,
        bfs.stats.expanded
    );
    let end = astar.tree.node(astar.best.unwrap()).state.clone();
    assert!(goal().reached(&end));
    let beam = run(Strategy::Beam(3));
    assert!(beam.found);
    assert_eq!(beam.skills.len(), 5);
    assert!(beam.stats.out_of_beam > 0);
    let dfs = run(Strategy::Exhaustive);
    assert!(dfs.found);
    assert!(goal().reached(&dfs.tree.node(dfs.best.unwrap()).state));
}

#[test]
fn exhaustive_stops_at_the_first_goal_depth_first() {
    let m = ShiftModel::new(1);
    let planner = Planner::new(&m, three())
        .unwrap()
        .goal(StateGoal::euclidean(vec![1.0], 0.01).unwrap())
        .config(PlanConfig {
            depth: 3,
            batch: 3,
            ..Default::default()
        });
    let plan = planner.plan(&[0.0]).unwrap();
    // Depth first with one parent per call: up, up reaches 1.0 first.
    assert_eq!(plan.skills, ["up", "up"]);
    assert_eq!(plan.stats.expanded, 6);
    assert_eq!(plan.stats.sequences_kept, 1);
}

#[test]
fn start_at_goal_is_an_empty_plan() {
    let m = ShiftModel::new(1);
    for s in [
        Strategy::Exhaustive,
        Strategy::Bfs,
        Strategy::AStar,
        Strategy::Beam(2),
    ] {
        let plan = Planner::new(&m, three())
            .unwrap()
            .goal(StateGoal::euclidean(vec![0.0], 0.01).unwrap())
            .strategy(s)
            .plan(&[0.0])
            .unwrap();
        assert!(plan.found, "{s}");
        assert!(plan.skills.is_empty());
        assert_eq!(plan.stats.expanded, 0);
    }
}

#[test]
fn unreachable_goal_finds_nothing() {
    let m = ShiftModel::new(1);
    let plan = Planner::new(&m, three())
        .unwrap()
        .goal(StateGoal::euclidean(vec![10.0], 0.01).unwrap())
        .strategy(Strategy::Bfs)
        .plan(&[0.0])
        .unwrap();
    assert!(!plan.found);
    assert!(plan.skills.is_empty() && plan.trajectory.is_empty());
    assert_eq!(plan.stats.expanded, 39);
}

#[test]
fn predicate_goal_and_closure_pruner() {
    let m = ShiftModel::new(1);
    let no_down = |c: &Candidate<'_>| {
        Decision::prune_if(c.skill.name == "down", "no-down", || "forbidden".into())
    };
    let plan = Planner::new(&m, three())
        .unwrap()
        .prune(no_down)
        .goal(|s: &[f64]| s[0] > 1.15)
        .strategy(Strategy::Bfs)
        .plan(&[0.0])
        .unwrap();
    assert_eq!(plan.skills.len(), 3);
    assert!(!plan.skills.iter().any(|s| s == "down"));
    assert!(plan.stats.prune_counts["no-down"] > 0);
}

#[test]
fn stop_ends_the_search() {
    let m = ShiftModel::new(1);
    let seen = AtomicUsize::new(0);
    let stopper = move |_: &Candidate<'_>| {
        if seen.fetch_add(1, Ordering::Relaxed) >= 4 {
            Decision::Stop
        } else {
            Decision::Keep
        }
    };
    let plan = Planner::new(&m, three())
        .unwrap()
        .prune(stopper)
        .plan(&[0.0])
        .unwrap();
    assert!(plan.stats.stopped);
    assert_eq!(plan.stats.expanded, 5);
    assert!(!plan.found);
}

#[test]
fn composition() {
    let m = ShiftModel::new(1)
        .with_std(0.01, 1.0)
        .with_box(vec![-1.0], vec![1.0]);
    let big_std = StdLimit::new(0.02).unwrap();
    let high = Bounds::new(vec![-10.0], vec![0.8]).unwrap();
    // any_of: either removes; all_of: only both.
    let any = Planner::new(&m, three())
        .unwrap()
        .prune(any_of(vec![
            Box::new(big_std.clone()),
            Box::new(high.clone()),
        ]))
        .plan(&[0.0])
        .unwrap();
    let all = Planner::new(&m, three())
        .unwrap()
        .prune(all_of(vec![Box::new(big_std), Box::new(high)]))
        .plan(&[0.0])
        .unwrap();
    assert!(any.stats.pruned > all.stats.pruned);
    assert!(all.stats.prune_counts.keys().all(|k| k == "std&bounds"));
    assert!(!all_of(vec![]).needs_trajectory());
    assert!(any_of(vec![Box::new(Sequence::new(0.1).unwrap())]).needs_trajectory());
}

#[test]
fn bad_input_is_a_clear_error() {
    let m = ShiftModel::new(1);
    let e = Planner::new(&m, vec![skill("a", &[1.0, 2.0])]).unwrap_err();
    assert!(
        matches!(
            e,
            Error::DimensionMismatch {
                expected: 1,
                found: 2,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("skill `a`"));
    assert!(matches!(Planner::new(&m, vec![]), Err(Error::NoSkills)));
    let dup = Planner::new(&m, vec![skill("a", &[1.0]), skill("a", &[2.0])]);
    assert!(matches!(dup, Err(Error::DuplicateSkill { .. })));
    let p = Planner::new(&m, three()).unwrap();
    let e = p.plan(&[0.0, 1.0]).unwrap_err();
    assert!(e.to_string().contains("start state"), "{e}");
    let e = Planner::new(&m, three())
        .unwrap()
        .depth(0)
        .plan(&[0.0])
        .unwrap_err();
    assert!(e.to_string().contains("depth"), "{e}");
    let e = "sideways".parse::<Strategy>().unwrap_err();
    assert!(e.to_string().contains("unknown strategy `sideways`"), "{e}");
    assert!("beam:0".parse::<Strategy>().is_err());
    assert_eq!("beam:4".parse::<Strategy>().unwrap(), Strategy::Beam(4));
    let e = Planner::new(&m, three())
        .unwrap()
        .strategy(Strategy::AStar)
        .plan(&[0.0])
        .unwrap_err();
    assert!(matches!(e, Error::GoalRequired { .. }));
    let e = Planner::new(&m, three())
        .unwrap()
        .depth(20)
        .plan(&[0.0])
        .unwrap_err();
    assert!(
        matches!(
            e,
            Error::NodeBudget {
                budget: 10_000_000,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("10000000"));
    // A beam's tree stays small, so it passes the budget.
    let plan = Planner::new(&m, three())
        .unwrap()
        .depth(20)
        .strategy(Strategy::Beam(2))
        .plan(&[0.0])
        .unwrap();
    assert!(plan.found);
    assert!(parse_pruner("junction:0.1").is_ok());
    assert!(parse_pruner("sequence:x").is_err());
    assert!(parse_pruner("wobble:1").is_err());
    assert!(parse_pruner("std:-1").is_err());
    assert!(matches!(p.dim("z"), Err(Error::UnknownDimension { .. })));
    assert_eq!(p.dim("y0").unwrap(), 0);
}

#[derive(Clone, Debug)]
enum Spec {
    Junction(f64),
    Std(f64),
    Bounds(f64, f64),
    /// A closure: no skill `.0` as step number `.1`.
    Forbid(usize, usize),
}

fn spec() -> impl proptest::strategy::Strategy<Value = Spec> {
    prop_oneof![
        (0.0..0.6f64).prop_map(Spec::Junction),
        (0.01..0.6f64).prop_map(Spec::Std),
        (-2.0..0.0f64, 0.0..2.0f64).prop_map(|(a, b)| Spec::Bounds(a, b)),
        (0usize..3, 1usize..5).prop_map(|(k, d)| Spec::Forbid(k, d)),
    ]
}

fn strategy() -> impl proptest::strategy::Strategy<Value = Strategy> {
    prop_oneof![
        Just(Strategy::Exhaustive),
        Just(Strategy::Bfs),
        Just(Strategy::AStar),
        (1usize..4).prop_map(Strategy::Beam),
    ]
}

use proptest::strategy::Strategy as _;

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// A plan never contains a step that a pruner would remove, and every
    /// junction of it is within the junction threshold.
    #[test]
    fn plans_never_contain_a_pruned_step(
        specs in proptest::collection::vec(spec(), 1..4),
        goal in -1.5..1.5f64,
        tol in 0.05..0.3f64,
        start in -0.5..0.5f64,
        s in strategy(),
    ) {
        let m = ShiftModel::new(1).with_box(vec![-0.6], vec![0.6]).with_std(0.01, 0.5);
        let mut planner = Planner::new(&m, three()).unwrap().depth(4).strategy(s)
            .goal(StateGoal::euclidean(vec![goal], tol).unwrap());
        for sp in &specs {
            planner = match *sp {
                Spec::Junction(t) => planner.prune(Junction::new(t).unwrap()),
                Spec::Std(v) => planner.prune(StdLimit::new(v).unwrap()),
                Spec::Bounds(a, b) => planner.prune(Bounds::new(vec![a], vec![b]).unwrap()),
                Spec::Forbid(k, d) => planner.prune(move |c: &Candidate<'_>| {
                    Decision::prune_if(c.skill_index == k && c.depth == d, "forbid", String::new)
                }),
            };
        }
        let plan = planner.plan(&[start]).unwrap();
        let Some(best) = plan.best else { return Ok(()); };
        let mut state = start;
        for id in plan.tree.path(best).into_iter().skip(1) {
            let n = plan.tree.node(id);
            prop_assert!(!matches!(n.status, NodeStatus::Pruned(_)));
            // The fake's analytic step, checked against every pruner.
            let tp = three()[n.skill.unwrap()].tp[0];
            let begin = m.clamp(&[state])[0];
            let std = 0.01 + 0.5 * m.outside(&[state]);
            let end = begin + tp;
            for sp in &specs {
                match *sp {
                    Spec::Junction(t) => prop_assert!((begin - state).abs() <= t + EPS),
                    Spec::Std(v) => prop_assert!(std <= v + EPS),
                    Spec::Bounds(a, b) => {
                        prop_assert!(begin >= a && begin <= b && end >= a && end <= b)
                    }
                    Spec::Forbid(k, d) => prop_assert!(!(n.skill == Some(k) && n.depth == d)),
                }
            }
            prop_assert!((n.state[0] - end).abs() < EPS);
            state = end;
        }
        prop_assert!((state - goal).abs() <= tol + EPS);
        if let Some(theta) = specs.iter().find_map(|s| match s { Spec::Junction(t) => Some(*t), _ => None }) {
            prop_assert!(plan.trajectory.junction_jumps().iter().all(|j| *j <= theta + EPS));
        }
    }

    /// Every sequence the `sequence` filter keeps has no step above it.
    #[test]
    fn kept_sequences_are_smooth(theta in 0.01..0.4f64, start in -0.8..0.8f64) {
        let m = ShiftModel::new(1).with_box(vec![-0.3], vec![0.4]);
        let planner = Planner::new(&m, three()).unwrap().prune(Sequence::new(theta).unwrap());
        let plan = planner.plan(&[start]).unwrap();
        prop_assert_eq!(plan.stats.leaves, 27);
        for tr in planner.trajectories_of(&plan.tree, &plan.kept).unwrap() {
            prop_assert!(tr.max_step() <= theta + EPS);
        }
    }

    /// A* finds plans as short as breadth-first search's, and the default
    /// heuristic never overestimates the steps left.
    #[test]
    fn astar_is_optimal_and_admissible(
        gx in -3i32..4, gy in -3i32..4, half in proptest::bool::ANY,
    ) {
        let m = ShiftModel::new(2);
        let g = vec![gx as f64 + if half { 0.5 } else { 0.0 }, gy as f64];
        let goal = StateGoal::euclidean(g.clone(), 0.05).unwrap();
        let run = |s: Strategy, start: &[f64]| Planner::new(&m, moves()).unwrap()
            .goal(goal.clone()).strategy(s).depth(5).plan(start).unwrap();
        let bfs = run(Strategy::Bfs, &[0.0, 0.0]);
        let astar = run(Strategy::AStar, &[0.0, 0.0]);
        prop_assert_eq!(bfs.found, astar.found);
        if !bfs.found { return Ok(()); }
        prop_assert_eq!(astar.skills.len(), bfs.skills.len());
        prop_assert!(astar.stats.expanded <= bfs.stats.expanded);
        // The largest displacement of these skills is 1.
        let path = bfs.tree.path(bfs.best.unwrap());
        for (i, id) in path.iter().enumerate() {
            let state = &bfs.tree.node(*id).state;
            let h = StepsToGoal.estimate(state, &goal, 1.0);
            let left = (path.len() - 1 - i) as f64;
            // From an optimal path's node, the steps left are optimal too.
            prop_assert!(h <= left + EPS, "h {} > {} steps left", h, left);
        }
    }
}

#[test]
fn node_bound_is_immediate_for_any_depth() {
    use concat_planner::{PlanConfig, Strategy};
    let t = std::time::Instant::now();
    for (strategy, skills, expected) in [
        (Strategy::Exhaustive, 3, u64::MAX),
        (Strategy::Exhaustive, 1, u64::MAX),
        (Strategy::Exhaustive, 0, 1),
        (Strategy::Beam(2), 3, u64::MAX),
    ] {
        let c = PlanConfig {
            depth: usize::MAX,
            strategy,
            ..PlanConfig::default()
        };
        assert_eq!(c.node_bound(skills), expected);
        assert!(c.validate().is_err());
    }
    // Small depths keep their exact counts.
    let c = PlanConfig {
        depth: 8,
        ..PlanConfig::default()
    };
    assert_eq!(c.node_bound(3), 9841);
    let c = PlanConfig {
        depth: 5,
        strategy: Strategy::Beam(2),
        ..PlanConfig::default()
    };
    assert_eq!(c.node_bound(3), 1 + 3 + 6 + 6 + 6 + 6);
    assert!(t.elapsed().as_secs() < 1);
}

#[test]
fn the_default_junction_tolerance_comes_from_the_ranges() {
    use concat_planner::{Junction, Tolerance, DEFAULT_JUNCTION_FRACTION};
    let j = Junction::from_ranges(&[2.0, 0.0, 10.0], DEFAULT_JUNCTION_FRACTION).unwrap();
    match j.tolerance() {
        Tolerance::PerDim(v) => {
            assert!((v[0] - 0.2).abs() < 1e-12 && v[1].is_infinite() && (v[2] - 1.0).abs() < 1e-12)
        }
        other => panic!("{other:?}"),
    }
    assert!(Junction::from_ranges(&[1.0], -0.1).is_err());
    assert!(Junction::from_ranges(&[1.0], f64::NAN).is_err());
}

/// A smooth network conditioned on a state none of a skill's demos
/// started in may follow the observation instead of jumping (here: a
/// `ShiftModel` without a box never jumps), so the jump alone keeps a
/// skill applied anywhere. With where the demos started, the junction
/// chains `right` only from x near 0 and `up` only from x near 1.
#[test]
fn a_skill_is_chained_only_where_its_demos_started() {
    let m = ShiftModel::new(2);
    let skills = vec![skill("up", &[0.0, 1.0]), skill("right", &[1.0, 0.0])];
    let info = cnmp_core::ModelInfo {
        ranges: vec![1.0, 1.0],
        starts: [
            ("up".to_string(), vec![[0.95, 1.05], [-0.05, 0.05]]),
            ("right".to_string(), vec![[-0.05, 0.05], [-0.05, 0.05]]),
        ]
        .into_iter()
        .collect(),
        ..Default::default()
    };
    let metric = cnmp_core::PoseDistance::euclidean(2);
    let plan = |info: &cnmp_core::ModelInfo| {
        let (pruners, _) = concat_planner::pruners_from_specs::<&str>(&[], info, &metric).unwrap();
        let mut p = Planner::new(&m, skills.clone()).unwrap();
        for pr in pruners {
            p = p.prune(pr);
        }
        p.goal(StateGoal::euclidean(vec![1.0, 1.0], 0.01).unwrap())
            .depth(3)
            .plan(&[0.0, 0.0])
            .unwrap()
    };
    let no_record = cnmp_core::ModelInfo {
        starts: Default::default(),
        ..info.clone()
    };
    // Without the record the first plan found goes up first, from where
    // no demo of `up` started.
    assert_eq!(plan(&no_record).skills, ["up", "right"]);
    let shown = plan(&info);
    assert_eq!(shown.skills, ["right", "up"]);
    let reasons: Vec<String> = shown.tree.pruned().map(|(_, r)| r.detail.clone()).collect();
    assert!(
        reasons.contains(&"up's demos start 0.9500 away from the state in y0".to_string()),
        "{reasons:?}"
    );
    // A given `junction:THETA` carries the record too.
    let (given, _) = concat_planner::pruners_from_specs(&["junction:0.1"], &info, &metric).unwrap();
    let mut p = Planner::new(&m, skills.clone()).unwrap();
    for pr in given {
        p = p.prune(pr);
    }
    let given = p
        .goal(StateGoal::euclidean(vec![1.0, 1.0], 0.01).unwrap())
        .depth(3)
        .plan(&[0.0, 0.0])
        .unwrap();
    assert_eq!(given.skills, ["right", "up"]);
}

#[test]
#[cfg_attr(
    not(target_os = "linux"),
    ignore = "needs the memory the system says is available (Linux's MemAvailable)"
)]
fn a_tree_larger_than_the_machine_is_refused_before_any_work() {
    assert!(
        cnmp_core::available_memory().is_some(),
        "this system does not say how much memory is available (MemAvailable in /proc/meminfo)"
    );
    let m = ShiftModel::new(1);
    for (depth, strategy) in [
        (40, Strategy::Exhaustive),
        (30, Strategy::Bfs),
        (1024, Strategy::Beam(1_000_000)),
        (concat_planner::MAX_DEPTH, Strategy::Beam(usize::MAX)),
    ] {
        let config = PlanConfig {
            depth,
            strategy,
            max_nodes: u64::MAX,
            ..PlanConfig::default()
        };
        let e = Planner::new(&m, three())
            .unwrap()
            .config(config)
            .plan(&[0.0])
            .unwrap_err();
        assert!(matches!(e, Error::Memory { .. }), "{depth} {strategy}: {e}");
        assert!(e.to_string().contains("MB of memory available"), "{e}");
    }
    // A tree that fits is searched as before, whatever the budget.
    let config = PlanConfig {
        depth: 3,
        max_nodes: u64::MAX,
        ..PlanConfig::default()
    };
    assert!(Planner::new(&m, three())
        .unwrap()
        .config(config)
        .plan(&[0.0])
        .is_ok());
}

/// A 1-D model whose predicted start jumps back into [0, 1], planned from
/// 1.2 to 0 with "down" twice, its trajectory written with `junctions`.
fn closed_plan(junctions: cnmp_core::PassThroughSetting) -> concat_planner::Plan {
    let m = ShiftModel::new(1).with_box(vec![0.0], vec![1.0]);
    Planner::new(m, three())
        .unwrap()
        .goal(StateGoal::euclidean(vec![0.0], 0.05).unwrap())
        .config(PlanConfig {
            strategy: Strategy::Bfs,
            junctions,
            ..Default::default()
        })
        .plan(&[1.2])
        .unwrap()
}

#[test]
fn closed_junctions_start_every_skill_where_the_last_one_ended() {
    use cnmp_core::PassThroughSetting::{Auto, Length, Off};
    let open = closed_plan(Off);
    assert_eq!(open.skills, ["down", "down"]);
    // As searched: the first skill starts in its box, 0.2 from the start.
    assert!((open.trajectory.mean(0)[0] - 1.0).abs() < EPS);
    assert_eq!(open.trajectory_reaches_goal, Some(true));
    // A predictor without model info has no length of its own: `auto`
    // leaves the trajectory as searched.
    assert_eq!(closed_plan(Auto).trajectory, open.trajectory);

    let closed = closed_plan(Length(0.1));
    assert_eq!(closed.skills, open.skills);
    let tr = &closed.trajectory;
    assert!((tr.mean(0)[0] - 1.2).abs() < 1e-6, "{}", tr.mean(0)[0]);
    assert!(
        tr.junction_jumps().iter().all(|j| *j < 1e-6),
        "{:?}",
        tr.junction_jumps()
    );
    // A short kernel carries nothing of the 0.2 to the skill's end.
    let end = tr.mean(tr.len() - 1)[0];
    assert!(end.abs() < 1e-6, "{end}");
    assert_eq!(closed.trajectory_reaches_goal, Some(true));

    // A long kernel carries most of it (0.2 exp(-1/8) = 0.18 at the first
    // skill's end), the second skill starts there, and the trajectory ends
    // outside the goal that the search reached: the plan says so.
    let long = closed_plan(Length(2.0));
    let tr = &long.trajectory;
    assert!(long.found);
    assert!(tr.junction_jumps().iter().all(|j| *j < 1e-6));
    let end = tr.mean(tr.len() - 1)[0];
    assert!((end - 0.2 * (-0.125f64).exp()).abs() < 1e-6, "{end}");
    assert_eq!(long.trajectory_reaches_goal, Some(false));
}

#[test]
fn a_junction_length_that_is_no_length_is_refused() {
    let m = ShiftModel::new(1);
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = Planner::new(&m, three())
            .unwrap()
            .config(PlanConfig {
                junctions: cnmp_core::PassThroughSetting::Length(bad),
                ..Default::default()
            })
            .plan(&[0.5])
            .unwrap_err();
        assert!(e.to_string().contains("junctions"), "{e}");
    }
}
