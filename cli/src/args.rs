//! Flags shared by several commands, turned into library values: where the
//! data comes from, the training settings, and the number of output rows.

use std::path::{Path, PathBuf};

use cnmp_train::{Augment, Dataset, LrSchedule, TrainConfig, TrainOverrides};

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
                cnmp_train::LoadConfig {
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
    /// Noise added to the observations while training, as a fraction of each dimension's std, or `auto` (the default: 0.2 where the demos' leave-one-out test calls for noise, else none).
    #[arg(long)]
    obs_noise: Option<String>,
    /// Validate (and keep the best model) every this many steps.
    #[arg(long)]
    validate_every: Option<u64>,
    /// Stop after this many validations without improvement.
    #[arg(long)]
    patience: Option<u32>,
    /// Precision of the training steps: f64 or f32 (the model file holds f64 weights either way).
    #[arg(long)]
    precision: Option<String>,
}

impl TrainFlags {
    /// The defaults (or the thesis's settings) with the flags given applied.
    pub(crate) fn config(&self) -> CliResult<TrainConfig> {
        let options = TrainOverrides {
            thesis: self.thesis,
            variant: self.variant.as_deref().map(str::parse).transpose()?,
            steps: self.steps,
            width: self.width,
            seed: Some(self.seed),
            batch: self.batch,
            targets: self.targets,
            obs_max: self.obs_max,
            lr: self.lr,
            schedule: self
                .schedule
                .as_deref()
                .map(str::parse::<LrSchedule>)
                .transpose()
                .map_err(|e| match e {
                    cnmp_train::Error::InvalidSetting { reason, .. } => {
                        CliError::input(format!("--schedule: {reason}"))
                    }
                    e => CliError::from(e),
                })?,
            normalise: self.normalise,
            augment: self
                .augment
                .as_deref()
                .map(str::parse::<Augment>)
                .transpose()
                .map_err(|e| CliError::input(format!("--augment: {e}")))?,
            obs_noise: self
                .obs_noise
                .as_deref()
                .map(str::parse::<cnmp_train::ObsNoise>)
                .transpose()
                .map_err(|e| CliError::input(format!("--obs-noise: {e}")))?,
            validate_every: self.validate_every,
            patience: self.patience,
            precision: self.precision.as_deref().map(str::parse).transpose()?,
            ..TrainOverrides::default()
        };
        Ok(options.config()?)
    }

    /// For `--resume`: the network the checkpoint was trained with, unless
    /// `--variant` or `--width` ask for one (a contradiction is refused by
    /// the library, naming both).
    pub(crate) fn resume_net(&self, config: &mut TrainConfig, checkpoint: &Path) -> CliResult {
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

/// Parses a `--pass-through` value (`auto`, `off`, `0` or a kernel
/// length); the error names the flag.
pub(crate) fn pass_through(s: &str) -> CliResult<cnmp_core::PassThroughSetting> {
    s.parse().map_err(|e| match e {
        cnmp_core::Error::InvalidConfig { reason, .. } => {
            CliError::input(format!("--pass-through: {reason}"))
        }
        e => CliError::from(e),
    })
}

/// Largest `--steps` of predict and blend (rows of the output): the
/// library's bound on a phase grid.
pub(crate) const MAX_STEPS: usize = cnmp_core::MAX_PHASES;

/// Evenly spaced phases from 0 to 1.
pub(crate) fn phases(steps: usize) -> CliResult<Vec<f64>> {
    if !(2..=MAX_STEPS).contains(&steps) {
        return Err(CliError::input(format!(
            "--steps {steps}: must be 2..={MAX_STEPS} (rows of the output, each held in memory)"
        )));
    }
    Ok((0..steps).map(|i| i as f64 / (steps - 1) as f64).collect())
}
