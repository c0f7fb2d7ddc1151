//! The planning part of `cnmp demo`: every sequence of `up` and `down`
//! (thesis fig. 4.20) and those a junction pruner keeps (fig. 4.21).

use std::path::Path;

use cnmp_core::{AnyCnmp, Cnmp, Precision};
use concat_planner::{Junction, Plan, Planner, Sequence, Trajectory};
use serde_json::json;

use crate::error::CliResult;
use crate::plot::plan as plan_plot;
use crate::report::{fill_trajectory, trajectory_table};

/// The thesis's concatenation example on a model trained on `updown`: every
/// sequence of `up` and `down` from y = 0 to depth 4 (fig. 4.20), and those
/// a junction pruner keeps (fig. 4.21). Writes CSVs and PNGs into `out_dir`
/// and returns a summary.
pub(crate) fn demo(model: &Cnmp, out_dir: &Path) -> CliResult<serde_json::Value> {
    const DEPTH: usize = 4;
    const THETA: f64 = 0.1;
    std::fs::create_dir_all(out_dir).map_err(crate::error::io_err(out_dir))?;
    let start = vec![0.0; cnmp_core::Predictor::d_y(&model)];
    // The model's stored skills (`up` and `down` for a model trained on updown).
    let base = || -> CliResult<Planner<AnyCnmp>> {
        Ok(Planner::for_model(model, Precision::F32)?.depth(DEPTH))
    };
    let all_planner = base()?;
    let skills = all_planner.skills().to_vec();
    let names = all_planner.names().to_vec();
    let all = all_planner.plan(&start)?;
    let kept_planner = base()?.prune(Junction::new(THETA)?);
    let kept = kept_planner.plan(&start)?;
    let seq = base()?.prune(Sequence::new(THETA)?).plan(&start)?;

    let label = |plan: &Plan, id| {
        plan.tree
            .skills_to(id)
            .iter()
            .map(|&i| skills[i].name.as_str())
            .collect::<Vec<_>>()
            .join(",")
    };
    let mut files = Vec::new();
    for (stem, planner, plan, title) in [
        (
            "plan_all",
            &all_planner,
            &all,
            format!(
                "All {} sequences of depth {DEPTH} (fig. 4.20)",
                all.kept.len()
            ),
        ),
        (
            "plan_kept",
            &kept_planner,
            &kept,
            format!(
                "Kept by junction:{THETA}: {} of {} (fig. 4.21)",
                kept.stats.sequences_kept, kept.stats.leaves
            ),
        ),
    ] {
        let trs = planner.trajectories_of(&plan.tree, &plan.kept)?;
        let labels: Vec<String> = plan.kept.iter().map(|&id| label(plan, id)).collect();
        let mut table = trajectory_table(&Trajectory::default(), &skills, &names, Some(("", "")));
        for (i, (tr, l)) in trs.iter().zip(&labels).enumerate() {
            fill_trajectory(&mut table, tr, &skills, Some((&i.to_string(), l)));
        }
        let csv = out_dir.join(format!("{stem}_sequences.csv"));
        table.write(&csv)?;
        let png = out_dir.join(format!("{stem}_sequences.png"));
        plan_plot::sequences(&png, &title, &trs, &labels, &names)?;
        let tree_png = out_dir.join(format!("{stem}_tree.png"));
        plan_plot::tree(&tree_png, &title, &plan.tree, &skills, &names)?;
        files.extend([csv, png, tree_png]);
    }
    let tree_csv = out_dir.join("plan_tree.csv");
    plan_plot::tree_table(&kept.tree, &skills, &names).write(&tree_csv)?;
    files.push(tree_csv);
    Ok(json!({
        "start": start,
        "depth": DEPTH,
        "skills": skills.iter().map(|s| s.name.clone()).collect::<Vec<_>>(),
        "sequences": all.stats.leaves,
        "pruner": format!("junction:{THETA}"),
        "expanded": kept.stats.expanded,
        "pruned": kept.stats.pruned,
        "sequences_kept": kept.stats.sequences_kept,
        "kept": kept.kept.iter().map(|&id| label(&kept, id)).collect::<Vec<_>>(),
        "plan": kept.skills,
        "sequence_filter": {
            "pruner": format!("sequence:{THETA}"),
            "sequences_kept": seq.stats.sequences_kept,
            "pruned": seq.stats.pruned,
        },
        "files": files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>(),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn demo_writes_its_figures() {
        let model = super::super::untrained_updown(1);
        let dir = tempfile::tempdir().unwrap();
        let v = demo(&model, dir.path()).unwrap();
        assert_eq!(v["sequences"], 16);
        for f in v["files"].as_array().unwrap() {
            let p = Path::new(f.as_str().unwrap());
            assert!(p.metadata().unwrap().len() > 0, "{}", p.display());
        }
        assert!(dir.path().join("plan_all_tree.png").exists());
        assert!(dir.path().join("plan_kept_sequences.png").exists());
    }
}
