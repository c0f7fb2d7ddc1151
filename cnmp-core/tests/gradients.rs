#![allow(clippy::needless_range_loop)]
//! Every gradient of the network checked against central finite
//! differences, for every activation.

use cnmp_core::{Activation, Batch, BlockUpdate, Cnmp, CnmpConfig, Normaliser, Variant, Workspace};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn small(variant: Variant, d_tp: usize, d_y: usize, floor: f64) -> CnmpConfig {
    CnmpConfig {
        variant,
        d_tp,
        d_y,
        encoder_hidden: vec![7, 6],
        representation: 5,
        decoder_hidden: vec![6, 4],
        std_floor: floor,
        activation: Activation::Relu,
        phase_scale: None,
    }
}

/// A batch of sets of `(observations, targets)`.
fn batch_of(d_tp: usize, d_y: usize, rng: &mut ChaCha8Rng, sets: &[(usize, usize)]) -> Batch {
    let mut b = Batch::new(d_tp, d_y);
    for &(n_obs, n_tgt) in sets {
        b.begin_set();
        let tp: Vec<f64> = (0..d_tp).map(|_| rng.random_range(-1.0..1.0)).collect();
        for _ in 0..n_obs {
            let y: Vec<f64> = (0..d_y).map(|_| rng.random_range(-2.0..2.0)).collect();
            b.observe(rng.random(), &tp, &y).unwrap();
        }
        for _ in 0..n_tgt {
            let y: Vec<f64> = (0..d_y).map(|_| rng.random_range(-2.0..2.0)).collect();
            b.target(rng.random(), &tp, &y).unwrap();
        }
    }
    b
}

/// Checks on a batch of several sets with different numbers of observations
/// and targets: 11 observations and 7 targets, so that the encoder runs
/// through the general product and the decoder through the few-row kernels.
fn check(config: CnmpConfig, seed: u64) {
    check_on(config, seed, &[(1, 1), (3, 2), (5, 4), (2, 0)]);
}

/// [`check_one`] with every activation.
fn check_on(config: CnmpConfig, seed: u64, sets: &[(usize, usize)]) {
    for activation in Activation::ALL {
        check_one(
            CnmpConfig {
                activation,
                ..config.clone()
            },
            seed,
            sets,
        );
    }
}

fn check_one(config: CnmpConfig, seed: u64, sets: &[(usize, usize)]) {
    let activation = config.activation;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (d_tp, d_y) = (config.d_tp, config.d_y);
    let norm = Normaliser {
        shift: (0..d_y).map(|i| 0.3 * i as f64).collect(),
        scale: vec![1.7; d_y],
    };
    let mut model = Cnmp::new(config, seed)
        .unwrap()
        .with_normaliser(norm)
        .unwrap();
    let b = batch_of(d_tp, d_y, &mut rng, sets);
    let mut ws = Workspace::default();
    // Poisoned: every entry must be written by loss_grad.
    let mut grad = vec![f64::NAN; model.n_params()];
    let loss = model.loss_grad(&b, &mut ws, &mut grad).unwrap();
    assert!((loss - model.loss(&b, &mut ws).unwrap()).abs() < 1e-12);
    let h = 1e-5;
    let mut worst = 0.0f64;
    for i in 0..model.n_params() {
        let orig = model.params()[i];
        model.params_mut()[i] = orig + h;
        let lp = model.loss(&b, &mut ws).unwrap();
        model.params_mut()[i] = orig - h;
        let lm = model.loss(&b, &mut ws).unwrap();
        model.params_mut()[i] = orig;
        let fd = (lp - lm) / (2.0 * h);
        let err = (fd - grad[i]).abs() / (1e-6 + fd.abs().max(grad[i].abs()));
        if (fd - grad[i]).abs() > 1e-7 {
            worst = worst.max(err);
        }
        assert!(
            (fd - grad[i]).abs() <= 1e-6 * (1.0 + fd.abs()),
            "{activation}, param {i}: analytic {} vs finite difference {fd}",
            grad[i]
        );
    }
    assert!(worst < 1e-3, "{activation}: worst relative error {worst}");
}

#[test]
fn gradients_both() {
    check(small(Variant::Both, 2, 3, 0.0), 1);
}

#[test]
fn gradients_condition_only() {
    check(small(Variant::ConditionOnly, 3, 2, 0.0), 2);
}

#[test]
fn gradients_query_only() {
    check(small(Variant::QueryOnly, 1, 1, 0.0), 3);
}

#[test]
fn gradients_with_std_floor_and_no_task_parameters() {
    check(small(Variant::Both, 0, 2, 0.05), 4);
}

#[test]
fn gradients_with_shallow_networks() {
    let c = CnmpConfig {
        encoder_hidden: vec![],
        decoder_hidden: vec![],
        representation: 4,
        ..small(Variant::Both, 1, 2, 0.0)
    };
    check(c, 5);
}

#[test]
fn gradients_on_few_rows() {
    // Every product through the few-row kernels (at most 8 rows).
    check_on(small(Variant::Both, 2, 3, 0.0), 6, &[(1, 1), (4, 3)]);
    check_on(small(Variant::QueryOnly, 1, 2, 0.0), 7, &[(8, 8)]);
}

#[test]
fn gradients_on_many_rows() {
    // Every product but the per-set one through faer's general product.
    check_on(small(Variant::Both, 2, 3, 0.0), 8, &[(6, 10), (5, 4)]);
    // Every product through faer's (9 sets).
    let sets: Vec<(usize, usize)> = (0..9).map(|i| (1 + i % 3, 1 + i % 2)).collect();
    check_on(small(Variant::ConditionOnly, 2, 1, 0.0), 9, &sets);
}

/// Plain gradient descent, block by block.
struct Sgd(f64);

impl BlockUpdate for Sgd {
    fn update(&mut self, _offset: usize, params: &mut [f64], grad: &[f64]) {
        for (p, g) in params.iter_mut().zip(grad) {
            *p -= self.0 * g;
        }
    }
}

impl BlockUpdate<f32> for Sgd {
    fn update(&mut self, _offset: usize, params: &mut [f32], grad: &[f32]) {
        for (p, g) in params.iter_mut().zip(grad) {
            *p -= self.0 as f32 * g;
        }
    }
}

/// Counts how often each parameter is handed over.
struct Count(Vec<u32>);

impl BlockUpdate for Count {
    fn update(&mut self, offset: usize, params: &mut [f64], _grad: &[f64]) {
        for c in &mut self.0[offset..offset + params.len()] {
            *c += 1;
        }
    }
}

#[test]
fn a_fused_step_is_the_gradient_then_the_update() {
    for (seed, sets) in [
        (10u64, vec![(1, 1)]),
        (11, vec![(5, 1)]),
        (12, vec![(1, 1), (3, 2), (5, 4), (2, 0)]),
        (13, vec![(6, 10), (5, 4)]),
    ] {
        for activation in Activation::ALL {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let config = CnmpConfig {
                activation,
                ..small(Variant::Both, 1, 2, 0.0)
            };
            let model = Cnmp::new(config, seed).unwrap();
            let b = batch_of(1, 2, &mut rng, &sets);
            let mut ws = Workspace::default();
            let mut grad = vec![0.0; model.n_params()];
            let loss = model.loss_grad(&b, &mut ws, &mut grad).unwrap();
            let mut want = model.clone();
            for (p, g) in want.params_mut().iter_mut().zip(&grad) {
                *p -= 0.01 * g;
            }
            let mut fused = model.clone();
            let fused_loss = fused.train_step(&b, &mut ws, &mut Sgd(0.01)).unwrap();
            assert_eq!(loss, fused_loss);
            assert_eq!(fused.params(), want.params(), "sets {sets:?}");
            // Every parameter exactly once per step.
            let mut count = Count(vec![0; model.n_params()]);
            model.clone().train_step(&b, &mut ws, &mut count).unwrap();
            assert!(count.0.iter().all(|&c| c == 1), "sets {sets:?}");
            // The same step in single precision, within its rounding.
            let mut single = model.cast::<f32>();
            let l32 = single
                .train_step(&b, &mut Workspace::default(), &mut Sgd(0.01))
                .unwrap();
            assert!(
                (l32 - loss).abs() < 1e-5 * (1.0 + loss.abs()),
                "{l32} vs {loss}"
            );
            let trained = single.cast::<f64>();
            for (a, b) in trained.params().iter().zip(want.params()) {
                assert!((a - b).abs() < 1e-5, "{activation}: {a} vs {b}");
            }
        }
    }
}
