//! `cnmp train`: fit a model to a built-in set or a folder of demos.

use std::path::{Path, PathBuf};

use cnmp_core::Checked;
use cnmp_train::{Dataset, Progress, TrainConfig};
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;

use crate::args::{DataSource, TrainFlags};
use crate::error::{CliError, CliResult};

/// Train a CNMP model.
#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    #[command(flatten)]
    data: DataSource,
    #[command(flatten)]
    flags: TrainFlags,
    /// Largest training time in seconds [default: 60 when --steps is not
    /// given either, else none].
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
    /// No start line, progress bar or progress lines.
    #[arg(long, short)]
    quiet: bool,
}

/// The time budget of a `cnmp train` given neither `--steps` nor
/// `--time-budget`: long enough for the built-in sets to pass the thesis's
/// accuracy several times over (`updown` does in 10 s, the two-arm plan
/// needs 60 s; docs/RESULTS.md), short enough to wait for.
pub(crate) const DEFAULT_TIME_BUDGET: f64 = 60.0;

/// The settings `cnmp train` uses by default.
pub(crate) fn default_config() -> TrainConfig {
    TrainConfig::default()
}

pub(crate) fn run(a: Args) -> CliResult {
    let dataset = a.data.load()?;
    for w in dataset.warnings() {
        eprintln!("warning: {w}");
    }
    let mut overrides = a.flags.overrides();
    let default_budget = a.time_budget.is_none() && !a.flags.steps_given();
    overrides.time_budget = match a.time_budget {
        None if default_budget => Some(DEFAULT_TIME_BUDGET),
        t => t,
    };
    overrides.checkpoint_every = Some(a.checkpoint_every);
    // Every output is checked before the training budget is spent.
    cnmp_core::check_writable(&a.out)?;
    overrides.checkpoint = match &a.checkpoint {
        Some(p) => Some(p.clone()),
        None => ckpt_path(&a.out),
    };
    if let Some(p) = &overrides.checkpoint {
        cnmp_core::check_writable(p)?;
        // The model must not replace the checkpoint (a later --resume
        // would find a model), nor the model the checkpoint it resumes.
        cnmp_core::check_distinct(&[("--out", &a.out), ("--checkpoint", p)])?;
    }
    if let Some(r) = &a.resume {
        cnmp_core::check_distinct(&[("--out", &a.out), ("--resume", r)])?;
    }
    // The library checks the settings once; a resumed run adopts the
    // checkpoint's network unless --variant or --width name one.
    let config = match &a.resume {
        Some(r) => overrides.config_resuming(r)?,
        None => overrides.config()?,
    };
    let variant = config.net.variant;
    if !a.quiet {
        eprintln!("{}", start_line(&a, &dataset, &config, default_budget));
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
        "pass_through": report.model.info().pass_through,
        "obs_noise": report.profile.obs_noise,
        "start_obs": report.profile.start_obs,
        "orientations": report.model.info().orientations.iter().map(|g| g.columns.map(|c| report.model.info().value_names[c].clone())).collect::<Vec<_>>(),
        "flipped": dataset.flipped,
        "rho": report.model.info().rho,
        "model": a.out.display().to_string(),
        "eval": report.report.to_json(),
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
        println!(
            "trained with observation noise {} (of each dimension's std{}) and the start observed first in {:.0} % of the tasks",
            report.profile.obs_noise,
            if config.obs_noise == cnmp_train::ObsNoise::Auto {
                ", chosen from the demos"
            } else {
                ""
            },
            100.0 * report.profile.start_obs
        );
        match report.model.info().pass_through {
            Some(l) => println!(
                "predictions pass through their observations with a kernel length of {l:.3} (chosen from the demos)"
            ),
            None => println!(
                "predictions pass through their observations with a kernel length of {} (the demos cannot tell: no two of one task start apart)",
                cnmp_core::DEFAULT_PASS_THROUGH
            ),
        }
        for g in &report.model.info().orientations {
            let names = g
                .columns
                .map(|c| report.model.info().value_names[c].as_str());
            println!(
                "orientation ({}) learnt as a rotation vector at its mean; pose weight rho {:.4} per radian",
                names.join(", "),
                report.model.info().pose_weight()
            );
        }
        if dataset.flipped > 0 {
            println!(
                "{} rows' quaternions were negated on loading (sign continuity, one hemisphere)",
                dataset.flipped
            );
        }
        crate::report::print_table(&report.report);
    }
    Ok(())
}

/// What training is about to do, in one line: data, network, budget,
/// precision and where checkpoints go.
fn start_line(a: &Args, data: &Dataset, config: &TrainConfig, default_budget: bool) -> String {
    let source = match (&a.data.source.dataset, &a.data.source.data) {
        (Some(name), _) => format!("`{name}`"),
        (None, Some(dir)) => dir.display().to_string(),
        (None, None) => "the data".to_string(),
    };
    let plural =
        |n: usize, one: &str, many: &str| format!("{n} {}", if n == 1 { one } else { many });
    let (train, valid) = (data.training().count(), data.validation().count());
    let net = &config.net;
    let layers = |v: &[usize]| v.iter().map(usize::to_string).collect::<Vec<_>>().join("-");
    let budget = match (config.time_budget, default_budget) {
        (Some(b), true) => format!("for {b} s (the default without --steps or --time-budget)"),
        (Some(b), false) => format!("for up to {} steps or {b} s", config.steps),
        (None, _) => format!("for {} steps", config.steps),
    };
    let checkpoint = match &config.checkpoint {
        Some(p) => format!(
            "checkpoints to {} every {} s",
            p.display(),
            config.checkpoint_every
        ),
        None => "no checkpoint".to_string(),
    };
    let resume = a
        .resume
        .as_ref()
        .map_or(String::new(), |r| format!(", resuming {}", r.display()));
    format!(
        "training on {source} ({} + {} for validation, {}, {}){resume}: variant {}, encoder {}, representation {}, decoder {}, {budget}, in {}, {checkpoint}; model to {}",
        plural(train, "demo", "demos"),
        valid,
        plural(data.d_y(), "value", "values"),
        plural(data.d_tp(), "task parameter", "task parameters"),
        net.variant,
        layers(&net.encoder_hidden),
        net.representation,
        layers(&net.decoder_hidden),
        config.precision,
        a.out.display()
    )
}

/// After the model could not be written to `out`: writes it beside `out`
/// (else in the temporary folder) and says where, as a failure (exit 1).
fn rescue(model: &cnmp_core::Cnmp, out: &Path, e: cnmp_core::Error) -> CliError {
    let at = cnmp_train::rescue(model, out);
    CliError::failure(format!(
        "{e}{}",
        cnmp_train::rescued_words(at.as_deref(), "the trained model")
    ))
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

/// Seconds between two progress lines on a stderr that is not a terminal.
const LINE_EVERY_S: f64 = 5.0;

/// Trains with progress on stderr: a bar on a terminal, else a line at most
/// every [`LINE_EVERY_S`] seconds (the step, loss and validation error
/// after a validation, the time used between validations); nothing when
/// `quiet`.
pub(crate) fn train_with_progress(
    dataset: &Dataset,
    config: &Checked<TrainConfig>,
    resume: Option<&Path>,
    quiet: bool,
) -> CliResult<cnmp_train::TrainReport> {
    use std::cell::Cell;
    use std::io::IsTerminal;
    let terminal = std::io::stderr().is_terminal();
    let lines = !quiet && !terminal;
    let bar = if quiet || !terminal {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(1000)
    };
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {percent:>3}% {msg}")
            .expect("static template")
            .progress_chars("=> "),
    );
    let started = std::time::Instant::now();
    // Seconds at the last line printed and at the last validation's line,
    // and the last validation's step.
    let last_line: Cell<Option<f64>> = Cell::new(None);
    let last_valid: Cell<Option<f64>> = Cell::new(None);
    let last_step = Cell::new(None);
    let due =
        |last: &Cell<Option<f64>>, now: f64| last.get().is_none_or(|t| now - t >= LINE_EVERY_S);
    let mut cb = |p: &Progress<'_>| {
        bar.set_position((p.fraction * 1000.0) as u64);
        bar.set_message(p.message());
        last_step.set(Some(p.step));
        let now = started.elapsed().as_secs_f64();
        if lines && due(&last_valid, now) {
            last_line.set(Some(now));
            last_valid.set(Some(now));
            eprintln!(
                "{} ({:.0}% done, {now:.0} s)",
                p.message(),
                100.0 * p.fraction
            );
        }
    };
    let budget = config.time_budget;
    let mut heartbeat = || {
        let now = started.elapsed().as_secs_f64();
        if lines && due(&last_line, now) {
            last_line.set(Some(now));
            let of = budget.map_or(String::new(), |b| format!(" of {b} s"));
            let since = last_step
                .get()
                .map_or(String::new(), |s| format!(", last validated at step {s}"));
            eprintln!("training: {now:.0} s{of}{since}");
        }
        false
    };
    let r = cnmp_train::train_with(dataset, config, resume, &mut cb, &mut heartbeat);
    bar.finish_and_clear();
    Ok(r?)
}
