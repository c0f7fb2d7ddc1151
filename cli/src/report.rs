//! The CSV tables and JSON summaries of results, shared by the commands
//! and the demo: predictions, blends and plans.

use blend::Blend;
use cnmp_core::{Cnmp, Observation, Skill};
use cnmp_train::EvalReport;
use concat_planner::{Plan, Trajectory};
use serde_json::json;

use crate::util::{num, Table};

/// Header `t, <dim>_mean, <dim>_std ...`.
pub(crate) fn value_header(model: &Cnmp) -> Vec<String> {
    model
        .info()
        .value_names
        .iter()
        .flat_map(|n| [format!("{n}_mean"), format!("{n}_std")])
        .collect()
}

/// The blend as CSV: `t`, the task parameters used, `<dim>_mean`,
/// `<dim>_std`, then `cond_<dim>`: each condition's values on the row
/// nearest its phase, empty elsewhere (so that a figure of the file shows
/// the conditions with the blend).
pub(crate) fn blend_table(model: &Cnmp, r: &Blend, conditions: &[Observation]) -> Table {
    let info = model.info();
    let mut header = vec!["t".to_string()];
    header.extend(info.tp_names.iter().cloned());
    header.extend(value_header(model));
    header.extend(info.value_names.iter().map(|n| format!("cond_{n}")));
    let mut table = Table::new(header);
    let d_y = r.trajectory.d_y;
    let t = &r.trajectory.t;
    let nearest = |c: &Observation| {
        (0..t.len()).min_by(|&a, &b| (t[a] - c.t).abs().total_cmp(&(t[b] - c.t).abs()))
    };
    let rows: Vec<Option<usize>> = conditions.iter().map(nearest).collect();
    for (i, &ti) in t.iter().enumerate() {
        let mut row = vec![num(ti)];
        row.extend(r.path[i].tp.iter().map(|v| num(*v)));
        for k in 0..d_y {
            row.push(num(r.trajectory.mean_at(i)[k]));
            row.push(num(r.trajectory.std_at(i)[k]));
        }
        match rows.iter().position(|&c| c == Some(i)) {
            Some(c) => row.extend(conditions[c].y.iter().map(|v| num(*v))),
            None => row.extend(std::iter::repeat_n(String::new(), d_y)),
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

/// The CSV of a stitched trajectory: `t`, `skill`, then mean and std per
/// dimension.
pub(crate) fn trajectory_table(
    tr: &Trajectory,
    skills: &[Skill],
    names: &[String],
    prefix: Option<(&str, &str)>,
) -> Table {
    let mut header = Vec::new();
    if prefix.is_some() {
        header.extend(["sequence".to_string(), "skills".to_string()]);
    }
    header.extend(["t".to_string(), "skill".to_string()]);
    header.extend(
        names
            .iter()
            .flat_map(|n| [format!("{n}_mean"), format!("{n}_std")]),
    );
    let mut table = Table::new(header);
    fill_trajectory(&mut table, tr, skills, prefix);
    table
}

pub(crate) fn fill_trajectory(
    table: &mut Table,
    tr: &Trajectory,
    skills: &[Skill],
    prefix: Option<(&str, &str)>,
) {
    for i in 0..tr.len() {
        let mut row = Vec::new();
        if let Some((id, seq)) = prefix {
            row.extend([id.to_string(), seq.to_string()]);
        }
        row.extend([num(tr.t[i]), skills[tr.skill[i]].name.clone()]);
        for (m, s) in tr.mean(i).iter().zip(tr.std(i)) {
            row.extend([num(*m), num(*s)]);
        }
        table.push(row);
    }
}

pub(crate) fn summary(plan: &Plan, seconds: f64) -> serde_json::Value {
    json!({
        "plan": plan.skills,
        "expanded": plan.stats.expanded,
        "pruned": plan.stats.pruned,
        "leaves": plan.stats.leaves,
        "sequences_kept": plan.stats.sequences_kept,
        "seconds": seconds,
    })
}

/// The table in text, on stdout.
pub(crate) fn print_table(r: &EvalReport) {
    // The smoothness columns: the group's worst prediction against its
    // demo (1: as smooth as the demo), `-` where it was not measured.
    println!(
        "{:<14} {:<12} {:>6} {:>11} {:>11} {:>11} {:>13} {:>11}",
        "kind", "tp", "demos", "MSE", "MAE", "RMSE", "v-jump/demo", "jerk/demo"
    );
    for (kind, groups) in [
        ("demonstrated", &r.demonstrated),
        ("interpolated", &r.interpolated),
    ] {
        for g in groups {
            let (jump, jerk) = match g.metrics.smoothness {
                Some(s) => (
                    format!("{:.3}", s.velocity_jump_ratio),
                    format!("{:.3}", s.jerk_ratio),
                ),
                None => ("-".into(), "-".into()),
            };
            println!(
                "{:<14} {:<12} {:>6} {:>11.3e} {:>11.3e} {:>11.3e} {:>13} {:>11}",
                kind, g.tp, g.demos, g.metrics.mse, g.metrics.mae, g.metrics.rmse, jump, jerk
            );
        }
    }
    // Orientation groups: the geodesic angle, radians (the table above
    // holds the other dimensions).
    let any = r
        .demonstrated
        .iter()
        .chain(&r.interpolated)
        .any(|g| !g.metrics.orientation.is_empty());
    if any {
        println!(
            "{:<14} {:<12} {:<20} {:>13} {:>13}",
            "kind", "tp", "orientation", "mean angle", "RMS angle"
        );
        for (kind, groups) in [
            ("demonstrated", &r.demonstrated),
            ("interpolated", &r.interpolated),
        ] {
            for g in groups {
                for a in &g.metrics.orientation {
                    println!(
                        "{:<14} {:<12} {:<20} {:>9.3e} rad {:>9.3e} rad",
                        kind, g.tp, a.group, a.mean, a.rms
                    );
                }
            }
        }
    }
}
