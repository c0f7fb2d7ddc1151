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
    /// Let the manifest name demo files outside its folder (and its `root`)
    /// and the data folder.
    #[arg(long, requires = "data")]
    pub(crate) allow_outside: bool,
}

impl DataSource {
    pub(crate) fn load(&self) -> CliResult<Dataset> {
        if self.source.dataset.is_some() && (self.manifest.is_some() || self.allow_outside) {
            return Err(CliError::input(
                "--manifest and --allow-outside go with --data DIR, not with --dataset",
            ));
        }
        match (&self.source.dataset, &self.source.data) {
            (Some(name), _) => Ok(Dataset::builtin(name)?),
            (None, Some(dir)) => Ok(Dataset::from_dir_with(
                dir,
                self.manifest.as_deref(),
                cnmp_train::LoadOptions {
                    allow_outside: self.allow_outside,
                },
            )?),
            (None, None) => Err(CliError::input("give --dataset NAME or --data DIR")),
        }
    }
}

/// The training settings, shared by `cnmp train` and `cnmp bench`.
#[derive(clap::Args, Debug, Clone)]
pub(crate) struct TrainFlags {
    /// Task-parameter placement: both (default), condition-only or query-only.
    #[arg(long)]
    pub(crate) variant: Option<String>,
    /// Largest number of optimisation steps.
    #[arg(long)]
    steps: Option<u64>,
    /// Width of every hidden layer and of the representation (default 128; 1 to 16384, at most 2^27 weights in all).
    #[arg(long)]
    width: Option<usize>,
    /// Seed of initialisation and sampling.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Use the thesis's training settings (1 task, 1 target, constant lr 1e-4, no normalisation, no augmentation).
    #[arg(long)]
    thesis: bool,
    /// Tasks per step (1 to 1024).
    #[arg(long)]
    batch: Option<usize>,
    /// Target points per task (1 to 1024).
    #[arg(long)]
    targets: Option<usize>,
    /// Largest number of observations per task (1 to 1024).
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
        if let Some(v) = &self.variant {
            config.net.variant = v.parse()?;
        }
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

    /// For `--resume`: the network the checkpoint was trained with, unless
    /// `--variant` or `--width` ask for one (a contradiction is refused by
    /// the library, naming both).
    fn resume_net(&self, config: &mut TrainConfig, checkpoint: &Path) -> CliResult {
        let ck = cnmp_train::Checkpoint::read(checkpoint)?;
        let saved = &ck.config().net;
        if self.variant.is_none() {
            config.net.variant = saved.variant;
        }
        if self.width.is_none() {
            config.net.encoder_hidden.clone_from(&saved.encoder_hidden);
            config.net.decoder_hidden.clone_from(&saved.decoder_hidden);
            config.net.representation = saved.representation;
        }
        config.net.std_floor = saved.std_floor;
        Ok(())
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
    /// Seconds between checkpoints (one is also written when training ends).
    #[arg(long, default_value_t = 10.0)]
    checkpoint_every: f64,
    /// Resume from a checkpoint: its network and training settings are kept;
    /// --steps, --time-budget, --checkpoint and --checkpoint-every apply, and
    /// a --variant, --width or dataset that contradicts it is refused.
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
    for w in dataset.warnings() {
        eprintln!("warning: {w}");
    }
    let mut config = a.flags.config()?;
    config.time_budget = a.time_budget;
    config.checkpoint_every = a.checkpoint_every;
    if let Some(r) = &a.resume {
        a.flags.resume_net(&mut config, r)?;
    }
    let variant = config.net.variant;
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
    if let Err(e) = report.model.save(&a.out) {
        return Err(rescue(&report.model, &a.out, e));
    }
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

/// After the model could not be written to `out`: writes it beside `out`
/// (else in the temporary folder) and says where, as a failure (exit 1).
fn rescue(model: &cnmp_core::Cnmp, out: &Path, e: cnmp_core::Error) -> CliError {
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "model.cnmp".into());
    let spare = format!("{name}.rescued-{}.cnmp", std::process::id());
    // Beside a regular output; a device's folder (/dev) is no place for it.
    let beside = std::fs::metadata(out)
        .map_or(true, |m| m.is_file())
        .then(|| out.with_file_name(&spare));
    for p in beside
        .into_iter()
        .chain([std::env::temp_dir().join(&spare)])
    {
        if model.save(&p).is_ok() {
            return CliError::failure(format!(
                "{e}; the trained model was written to {} instead",
                p.display()
            ));
        }
    }
    CliError::failure(format!(
        "{e}; the trained model could not be written anywhere"
    ))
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
