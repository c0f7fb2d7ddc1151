//! The planner over a real (untrained) CNMP: stored skills and names, one
//! prediction call per frontier, states equal to single predictions.

use cnmp_core::{Batch, Cnmp, CnmpConfig, ModelInfo, Precision, Predictor, Skill};
use concat_planner::{Planner, Strategy};

fn model() -> Cnmp {
    let config = CnmpConfig {
        d_tp: 3,
        d_y: 1,
        encoder_hidden: vec![16],
        representation: 16,
        decoder_hidden: vec![16],
        ..Default::default()
    };
    let mut info = ModelInfo::unnamed(3, 1);
    info.value_names = vec!["y".into()];
    info.skills = ["line", "parabola", "sine"]
        .iter()
        .enumerate()
        .map(|(i, n)| Skill {
            name: n.to_string(),
            tp: (0..3).map(|j| if i == j { 1.0 } else { 0.0 }).collect(),
        })
        .collect();
    Cnmp::new(config, 11).unwrap().with_info(info).unwrap()
}

#[test]
fn plans_over_a_cnmp_with_one_call_per_frontier() {
    let m = model();
    let planner = Planner::for_model(&m, Precision::F64)
        .unwrap()
        .depth(3)
        .strategy(Strategy::Bfs);
    assert_eq!(planner.names(), ["y"]);
    assert_eq!(planner.skills().len(), 3);
    let plan = planner.plan(&[0.5]).unwrap();
    assert_eq!(plan.stats.expanded, 39);
    assert_eq!(plan.stats.batches, 3);
    assert_eq!(plan.stats.leaves, 27);
    // A child's state is the model's own prediction at t = 1.
    let root = plan.tree.root();
    for c in plan.tree.children(root) {
        let n = plan.tree.node(c);
        let tp = &planner.skills()[n.skill.unwrap()].tp;
        let mut b = Batch::new(3, 1);
        b.observe(0.0, tp, &[0.5]).unwrap();
        b.query(0.0, tp).unwrap();
        b.query(1.0, tp).unwrap();
        let p = m.predict(&b).unwrap();
        // Equal up to rounding: a batch of many sets may sum in another order.
        assert!((p.mean(1)[0] - n.state[0]).abs() < 1e-12);
        assert!((p.mean(0)[0] - n.start_mean[0]).abs() < 1e-12);
        assert!((p.std(1)[0] - n.end_std[0]).abs() < 1e-12);
    }
    // The stitched plan passes through the tree's states at its junctions.
    let best = plan.best.unwrap();
    let tr = &plan.trajectory;
    let path = plan.tree.path(best);
    for (i, id) in path.iter().enumerate().skip(1) {
        let row = i * 200 - 1;
        assert!((tr.mean(row)[0] - plan.tree.node(*id).state[0]).abs() < 1e-12);
    }
}
