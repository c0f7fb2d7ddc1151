//! `cnmp plan`: chain a model's skills from a start state, and the planning
//! part of `cnmp demo` (thesis figs. 4.20 and 4.21).

use std::path::PathBuf;
use std::time::Instant;

use cnmp_core::{Cnmp, Predictor, Skill};
use concat_planner::{
    pruners_from_specs, JunctionSource, PlanConfig, Planner, StateGoal, Strategy,
};
use serde_json::json;

use crate::args::{setting, skill};
use crate::error::{CliError, CliResult};
use crate::plot::plan as plan_plot;
use crate::report::{summary, trajectory_table};
use crate::util::parse_f64_list;

/// Chain skills from a start state: a search tree with pruning.
#[derive(clap::Args, Debug)]
pub(crate) struct Args {
    /// Model file written by `cnmp train`.
    #[arg(long)]
    model: PathBuf,
    /// A skill `NAME=TP`, with task parameters `a,b,...`; repeat for more.
    /// Without any, the skills stored in the model are used.
    #[arg(long = "skill", value_name = "NAME=TP", value_parser = skill)]
    skills: Vec<Skill>,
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
    /// Tolerance of the goal: the pose distance for `--goal` (Euclidean
    /// without orientation groups), per dimension for `--goal-dims`
    /// [default: 0.05].
    #[arg(long)]
    tol: Option<f64>,
    /// Pose distance weight: the length (in the data's units) one radian of
    /// turn counts as in `|dp| + rho * angle(dq)`, the distance of the goal
    /// and the junctions of a model with orientation groups [default: the
    /// model's recorded weight].
    #[arg(long)]
    rho: Option<f64>,
    /// A forbidden state, as a conjunction of clauses `NAME OP VALUE` joined
    /// by `&`, `OP` one of `=`, `!=`, `<`, `>`: a step whose predicted start
    /// or end satisfies every clause is pruned. `"left_arm=1 & right_arm=1"`
    /// forbids both arms in the centre. Repeat for more.
    #[arg(long = "constraint", value_name = "CLAUSES")]
    constraints: Vec<String>,
    /// Marks a dimension as a discrete world dimension with these levels,
    /// `NAME=L1:L2:...` (for example `object=0:1:2`); repeat for more.
    /// A model whose data gave levels (a manifest's `levels`, the `two-arms` set) has them without it.
    #[arg(long = "levels", value_name = "NAME=L1:L2:...", value_parser = setting::<env_state::Levels>("--levels"))]
    levels: Vec<env_state::Levels>,
    /// Prunes a step whose predicted start moves a world dimension by more
    /// than THETA from the state (the action expects another world).
    #[arg(long, value_name = "THETA")]
    world_jump: Option<f64>,
    /// Largest number of skills in a row (3 for the thesis's `max_depth=2`; 1 to 1024).
    #[arg(long)]
    depth: usize,
    /// Arithmetic of the search's predictions: `f32` (the model in single
    /// precision: faster, its states within f32's rounding of the data's
    /// scale) or `f64` (the model as trained).
    #[arg(long, default_value = "f32", value_parser = setting::<cnmp_core::Precision>("--precision"))]
    precision: cnmp_core::Precision,
    /// Search strategy: exhaustive, bfs, astar or beam:K.
    #[arg(long, default_value = "exhaustive", value_parser = setting::<Strategy>("--strategy"))]
    strategy: Strategy,
    /// Pruner `junction:THETA`, `sequence:THETA` or `std:S`; repeat to
    /// combine (a step is pruned when any of them prunes it). Without a
    /// `junction:` one, a step whose start is more than 0.1 of a
    /// dimension's spread in the training demos (recorded in the model)
    /// from where the last one ended is pruned; `--prune none` turns every
    /// pruner off, that default included.
    #[arg(long = "prune", value_name = "KIND:VALUE")]
    prune: Vec<String>,
    /// Node budget: a search whose tree could grow past it, or past the
    /// memory the machine has available, is refused.
    #[arg(long, default_value_t = 10_000_000)]
    max_nodes: u64,
    /// Points per skill in the output trajectory (2 to 100000).
    #[arg(long, default_value_t = 200)]
    steps: usize,
    /// How the output trajectory meets each skill's start: `auto` bends
    /// every skill through where the last one ended with the model's
    /// pass-through length (no jump at a junction), a kernel length uses
    /// that one, `off` writes the skills as the search predicted them.
    #[arg(long, default_value = "auto", allow_negative_numbers = true, value_parser = setting::<cnmp_core::PassThroughSetting>("--junctions"))]
    junctions: cnmp_core::PassThroughSetting,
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

fn state_arg(s: &str, flag: &str, names: &[String]) -> CliResult<Vec<f64>> {
    let v = parse_f64_list(s, flag)?;
    match cnmp_core::count_mismatch(v.len(), "values", names) {
        Some(m) => Err(CliError::input(format!("{flag}: {m}"))),
        None => Ok(v),
    }
}

/// The world of a model's dimensions as its data described them (world
/// dimensions and discrete levels), with the `--levels` ones marked
/// discrete on top.
fn world_of(
    info: &cnmp_core::ModelInfo,
    names: &[String],
    levels: &[env_state::Levels],
) -> CliResult<env_state::World> {
    let mut world = if names == info.value_names.as_slice() {
        env_state::World::of_model(info)?
    } else {
        env_state::World::new(names.iter().cloned())?
    };
    for l in levels {
        world = world.with_levels(l)?;
    }
    Ok(world)
}

pub(crate) fn run(a: Args) -> CliResult {
    let model = Cnmp::load(&a.model)?;
    let skills = if a.skills.is_empty() {
        model.info().skills.clone()
    } else {
        a.skills.clone()
    };
    let predictor = cnmp_core::AnyCnmp::new(model.clone(), a.precision);
    search(&a, &model, Planner::new(predictor, skills)?)
}

/// The search of `cnmp plan` with `planner`'s predictor.
fn search<P: Predictor>(a: &Args, model: &Cnmp, planner: Planner<P>) -> CliResult {
    let mut planner = planner.with_names(model.info().value_names.clone())?;
    let names = planner.names().to_vec();
    let start = state_arg(&a.start, "--start", &names)?;
    let strategy = a.strategy;
    let mut warning = None;
    let metric = model.info().pose_distance(a.rho)?;
    let (pruners, source) = pruners_from_specs(&a.prune, model.info(), &metric)?;
    for p in pruners {
        planner = planner.prune(p);
    }
    let mut junction = match &source {
        JunctionSource::Off => json!({"source": "none"}),
        JunctionSource::Given => json!({"source": "flag"}),
        JunctionSource::NoRanges => {
            warning = Some(format!(
                "warning: {} records no value ranges (trained by an older build): no default junction pruning; pass --prune junction:THETA",
                a.model.display()
            ));
            json!({"source": "none", "reason": "the model records no value ranges"})
        }
        JunctionSource::Default {
            fraction,
            tolerance,
        } => json!({
            "source": "default",
            "fraction": fraction,
            "tolerance": tolerance
                .iter()
                .map(|x| if x.is_finite() { json!(x) } else { json!(null) })
                .collect::<Vec<_>>(),
        }),
        JunctionSource::DefaultPose { fraction, theta } => json!({
            "source": "default",
            "fraction": fraction,
            "pose_distance": theta,
            "rho": metric.rho(),
        }),
        _ => json!({"source": "unknown"}),
    };
    if !matches!(source, JunctionSource::Off) {
        // The skills whose start region the junction checks.
        junction["start_regions"] = json!(model.info().starts.len());
    }
    let world = world_of(model.info(), &names, &a.levels)?;
    for c in &a.constraints {
        planner = planner.prune(env_state::Constraint::parse(&world, c)?);
    }
    if let Some(theta) = a.world_jump {
        planner = planner.prune(env_state::WorldJump::for_model(
            &world,
            model.info(),
            theta,
        )?);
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
            planner = planner.goal(StateGoal::pose(goal, metric.clone(), tol.unwrap_or(0.05))?);
        }
        (None, Some(_)) => return Err(CliError::input("--tol needs a --goal or --goal-dims")),
        (None, None) => {}
    }
    let planner = planner.config(PlanConfig {
        depth: a.depth,
        strategy,
        max_nodes: a.max_nodes,
        steps: a.steps,
        junctions: a.junctions,
        ..PlanConfig::default()
    });
    let clock = Instant::now();
    let plan = planner.plan(&start)?;
    let seconds = clock.elapsed().as_secs_f64();
    if let Some(w) = warning {
        eprintln!("{w}");
    }
    if plan.trajectory_reaches_goal == Some(false) {
        eprintln!(
            "warning: the trajectory, each skill run from where the last one ended (--junctions {}), ends outside the goal that the search's predictions reach; --junctions off writes the searched predictions",
            a.junctions
        );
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
        v["trajectory_reaches_goal"] = json!(plan.trajectory_reaches_goal);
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
