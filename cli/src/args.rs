//! Flags shared by several commands, turned into library values: where the
//! data comes from, the training settings, and the number of output rows.

use std::fmt::Display;
use std::path::PathBuf;
use std::str::FromStr;

use cnmp_core::{Activation, Precision, SettingError, Skill, Variant};
use cnmp_train::{Augment, Dataset, LrSchedule, ObsNoise, PhaseScale, TrainOverrides};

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
    #[arg(long, value_parser = setting::<Variant>("--variant"))]
    variant: Option<Variant>,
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
    #[arg(long, value_parser = setting::<LrSchedule>("--schedule"))]
    schedule: Option<LrSchedule>,
    /// Normalise each value dimension to zero mean and unit variance (`true` or `false`).
    #[arg(long)]
    normalise: Option<bool>,
    /// Synthetic demos mixed from each skill's demos: `none`, `convex[:FRACTION]` or `gaussian[:FRACTION[:SCALE]]`.
    #[arg(long, value_parser = setting::<Augment>("--augment"))]
    augment: Option<Augment>,
    /// Noise added to the observations while training, as a fraction of each dimension's std, or `auto` (the default: a level chosen from the demos by leave-one-out, none where their starts determine them; the model file and the summary record it).
    #[arg(long, value_parser = setting::<ObsNoise>("--obs-noise"))]
    obs_noise: Option<ObsNoise>,
    /// Probability that a training task observes its demo's start (phase 0) first, in [0, 1].
    #[arg(long)]
    start_obs: Option<f64>,
    /// Validate (and keep the best model) every this many steps.
    #[arg(long)]
    validate_every: Option<u64>,
    /// Stop after this many validations without improvement.
    #[arg(long)]
    patience: Option<u32>,
    /// Activation of the hidden layers: relu (the thesis's), silu, gelu-tanh, softplus or tanh (smooth predictions).
    #[arg(long, value_parser = setting::<Activation>("--activation"))]
    activation: Option<Activation>,
    /// Spread of the phase weights of the first encoder and decoder layers at initialisation: uniform in +-this (per unit phase), or `torch` (+-1/sqrt(fan_in), the thesis's and PyTorch's).
    #[arg(long, value_parser = setting::<PhaseScale>("--phase-scale"))]
    phase_scale: Option<PhaseScale>,
    /// Precision of the training steps: f64 or f32 (the model file holds f64 weights either way).
    #[arg(long, value_parser = setting::<Precision>("--precision"))]
    precision: Option<Precision>,
}

impl TrainFlags {
    /// Whether `--steps` was given.
    pub(crate) fn steps_given(&self) -> bool {
        self.steps.is_some()
    }

    /// The settings these flags name, for the library to apply on top of
    /// its defaults (or the thesis's settings) and check.
    pub(crate) fn overrides(&self) -> TrainOverrides {
        TrainOverrides {
            thesis: self.thesis,
            variant: self.variant,
            activation: self.activation,
            phase_scale: self.phase_scale,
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
        }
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

/// A clap value parser by `T`'s `FromStr` (the library's parser):
/// `FLAG: REASON`, the library's reason under the flag's name
/// ([`worded`](crate::error::worded)).
pub(crate) fn setting<T>(flag: &'static str) -> impl Fn(&str) -> Parsed<T> + Clone + Send + Sync
where
    T: FromStr,
    T::Err: SettingError + Display,
{
    move |s| {
        s.parse()
            .map_err(|e: T::Err| FlagError(worded_as(flag, &e)))
    }
}

/// A clap value parser by `T`'s `FromStr` for a value that is no library
/// setting (a robot command's `--perturb`, `--hold`, ...): `FLAG: ERROR`.
pub(crate) fn named<T>(flag: &'static str) -> impl Fn(&str) -> Parsed<T> + Clone + Send + Sync
where
    T: FromStr,
    T::Err: Display,
{
    move |s| s.parse().map_err(|e| FlagError(format!("{flag}: {e}")))
}

/// [`worded`](crate::error::worded) for a value that `flag` gave: `FLAG: REASON`, or `FLAG:
/// MESSAGE` where the library names no setting.
fn worded_as(flag: &str, e: &(impl SettingError + Display)) -> String {
    match e.setting() {
        Some((_, reason)) => format!("{flag}: {reason}"),
        None => format!("{flag}: {e}"),
    }
}

/// A `--skill NAME=a,b,...` (the library's message names the skill).
pub(crate) fn skill(s: &str) -> Parsed<Skill> {
    s.parse()
        .map_err(|e: cnmp_core::Error| FlagError(format!("--{e}")))
}

/// Evenly spaced phases from 0 to 1 for `--steps` (the library's
/// [`cnmp_core::phases`], which bounds their number).
pub(crate) fn phases(steps: usize) -> CliResult<Vec<f64>> {
    Ok(cnmp_core::phases(steps)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::{flag_of, worded};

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
    fn refusals_name_the_flag_with_the_librarys_reason() {
        let e = setting::<blend::PathKind>("--path")("straight").unwrap_err();
        assert_eq!(e.to_string(), "--path: `straight` is not follow or thesis");
        let e = setting::<blend::Search>("--search")("some").unwrap_err();
        assert!(
            e.to_string().starts_with("--search: unknown search `some`"),
            "{e}"
        );
        let e = setting::<Precision>("--precision")("f16").unwrap_err();
        assert_eq!(
            e.to_string(),
            "--precision: unknown precision `f16` (expected f32 or f64)"
        );
        // A setting checked later, by its settings type, names the same flag.
        let e = cnmp_train::TrainOverrides {
            start_obs: Some(1.5),
            ..Default::default()
        }
        .config()
        .unwrap_err();
        assert_eq!(
            worded(&e),
            "--start-obs: `1.5` is not a probability in [0, 1]"
        );
        assert_eq!(flag_of("obs_max").as_deref(), Some("--obs-max"));
        assert_eq!(flag_of("representation").as_deref(), Some("--width"));
        assert_eq!(flag_of("adam"), None);
    }
}
