//! Benchmarks of blending: the closest-point searches between two
//! trajectories, and a whole 200-point blend through three conditions.
//!
//! `cargo bench -p blend --bench closest`; results land in
//! `target/criterion/blend/<id>/`.

// criterion's macros generate undocumented public functions.
#![allow(missing_docs)]

use std::hint::black_box;

use blend::{closest_all_pairs, closest_same_time, phases, BlendConfig, Blender, ScheduleKind};
use cnmp_core::{Cnmp, CnmpConfig, Observation, Variant};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn trajectory(rng: &mut ChaCha8Rng, n: usize, dim: usize) -> Vec<f64> {
    (0..n * dim).map(|_| rng.random_range(-1.0..1.0)).collect()
}

fn closest(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut g = c.benchmark_group("blend");
    let (a, b) = (trajectory(&mut rng, 200, 7), trajectory(&mut rng, 200, 7));
    println!(
        "closest_all_pairs_200x7: all 40,000 pairs of two 200-point, 7-dimensional trajectories"
    );
    g.bench_function("closest_all_pairs_200x7", |bench| {
        bench.iter(|| closest_all_pairs(black_box(&a), black_box(&b), 7, None).unwrap())
    });
    g.bench_function("closest_same_time_200x7", |bench| {
        bench.iter(|| closest_same_time(black_box(&a), black_box(&b), 7, None).unwrap())
    });
    for n in [50usize, 100, 400, 1000] {
        let (a, b) = (trajectory(&mut rng, n, 7), trajectory(&mut rng, n, 7));
        g.bench_with_input(
            BenchmarkId::new("closest_all_pairs_x7", n),
            &n,
            |bench, _| {
                bench.iter(|| closest_all_pairs(black_box(&a), black_box(&b), 7, None).unwrap())
            },
        );
    }
    g.finish();
}

fn trajectory_three_conditions(c: &mut Criterion) {
    let config = CnmpConfig {
        variant: Variant::Both,
        d_tp: 3,
        d_y: 1,
        ..Default::default()
    };
    let model = Cnmp::new(config, 1).unwrap();
    let conditions = [
        Observation::new(0.0, [1.0, 0.0, 0.0], [0.99]),
        Observation::new(0.5, [0.0, 1.0, 0.0], [0.6]),
        Observation::new(1.0, [0.0, 0.0, 1.0], [0.35]),
    ];
    let blender = Blender::new(ScheduleKind::default(), BlendConfig::default()).unwrap();
    let times = phases(200).unwrap();
    let mut g = c.benchmark_group("blend");
    println!(
        "trajectory_200_three_conditions: a 200-point blend through three conditions with a \
         thesis-sized (128-wide) network: 3 trajectories for the search, 2 searches, 203 \
         single-observation sets and the baseline"
    );
    g.bench_function("trajectory_200_three_conditions", |bench| {
        bench.iter(|| {
            blender
                .blend(&model, black_box(&conditions), &times)
                .unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, closest, trajectory_three_conditions);
criterion_main!(benches);
