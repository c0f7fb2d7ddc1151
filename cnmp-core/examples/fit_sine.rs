//! Fits a CNMP to two sine demonstrations with plain gradient descent on the
//! core's gradient API, then predicts from one observation.
//!
//! `cargo run -p cnmp-core --example fit_sine`

use cnmp_core::{Batch, Cnmp, CnmpConfig, Observation, Predictor, Query, Workspace};
use rand::{Rng, SeedableRng};

fn main() -> cnmp_core::Result<()> {
    let config = CnmpConfig {
        d_tp: 1,
        d_y: 1,
        encoder_hidden: vec![32],
        representation: 32,
        decoder_hidden: vec![32],
        ..Default::default()
    };
    let mut model = Cnmp::new(config, 0)?;
    let demo = |tp: f64, t: f64| (std::f64::consts::TAU * t).sin() * tp;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let mut ws = Workspace::default();
    let mut grad = vec![0.0; model.n_params()];
    for step in 0..3000 {
        let mut batch = Batch::new(1, 1);
        for _ in 0..8 {
            let tp: f64 = if rng.random() { 1.0 } else { 0.5 };
            batch.begin_set();
            let t0: f64 = rng.random();
            batch.observe(t0, &[tp], &[demo(tp, t0)])?;
            for _ in 0..4 {
                let t: f64 = rng.random();
                batch.target(t, &[tp], &[demo(tp, t)])?;
            }
        }
        let loss = model.loss_grad(&batch, &mut ws, &mut grad)?;
        for (p, g) in model.params_mut().iter_mut().zip(&grad) {
            *p -= 0.01 * g;
        }
        if step % 1000 == 0 {
            println!("step {step}: loss {loss:.4}");
        }
    }
    let obs = [Observation::new(0.25, [1.0], [1.0])];
    let queries: Vec<Query> = (0..5).map(|i| Query::new(i as f64 / 4.0, [1.0])).collect();
    let pred = model.predict_one(&obs, &queries)?;
    for (i, q) in queries.iter().enumerate() {
        println!(
            "t={:.2} mean={:+.3} std={:.3} true={:+.3}",
            q.t,
            pred.mean(i)[0],
            pred.std(i)[0],
            demo(1.0, q.t)
        );
    }
    Ok(())
}
