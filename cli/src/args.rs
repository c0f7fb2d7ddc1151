//! Flags shared by several commands, turned into library values: where the
//! data comes from, the training settings, and the number of output rows.

use std::fmt::Display;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use cnmp_core::{Activation, Precision, Skill, Variant};
use cnmp_train::{Augment, Dataset, LrSchedule, ObsNoise, TrainConfig, TrainOverrides};

use crate::error::{CliError, CliResult};

/// Where the training data comes from.
#[derive(clap::Args, Debug, Clone)]
#[group(required = true, multiple = false)]
pub(crate) struct DataArgs {
    /// A built-in dataset: updown, three-skills, two-arms, reach.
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
    #[arg(long, value_parser = plain::<Variant>)]
    pub(crate) variant: Option<Variant>,
    /// Largest number of optimisation steps [default: 1000000, with `cnmp
    /// train`'s 60 s budget when --time-budget is not given either].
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
    #[arg(long, value_parser = lr_schedule)]
    schedule: Option<LrSchedule>,
    /// Normalise each value dimension to zero mean and unit variance (`true` or `false`).
    #[arg(long)]
    normalise: Option<bool>,
    /// Synthetic demos mixed from each skill's demos: `none`, `convex[:FRACTION]` or `gaussian[:FRACTION[:SCALE]]`.
    #[arg(long, value_parser = named::<Augment>("--augment"))]
    augment: Option<Augment>,
    /// Noise added to the observations while training, as a fraction of each dimension's std, or `auto` (the default: 0.2 where the demos' leave-one-out test calls for noise, 1.0 for two demos per task whose starts do not explain their difference, else none).
    #[arg(long, value_parser = named::<ObsNoise>("--obs-noise"))]
    obs_noise: Option<ObsNoise>,
    /// Probability that a training task observes its demo's start (phase 0) first, in [0, 1].
    #[arg(long, value_parser = probability("--start-obs"))]
    start_obs: Option<f64>,
    /// Validate (and keep the best model) every this many steps.
    #[arg(long)]
    validate_every: Option<u64>,
    /// Stop after this many validations without improvement.
    #[arg(long)]
    patience: Option<u32>,
    /// Activation of the hidden layers: relu (the thesis's), silu, gelu-tanh, softplus or tanh (smooth predictions).
    #[arg(long, value_parser = plain::<Activation>)]
    activation: Option<Activation>,
    /// Precision of the training steps: f64 or f32 (the model file holds f64 weights either way).
    #[arg(long, value_parser = plain::<Precision>)]
    precision: Option<Precision>,
}

impl TrainFlags {
    /// Whether `--steps` was given.
    pub(crate) fn steps_given(&self) -> bool {
        self.steps.is_some()
    }

    /// The defaults (or the thesis's settings) with the flags given applied.
    pub(crate) fn config(&self) -> CliResult<TrainConfig> {
        let options = TrainOverrides {
            thesis: self.thesis,
            variant: self.variant,
            activation: self.activation,
            steps: self.steps,
            width: self.width,
            seed: Some(self.seed),
            batch: self.batch,
            targets: self.targets,
            obs_max: self.obs_max,
            lr: self.lr,
            schedule: self.schedule,
            normalise: self.normalise,
            augment: self.augment,
            obs_noise: self.obs_noise,
            start_obs: self.start_obs,
            validate_every: self.validate_every,
            patience: self.patience,
            precision: self.precision,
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

/// A flag value that its type refused, worded as the one line the command
/// prints: clap carries it as the source of its `ValueValidation` error
/// and `main` prints it as it is.
#[derive(Debug)]
pub(crate) struct FlagError(String);

impl std::fmt::Display for FlagError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for FlagError {}

/// The result of a clap value parser of this module.
pub(crate) type Parsed<T> = Result<T, FlagError>;

/// A clap value parser by `T`'s `FromStr`: the error is `FLAG: ERROR`.
pub(crate) fn named<T>(flag: &'static str) -> impl Fn(&str) -> Parsed<T> + Clone + Send + Sync
where
    T: FromStr,
    T::Err: Display,
{
    move |s| s.parse().map_err(|e| FlagError(format!("{flag}: {e}")))
}

/// A clap value parser of a probability in [0, 1]: `FLAG: REASON`.
pub(crate) fn probability(
    flag: &'static str,
) -> impl Fn(&str) -> Parsed<f64> + Clone + Send + Sync {
    move |s| match s.parse::<f64>() {
        Ok(p) if (0.0..=1.0).contains(&p) => Ok(p),
        _ => Err(FlagError(format!(
            "{flag}: `{s}` is not a probability in [0, 1]"
        ))),
    }
}

/// A clap value parser by `T`'s `FromStr`: the error is the library's
/// message as it is (it names what it refused).
pub(crate) fn plain<T>(s: &str) -> Parsed<T>
where
    T: FromStr,
    T::Err: Display,
{
    s.parse().map_err(|e: T::Err| FlagError(e.to_string()))
}

/// A clap value parser of a blend setting: `FLAG: REASON`.
pub(crate) fn blend_setting<T>(
    flag: &'static str,
) -> impl Fn(&str) -> Parsed<T> + Clone + Send + Sync
where
    T: FromStr<Err = blend::Error>,
{
    move |s| {
        s.parse().map_err(|e| match e {
            blend::Error::InvalidSetting { reason, .. } => FlagError(format!("{flag}: {reason}")),
            e => FlagError(format!("{flag}: {e}")),
        })
    }
}

/// `--schedule` of training (`constant` or `cosine[:FINAL]`).
pub(crate) fn lr_schedule(s: &str) -> Parsed<LrSchedule> {
    s.parse().map_err(|e| match e {
        cnmp_train::Error::InvalidSetting { reason, .. } => {
            FlagError(format!("--schedule: {reason}"))
        }
        e => FlagError(e.to_string()),
    })
}

/// `--pass-through` (`auto`, `off`, `0` or a kernel length).
pub(crate) fn pass_through(s: &str) -> Parsed<cnmp_core::PassThroughSetting> {
    s.parse().map_err(|e| match e {
        cnmp_core::Error::InvalidConfig { reason, .. } => {
            FlagError(format!("--pass-through: {reason}"))
        }
        e => FlagError(e.to_string()),
    })
}

/// A `--skill NAME=a,b,...` (the library's message names the skill).
pub(crate) fn skill(s: &str) -> Parsed<Skill> {
    s.parse()
        .map_err(|e: cnmp_core::Error| FlagError(format!("--{e}")))
}

/// `--precision` of the planner's predictions: `f32` or `f64`.
pub(crate) fn plan_precision(s: &str) -> Parsed<Precision> {
    match s {
        "f32" => Ok(Precision::F32),
        "f64" => Ok(Precision::F64),
        other => Err(FlagError(format!(
            "--precision: `{other}` is not f32 or f64"
        ))),
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn skills_parse() {
        let s = skill("line=1,0,0").unwrap();
        assert_eq!(s.name, "line");
        assert_eq!(s.tp, [1.0, 0.0, 0.0]);
        assert!(skill("line").is_err());
        assert!(skill("=1").is_err());
        assert!(skill("a=x").is_err());
    }

    #[test]
    fn refusals_name_the_flag_as_before_clap_parsed_them() {
        let e = named::<blend::PathKind>("--path")("straight").unwrap_err();
        assert_eq!(
            e.to_string(),
            "--path: invalid setting `path`: `straight` is not follow or thesis"
        );
        let e = blend_setting::<blend::Search>("--search")("some").unwrap_err();
        assert!(
            e.to_string().starts_with("--search: unknown search `some`"),
            "{e}"
        );
        let e = plan_precision("f16").unwrap_err();
        assert_eq!(e.to_string(), "--precision: `f16` is not f32 or f64");
    }
}
