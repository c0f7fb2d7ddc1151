//! The training loop: sampling, Adam, validation, early stopping and
//! checkpoints.

use std::path::{Path, PathBuf};
use std::time::Instant;

use cnmp_core::{Batch, Cnmp, CnmpConfig, Container, Variant, Workspace};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::adam::{Adam, AdamConfig};
use crate::dataset::Dataset;
use crate::error::{Error, Result};
use crate::eval::{evaluate, EvalReport};
use crate::sampler::{Augment, Sampler};

/// How the learning rate changes over training.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LrSchedule {
    /// The base rate throughout (the thesis).
    Constant,
    /// Cosine decay from the base rate to `final_fraction` of it, over the
    /// step count or the time budget, whichever ends first.
    Cosine {
        /// Rate at the end, as a fraction of the base rate.
        final_fraction: f64,
    },
}

/// Largest number of tasks (condition sets) per step.
pub const MAX_BATCH: usize = 1024;
/// Largest number of observations or of targets per task.
pub const MAX_SET: usize = 1024;
/// Largest number of activations of one layer in one step (2^28, 2 GiB).
pub const MAX_ACTIVATIONS: usize = 1 << 28;

/// Training settings. `Default` gives this toolkit's measured defaults;
/// [`TrainConfig::thesis`] the thesis's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainConfig {
    /// Network settings; `d_tp` and `d_y` are taken from the data.
    pub net: CnmpConfig,
    /// Largest number of optimisation steps.
    pub steps: u64,
    /// Largest training time in seconds, if any.
    pub time_budget: Option<f64>,
    /// Seed of the initialisation and of the sampling.
    pub seed: u64,
    /// Optimiser settings (the base learning rate is `adam.lr`).
    pub adam: AdamConfig,
    /// Learning-rate schedule.
    pub lr_schedule: LrSchedule,
    /// Tasks (condition sets) per step.
    pub batch_size: usize,
    /// Each task takes n ~ U{1..obs_max} observations.
    pub obs_max: usize,
    /// Target points per task.
    pub targets: usize,
    /// Normalise each value dimension to zero mean and unit variance.
    pub normalise: bool,
    /// Synthetic demos mixed from the demos of each skill.
    #[serde(default)]
    pub augment: Augment,
    /// Standard deviation of the Gaussian noise added to every observation
    /// value while training (never to targets), as a fraction of each value
    /// dimension's standard deviation over the training demos; 0: none.
    #[serde(default)]
    pub obs_noise: f64,
    /// Validate every this many steps.
    pub validate_every: u64,
    /// Stop after this many validations without improvement (None: never).
    pub patience: Option<u32>,
    /// Where to write checkpoints (atomically), if anywhere.
    pub checkpoint: Option<PathBuf>,
    /// Seconds between checkpoints, checked at every step (0: every step);
    /// a checkpoint is also written when training ends.
    pub checkpoint_every: f64,
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            net: CnmpConfig::default(),
            steps: 1_000_000,
            time_budget: None,
            seed: 0,
            adam: AdamConfig {
                lr: 1e-3,
                ..AdamConfig::default()
            },
            lr_schedule: LrSchedule::Cosine {
                final_fraction: 0.01,
            },
            batch_size: 4,
            obs_max: 5,
            targets: 16,
            normalise: true,
            augment: Augment::Gaussian {
                fraction: 0.8,
                scale: 1.5,
            },
            obs_noise: 0.0,
            validate_every: 5000,
            patience: None,
            checkpoint: None,
            checkpoint_every: 10.0,
        }
    }
}

impl TrainConfig {
    /// The thesis's settings: one task of up to 5 observations and one
    /// target per step, Adam at 1e-4, 1e6 steps, no normalisation.
    pub fn thesis() -> Self {
        TrainConfig {
            steps: 1_000_000,
            adam: AdamConfig::default(),
            lr_schedule: LrSchedule::Constant,
            batch_size: 1,
            obs_max: 5,
            targets: 1,
            normalise: false,
            augment: Augment::None,
            obs_noise: 0.0,
            ..Default::default()
        }
    }

    /// Sets the variant.
    pub fn with_variant(mut self, v: Variant) -> Self {
        self.net.variant = v;
        self
    }

    /// Checks every setting; [`train`] calls it before anything runs, and
    /// the command line and a checkpoint's stored settings go through this
    /// same check, with the same messages.
    pub fn validate(&self) -> Result<()> {
        let bad = |name, reason: &str| {
            Err(Error::InvalidSetting {
                name,
                reason: reason.into(),
            })
        };
        let range = |name, v: usize, max: usize| {
            if (1..=max).contains(&v) {
                Ok(())
            } else {
                Err(Error::InvalidSetting {
                    name,
                    reason: format!("{v} is outside 1..={max}"),
                })
            }
        };
        range("batch_size", self.batch_size, MAX_BATCH)?;
        range("obs_max", self.obs_max, MAX_SET)?;
        range("targets", self.targets, MAX_SET)?;
        self.net.validate()?;
        let widest = self
            .net
            .encoder_hidden
            .iter()
            .chain(&self.net.decoder_hidden)
            .chain(std::iter::once(&self.net.representation))
            .copied()
            .max()
            .unwrap_or(1) as u128;
        let rows = self.batch_size as u128 * (self.obs_max + self.targets) as u128;
        if rows * widest > MAX_ACTIVATIONS as u128 {
            return Err(Error::InvalidSetting {
                name: "batch_size",
                reason: format!(
                    "{} tasks x ({} observations + {} targets) x {widest} units is more than the {MAX_ACTIVATIONS} activations per layer that fit (2 GiB): lower the batch, targets, obs_max or width",
                    self.batch_size, self.obs_max, self.targets
                ),
            });
        }
        self.adam.validate()?;
        if !(self.checkpoint_every >= 0.0 && self.checkpoint_every.is_finite()) {
            return bad(
                "checkpoint_every",
                "must be finite seconds >= 0 (0: every step)",
            );
        }
        if let Some(b) = self.time_budget {
            if !(b > 0.0 && b.is_finite()) {
                return bad("time_budget", "must be positive seconds");
            }
        }
        if let Err(reason) = self.augment.check() {
            return Err(Error::InvalidSetting {
                name: "augment",
                reason,
            });
        }
        if !(self.obs_noise >= 0.0 && self.obs_noise.is_finite()) {
            return bad("obs_noise", "must be a finite fraction >= 0");
        }
        if self.validate_every == 0 {
            return bad("validate_every", "must be at least 1");
        }
        if let LrSchedule::Cosine { final_fraction } = self.lr_schedule {
            if !(0.0..=1.0).contains(&final_fraction) {
                return bad("lr_schedule", "final fraction must be in [0, 1]");
            }
        }
        Ok(())
    }

    fn lr_at(&self, progress: f64) -> f64 {
        match self.lr_schedule {
            LrSchedule::Constant => self.adam.lr,
            LrSchedule::Cosine { final_fraction } => {
                let c = 0.5 * (1.0 + (std::f64::consts::PI * progress.clamp(0.0, 1.0)).cos());
                self.adam.lr * (final_fraction + (1.0 - final_fraction) * c)
            }
        }
    }
}

/// What the progress callback sees at each validation.
#[derive(Clone, Debug)]
pub struct Progress<'a> {
    /// Steps done.
    pub step: u64,
    /// Step limit.
    pub steps: u64,
    /// Seconds since the start (of this run).
    pub seconds: f64,
    /// Fraction of the step count or time budget used, whichever is larger.
    pub fraction: f64,
    /// Mean training loss since the previous validation.
    pub loss: f64,
    /// The validation just done.
    pub report: &'a EvalReport,
    /// Best selection MSE so far.
    pub best_valid_mse: f64,
}

impl Progress<'_> {
    /// The one-line summary front ends show beside their progress bar:
    /// `step N loss L valid V best B`.
    pub fn message(&self) -> String {
        format!(
            "step {} loss {:.3} valid {:.2e} best {:.2e}",
            self.step,
            self.loss,
            self.report.selection_mse(),
            self.best_valid_mse
        )
    }
}

/// Why training stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum StopReason {
    /// The step count was reached.
    Steps,
    /// The time budget was used up.
    TimeBudget,
    /// Validation stopped improving for `patience` validations.
    EarlyStop,
    /// The caller's interrupt check said stop (Ctrl-C in a front end).
    Interrupted,
}

/// The outcome of training.
#[derive(Clone, Debug)]
pub struct TrainReport {
    /// The model with the best validation error seen.
    pub model: Cnmp,
    /// Steps done (including resumed ones).
    pub steps: u64,
    /// Seconds of this run.
    pub seconds: f64,
    /// Steps per second of this run.
    pub steps_per_s: f64,
    /// Best selection MSE (validation demos, or training demos without any).
    pub best_valid_mse: f64,
    /// Step of the best model.
    pub best_step: u64,
    /// Why training stopped.
    pub stop: StopReason,
    /// The evaluation of the returned model.
    pub report: EvalReport,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
struct TrainState {
    step: u64,
    adam_t: u64,
    seed: u64,
    word_pos: String,
    best_valid_mse: f64,
    best_step: u64,
    config: TrainConfig,
    /// Validations since the best one (for `patience`).
    #[serde(default)]
    stale: u32,
    /// [`Dataset::fingerprint`] of the data trained on.
    #[serde(default)]
    dataset: Option<String>,
}

/// A training checkpoint, read and checked: the model being trained, the
/// best model so far, the optimiser state and the training settings.
///
/// A checkpoint is a model file with more in it: [`Cnmp::load`] reads the
/// current model from it. Besides the model's tensors it holds `adam.m`,
/// `adam.v`, the best model's weights as `best.params` (one flat vector in
/// the model's parameter order) and the `train_state` metadata.
#[derive(Clone, Debug)]
pub struct Checkpoint {
    model: Cnmp,
    best: Cnmp,
    adam: Adam,
    rng: ChaCha8Rng,
    state: TrainState,
}

impl Checkpoint {
    /// Reads and checks a checkpoint file.
    pub fn read(path: &Path) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_bytes(&bytes, path)
    }

    /// Parses and checks a checkpoint; `path` only names it in errors. Every
    /// stored setting is checked as [`TrainConfig::validate`] checks flags.
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Self> {
        let fail = |reason: String| Error::Resume {
            path: path.to_path_buf(),
            reason,
        };
        let mut c = Container::from_bytes(bytes, path)?;
        let state: TrainState = serde_json::from_str(
            c.metadata
                .get("train_state")
                .ok_or_else(|| fail("not a training checkpoint (no train_state)".into()))?,
        )
        .map_err(|e| fail(format!("train_state is malformed: {e}")))?;
        let model = Cnmp::from_container(&mut c, path)?;
        let mut config = state.config.clone();
        config.net.d_tp = model.config().d_tp;
        config.net.d_y = model.config().d_y;
        config
            .validate()
            .map_err(|e| fail(format!("stored settings: {e}")))?;
        if config.net != *model.config() {
            return Err(fail(
                "the stored training settings do not match the stored network".into(),
            ));
        }
        if state.best_step > state.step {
            return Err(fail(format!(
                "best step {} is after the last step {}",
                state.best_step, state.step
            )));
        }
        if state.best_valid_mse.is_nan() || state.best_valid_mse < 0.0 {
            return Err(fail(format!(
                "best validation error {} is not a number >= 0",
                state.best_valid_mse
            )));
        }
        let n = model.n_params();
        let m = c.take("adam.m", n, path)?;
        let v = c.take("adam.v", n, path)?;
        if m.iter().any(|x| !x.is_finite()) || v.iter().any(|x| !(x.is_finite() && *x >= 0.0)) {
            return Err(fail(
                "optimiser moments are not finite (or negative)".into(),
            ));
        }
        let best_params = c.take("best.params", n, path)?;
        if best_params.iter().any(|x| !x.is_finite()) {
            return Err(fail("best model's weights are not finite".into()));
        }
        let mut best = model.clone();
        best.params_mut().copy_from_slice(&best_params);
        let adam = Adam {
            config: config.adam,
            m,
            v,
            t: state.adam_t,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(state.seed ^ 0x5eed_cafe);
        let pos: u128 = state
            .word_pos
            .parse()
            .map_err(|_| fail("bad RNG position".into()))?;
        rng.set_word_pos(pos);
        Ok(Checkpoint {
            model,
            best,
            adam,
            rng,
            state,
        })
    }

    /// The training settings stored (network included).
    pub fn config(&self) -> &TrainConfig {
        &self.state.config
    }

    /// The model as it was being trained.
    pub fn model(&self) -> &Cnmp {
        &self.model
    }

    /// The best model so far, its validation error and its step.
    pub fn best(&self) -> (&Cnmp, f64, u64) {
        (&self.best, self.state.best_valid_mse, self.state.best_step)
    }

    /// Steps done.
    pub fn step(&self) -> u64 {
        self.state.step
    }

    /// Whether `dataset` fits: its dimensions, and its fingerprint when the
    /// checkpoint recorded one.
    fn check_dataset(&self, dataset: &Dataset, path: &Path) -> Result<()> {
        let fail = |reason: String| Error::Resume {
            path: path.to_path_buf(),
            reason,
        };
        let (d_tp, d_y) = (self.model.config().d_tp, self.model.config().d_y);
        if d_tp != dataset.d_tp() || d_y != dataset.d_y() {
            return Err(fail(format!(
                "checkpoint has {d_tp} task parameters and {d_y} values, the dataset {} and {}",
                dataset.d_tp(),
                dataset.d_y()
            )));
        }
        if let Some(fp) = &self.state.dataset {
            let here = dataset.fingerprint();
            if *fp != here {
                return Err(fail(format!(
                    "the checkpoint was trained on another dataset ({fp}), this one is ({here})"
                )));
            }
        }
        Ok(())
    }
}

fn widths(c: &CnmpConfig) -> String {
    format!(
        "encoder {:?}, representation {}, decoder {:?}",
        c.encoder_hidden, c.representation, c.decoder_hidden
    )
}

/// Trains a CNMP on `dataset`, calling `progress` after each validation.
pub fn train(
    dataset: &Dataset,
    config: &TrainConfig,
    progress: &mut dyn FnMut(&Progress<'_>),
) -> Result<TrainReport> {
    run(dataset, config, None, progress, &mut || false)
}

/// Resumes training from a checkpoint written by an earlier run on the
/// same dataset; the checkpoint's settings are used except the step count,
/// time budget, checkpoint path and interval of `config`. A network in
/// `config` (variant, widths, std floor) or a dataset that contradicts the
/// checkpoint is an error naming both. The run starts from the stored best
/// model and error, so the model returned is the best of both runs.
pub fn resume(
    dataset: &Dataset,
    checkpoint: &Path,
    config: &TrainConfig,
    progress: &mut dyn FnMut(&Progress<'_>),
) -> Result<TrainReport> {
    run(dataset, config, Some(checkpoint), progress, &mut || false)
}

/// Seconds between two calls of the interrupt check of [`train_with`].
pub const INTERRUPT_CHECK_S: f64 = 0.05;

/// [`train`] (or, with `resume_from`, [`resume`]) that also asks
/// `interrupted` about every [`INTERRUPT_CHECK_S`] seconds whether to stop.
/// When it says yes, the current model is validated (and checkpointed, with
/// a checkpoint path) as at the end of a time budget, and the report, whose
/// stop is [`StopReason::Interrupted`], holds the best model so far.
pub fn train_with(
    dataset: &Dataset,
    config: &TrainConfig,
    resume_from: Option<&Path>,
    progress: &mut dyn FnMut(&Progress<'_>),
    interrupted: &mut dyn FnMut() -> bool,
) -> Result<TrainReport> {
    run(dataset, config, resume_from, progress, interrupted)
}

fn run(
    dataset: &Dataset,
    config: &TrainConfig,
    resume_from: Option<&Path>,
    progress: &mut dyn FnMut(&Progress<'_>),
    interrupted: &mut dyn FnMut() -> bool,
) -> Result<TrainReport> {
    dataset.check()?;
    config.validate()?;
    let start = Instant::now();
    let mut config = config.clone();
    config.net.d_tp = dataset.d_tp();
    config.net.d_y = dataset.d_y();

    let mut resumed_best = None;
    let (mut model, mut adam, mut rng, mut step, mut best_mse, mut best_step) = match resume_from {
        None => {
            let norm = if config.normalise {
                dataset.fit_normaliser()
            } else {
                cnmp_core::Normaliser::identity(dataset.d_y())
            };
            let model = Cnmp::new(config.net.clone(), config.seed)?
                .with_info(dataset.model_info())?
                .with_normaliser(norm)?;
            let n = model.n_params();
            let rng = ChaCha8Rng::seed_from_u64(config.seed ^ 0x5eed_cafe);
            (
                model,
                Adam::new(config.adam, n),
                rng,
                0u64,
                f64::INFINITY,
                0u64,
            )
        }
        Some(path) => {
            let ck = Checkpoint::read(path)?;
            ck.check_dataset(dataset, path)?;
            let saved = ck.model.config();
            let fail = |reason: String| Error::Resume {
                path: path.to_path_buf(),
                reason,
            };
            if saved.variant != config.net.variant {
                return Err(fail(format!(
                    "the checkpoint was trained with variant {}, this run asks for {}",
                    saved.variant, config.net.variant
                )));
            }
            if widths(saved) != widths(&config.net) {
                return Err(fail(format!(
                    "the checkpoint's network is ({}), this run asks for ({})",
                    widths(saved),
                    widths(&config.net)
                )));
            }
            if saved.std_floor != config.net.std_floor {
                return Err(fail(format!(
                    "the checkpoint's std floor is {}, this run asks for {}",
                    saved.std_floor, config.net.std_floor
                )));
            }
            let Checkpoint {
                model,
                best: best_model,
                adam,
                rng,
                state,
            } = ck;
            let TrainState {
                step,
                best_valid_mse,
                best_step,
                config: saved,
                stale,
                ..
            } = state;
            config = TrainConfig {
                steps: config.steps,
                time_budget: config.time_budget,
                checkpoint: config.checkpoint.clone(),
                checkpoint_every: config.checkpoint_every,
                ..saved
            };
            config.net.d_tp = dataset.d_tp();
            config.net.d_y = dataset.d_y();
            resumed_best = Some((best_model, stale));
            (model, adam, rng, step, best_valid_mse, best_step)
        }
    };
    let (mut best, mut stale) = resumed_best.unwrap_or_else(|| (model.clone(), 0));
    let fingerprint = dataset.fingerprint();
    let mut sampler = Sampler::new(dataset, config.batch_size, config.obs_max, config.targets)
        .with_augment(config.augment)
        .with_obs_noise(if config.obs_noise > 0.0 {
            let scale = dataset.fit_normaliser().scale;
            scale.iter().map(|s| s * config.obs_noise).collect()
        } else {
            Vec::new()
        });
    let mut batch = Batch::new(dataset.d_tp(), dataset.d_y());
    let mut ws = Workspace::default();
    let mut grad = vec![0.0; model.n_params()];
    let mut last_ckpt = Instant::now();
    let mut have_ckpt = false;
    let mut loss_sum = 0.0;
    let mut loss_n = 0u64;
    let first_step = step;
    let mut last_interrupt_check = 0.0;
    let mut halted = false;
    let stop;
    loop {
        let elapsed = start.elapsed().as_secs_f64();
        let fraction = (step as f64 / config.steps.max(1) as f64)
            .max(config.time_budget.map_or(0.0, |b| elapsed / b));
        if elapsed - last_interrupt_check >= INTERRUPT_CHECK_S {
            last_interrupt_check = elapsed;
            halted = interrupted();
        }
        let done_steps = step >= config.steps;
        let done_time = config.time_budget.is_some_and(|b| elapsed >= b) || halted;
        let validate_now = step % config.validate_every == 0 || done_steps || done_time;
        let validated = validate_now && (step > first_step || resume_from.is_none());
        if validated {
            let report = evaluate(&model, dataset)?;
            let mse = report.selection_mse();
            if mse < best_mse || step == 0 {
                best_mse = mse;
                best_step = step;
                best.clone_from(&model);
                stale = 0;
            } else {
                stale += 1;
            }
            let loss = if loss_n > 0 {
                loss_sum / loss_n as f64
            } else {
                f64::NAN
            };
            loss_sum = 0.0;
            loss_n = 0;
            progress(&Progress {
                step,
                steps: config.steps,
                seconds: elapsed,
                fraction: fraction.min(1.0),
                loss,
                report: &report,
                best_valid_mse: best_mse,
            });
        }
        let stop_now = if halted {
            Some(StopReason::Interrupted)
        } else if done_steps {
            Some(StopReason::Steps)
        } else if done_time {
            Some(StopReason::TimeBudget)
        } else if validated && config.patience.is_some_and(|p| stale >= p) {
            Some(StopReason::EarlyStop)
        } else {
            None
        };
        // A checkpoint every `checkpoint_every` seconds of training, checked
        // at every step, and one when training ends.
        if let Some(path) = &config.checkpoint {
            if stop_now.is_some() || last_ckpt.elapsed().as_secs_f64() >= config.checkpoint_every {
                let state = TrainState {
                    step,
                    adam_t: adam.t,
                    seed: config.seed,
                    word_pos: rng.get_word_pos().to_string(),
                    best_valid_mse: best_mse,
                    best_step,
                    config: config.clone(),
                    stale,
                    dataset: Some(fingerprint.clone()),
                };
                write_checkpoint(path, &model, &best, &adam, &state)?;
                last_ckpt = Instant::now();
                have_ckpt = true;
            }
        }
        if let Some(reason) = stop_now {
            stop = reason;
            break;
        }
        sampler.sample(&mut rng, &mut batch)?;
        let loss = model.loss_grad(&batch, &mut ws, &mut grad)?;
        // A non-finite gradient makes the parameters non-finite and so the
        // next loss: checking the loss alone catches it one step later.
        if !loss.is_finite() {
            return Err(Error::Diverged {
                step: step + 1,
                loss,
                checkpoint: config.checkpoint.clone().filter(|_| have_ckpt),
            });
        }
        loss_sum += loss;
        loss_n += 1;
        let lr = config.lr_at(fraction);
        adam.step(model.params_mut(), &grad, lr);
        step += 1;
    }
    let seconds = start.elapsed().as_secs_f64();
    let report = evaluate(&best, dataset)?;
    Ok(TrainReport {
        model: best,
        steps: step,
        seconds,
        steps_per_s: (step - first_step) as f64 / seconds.max(1e-9),
        best_valid_mse: best_mse,
        best_step,
        stop,
        report,
    })
}

fn write_checkpoint(
    path: &Path,
    model: &Cnmp,
    best: &Cnmp,
    adam: &Adam,
    state: &TrainState,
) -> Result<()> {
    let mut c = model.to_container();
    let n = adam.m.len();
    c.tensors.insert("adam.m".into(), (vec![n], adam.m.clone()));
    c.tensors.insert("adam.v".into(), (vec![n], adam.v.clone()));
    c.tensors
        .insert("best.params".into(), (vec![n], best.params().to_vec()));
    c.metadata.insert(
        "train_state".into(),
        serde_json::to_string(state).expect("serialises"),
    );
    c.write(path)?;
    Ok(())
}
