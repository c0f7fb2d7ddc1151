//! `cnmp plan`: chain a model's skills from a start state, and the planning
//! part of `cnmp demo` (thesis figs. 4.20 and 4.21).

use std::path::{Path, PathBuf};
use std::time::Instant;

use cnmp_core::{Cnmp, CnmpF32, Predictor, Skill};
use concat_planner::{
    parse_pruner, Junction, Plan, PlanConfig, Planner, Sequence, StateGoal, Strategy, Trajectory,
};
use serde_json::json;

use crate::error::{CliError, CliResult};
use crate::plan_plot;
use crate::util::{num, parse_f64_list, Table};

impl From<concat_planner::Error> for CliError {
    fn from(e: concat_planner::Error) -> Self {
        match e {
            concat_planner::Error::Core(e) => CliError::from(e),
            // Every other planner error is a setting or an input to fix.
            e => CliError::input(e),
        }
    }
}

impl From<env_state::Error> for CliError {
    fn from(e: env_state::Error) -> Self {
        match e {
            env_state::Error::Planner(e) => CliError::from(e),
            e => CliError::input(e),
        }
    }
}

/// Chain skills from a start state: a search tree with pruning.
#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// Model file written by `cnmp train`.
    #[arg(long)]
    model: PathBuf,
    /// A skill `NAME=TP`, with task parameters `a,b,...`; repeat for more.
    /// Without any, the skills stored in the model are used.
    #[arg(long = "skill", value_name = "NAME=TP")]
    skills: Vec<String>,
    /// Start state `v1,v2,...`, one value per dimension, in the data's units.
    #[arg(long)]
    start: String,
    /// Goal state `v1,v2,...`; without it, every sequence of the full depth
    /// is enumerated and the plan is the kept one of lowest cost.
    #[arg(long)]
    goal: Option<String>,
    /// A goal on some dimensions only, `NAME=VALUE[,NAME=VALUE...]` (for
    /// example `object=2`); the others are free. Each named dimension must be
    /// within `--tol`; a discrete one (see `--levels`) is read at its nearest
    /// level first.
    #[arg(long, value_name = "NAME=VALUE,...", conflicts_with = "goal")]
    goal_dims: Option<String>,
    /// Tolerance of the goal: Euclidean for `--goal`, per dimension for
    /// `--goal-dims` [default: 0.05].
    #[arg(long)]
    tol: Option<f64>,
    /// A forbidden state, as a conjunction of clauses `NAME OP VALUE` joined
    /// by `&`, `OP` one of `=`, `!=`, `<`, `>`: a step whose predicted start
    /// or end satisfies every clause is pruned. `"left_arm=1 & right_arm=1"`
    /// forbids both arms in the centre. Repeat for more.
    #[arg(long = "constraint", value_name = "CLAUSES")]
    constraints: Vec<String>,
    /// Marks a dimension as a discrete world dimension with these levels,
    /// `NAME=L1:L2:...` (for example `object=0:1:2`); repeat for more.
    /// A model whose data gave levels (a manifest's `levels`, the `two-arms` set) has them without it.
    #[arg(long = "levels", value_name = "NAME=L1:L2:...")]
    levels: Vec<String>,
    /// Prunes a step whose predicted start moves a world dimension by more
    /// than THETA from the state (the action expects another world).
    #[arg(long, value_name = "THETA")]
    world_jump: Option<f64>,
    /// Largest number of skills in a row (3 for the thesis's `max_depth=2`; 1 to 1024).
    #[arg(long)]
    depth: usize,
    /// Arithmetic of the search's predictions: `f32` (the model's
    /// single-precision copy, about twice as fast; states within about 1e-6
    /// of the data's scale) or `f64` (the model as trained).
    #[arg(long, default_value = "f32")]
    precision: String,
    /// Search strategy: exhaustive, bfs, astar or beam:K.
    #[arg(long, default_value = "exhaustive")]
    strategy: String,
    /// Pruner `junction:THETA`, `sequence:THETA` or `std:S`; repeat to
    /// combine (a step is pruned when any of them prunes it). Without a
    /// `junction:` one, a step whose start is more than 0.1 of a
    /// dimension's spread in the training demos (recorded in the model)
    /// from where the last one ended is pruned; `--prune none` turns every
    /// pruner off, that default included.
    #[arg(long = "prune", value_name = "KIND:VALUE")]
    prune: Vec<String>,
    /// Node budget: a search whose tree could grow past it is refused.
    #[arg(long, default_value_t = 10_000_000)]
    max_nodes: u64,
    /// Points per skill in the output trajectory (2 to 100000).
    #[arg(long, default_value_t = 200)]
    steps: usize,
    /// Output CSV: `t` over the whole plan, `skill`, then `<dim>_mean`,
    /// `<dim>_std` per dimension.
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    format: crate::recorder_out::OutputFormat,
    /// Also draw the search tree as a PNG (nodes coloured by status,
    /// pruned nodes as crosses with their reasons counted in the legend).
    #[arg(long, value_name = "PNG")]
    tree: Option<PathBuf>,
    /// Print a JSON summary as the last line of stdout.
    #[arg(long)]
    json: bool,
}

/// Parses `NAME=a,b,...`.
fn parse_skill(s: &str) -> CliResult<Skill> {
    s.parse::<Skill>()
        .map_err(|e| CliError::input(format!("--{e}")))
}

fn state_arg(s: &str, flag: &str, names: &[String]) -> CliResult<Vec<f64>> {
    let v = parse_f64_list(s, flag)?;
    if v.len() != names.len() {
        return Err(CliError::input(format!(
            "{flag}: {} values given, the model has {} ({})",
            v.len(),
            names.len(),
            names.join(", ")
        )));
    }
    Ok(v)
}

/// The world of a model's dimensions as its data described them (world
/// dimensions and discrete levels), with the `--levels` ones marked
/// discrete on top.
fn world_of(
    info: &cnmp_core::ModelInfo,
    names: &[String],
    levels: &[String],
) -> CliResult<env_state::World> {
    let mut world = if names == info.value_names.as_slice() {
        env_state::World::of_model(info)?
    } else {
        env_state::World::new(names.iter().cloned())?
    };
    for spec in levels {
        let (name, ls) = spec.split_once('=').ok_or_else(|| {
            CliError::input(format!(
                "--levels `{spec}`: expected NAME=L1:L2:..., for example object=0:1:2"
            ))
        })?;
        let ls = ls
            .split(':')
            .map(|l| {
                l.trim().parse::<f64>().map_err(|_| {
                    CliError::input(format!("--levels `{spec}`: `{l}` is not a number"))
                })
            })
            .collect::<CliResult<Vec<_>>>()?;
        world = world.mark(name.trim(), env_state::Kind::Discrete(ls))?;
    }
    Ok(world)
}

/// The CSV of a stitched trajectory: `t`, `skill`, then mean and std per
/// dimension.
fn trajectory_table(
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

fn fill_trajectory(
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

fn summary(plan: &Plan, seconds: f64) -> serde_json::Value {
    json!({
        "plan": plan.skills,
        "expanded": plan.stats.expanded,
        "pruned": plan.stats.pruned,
        "leaves": plan.stats.leaves,
        "sequences_kept": plan.stats.sequences_kept,
        "seconds": seconds,
    })
}

pub(crate) fn run(a: Args) -> CliResult {
    let model = Cnmp::load(&a.model)?;
    let skills = if a.skills.is_empty() {
        model.info().skills.clone()
    } else {
        a.skills
            .iter()
            .map(|s| parse_skill(s))
            .collect::<CliResult<Vec<_>>>()?
    };
    match a.precision.as_str() {
        "f32" => search(&a, &model, Planner::new(model.to_f32(), skills)?),
        "f64" => search(&a, &model, Planner::new(&model, skills)?),
        other => Err(CliError::input(format!(
            "--precision: `{other}` is not f32 or f64"
        ))),
    }
}

/// The search of `cnmp plan` with `planner`'s predictor.
fn search<P: Predictor>(a: &Args, model: &Cnmp, planner: Planner<P>) -> CliResult {
    let mut planner = planner.with_names(model.info().value_names.clone())?;
    let names = planner.names().to_vec();
    let start = state_arg(&a.start, "--start", &names)?;
    let strategy: Strategy = a.strategy.parse()?;
    let mut warning = None;
    let none = a.prune.iter().any(|s| s.trim() == "none");
    if none && a.prune.len() > 1 {
        return Err(CliError::input(
            "--prune none turns every pruner off; give it alone",
        ));
    }
    let explicit_junction = a.prune.iter().any(|s| s.trim().starts_with("junction"));
    for spec in a.prune.iter().filter(|_| !none) {
        planner = planner.prune(parse_pruner(spec)?);
    }
    let ranges = &model.info().ranges;
    let junction = if none {
        json!({"source": "none"})
    } else if explicit_junction {
        json!({"source": "flag"})
    } else if ranges.is_empty() {
        warning = Some(format!(
            "warning: {} records no value ranges (trained by an older build): no default junction pruning; pass --prune junction:THETA",
            a.model.display()
        ));
        json!({"source": "none", "reason": "the model records no value ranges"})
    } else {
        let j = Junction::from_ranges(ranges, concat_planner::DEFAULT_JUNCTION_FRACTION)?;
        let tol = match j.tolerance() {
            concat_planner::Tolerance::PerDim(v) => v
                .iter()
                .map(|x| if x.is_finite() { json!(x) } else { json!(null) })
                .collect::<Vec<_>>(),
            _ => Vec::new(),
        };
        planner = planner.prune(j);
        json!({
            "source": "default",
            "fraction": concat_planner::DEFAULT_JUNCTION_FRACTION,
            "tolerance": tol,
        })
    };
    let world = world_of(model.info(), &names, &a.levels)?;
    for c in &a.constraints {
        planner = planner.prune(env_state::Constraint::parse(&world, c)?);
    }
    if let Some(theta) = a.world_jump {
        planner = planner.prune(env_state::WorldJump::new(&world, theta)?);
    }
    match (&a.goal, a.tol) {
        _ if a.goal_dims.is_some() => {
            let text = a.goal_dims.as_deref().unwrap_or_default();
            planner = planner.goal(env_state::DimGoal::parse(
                &world,
                text,
                a.tol.unwrap_or(0.05),
            )?);
        }
        (Some(g), tol) => {
            let goal = state_arg(g, "--goal", &names)?;
            planner = planner.goal(StateGoal::euclidean(goal, tol.unwrap_or(0.05))?);
        }
        (None, Some(_)) => return Err(CliError::input("--tol needs a --goal or --goal-dims")),
        (None, None) => {}
    }
    let planner = planner.config(PlanConfig {
        depth: a.depth,
        strategy,
        max_nodes: a.max_nodes,
        steps: a.steps,
        ..PlanConfig::default()
    });
    let clock = Instant::now();
    let plan = planner.plan(&start)?;
    let seconds = clock.elapsed().as_secs_f64();
    if let Some(w) = warning {
        eprintln!("{w}");
    }
    if plan.found {
        if a.format.is_recorder() {
            a.format
                .write_recorder(&a.out, &plan.trajectory.t, &names, &plan.trajectory.mean)?;
        } else {
            trajectory_table(&plan.trajectory, planner.skills(), &names, None).write(&a.out)?;
        }
    }
    if let Some(png) = &a.tree {
        let title = format!(
            "cnmp plan: {} ({})",
            planner.settings().strategy,
            a.prune.join(" ")
        );
        plan_plot::tree(png, &title, &plan.tree, planner.skills(), &names)?;
    }
    if a.json {
        let mut v = summary(&plan, seconds);
        v["junction"] = junction;
        println!("{v}");
    } else {
        println!(
            "plan: {}",
            if plan.skills.is_empty() {
                "(none)".to_string()
            } else {
                plan.skills.join(" -> ")
            }
        );
        println!(
            "expanded {}, pruned {}, leaves {}, sequences kept {}, {:.3} s",
            plan.stats.expanded,
            plan.stats.pruned,
            plan.stats.leaves,
            plan.stats.sequences_kept,
            seconds
        );
        for (pruner, n) in &plan.stats.prune_counts {
            println!("  pruned by {pruner}: {n}");
        }
    }
    if !plan.found {
        let why = if a.goal.is_some() || a.goal_dims.is_some() {
            format!("no plan reaches the goal within {} skills", a.depth)
        } else {
            "every sequence was pruned".to_string()
        };
        return Err(CliError::failure(format!(
            "{why} (expanded {}, pruned {})",
            plan.stats.expanded, plan.stats.pruned
        )));
    }
    Ok(())
}

/// The thesis's concatenation example on a model trained on `updown`: every
/// sequence of `up` and `down` from y = 0 to depth 4 (fig. 4.20), and those
/// a junction pruner keeps (fig. 4.21). Writes CSVs and PNGs into `out_dir`
/// and returns a summary.
pub(crate) fn demo(model: &Cnmp, out_dir: &Path) -> CliResult<serde_json::Value> {
    const DEPTH: usize = 4;
    const THETA: f64 = 0.1;
    std::fs::create_dir_all(out_dir).map_err(crate::error::io_err(out_dir))?;
    let start = vec![0.0; model.config().d_y];
    // The model's stored skills (`up` and `down` for a model trained on updown).
    let base =
        || -> CliResult<Planner<CnmpF32>> { Ok(Planner::for_model_f32(model)?.depth(DEPTH)) };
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

/// The thesis's two-arm example (table 4.4) on a model trained on
/// `two-arms`: from [0, 0, 2] to the object at 2, with both arms in the
/// centre forbidden, by BFS and A*. Writes the plan's CSV and a PNG of the
/// world state over time along it into `out_dir`, and returns a summary.
pub(crate) fn two_arms_demo(model: &Cnmp, out_dir: &Path) -> CliResult<serde_json::Value> {
    const THETA: f64 = 0.2;
    std::fs::create_dir_all(out_dir).map_err(crate::error::io_err(out_dir))?;
    let world = env_state::World::two_arms();
    let start = [0.0, 0.0, 2.0];
    let mut runs = serde_json::Map::new();
    let mut drawn = None;
    for strategy in [Strategy::Bfs, Strategy::AStar] {
        let planner = Planner::for_model_f32(model)?
            .prune(Junction::new(THETA)?)
            .prune(env_state::WorldJump::new(&world, THETA)?)
            .prune(env_state::Constraint::parse(
                &world,
                "left_arm=1 & right_arm=1",
            )?)
            .goal(env_state::DimGoal::parse(&world, "object=2", 0.1)?)
            .strategy(strategy)
            .depth(6);
        let plan = planner.plan(&start)?;
        println!(
            "two-arms {strategy}: {} (expanded {}, pruned {})",
            if plan.found {
                plan.skills.join(" -> ")
            } else {
                "(none)".into()
            },
            plan.stats.expanded,
            plan.stats.pruned
        );
        runs.insert(strategy.to_string(), summary(&plan, 0.0));
        if plan.found && drawn.is_none() {
            drawn = Some((plan, planner.skills().to_vec()));
        }
    }
    if let Some((plan, skills)) = drawn {
        let names = world.names();
        trajectory_table(&plan.trajectory, &skills, &names, None)
            .write(&out_dir.join("two_arms_plan.csv"))?;
        let tr = &plan.trajectory;
        let series = (0..names.len())
            .map(|k| {
                crate::plot::Series::line(
                    names[k].clone(),
                    (0..tr.len()).map(|i| (tr.t[i], tr.mean(i)[k])).collect(),
                    crate::plot::PALETTE[k],
                )
            })
            .collect();
        let title = format!("two-arms plan: {}", plan.skills.join(", "));
        crate::plot::line_panels(
            &out_dir.join("two_arms_world.png"),
            &[(
                title,
                "t (one unit per skill)".into(),
                "position (0 left, 1 centre, 2 right)".into(),
                series,
            )],
            (1100, 500),
        )?;
    }
    Ok(serde_json::Value::Object(runs))
}

#[cfg(test)]
mod tests {
    use super::*;
    use cnmp_core::{CnmpConfig, ModelInfo};

    #[test]
    fn demo_writes_its_figures() {
        let mut info = ModelInfo::unnamed(1, 1);
        info.value_names = vec!["y".into()];
        info.skills = vec![
            Skill {
                name: "up".into(),
                tp: vec![1.0],
            },
            Skill {
                name: "down".into(),
                tp: vec![2.0],
            },
        ];
        let config = CnmpConfig {
            encoder_hidden: vec![16],
            representation: 16,
            decoder_hidden: vec![16],
            ..Default::default()
        };
        let model = Cnmp::new(config, 1).unwrap().with_info(info).unwrap();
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

    #[test]
    fn skills_parse() {
        let s = parse_skill("line=1,0,0").unwrap();
        assert_eq!(s.name, "line");
        assert_eq!(s.tp, [1.0, 0.0, 0.0]);
        assert!(parse_skill("line").is_err());
        assert!(parse_skill("=1").is_err());
        assert!(parse_skill("a=x").is_err());
    }
}
