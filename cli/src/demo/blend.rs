//! The blend part of `cnmp demo`: the thesis's updown blend with every
//! schedule, against the thesis's path, and its figures.

use std::path::Path;

use blend::{BlendConfig, Blender, PathKind, Window};
use cnmp_core::{Cnmp, Observation, Predictor};
use serde_json::json;

use crate::error::{CliError, CliResult};
use crate::report::{blend_table, metrics_json, path_table};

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
    let times = crate::args::phases(200)?;
    let data = cnmp_train::Dataset::builtin("updown")?;
    let demo_step = data
        .training()
        .flat_map(|d| blend::max_step(&d.values, 1))
        .fold(0.0f64, f64::max);

    // The defaults, held to the demos' speed the model recorded.
    let settings = BlendConfig {
        speed_limit: blend::speed_limit_of(model.info(), &conditions),
        ..Default::default()
    };
    let mut files = Vec::new();
    let mut per_schedule = serde_json::Map::new();
    let mut results = Vec::new();
    for name in DEMO_SCHEDULES {
        let r = Blender::new(name.parse::<blend::ScheduleKind>()?, settings.clone())?.blend(
            model,
            &conditions,
            &times,
        )?;
        let file = format!("blend_updown_{}.csv", name.replace(':', "_"));
        blend_table(model, &r, &conditions).write(&out_dir.join(&file))?;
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
        let thesis_settings = BlendConfig {
            path: PathKind::Thesis,
            window: Window::Span,
            ..settings.clone()
        };
        let r = Blender::new(name.parse::<blend::ScheduleKind>()?, thesis_settings)?.blend(
            model,
            &conditions,
            &times,
        )?;
        let mut m = metrics_json(&r);
        m["within_demo_speed"] = json!(r.metrics.blend.max_step[0] <= 1.1 * demo_step);
        thesis.insert(name.to_string(), m);
    }
    let linear = &results[0].1;
    blend_table(model, linear, &conditions).write(&out_dir.join("blend_updown.csv"))?;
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
    crate::plot::blend::surface(&out_dir.join("blend_surface.png"), &surface, linear)?;
    crate::plot::blend::trajectory(
        &out_dir.join("blend_trajectory.png"),
        &data,
        &conditions,
        linear,
        &results
            .iter()
            .map(|(n, r)| (n.to_string(), r))
            .collect::<Vec<_>>(),
    )?;
    crate::plot::blend::path(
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

    use std::path::PathBuf;

    use super::*;

    /// The demo's files from an untrained `updown`-shaped network; with
    /// `CNMP_BLEND_DEMO_MODEL` (and optionally `CNMP_BLEND_DEMO_OUT`) set,
    /// from that model into that folder, to look at the figures.
    #[test]
    fn demo_writes_its_files() {
        let model = match std::env::var_os("CNMP_BLEND_DEMO_MODEL") {
            Some(p) => Cnmp::load(p).unwrap(),
            None => super::super::untrained_updown(2),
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
