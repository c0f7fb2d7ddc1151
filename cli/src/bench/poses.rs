//! `cnmp bench poses`: held-out orientation and position error on demos
//! with orientation groups, against Markley's mean and a ProMP
//! (`cnmp_bench::poses`), with the sign-flip experiment's switches.

use std::path::PathBuf;

use cnmp_bench::poses::{self, PoseConfig};
use cnmp_train::{Dataset, TrainConfig};
use serde_json::json;

use crate::error::{CliError, CliResult};

/// Leave one demo out on pose data: CNMP, Markley's mean and ProMP.
#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// A folder of demos with orientation groups (a manifest's
    /// `orientation`, or the recorder layout's quaternion columns); with
    /// several skills, one network learns them all and each skill's
    /// baselines see only its own demos.
    #[arg(
        long,
        required_unless_present = "lasa_like",
        conflicts_with = "lasa_like"
    )]
    data: Option<PathBuf>,
    /// A LASA shape folder, made into the LASA-like orientation set (the
    /// path's heading and tilts as a unit quaternion).
    #[arg(long)]
    lasa_like: Option<PathBuf>,
    /// Keep only the first N demos (by file name).
    #[arg(long)]
    demos: Option<usize>,
    /// Training steps of each fold.
    #[arg(long, default_value_t = 3000)]
    steps: u64,
    /// Training seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Negate random runs of each demo's quaternions first (seeded, one to
    /// three sign changes per demo), as real recordings flip.
    #[arg(long)]
    flip_seed: Option<u64>,
    /// Learn the four quaternion numbers as plain values (no group).
    #[arg(long)]
    plain: bool,
    /// Print one JSON line.
    #[arg(long)]
    json: bool,
}

pub(crate) fn run(a: Args) -> CliResult {
    let mut data = match (&a.data, &a.lasa_like) {
        (Some(dir), _) => Dataset::from_dir(dir, None)?,
        (None, Some(dir)) => poses::lasa_poses(&Dataset::from_dir(dir, None)?)?,
        (None, None) => return Err(CliError::input("give --data DIR or --lasa-like DIR")),
    };
    if let Some(n) = a.demos {
        data.demos.truncate(n);
    }
    let groups = data.orientations.clone();
    if groups.is_empty() {
        return Err(CliError::input(
            "--data: the demos have no orientation group (name one with `orientation` in a manifest)",
        ));
    }
    let mut negated = 0;
    if let Some(seed) = a.flip_seed {
        let (flipped, n) = poses::flip_signs(&data, &groups, seed);
        negated = n;
        data = flipped;
        if !a.plain {
            data.set_orientations(groups.clone())?;
        }
    }
    let config = PoseConfig {
        train: TrainConfig {
            steps: a.steps,
            validate_every: (a.steps / 3).max(1),
            seed: a.seed,
            ..TrainConfig::default()
        },
        plain: a.plain,
        ..PoseConfig::default()
    };
    if !a.json {
        eprintln!(
            "{} demos, {} orientation group(s), {} steps per fold{}{}",
            data.demos.len(),
            groups.len(),
            a.steps,
            a.flip_seed.map_or(String::new(), |s| format!(
                ", {negated} rows' quaternions negated (seed {s})"
            )),
            if a.plain { ", four plain numbers" } else { "" }
        );
    }
    let folds = poses::run(&data, &groups, &config)?;
    let names: Vec<&str> = groups
        .iter()
        .map(|g| data.value_names[g[0]].as_str())
        .collect();
    if a.json {
        let per_group: Vec<_> = (0..groups.len())
            .map(|g| {
                let (c, m, p) = poses::mean_angles(&folds, g);
                json!({"group": names[g], "cnmp": c, "markley_mean": m, "promp": p})
            })
            .collect();
        let n = folds.len().max(1) as f64;
        let folds_json: Vec<_> = folds
            .iter()
            .map(|f| {
                json!({"held_out": f.held_out, "skill": f.skill, "cnmp_angle": f.cnmp.angle, "markley_angle": f.markley.angle,
                       "promp_angle": f.promp.angle, "cnmp_rmse": f.cnmp.rmse, "mean_rmse": f.markley.rmse,
                       "promp_rmse": f.promp.rmse, "cnmp_start_angle": f.cnmp_start_angle})
            })
            .collect();
        let skills: Vec<_> = poses::by_skill(&folds)
            .iter()
            .map(|s| {
                let groups: Vec<_> = s
                    .angles
                    .iter()
                    .zip(&s.below)
                    .enumerate()
                    .map(|(g, ((c, m, p), (bm, bp)))| {
                        json!({"group": names[g], "cnmp": c, "markley_mean": m, "promp": p,
                               "cnmp_below_markley": bm, "cnmp_below_promp": bp})
                    })
                    .collect();
                json!({"skill": s.skill, "folds": s.folds, "orientation": groups,
                       "position": {"cnmp": s.rmse.0, "mean_demo": s.rmse.1, "promp": s.rmse.2}})
            })
            .collect();
        println!(
            "{}",
            json!({
                "orientation": per_group,
                "skills": skills,
                "position": {
                    "cnmp": folds.iter().map(|f| f.cnmp.rmse).sum::<f64>() / n,
                    "mean_demo": folds.iter().map(|f| f.markley.rmse).sum::<f64>() / n,
                    "promp": folds.iter().map(|f| f.promp.rmse).sum::<f64>() / n,
                },
                "negated": negated,
                "plain": a.plain,
                "folds": folds_json,
            })
        );
        return Ok(());
    }
    for f in &folds {
        for (g, name) in names.iter().enumerate() {
            println!(
                "{} {name}: CNMP {:.4} rad (start {:.1e}), Markley mean {:.4}, ProMP {:.4}; other dims RMSE CNMP {:.4}, mean {:.4}, ProMP {:.4}",
                f.held_out,
                f.cnmp.angle[g],
                f.cnmp_start_angle[g],
                f.markley.angle[g],
                f.promp.angle[g],
                f.cnmp.rmse,
                f.markley.rmse,
                f.promp.rmse
            );
        }
    }
    let skills = poses::by_skill(&folds);
    if skills.len() > 1 {
        for s in &skills {
            for (g, name) in names.iter().enumerate() {
                let ((c, m, p), (bm, bp)) = (s.angles[g], s.below[g]);
                println!(
                    "skill {} {name}: CNMP {c:.4} rad, Markley mean {m:.4}, ProMP {p:.4} (CNMP below them on {bm} and {bp} of {} folds)",
                    s.skill.as_deref().unwrap_or("-"),
                    s.folds
                );
            }
        }
    }
    for (g, name) in names.iter().enumerate() {
        let (c, m, p) = poses::mean_angles(&folds, g);
        println!("mean {name}: CNMP {c:.4} rad, Markley mean {m:.4}, ProMP {p:.4}");
    }
    Ok(())
}
