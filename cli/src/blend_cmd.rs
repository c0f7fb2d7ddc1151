//! `cnmp blend`: move from one skill to another through conditions, and
//! the blend part of `cnmp demo`.

use std::path::{Path, PathBuf};

use blend::{Blend, BlendSettings, Blender, PathKind, ScheduleKind, Search, Window};
use cnmp_core::{Cnmp, Observation, Predictor};
use serde_json::json;

use crate::error::{CliError, CliResult};
use crate::util::{num, parse_f64_list, Table};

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
    #[arg(long, default_value = "linear")]
    schedule: String,
    /// Number of evenly spaced phases to predict, from 0 to 1 (2 to 1000000).
    #[arg(long, default_value_t = 200)]
    steps: usize,
    /// Closest-point search between consecutive conditions' trajectories:
    /// all-pairs (any two times, as the thesis does) or same-time.
    #[arg(long, default_value = "all-pairs")]
    search: String,
    /// When each transition runs within its two conditions' span: `span`
    /// (all of it) or `closest[:W]` (around the closest points' times,
    /// widened by W x the span, default 0.2).
    #[arg(long, default_value = "span")]
    window: String,
    /// How the conditioning point moves in a transition: `follow` (along
    /// the blend, the two skills' velocities mixed, held to the faster
    /// skill's speed) or `thesis` (from the closest point on one
    /// trajectory to the closest on the next).
    #[arg(long, default_value = "follow")]
    path: String,
    /// Kernel length (phase) with which the blend's predictions are made to
    /// pass through their observations, so the blend meets its conditions
    /// and, on the `follow` path, its path; 0 uses the model as it is. The
    /// plain-CNMP baseline never passes through.
    #[arg(long, default_value_t = blend::DEFAULT_PASS_THROUGH)]
    pass_through: f64,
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
    /// Also write the conditioning path: at each t the observation used,
    /// `t, obs_t, obs_<tp>..., obs_<dim>...`.
    #[arg(long)]
    path_out: Option<PathBuf>,
    /// Print the metrics as one JSON line (the last line of stdout).
    #[arg(long)]
    json: bool,
}

impl From<blend::Error> for CliError {
    fn from(e: blend::Error) -> Self {
        CliError::input(e)
    }
}

/// Parses one `--cond` value `t=..;tp=..;y=..` for `model`.
pub(crate) fn parse_cond(s: &str, index: usize, model: &Cnmp) -> CliResult<Observation> {
    let flag = format!("--cond {index}");
    let (d_tp, d_y) = (model.d_tp(), model.d_y());
    let (mut t, mut tp, mut y) = (None, None, None);
    for part in s.split(';').map(str::trim).filter(|p| !p.is_empty()) {
        let (key, value) = part.split_once('=').ok_or_else(|| {
            CliError::input(format!(
                "{flag}: `{part}` is not `key=value` (expected t=PHASE;tp=A,..;y=V1,..)"
            ))
        })?;
        let (key, value) = (key.trim(), value.trim());
        let slot = match key {
            "t" => &mut t,
            "tp" => &mut tp,
            "y" => &mut y,
            _ => {
                return Err(CliError::input(format!(
                    "{flag}: unknown key `{key}` (expected t, tp and y)"
                )))
            }
        };
        if slot.is_some() {
            return Err(CliError::input(format!("{flag}: `{key}` is given twice")));
        }
        *slot = Some(value.to_string());
    }
    let t = t.ok_or_else(|| CliError::input(format!("{flag}: `t=PHASE` is missing")))?;
    let tv = parse_f64_list(&t, &format!("{flag} t"))?;
    if tv.len() != 1 {
        return Err(CliError::input(format!(
            "{flag}: t needs exactly one number, got {}",
            tv.len()
        )));
    }
    let t = tv[0];
    if !(0.0..=1.0).contains(&t) {
        return Err(CliError::input(format!(
            "{flag}: phase t={t} is outside [0, 1]"
        )));
    }
    let tp = match tp {
        None if d_tp == 0 => Vec::new(),
        None => {
            return Err(CliError::input(format!(
                "{flag}: `tp=...` is missing (the model has {d_tp} task parameters: {})",
                model.info().tp_names.join(", ")
            )))
        }
        Some(v) => match model.info().skill(&v) {
            Some(skill) => skill.tp.clone(),
            None => parse_f64_list(&v, &format!("{flag} tp")).map_err(|e| {
                let skills: Vec<&str> = model
                    .info()
                    .skills
                    .iter()
                    .map(|s| s.name.as_str())
                    .collect();
                if skills.is_empty() {
                    e
                } else {
                    CliError::input(format!("{} (or a skill: {})", e.message, skills.join(", ")))
                }
            })?,
        },
    };
    if tp.len() != d_tp {
        return Err(CliError::input(format!(
            "{flag}: {} task parameters given, the model has {d_tp} ({})",
            tp.len(),
            model.info().tp_names.join(", ")
        )));
    }
    let y = y.ok_or_else(|| CliError::input(format!("{flag}: `y=V1,...` is missing")))?;
    let y = parse_f64_list(&y, &format!("{flag} y"))?;
    if y.len() != d_y {
        return Err(CliError::input(format!(
            "{flag}: {} values given, the model has {d_y} ({})",
            y.len(),
            model.info().value_names.join(", ")
        )));
    }
    Ok(Observation::new(t, tp, y))
}

fn parse_search(s: &str) -> CliResult<Search> {
    match s {
        "all-pairs" => Ok(Search::AllPairs),
        "same-time" => Ok(Search::SameTime),
        _ => Err(CliError::input(format!(
            "--search: unknown search `{s}` (expected all-pairs or same-time)"
        ))),
    }
}

fn parse_window(s: &str) -> CliResult<Window> {
    let bad = || {
        CliError::input(format!(
            "--window: `{s}` is not span or closest[:W] with W in [0, 1]"
        ))
    };
    match s.split_once(':') {
        None if s == "span" => Ok(Window::Span),
        None if s == "closest" => Ok(Window::Closest { width: 0.2 }),
        Some(("closest", w)) => {
            let width: f64 = w.trim().parse().map_err(|_| bad())?;
            if (0.0..=1.0).contains(&width) {
                Ok(Window::Closest { width })
            } else {
                Err(bad())
            }
        }
        _ => Err(bad()),
    }
}

fn parse_schedule(s: &str) -> CliResult<ScheduleKind> {
    s.parse()
        .map_err(|e: blend::Error| CliError::input(format!("--schedule: {e}")))
}

/// The blend as CSV: `t`, the task parameters used, `<dim>_mean`, `<dim>_std`.
pub(crate) fn blend_table(model: &Cnmp, r: &Blend) -> Table {
    let info = model.info();
    let mut header = vec!["t".to_string()];
    header.extend(info.tp_names.iter().cloned());
    header.extend(crate::predict::value_header(model));
    let mut table = Table::new(header);
    let d_y = r.trajectory.d_y;
    for (i, &t) in r.trajectory.t.iter().enumerate() {
        let mut row = vec![num(t)];
        row.extend(r.path[i].tp.iter().map(|v| num(*v)));
        for k in 0..d_y {
            row.push(num(r.trajectory.mean_at(i)[k]));
            row.push(num(r.trajectory.std_at(i)[k]));
        }
        table.push(row);
    }
    table
}

/// The conditioning path as CSV: `t, obs_t, obs_<tp>..., obs_<dim>...`.
pub(crate) fn path_table(model: &Cnmp, r: &Blend) -> Table {
    let info = model.info();
    let mut header = vec!["t".to_string(), "obs_t".to_string()];
    header.extend(info.tp_names.iter().map(|n| format!("obs_{n}")));
    header.extend(info.value_names.iter().map(|n| format!("obs_{n}")));
    let mut table = Table::new(header);
    for (t, o) in r.trajectory.t.iter().zip(&r.path) {
        let mut row = vec![num(*t), num(o.t)];
        row.extend(o.tp.iter().chain(&o.y).map(|v| num(*v)));
        table.push(row);
    }
    table
}

/// The `--json` line's object.
pub(crate) fn metrics_json(r: &Blend) -> serde_json::Value {
    let m = &r.metrics;
    json!({
        "condition_errors": m.blend.condition_errors,
        "max_step": m.blend.max_step,
        "baseline_condition_errors": m.baseline.condition_errors,
        "baseline_max_step": m.baseline.max_step,
    })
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
    let schedule = parse_schedule(&a.schedule)?;
    let weights = a
        .weights
        .as_deref()
        .map(|w| parse_f64_list(w, "--weights"))
        .transpose()?;
    if let Some(w) = &weights {
        if w.len() != model.d_y() {
            return Err(CliError::input(format!(
                "--weights: {} weights given, the model has {} dimensions ({})",
                w.len(),
                model.d_y(),
                model.info().value_names.join(", ")
            )));
        }
    }
    let settings = BlendSettings {
        search: parse_search(&a.search)?,
        weights,
        window: parse_window(&a.window)?,
        path: a
            .path
            .parse()
            .map_err(|e| CliError::input(format!("--path: {e}")))?,
        pass_through: match a.pass_through {
            0.0 => None,
            l if l > 0.0 && l.is_finite() => Some(l),
            l => {
                return Err(CliError::input(format!(
                    "--pass-through: {l} is not a kernel length >= 0"
                )))
            }
        },
        // The demonstrations' speed, where training recorded it for every
        // condition's skill.
        speed_limit: blend::speed_limit_of(model.info(), &conditions),
        ..Default::default()
    };
    let times = crate::predict::phases(a.steps)?;
    let r = Blender::new(schedule, settings)?.blend(&model, &conditions, &times)?;
    if a.format.is_recorder() {
        let names = &model.info().value_names;
        a.format
            .write_recorder(&a.out, &r.trajectory.t, names, &r.trajectory.mean)?;
    } else {
        blend_table(&model, &r).write(&a.out)?;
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

/// The schedules the demo compares.
const DEMO_SCHEDULES: [&str; 5] = ["linear", "sigmoid:10", "step:0.5", "log", "minjerk"];

/// The blend part of `cnmp demo`, for a model trained on `updown`: from an
/// ascending demo at t = 0 (tp 1, y = -0.05) to a descending one at t = 1
/// (tp 2, y = 0.05), with every schedule, with the default settings and (in
/// the summary only) with the thesis's path over the whole span. Writes `blend_updown.csv` and
/// `blend_updown_path.csv` (linear schedule), `blend_updown_<schedule>.csv`,
/// and the figures `blend_surface.png`, `blend_trajectory.png` and
/// `blend_path.png` into `out_dir`; returns a JSON summary.
pub(crate) fn demo(model: &Cnmp, out_dir: &Path) -> CliResult<serde_json::Value> {
    if model.d_tp() != 1 || model.d_y() != 1 {
        return Err(CliError::input(format!(
            "the blend demo needs a model of `updown` (1 task parameter, 1 value), this one has {} and {}",
            model.d_tp(),
            model.d_y()
        )));
    }
    std::fs::create_dir_all(out_dir)
        .map_err(|e| CliError::failure(format!("{}: {e}", out_dir.display())))?;
    let skill_tp = |name: &str, default: f64| {
        model
            .info()
            .skill(name)
            .map_or(vec![default], |s| s.tp.clone())
    };
    let (tp_up, tp_down) = (skill_tp("up", 1.0), skill_tp("down", 2.0));
    let conditions = [
        Observation::new(0.0, tp_up.clone(), [-0.05]),
        Observation::new(1.0, tp_down.clone(), [0.05]),
    ];
    let times = crate::predict::phases(200)?;
    let data = cnmp_train::Dataset::builtin("updown")?;
    let demo_step = data
        .training()
        .flat_map(|d| blend::max_step(&d.values, 1))
        .fold(0.0f64, f64::max);

    // The defaults, held to the demos' speed the model recorded.
    let settings = BlendSettings {
        speed_limit: blend::speed_limit_of(model.info(), &conditions),
        ..Default::default()
    };
    let mut files = Vec::new();
    let mut per_schedule = serde_json::Map::new();
    let mut results = Vec::new();
    for name in DEMO_SCHEDULES {
        let r = Blender::new(parse_schedule(name)?, settings.clone())?.blend(
            model,
            &conditions,
            &times,
        )?;
        let file = format!("blend_updown_{}.csv", name.replace(':', "_"));
        blend_table(model, &r).write(&out_dir.join(&file))?;
        files.push(file);
        let mut m = metrics_json(&r);
        let fastest = r.metrics.blend.max_step[0];
        m["within_demo_speed"] = json!(fastest <= 1.1 * demo_step);
        m["path_start"] = json!({"t": r.transitions[0].start.t, "y": r.transitions[0].start.y});
        m["path_end"] = json!({"t": r.transitions[0].end.t, "y": r.transitions[0].end.y});
        per_schedule.insert(name.to_string(), m);
        results.push((name, r));
    }
    // The thesis's blend for comparison: its path over the whole span.
    let mut thesis = serde_json::Map::new();
    for name in DEMO_SCHEDULES {
        let thesis_settings = BlendSettings {
            path: PathKind::Thesis,
            window: Window::Span,
            ..settings.clone()
        };
        let r = Blender::new(parse_schedule(name)?, thesis_settings)?.blend(
            model,
            &conditions,
            &times,
        )?;
        let mut m = metrics_json(&r);
        m["within_demo_speed"] = json!(r.metrics.blend.max_step[0] <= 1.1 * demo_step);
        thesis.insert(name.to_string(), m);
    }
    let linear = &results[0].1;
    blend_table(model, linear).write(&out_dir.join("blend_updown.csv"))?;
    path_table(model, linear).write(&out_dir.join("blend_updown_path.csv"))?;
    files.push("blend_updown.csv".into());
    files.push("blend_updown_path.csv".into());

    // The figures.
    let start = &linear.transitions[0].start;
    let surface = blend::tp_surface(model, start, &tp_up, &tp_down, 41, &times)?;
    let cond_traj = |c: &Observation| -> CliResult<Vec<(f64, f64)>> {
        let q: Vec<cnmp_core::Query> = times
            .iter()
            .map(|&t| cnmp_core::Query::new(t, c.tp.clone()))
            .collect();
        let p = model.predict_one(std::slice::from_ref(c), &q)?;
        Ok(times
            .iter()
            .enumerate()
            .map(|(i, &t)| (t, p.mean(i)[0]))
            .collect())
    };
    let traj_up = cond_traj(&conditions[0])?;
    let traj_down = cond_traj(&conditions[1])?;
    crate::blend_plot::surface(&out_dir.join("blend_surface.png"), &surface, linear)?;
    crate::blend_plot::trajectory(
        &out_dir.join("blend_trajectory.png"),
        &data,
        &conditions,
        linear,
        &results
            .iter()
            .map(|(n, r)| (n.to_string(), r))
            .collect::<Vec<_>>(),
    )?;
    crate::blend_plot::path(
        &out_dir.join("blend_path.png"),
        linear,
        &traj_up,
        &traj_down,
        &results
            .iter()
            .map(|(n, r)| (n.to_string(), r))
            .collect::<Vec<_>>(),
    )?;
    files.extend(
        [
            "blend_surface.png",
            "blend_trajectory.png",
            "blend_path.png",
        ]
        .iter()
        .map(|s| s.to_string()),
    );
    Ok(json!({
        "conditions": conditions.iter().map(|c| json!({"t": c.t, "tp": c.tp, "y": c.y})).collect::<Vec<_>>(),
        "demo_max_step": demo_step,
        "schedules": per_schedule,
        "thesis_path_span": thesis,
        "files": files,
    }))
}

#[cfg(test)]
mod tests {
    use cnmp_core::{CnmpConfig, ModelInfo, Skill, Variant};

    use super::*;

    /// The demo's files from an untrained `updown`-shaped network; with
    /// `CNMP_BLEND_DEMO_MODEL` (and optionally `CNMP_BLEND_DEMO_OUT`) set,
    /// from that model into that folder, to look at the figures.
    #[test]
    fn demo_writes_its_files() {
        let model = match std::env::var_os("CNMP_BLEND_DEMO_MODEL") {
            Some(p) => Cnmp::load(p).unwrap(),
            None => {
                let config = CnmpConfig {
                    variant: Variant::Both,
                    d_tp: 1,
                    d_y: 1,
                    encoder_hidden: vec![16],
                    representation: 16,
                    decoder_hidden: vec![16],
                    ..Default::default()
                };
                let info = ModelInfo {
                    value_names: vec!["y".into()],
                    tp_names: vec!["tp".into()],
                    skills: vec![
                        Skill {
                            name: "up".into(),
                            tp: vec![1.0],
                        },
                        Skill {
                            name: "down".into(),
                            tp: vec![2.0],
                        },
                    ],
                    ..Default::default()
                };
                Cnmp::new(config, 2).unwrap().with_info(info).unwrap()
            }
        };
        let tmp = tempfile::tempdir().unwrap();
        let out = std::env::var_os("CNMP_BLEND_DEMO_OUT")
            .map_or_else(|| tmp.path().to_path_buf(), PathBuf::from);
        let summary = demo(&model, &out).unwrap();
        for f in summary["files"].as_array().unwrap() {
            let p = out.join(f.as_str().unwrap());
            assert!(std::fs::metadata(&p).unwrap().len() > 0, "{}", p.display());
        }
        assert_eq!(summary["schedules"].as_object().unwrap().len(), 5);
        assert!(summary["schedules"]["linear"]["condition_errors"].is_array());
    }
}
