//! Expanding a search tree with a thesis-size CNMP (128-wide layers, one
//! value, one-hot task parameters), one batched prediction per frontier.
//!
//! `planner/exhaustive_{n_a}x{d}`: exhaustive expansion of `n_a` skills to
//! depth `d` with a junction pruner that keeps everything, so every one of
//! the `n_a + n_a^2 + ... + n_a^d` children is predicted (3x8: 9,840); the
//! plan's stitched 200-point trajectory is left out (it is one more call of
//! `d x 200` queries, which would hide the growth at small sizes).
//! `planner/astar_three_skills`: A* to a state three skills away, the plan's
//! trajectory included.
//! Per-expansion cost = time / expansions (printed before each group).

// criterion's macros define undocumented functions.
#![allow(missing_docs)]

use cnmp_core::{Cnmp, CnmpConfig, ModelInfo, Precision, Predictor, Skill};
use concat_planner::{Junction, PlanConfig, Planner, StateGoal, Strategy};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use std::hint::black_box;
use std::time::Duration;

fn model(n_a: usize) -> Cnmp {
    let config = CnmpConfig {
        d_tp: n_a,
        d_y: 1,
        ..Default::default()
    };
    let mut info = ModelInfo::unnamed(n_a, 1);
    info.skills = (0..n_a)
        .map(|i| Skill {
            name: format!("s{i}"),
            tp: (0..n_a).map(|j| f64::from(u8::from(i == j))).collect(),
        })
        .collect();
    Cnmp::new(config, 3).unwrap().with_info(info).unwrap()
}

/// Exhaustive expansion of `n_a` skills to depth `d`, junction pruning that
/// keeps everything.
fn exhaustive_planner<P: Predictor>(planner: Planner<P>, d: usize) -> Planner<P> {
    planner
        .prune(Junction::new(1e9).unwrap())
        .config(PlanConfig {
            depth: d,
            trajectory: false,
            ..PlanConfig::default()
        })
}

fn exhaustive(c: &mut Criterion) {
    let mut g = c.benchmark_group("planner");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2));
    for n_a in [2usize, 3, 4] {
        let m = model(n_a);
        for d in 2..=8usize {
            // Single precision, as `cnmp plan` runs by default.
            let planner = exhaustive_planner(Planner::for_model(&m, Precision::F32).unwrap(), d);
            let expansions: usize = (1..=d as u32).map(|k| n_a.pow(k)).sum();
            eprintln!("planner/exhaustive_{n_a}x{d}: {expansions} expansions per iteration");
            g.bench_function(
                BenchmarkId::from_parameter(format!("exhaustive_{n_a}x{d}")),
                |b| b.iter(|| black_box(planner.plan(black_box(&[0.5])).unwrap().stats.expanded)),
            );
        }
    }
    // The same search in double precision (`cnmp plan --precision f64`).
    let m = model(3);
    let planner = exhaustive_planner(Planner::for_model(&m, Precision::F64).unwrap(), 8);
    g.bench_function("exhaustive_3x8_f64", |b| {
        b.iter(|| black_box(planner.plan(black_box(&[0.5])).unwrap().stats.expanded))
    });
    g.finish();
}

fn astar(c: &mut Criterion) {
    let m = model(3);
    let base = Planner::for_model(&m, Precision::F64).unwrap();
    let end = base.stitch(&[0.5], &[0, 1, 2]).unwrap();
    let goal = end.mean(end.len() - 1).to_vec();
    let planner = Planner::for_model(&m, Precision::F64)
        .unwrap()
        .goal(StateGoal::euclidean(goal, 1e-6).unwrap())
        .strategy(Strategy::AStar)
        .depth(3);
    let plan = planner.plan(&[0.5]).unwrap();
    eprintln!(
        "planner/astar_three_skills: {} expansions, plan {:?}",
        plan.stats.expanded, plan.skills
    );
    let mut g = c.benchmark_group("planner");
    g.sample_size(20).measurement_time(Duration::from_secs(2));
    g.bench_function("astar_three_skills", |b| {
        b.iter(|| black_box(planner.plan(black_box(&[0.5])).unwrap().stats.expanded))
    });
    g.finish();
}

criterion_group!(benches, exhaustive, astar);
criterion_main!(benches);
