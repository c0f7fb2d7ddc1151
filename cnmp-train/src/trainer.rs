//! The training loop: sampling, Adam, validation, early stopping and
//! checkpoints.

use std::path::Path;
use std::time::Instant;

use cnmp_core::{AsChecked, Batch, Cnmp, Precision, Workspace};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::adam::{Adam, AdamFloat};
use crate::checkpoint::{widths, write_checkpoint, Checkpoint, TrainState};
use crate::config::TrainConfig;
use crate::dataset::Dataset;
use crate::error::{Error, Result};
use crate::eval::{evaluate, validation_errors, EvalReport};
use crate::profile::Profile;
use crate::sampler::Sampler;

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
    /// Mean training loss since the previous validation; NaN when no step
    /// ran since then (the validation before the first step).
    pub loss: f64,
    /// The validation just done.
    pub report: &'a EvalReport,
    /// Best selection MSE so far.
    pub best_valid_mse: f64,
}

impl Progress<'_> {
    /// The one-line summary front ends show beside their progress bar:
    /// `step N loss L valid V best B`; before the first step of a run (no
    /// loss yet) the loss is left out rather than shown as NaN.
    pub fn message(&self) -> String {
        let loss = if self.loss.is_finite() {
            format!(" loss {:.3}", self.loss)
        } else {
            String::new()
        };
        format!(
            "step {}{loss} valid {:.2e} best {:.2e}",
            self.step,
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
    /// What training chose from the data ([`Dataset::profile`]), as the
    /// model file records it.
    pub profile: Profile,
}

/// Trains a CNMP on `dataset`, calling `progress` after each validation.
/// `config` is a [`TrainConfig`], checked here, or one checked already
/// ([`cnmp_core::Checked`], from [`cnmp_core::Settings::check`] or
/// [`TrainOverrides::config`](crate::TrainOverrides::config)).
pub fn train(
    dataset: &Dataset,
    config: &impl AsChecked<TrainConfig>,
    progress: &mut dyn FnMut(&Progress<'_>),
) -> Result<TrainReport> {
    train_with(dataset, config, None, progress, &mut || false)
}

/// Resumes training from a checkpoint written by an earlier run on the
/// same dataset; the checkpoint's settings are used except the step count,
/// time budget, checkpoint path and interval of `config`. A network in
/// `config` (variant, widths, std floor) or a dataset that contradicts the
/// checkpoint is an error naming both
/// ([`TrainOverrides::config_resuming`](crate::TrainOverrides::config_resuming)
/// gives the settings that adopt the checkpoint's network). The run starts
/// from the stored best model and error, so the model returned is the best
/// of both runs.
pub fn resume(
    dataset: &Dataset,
    checkpoint: &Path,
    config: &impl AsChecked<TrainConfig>,
    progress: &mut dyn FnMut(&Progress<'_>),
) -> Result<TrainReport> {
    train_with(dataset, config, Some(checkpoint), progress, &mut || false)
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
    config: &impl AsChecked<TrainConfig>,
    resume_from: Option<&Path>,
    progress: &mut dyn FnMut(&Progress<'_>),
    interrupted: &mut dyn FnMut() -> bool,
) -> Result<TrainReport> {
    dataset.check()?;
    let checked = config.as_checked()?;
    let start = Instant::now();
    let mut config = TrainConfig::clone(&checked);
    // The network learns each orientation group as a rotation vector at
    // its reference (cnmp_core::Chart): it trains on the data in those
    // columns, and its model predicts and is evaluated in data rows.
    let chart = cnmp_core::Chart::new(dataset.d_y(), &dataset.orientation_groups())?;
    let in_chart = if chart.is_identity() {
        None
    } else {
        Some(dataset.in_chart(&chart)?)
    };
    let net_data = in_chart.as_ref().unwrap_or(dataset);
    config.net.d_tp = dataset.d_tp();
    config.net.d_y = net_data.d_y();

    let mut resumed_best = None;
    let mut profile = None;
    let (model, adam, rng, step, best_mse, best_step) = match resume_from {
        None => {
            let norm = if config.normalise {
                net_data.fit_normaliser()
            } else {
                cnmp_core::Normaliser::identity(net_data.d_y())
            };
            let chosen = net_data.profile(&config);
            profile = Some(chosen);
            let model = Cnmp::new(config.net.clone(), config.seed)?
                .with_info(chosen.record(dataset.model_info()))?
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
            config.net.d_y = net_data.d_y();
            resumed_best = Some((best_model, stale));
            (model, adam, rng, step, best_valid_mse, best_step)
        }
    };
    // A resumed run makes the same choices again from the stored settings.
    let profile = profile.unwrap_or_else(|| net_data.profile(&config));
    let (best, stale) = resumed_best.unwrap_or_else(|| (model.clone(), 0));
    let state = LoopState {
        profile,
        start,
        resumed: resume_from.is_some(),
        rng,
        step,
        best_mse,
        best_step,
        best,
        stale,
    };
    // The one place the precision of the steps is chosen: the loop is
    // generic over it.
    match config.precision {
        Precision::F64 => run_loop(
            (dataset, net_data),
            &config,
            model,
            adam,
            state,
            progress,
            interrupted,
        ),
        Precision::F32 => run_loop(
            (dataset, net_data),
            &config,
            model.cast::<f32>(),
            adam.convert(),
            state,
            progress,
            interrupted,
        ),
    }
}

/// Where the loop starts: fresh, or from a checkpoint.
struct LoopState {
    profile: Profile,
    start: Instant,
    resumed: bool,
    rng: ChaCha8Rng,
    step: u64,
    best_mse: f64,
    best_step: u64,
    best: Cnmp,
    stale: u32,
}

/// The training loop proper, in the precision of `net`.
/// `data` is the dataset (evaluated in data rows) and the same in the
/// network's columns (sampled from).
fn run_loop<T: AdamFloat>(
    data: (&Dataset, &Dataset),
    config: &TrainConfig,
    mut net: Cnmp<T>,
    mut adam: Adam<T>,
    state: LoopState,
    progress: &mut dyn FnMut(&Progress<'_>),
    interrupted: &mut dyn FnMut() -> bool,
) -> Result<TrainReport> {
    let LoopState {
        profile,
        start,
        resumed,
        mut rng,
        mut step,
        mut best_mse,
        mut best_step,
        mut best,
        mut stale,
    } = state;
    let (dataset, net_data) = data;
    let fingerprint = dataset.fingerprint();
    let obs_noise = profile.obs_noise;
    let mut sampler = Sampler::new(net_data, config.batch_size, config.obs_max, config.targets)
        .with_augment(config.augment)
        .with_start_obs(profile.start_obs)
        .with_obs_noise(if obs_noise > 0.0 {
            let scale = net_data.fit_normaliser().scale;
            scale.iter().map(|s| s * obs_noise).collect()
        } else {
            Vec::new()
        });
    let mut batch = Batch::new(net_data.d_tp(), net_data.d_y());
    let mut ws = Workspace::<T>::default();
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
        let validated = validate_now && (step > first_step || !resumed);
        if validated {
            let model = net.as_f64();
            let report = validation_errors(&model, dataset)?;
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
                let adam = adam.convert::<f64>();
                // A failed checkpoint (full disk) keeps the best model
                // somewhere the error names: nothing trained is lost.
                if let Err(e) = write_checkpoint(path, &net.as_f64(), &best, &adam, &state) {
                    let reason = match e {
                        Error::Core(cnmp_core::Error::Write { source, .. }) => source.to_string(),
                        e => e.to_string(),
                    };
                    return Err(Error::Checkpoint {
                        path: path.clone(),
                        step,
                        reason,
                        rescued: crate::rescue(&best, path),
                    });
                }
                last_ckpt = Instant::now();
                have_ckpt = true;
            }
        }
        if let Some(reason) = stop_now {
            stop = reason;
            break;
        }
        sampler.sample(&mut rng, &mut batch)?;
        let lr = config.lr_at(fraction);
        // The gradient and Adam's update in one backward pass.
        let loss = net.train_step(&batch, &mut ws, &mut adam.begin_step(lr))?;
        // A non-finite loss makes the parameters non-finite: the run stops
        // here with the last checkpoint (written before this step).
        if !loss.is_finite() {
            return Err(Error::Diverged {
                step: step + 1,
                loss,
                checkpoint: config.checkpoint.clone().filter(|_| have_ckpt),
            });
        }
        loss_sum += loss;
        loss_n += 1;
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
        profile,
    })
}
