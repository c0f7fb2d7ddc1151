//! Evaluation predicts in chunks: a demo longer than a chunk scores as it
//! would in one batch.

use cnmp_core::{Batch, Cnmp, CnmpConfig, Predictor};
use cnmp_train::{demo_metrics, Demo, EVAL_CHUNK};

#[test]
fn a_demo_longer_than_a_chunk_scores_as_in_one_batch() {
    let n = 2 * EVAL_CHUNK + 123;
    let phase: Vec<f64> = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
    let values: Vec<f64> = phase.iter().map(|t| (5.0 * t).sin()).collect();
    let short = Demo {
        name: "short".into(),
        phase: vec![0.0, 0.5, 1.0],
        values: vec![0.0, 1.0, 0.0],
        tp: vec![1.0],
        skill: None,
        validation: false,
    };
    let long = Demo {
        name: "long".into(),
        phase,
        values,
        tp: vec![2.0],
        skill: None,
        validation: false,
    };
    let model = Cnmp::new(
        CnmpConfig {
            encoder_hidden: vec![4],
            representation: 4,
            decoder_hidden: vec![4],
            ..Default::default()
        },
        1,
    )
    .unwrap();
    let got = demo_metrics(&model, [&short, &long, &short]).unwrap();
    for (k, d) in [&short, &long, &short].into_iter().enumerate() {
        let mut b = Batch::new(1, 1);
        b.begin_set();
        b.observe(d.phase[0], &d.tp, d.row(0)).unwrap();
        for &t in &d.phase {
            b.query(t, &d.tp).unwrap();
        }
        let p = model.predict(&b).unwrap();
        let sq: f64 = (0..d.len())
            .map(|i| (p.mean(i)[0] - d.row(i)[0]).powi(2))
            .sum();
        let mse = sq / d.len() as f64;
        assert!(
            (got[k].mse - mse).abs() <= 1e-12 * mse.max(1e-300),
            "demo {k}: {} vs {mse}",
            got[k].mse
        );
    }
}
