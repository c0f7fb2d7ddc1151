//! Times the parts of one thesis training step.
use cnmp_core::{Batch, Cnmp, CnmpConfig, Workspace};
use cnmp_train::{Adam, AdamConfig, Dataset, Sampler};
use rand::SeedableRng;
use std::time::Instant;
fn main() {
    let ds = Dataset::builtin("updown").unwrap();
    let model = Cnmp::new(CnmpConfig::default(), 0).unwrap();
    let mut m = model.clone();
    let mut sampler = Sampler::new(&ds, 1, 5, 1);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let mut batch = Batch::new(1, 1);
    let mut ws = Workspace::default();
    let mut grad = vec![0.0; m.n_params()];
    let mut adam = Adam::new(AdamConfig::default(), m.n_params());
    let n = 3000;
    let t0 = Instant::now();
    for _ in 0..n {
        sampler.sample(&mut rng, &mut batch).unwrap();
    }
    let ts = t0.elapsed().as_secs_f64() / n as f64 * 1e6;
    let t0 = Instant::now();
    for _ in 0..n {
        m.loss_grad(&batch, &mut ws, &mut grad).unwrap();
    }
    let tg = t0.elapsed().as_secs_f64() / n as f64 * 1e6;
    let t0 = Instant::now();
    for _ in 0..n {
        adam.step(m.params_mut(), &grad, 1e-4);
    }
    let ta = t0.elapsed().as_secs_f64() / n as f64 * 1e6;
    println!(
        "sample {ts:.1} us, loss_grad {tg:.1} us, adam {ta:.1} us, params {}",
        m.n_params()
    );
}
