#![allow(clippy::needless_range_loop)]
//! Every gradient of the network checked against central finite differences.

use cnmp_core::{Batch, Cnmp, CnmpConfig, Normaliser, Variant, Workspace};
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
    }
}

/// A batch of several sets with different numbers of observations and targets.
fn batch(d_tp: usize, d_y: usize, rng: &mut ChaCha8Rng) -> Batch {
    let mut b = Batch::new(d_tp, d_y);
    for (n_obs, n_tgt) in [(1, 1), (3, 2), (5, 4), (2, 0)] {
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

fn check(config: CnmpConfig, seed: u64) {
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
    let b = batch(d_tp, d_y, &mut rng);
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
            "param {i}: analytic {} vs finite difference {fd}",
            grad[i]
        );
    }
    assert!(worst < 1e-3, "worst relative error {worst}");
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
