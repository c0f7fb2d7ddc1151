//! How far Adam's refined-estimate update (the AVX-512 path of
//! `cnmp_train::Adam`) moves training from the plain update PyTorch
//! computes, and how far any change of rounding moves it: trains `updown`
//! three times from the same seed and batches, with
//! - the library's Adam (on a core with AVX-512: square root and division
//!   from refined 14-bit estimates, within 4 ulp of the plain update),
//! - the plain update `p -= step * m / (sqrt(v) * c + eps)`,
//! - the plain update rounded differently, `p -= step * (m / (...))`,
//!
//! and prints the largest relative difference of the parameters from the
//! plain run after 1, 10, 100, ... steps, then the updown table of each.
//!
//! `cargo run --release -p cnmp-bench --example adam_rounding [STEPS]`

use cnmp_core::{BlockUpdate, Cnmp, Workspace};
use cnmp_train::{evaluate, Adam, AdamConfig, Dataset, Sampler, TrainConfig};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Adam as PyTorch writes it, with its own moments; `reassociate` divides
/// before multiplying by the step.
struct Plain {
    m: Vec<f64>,
    v: Vec<f64>,
    t: i32,
    reassociate: bool,
    step: f64,
    c: f64,
}

impl Plain {
    fn new(n: usize, reassociate: bool) -> Self {
        Plain {
            m: vec![0.0; n],
            v: vec![0.0; n],
            t: 0,
            reassociate,
            step: 0.0,
            c: 0.0,
        }
    }

    fn begin(&mut self, lr: f64) -> &mut Self {
        self.t += 1;
        self.step = lr / (1.0 - 0.9f64.powi(self.t));
        self.c = 1.0 / (1.0 - 0.999f64.powi(self.t)).sqrt();
        self
    }
}

impl BlockUpdate for Plain {
    fn update(&mut self, offset: usize, p: &mut [f64], g: &[f64]) {
        for (i, (p, &g)) in p.iter_mut().zip(g).enumerate() {
            let (m, v) = (&mut self.m[offset + i], &mut self.v[offset + i]);
            *m = 0.9 * *m + 0.1 * g;
            *v = 0.999 * *v + 0.001 * g * g;
            let d = v.sqrt() * self.c + 1e-8;
            *p -= if self.reassociate {
                self.step * (*m / d)
            } else {
                self.step * *m / d
            };
        }
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let steps: u64 = std::env::args().nth(1).map_or(Ok(20_000), |s| s.parse())?;
    let data = Dataset::builtin("updown")?;
    let config = TrainConfig::default();
    let model = Cnmp::new(
        cnmp_core::CnmpConfig {
            d_tp: data.d_tp(),
            d_y: data.d_y(),
            ..config.net.clone()
        },
        config.seed,
    )?
    .with_info(data.model_info())?
    .with_normaliser(data.fit_normaliser())?;
    let n = model.n_params();
    let (mut lib, mut plain, mut other) = (model.clone(), model.clone(), model);
    let mut adam = Adam::new(AdamConfig::default(), n);
    let (mut p_plain, mut p_other) = (Plain::new(n, false), Plain::new(n, true));
    let mut sampler = Sampler::new(&data, config.batch_size, config.obs_max, config.targets)
        .with_augment(config.augment);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut batch = cnmp_core::Batch::new(data.d_tp(), data.d_y());
    let mut ws = Workspace::default();
    let lr = 1e-3;
    let rel = |a: &Cnmp, b: &Cnmp| {
        a.params()
            .iter()
            .zip(b.params())
            .map(|(x, y)| (x - y).abs() / y.abs().max(1e-3))
            .fold(0.0f64, f64::max)
    };
    println!(
        "step  library-vs-plain  reassociated-vs-plain (largest relative parameter difference)"
    );
    let mut report_at = 1;
    for step in 1..=steps {
        sampler.sample(&mut rng, &mut batch)?;
        lib.train_step(&batch, &mut ws, &mut adam.begin_step(lr))?;
        plain.train_step(&batch, &mut ws, p_plain.begin(lr))?;
        other.train_step(&batch, &mut ws, p_other.begin(lr))?;
        if step == report_at || step == steps {
            println!(
                "{step:>6}  {:.3e}  {:.3e}",
                rel(&lib, &plain),
                rel(&other, &plain)
            );
            report_at *= 10;
        }
    }
    println!("updown table (MSE per group and task parameter):");
    for (name, m) in [
        ("library", &lib),
        ("plain", &plain),
        ("reassociated", &other),
    ] {
        let r = evaluate(m, &data)?;
        let cells: Vec<String> = r
            .demonstrated
            .iter()
            .chain(&r.interpolated)
            .map(|g| format!("{:.4e}", g.metrics.mse))
            .collect();
        println!("{name:>13}: {}", cells.join("  "));
    }
    Ok(())
}
