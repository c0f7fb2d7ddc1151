//! Research tool for the LASA benchmark: trains one model per fold with the
//! given settings and writes its pass-through predictions of every protocol
//! (one JSON line per fold), so that ensembles and settings can be compared
//! offline on the same trained models.
//!
//! `cargo run --release -p cnmp-bench --example lasa_explore -- DATA FOLDS STEPS SEED OUT [KEY=VALUE...]`
//! with KEY one of width, precision, obs_noise, augment, lr, batch, targets, obs_max.

use std::io::Write;
use std::path::Path;
use std::sync::Mutex;

use cnmp_bench::lasa::{self, PHASES};
use cnmp_bench::FoldConfig;
use cnmp_core::{PassThrough, PassThroughSetting};
use cnmp_train::{Augment, TrainConfig};
use serde_json::json;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().collect();
    let shapes = lasa::load_shapes(Path::new(&a[1]))?;
    let folds: Vec<usize> = a[2]
        .split(',')
        .map(|s| s.parse())
        .collect::<Result<_, _>>()?;
    let mut cfg = TrainConfig {
        steps: a[3].parse()?,
        seed: a[4].parse()?,
        ..TrainConfig::default()
    };
    cfg.validate_every = cfg.steps + 1;
    let mut jobs = 2;
    for kv in &a[6..] {
        let (k, v) = kv.split_once('=').ok_or("KEY=VALUE")?;
        match k {
            "width" => {
                let w: usize = v.parse()?;
                cfg.net.encoder_hidden = vec![w; cfg.net.encoder_hidden.len()];
                cfg.net.decoder_hidden = vec![w; cfg.net.decoder_hidden.len()];
                cfg.net.representation = w;
            }
            "precision" => cfg.precision = v.parse()?,
            "obs_noise" => cfg.obs_noise = v.parse()?,
            "augment" => cfg.augment = v.parse::<Augment>()?,
            "lr" => cfg.adam.lr = v.parse()?,
            "batch" => cfg.batch_size = v.parse()?,
            "targets" => cfg.targets = v.parse()?,
            "obs_max" => cfg.obs_max = v.parse()?,
            "start_obs" => cfg.start_obs = v.parse()?,
            "jobs" => jobs = v.parse()?,
            _ => return Err(format!("unknown key {k}").into()),
        }
    }
    let out = Mutex::new(std::fs::File::create(&a[5])?);
    let work: Vec<(usize, usize)> = (0..shapes.len())
        .flat_map(|s| folds.iter().map(move |&f| (s, f)))
        .collect();
    let next = std::sync::atomic::AtomicUsize::new(0);
    std::thread::scope(|sc| {
        for _ in 0..jobs {
            sc.spawn(|| loop {
                let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some(&(s, f)) = work.get(k) else { break };
                let shape = &shapes[s];
                let held = shape.data.demos[f].resample(PHASES);
                // The step count alone bounds each fold.
                let config = lasa::BenchConfig {
                    train: cfg.clone(),
                    pass_through: PassThroughSetting::Off,
                    folds: FoldConfig {
                        time_budget_per_fold: None,
                        ..FoldConfig::default()
                    },
                };
                let (fold, model) = lasa::run_fold(shape, f, &config).expect("train");
                let pt = PassThrough::new(&model, lasa::DEFAULT_PASS_THROUGH).expect("pt");
                let scored = lasa::score(&pt, &held).expect("score");
                let line = json!({
                    "shape": shape.name,
                    "fold": f,
                    "steps": fold.steps,
                    "seconds": fold.seconds,
                    "mean": scored.iter().map(|(c, _)| &c.mean).collect::<Vec<_>>(),
                    "std": scored.iter().map(|(c, _)| &c.std).collect::<Vec<_>>(),
                    "rmse": scored.iter().map(|(_, s)| s.rmse).collect::<Vec<_>>(),
                })
                .to_string()
                    + "\n";
                out.lock().unwrap().write_all(line.as_bytes()).unwrap();
            });
        }
    });
    Ok(())
}
