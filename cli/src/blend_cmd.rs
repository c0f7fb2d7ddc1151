//! `cnmp blend`: move from one skill to another through conditions, and
//! the blend part of `cnmp demo`.

use std::path::PathBuf;

use blend::{BlendConfig, Blender, PathKind, ScheduleKind, Search, Window};
use cnmp_core::{Cnmp, Observation, PassThroughSetting};

use crate::args::setting;
use crate::error::{CliError, CliResult};
use crate::report::{blend_table, metrics_json, path_table};
use crate::util::parse_f64_list;

/// Blend skills through conditions: the task parameters shift in time so
/// that the trajectory passes every condition.
#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// Model file written by `cnmp train`.
    #[arg(long)]
    model: PathBuf,
    /// A condition `t=PHASE;tp=A,B,...;y=V1,V2,...`: phase in [0, 1], the
    /// task parameters (numbers, or a skill name stored in the model) and
    /// one value per output dimension in data units. Give two or more.
    #[arg(long = "cond", required = true)]
    conds: Vec<String>,
    /// How the task parameters move between two conditions: linear,
    /// sigmoid:K, step:S, log or minjerk.
    #[arg(long, default_value = "linear", value_parser = setting::<ScheduleKind>("--schedule"))]
    schedule: ScheduleKind,
    /// Number of evenly spaced phases to predict, from 0 to 1 (2 to 1000000).
    #[arg(long, default_value_t = 200)]
    steps: usize,
    /// Closest-point search between consecutive conditions' trajectories:
    /// all-pairs (any two times, as the thesis does) or same-time.
    #[arg(long, default_value = "all-pairs", value_parser = setting::<Search>("--search"))]
    search: Search,
    /// When each transition runs within its two conditions' span: `span`
    /// (all of it) or `closest[:W]` (around the closest points' times,
    /// widened by W x the span, default 0.2).
    #[arg(long, default_value = "span", value_parser = setting::<Window>("--window"))]
    window: Window,
    /// How the conditioning point moves in a transition: `follow` (along
    /// the blend, the two skills' velocities mixed, held to the
    /// demonstrations' recorded speed, or without a record to the fastest
    /// condition's predicted speed) or `thesis` (from the closest point on
    /// one trajectory to the closest on the next).
    #[arg(long, default_value = "follow", value_parser = setting::<PathKind>("--path"))]
    path: PathKind,
    /// Kernel length (phase) with which the blend's predictions are made to
    /// pass through their observations, so the blend meets its conditions
    /// and, on the `follow` path, its path; `auto` uses the length the
    /// model recorded at training, `off` or 0 the model as it is. The
    /// plain-CNMP baseline never passes through.
    #[arg(long, default_value = "0.1", allow_negative_numbers = true, value_parser = setting::<PassThroughSetting>("--pass-through"))]
    pass_through: PassThroughSetting,
    /// Per-dimension weights of the closest-point distance `w1,w2,...`
    /// (default: all 1).
    #[arg(long)]
    weights: Option<String>,
    /// Output CSV: `t`, the task parameters used at each t, then
    /// `<dim>_mean`, `<dim>_std` per dimension.
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    format: crate::recorder_out::OutputFormat,
    /// Pose distance weight of the closest-point search: the length (data
    /// units) one radian of turn counts as in `|dp| + rho * angle(dq)` for a
    /// model with orientation groups [default: the model's recorded weight].
    #[arg(long)]
    rho: Option<f64>,
    /// Also write the conditioning path: at each t the observation used,
    /// `t, obs_t, obs_<tp>..., obs_<dim>...`.
    #[arg(long)]
    path_out: Option<PathBuf>,
    /// Print the metrics as one JSON line (the last line of stdout).
    #[arg(long)]
    json: bool,
}

/// Parses one `--cond` value `t=..;tp=..;y=..` for `model` (the text by
/// [`cnmp_core::ConditionSpec`], then checked against the model).
pub(crate) fn parse_cond(s: &str, index: usize, model: &Cnmp) -> CliResult<Observation> {
    let flag = format!("--cond {index}");
    Ok(cnmp_core::ConditionSpec::parse_named(s, &flag)?.resolve(model.info(), &flag)?)
}

fn fmt_list(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x:.4}")).collect();
    format!("[{}]", parts.join(", "))
}

pub(crate) fn run(a: Args) -> CliResult {
    if a.conds.len() < 2 {
        return Err(CliError::input(format!(
            "--cond: {} condition given; a blend needs two or more",
            a.conds.len()
        )));
    }
    let model = Cnmp::load(&a.model)?;
    let conditions = a
        .conds
        .iter()
        .enumerate()
        .map(|(i, s)| parse_cond(s, i + 1, &model))
        .collect::<CliResult<Vec<_>>>()?;
    let schedule = a.schedule;
    let weights = a
        .weights
        .as_deref()
        .map(|w| parse_f64_list(w, "--weights"))
        .transpose()?;
    if let Some(w) = &weights {
        if let Some(m) = cnmp_core::count_mismatch(w.len(), "weights", &model.info().value_names) {
            return Err(CliError::input(format!("--weights: {m}")));
        }
    }
    let settings = BlendConfig {
        search: a.search,
        weights,
        window: a.window,
        path: a.path,
        pass_through: a.pass_through,
        // The demonstrations' speed, where training recorded it for every
        // condition's skill.
        speed_limit: blend::speed_limit_of(model.info(), &conditions),
        rho: a.rho,
        ..Default::default()
    };
    let times = crate::args::phases(a.steps)?;
    let r = Blender::new(schedule, settings)?.blend(&model, &conditions, &times)?;
    if a.format.is_recorder() {
        let names = &model.info().value_names;
        a.format
            .write_recorder(&a.out, &r.trajectory.t, names, &r.trajectory.mean)?;
    } else {
        blend_table(&model, &r, &conditions).write(&a.out)?;
    }
    if let Some(p) = &a.path_out {
        path_table(&model, &r).write(p)?;
    }
    if a.json {
        println!("{}", metrics_json(&r));
    } else {
        let m = &r.metrics;
        println!(
            "blend ({schedule}): condition errors {}, max step {}",
            fmt_list(&m.blend.condition_errors),
            fmt_list(&m.blend.max_step)
        );
        println!(
            "plain CNMP on all conditions: condition errors {}, max step {}",
            fmt_list(&m.baseline.condition_errors),
            fmt_list(&m.baseline.max_step)
        );
        println!("wrote {}", a.out.display());
    }
    Ok(())
}
