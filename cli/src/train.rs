//! `cnmp train`: fit a model to a built-in set or a folder of demos.

use std::path::{Path, PathBuf};

use cnmp_train::{Augment, Dataset, LrSchedule, Progress, TrainConfig};
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;

use crate::error::{CliError, CliResult};

/// Where the training data comes from.
#[derive(clap::Args, Debug, Clone)]
#[group(required = true, multiple = false)]
pub(crate) struct DataArgs {
    /// A built-in dataset: updown, three-skills, two-arms.
    #[arg(long)]
    pub(crate) dataset: Option<String>,
    /// A folder of CSV demos (one per file), optionally with a dataset.toml.
    #[arg(long)]
    pub(crate) data: Option<PathBuf>,
}

/// Manifest and data source together.
#[derive(clap::Args, Debug, Clone)]
pub(crate) struct DataSource {
    #[command(flatten)]
    pub(crate) source: DataArgs,
    /// A manifest to use instead of DIR/dataset.toml (with --data).
    #[arg(long, requires = "data")]
    pub(crate) manifest: Option<PathBuf>,
}

impl DataSource {
    pub(crate) fn load(&self) -> CliResult<Dataset> {
        match (&self.source.dataset, &self.source.data) {
            (Some(name), _) => Ok(Dataset::builtin(name)?),
            (None, Some(dir)) => Ok(Dataset::from_dir(dir, self.manifest.as_deref())?),
            (None, None) => Err(CliError::input("give --dataset NAME or --data DIR")),
        }
    }
}

/// The training settings, shared by `cnmp train` and `cnmp bench`.
#[derive(clap::Args, Debug, Clone)]
pub(crate) struct TrainFlags {
    /// Task-parameter placement: both, condition-only or query-only.
    #[arg(long, default_value = "both")]
    pub(crate) variant: String,
    /// Largest number of optimisation steps.
    #[arg(long)]
    steps: Option<u64>,
    /// Width of every hidden layer and of the representation (default 128).
    #[arg(long)]
    width: Option<usize>,
    /// Seed of initialisation and sampling.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Use the thesis's training settings (1 task, 1 target, constant lr 1e-4, no normalisation, no augmentation).
    #[arg(long)]
    thesis: bool,
    /// Tasks per step.
    #[arg(long)]
    batch: Option<usize>,
    /// Target points per task.
    #[arg(long)]
    targets: Option<usize>,
    /// Largest number of observations per task.
    #[arg(long)]
    obs_max: Option<usize>,
    /// Base learning rate.
    #[arg(long)]
    lr: Option<f64>,
    /// Learning-rate schedule: `constant` or `cosine[:FINAL]` (decay to FINAL x lr).
    #[arg(long)]
    schedule: Option<String>,
    /// Normalise each value dimension to zero mean and unit variance (`true` or `false`).
    #[arg(long)]
    normalise: Option<bool>,
    /// Synthetic demos mixed from each skill's demos: `none`, `convex[:FRACTION]` or `gaussian[:FRACTION[:SCALE]]`.
    #[arg(long)]
    augment: Option<String>,
    /// Noise added to the observations while training, as a fraction of each dimension's std.
    #[arg(long)]
    obs_noise: Option<f64>,
    /// Validate (and keep the best model) every this many steps.
    #[arg(long)]
    validate_every: Option<u64>,
    /// Stop after this many validations without improvement.
    #[arg(long)]
    patience: Option<u32>,
}

impl TrainFlags {
    /// The defaults (or the thesis's settings) with the flags given applied.
    pub(crate) fn config(&self) -> CliResult<TrainConfig> {
        let mut config = if self.thesis {
            TrainConfig::thesis()
        } else {
            default_config()
        };
        config.net.variant = self.variant.parse()?;
        config.seed = self.seed;
        if let Some(s) = self.steps {
            config.steps = s;
        }
        if let Some(w) = self.width {
            let net = &mut config.net;
            net.encoder_hidden.iter_mut().for_each(|h| *h = w);
            net.decoder_hidden.iter_mut().for_each(|h| *h = w);
            net.representation = w;
        }
        if let Some(b) = self.batch {
            config.batch_size = b;
        }
        if let Some(t) = self.targets {
            config.targets = t;
        }
        if let Some(o) = self.obs_max {
            config.obs_max = o;
        }
        if let Some(lr) = self.lr {
            config.adam.lr = lr;
        }
        if let Some(s) = &self.schedule {
            config.lr_schedule = parse_schedule(s)?;
        }
        if let Some(n) = self.normalise {
            config.normalise = n;
        }
        if let Some(a) = &self.augment {
            config.augment = a
                .parse::<Augment>()
                .map_err(|e| CliError::input(format!("--augment: {e}")))?;
        }
        if let Some(n) = self.obs_noise {
            config.obs_noise = n;
        }
        if let Some(v) = self.validate_every {
            config.validate_every = v;
        }
        if self.patience.is_some() {
            config.patience = self.patience;
        }
        Ok(config)
    }
}

/// Train a CNMP model.
#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    #[command(flatten)]
    data: DataSource,
    #[command(flatten)]
    flags: TrainFlags,
    /// Largest training time in seconds.
    #[arg(long)]
    time_budget: Option<f64>,
    /// Checkpoint file (default: OUT.ckpt), written atomically while training.
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    /// Resume from a checkpoint.
    #[arg(long)]
    resume: Option<PathBuf>,
    /// Model file to write (atomically).
    #[arg(long)]
    out: PathBuf,
    /// Print a JSON summary as the last stdout line.
    #[arg(long)]
    json: bool,
    /// No progress bar.
    #[arg(long, short)]
    quiet: bool,
}

/// The settings `cnmp train` uses by default.
pub(crate) fn default_config() -> TrainConfig {
    TrainConfig::default()
}

pub(crate) fn run(a: Args) -> CliResult {
    let dataset = a.data.load()?;
    let mut config = a.flags.config()?;
    let variant = config.net.variant;
    config.time_budget = a.time_budget;
    // Every output is checked before the training budget is spent.
    cnmp_core::check_writable(&a.out)?;
    config.checkpoint = match &a.checkpoint {
        Some(p) => Some(p.clone()),
        None => ckpt_path(&a.out),
    };
    if let Some(p) = &config.checkpoint {
        cnmp_core::check_writable(p)?;
    }
    let report = train_with_progress(&dataset, &config, a.resume.as_deref(), a.quiet)?;
    report.model.save(&a.out)?;
    let summary = json!({
        "steps": report.steps,
        "seconds": report.seconds,
        "steps_per_s": report.steps_per_s,
        "best_valid_mse": report.best_valid_mse,
        "best_step": report.best_step,
        "stop": report.stop,
        "variant": variant.name(),
        "model": a.out.display().to_string(),
        "eval": crate::eval::report_json(&report.report),
    });
    if a.json {
        println!("{summary}");
    } else {
        println!(
            "trained {} steps in {:.1} s ({:.0} steps/s), best validation MSE {:.3e} at step {}; wrote {}",
            report.steps,
            report.seconds,
            report.steps_per_s,
            report.best_valid_mse,
            report.best_step,
            a.out.display()
        );
        crate::eval::print_table(&report.report);
    }
    Ok(())
}

fn parse_schedule(s: &str) -> CliResult<LrSchedule> {
    match s.split_once(':') {
        None if s == "constant" => Ok(LrSchedule::Constant),
        None if s == "cosine" => Ok(LrSchedule::Cosine {
            final_fraction: 0.01,
        }),
        Some(("cosine", f)) => {
            let final_fraction: f64 = f
                .parse()
                .map_err(|_| CliError::input(format!("--schedule: `{f}` is not a number")))?;
            Ok(LrSchedule::Cosine { final_fraction })
        }
        _ => Err(CliError::input(format!(
            "--schedule: `{s}` is not constant or cosine[:FINAL]"
        ))),
    }
}

/// The default checkpoint: `NAME.ckpt` in the folder of `out` (after
/// `check_writable`, `out` has a file name). An output that is not a regular
/// file (a device, a FIFO, a socket) gets no default checkpoint.
fn ckpt_path(out: &Path) -> Option<PathBuf> {
    if std::fs::metadata(out).is_ok_and(|m| !m.is_file()) {
        return None;
    }
    let mut name = out.file_name()?.to_owned();
    name.push(".ckpt");
    Some(out.with_file_name(name))
}

/// Trains with a progress bar on stderr (hidden when `quiet` or not a terminal).
pub(crate) fn train_with_progress(
    dataset: &Dataset,
    config: &TrainConfig,
    resume: Option<&Path>,
    quiet: bool,
) -> CliResult<cnmp_train::TrainReport> {
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(1000)
    };
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {percent:>3}% {msg}")
            .expect("static template")
            .progress_chars("=> "),
    );
    let mut cb = |p: &Progress<'_>| {
        bar.set_position((p.fraction * 1000.0) as u64);
        bar.set_message(format!(
            "step {} loss {:.3} valid {:.2e} best {:.2e}",
            p.step,
            p.loss,
            p.report.selection_mse(),
            p.best_valid_mse
        ));
    };
    let r = match resume {
        Some(path) => cnmp_train::resume(dataset, path, config, &mut cb),
        None => cnmp_train::train(dataset, config, &mut cb),
    };
    bar.finish_and_clear();
    Ok(r?)
}
