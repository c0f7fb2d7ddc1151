//! Training steps and predictions of the CNMP core.
#![allow(missing_docs)] // criterion_group! generates undocumented items

use cnmp_benches::{updown_model, MEASUREMENT, WARM_UP};
use cnmp_core::{Activation, Batch, Cnmp, CnmpConfig, Prediction, Scalar, Workspace};
use cnmp_train::{Adam, AdamConfig, AdamFloat, Dataset, Sampler};
use criterion::measurement::WallTime;
use criterion::{
    criterion_group, criterion_main, BenchmarkGroup, BenchmarkId, Criterion, Throughput,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// 256 pre-drawn batches of `batch_size` tasks (up to 5 observations,
/// `targets` targets each), as the reference pre-draws its samples.
fn batches(data: &Dataset, batch_size: usize, targets: usize) -> Vec<Batch> {
    let mut sampler = Sampler::new(data, batch_size, 5, targets);
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    (0..256)
        .map(|_| {
            let mut b = Batch::new(data.d_tp(), data.d_y());
            sampler.sample(&mut rng, &mut b).expect("sample");
            b
        })
        .collect()
}

/// The trainer's step (gradient and update in one pass) of `model` in
/// precision `T` over `batches` in turn, as benchmark `id` of `g`.
fn bench_step<T: Scalar + AdamFloat>(
    g: &mut BenchmarkGroup<'_, WallTime>,
    id: BenchmarkId,
    mut model: Cnmp<T>,
    batches: &[Batch],
) {
    let mut ws = Workspace::<T>::default();
    let mut adam = Adam::<T>::new(AdamConfig::default(), model.n_params());
    let mut i = 0;
    g.bench_function(id, |b| {
        b.iter(|| {
            let batch = &batches[i % batches.len()];
            i += 1;
            model
                .train_step(batch, &mut ws, &mut adam.begin_step(1e-4))
                .expect("step")
        })
    });
}

/// One thesis step: 1 task, up to 5 observations, 1 target, forward +
/// backward + Adam; plus batched steps of the toolkit's defaults, and the
/// same steps in single precision (`--precision f32`).
fn train_step(c: &mut Criterion) {
    let (model, data) = updown_model();
    let mut g = c.benchmark_group("train_step");
    g.measurement_time(MEASUREMENT).warm_up_time(WARM_UP);
    for (id, batch_size, targets) in [
        ("thesis", 1, 1),
        ("batch4_targets16", 4, 16),
        ("batch16_targets16", 16, 16),
    ] {
        let batches = batches(&data, batch_size, targets);
        bench_step(
            &mut g,
            BenchmarkId::from_parameter(id),
            model.clone(),
            &batches,
        );
        if batch_size != 16 {
            let id = BenchmarkId::from_parameter(format!("{id}_f32"));
            bench_step(&mut g, id, model.cast::<f32>(), &batches);
        }
    }
    g.finish();
}

/// The toolkit's default step (4 tasks, 16 targets) for every hidden
/// activation, f64 and f32, with the same pre-drawn batches: the smooth
/// ones cost an exponential per unit where ReLU is fused into the product.
fn train_step_activation(c: &mut Criterion) {
    let (relu, data) = updown_model();
    let mut g = c.benchmark_group("train_step_activation");
    g.measurement_time(MEASUREMENT).warm_up_time(WARM_UP);
    let batches = batches(&data, 4, 16);
    for act in Activation::ALL {
        let config = CnmpConfig {
            activation: act,
            ..relu.config().clone()
        };
        let model = Cnmp::new(config, 0).expect("valid config");
        let f32 = model.cast::<f32>();
        bench_step(&mut g, BenchmarkId::new("f64", act.name()), model, &batches);
        bench_step(&mut g, BenchmarkId::new("f32", act.name()), f32, &batches);
    }
    g.finish();
}

/// A 200-point trajectory from one observation, and many condition sets of
/// two queries each (the planner's call).
fn predict(c: &mut Criterion) {
    let (model, data) = updown_model();
    let demo = &data.demos[0];
    let mut g = c.benchmark_group("predict");
    g.measurement_time(MEASUREMENT).warm_up_time(WARM_UP);
    let mut batch = Batch::new(1, 1);
    batch.begin_set();
    batch
        .observe(demo.phase[0], &demo.tp, demo.row(0))
        .expect("observe");
    for &t in &demo.phase {
        batch.query(t, &demo.tp).expect("query");
    }
    let mut ws = Workspace::default();
    let mut out = Prediction::default();
    g.bench_function("trajectory_200", |b| {
        b.iter(|| {
            model
                .predict_with(&batch, &mut ws, &mut out)
                .expect("predict")
        })
    });
    for sets in [16usize, 256, 4096] {
        let mut batch = Batch::new(1, 1);
        for s in 0..sets {
            batch.begin_set();
            let y = (s as f64 / sets as f64) - 0.5;
            batch
                .observe(0.0, &[1.0 + (s % 2) as f64], &[y])
                .expect("observe");
            batch.query(0.0, &[1.0 + (s % 2) as f64]).expect("query");
            batch.query(1.0, &[1.0 + (s % 2) as f64]).expect("query");
        }
        g.throughput(Throughput::Elements(sets as u64));
        g.bench_with_input(
            BenchmarkId::new("sets_2_queries", sets),
            &batch,
            |b, batch| {
                b.iter(|| {
                    model
                        .predict_with(batch, &mut ws, &mut out)
                        .expect("predict")
                })
            },
        );
    }
    g.finish();
}

/// The optimiser alone: one Adam update of the default network's 67,074
/// parameters (the floor under any training step), in both precisions.
fn adam_step(c: &mut Criterion) {
    let (mut model, _) = updown_model();
    let mut g = c.benchmark_group("adam");
    g.measurement_time(MEASUREMENT).warm_up_time(WARM_UP);
    let n = model.n_params();
    let grad: Vec<f64> = (0..n).map(|i| ((i % 17) as f64 - 8.0) * 1e-3).collect();
    let mut adam = Adam::new(AdamConfig::default(), n);
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function("step_default_net", |b| {
        b.iter(|| adam.step(model.params_mut(), &grad, 1e-4))
    });
    // The same update on 4,096 parameters (all in the L1 and L2 caches):
    // the cost per parameter without the memory traffic.
    let small = 4096;
    let mut adam = Adam::new(AdamConfig::default(), small);
    let mut params = vec![0.1; small];
    g.throughput(Throughput::Elements(small as u64));
    g.bench_function("step_4096_cached", |b| {
        b.iter(|| adam.step(&mut params, &grad[..small], 1e-4))
    });
    // Both again in single precision (`--precision f32`).
    let grad32: Vec<f32> = grad.iter().map(|&x| x as f32).collect();
    let mut params32 = model.cast::<f32>().params().to_vec();
    let mut adam = Adam::<f32>::new(AdamConfig::default(), n);
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function("step_default_net_f32", |b| {
        b.iter(|| adam.step(&mut params32, &grad32, 1e-4))
    });
    let mut adam = Adam::<f32>::new(AdamConfig::default(), small);
    let mut params32 = vec![0.1f32; small];
    g.throughput(Throughput::Elements(small as u64));
    g.bench_function("step_4096_cached_f32", |b| {
        b.iter(|| adam.step(&mut params32, &grad32[..small], 1e-4))
    });
    g.finish();
}

criterion_group!(
    benches,
    train_step,
    train_step_activation,
    predict,
    adam_step
);
criterion_main!(benches);
