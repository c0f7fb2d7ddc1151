//! `cnmp.plan`: chain the model's skills from a start state to a goal.

use cnmp_core::{Cnmp, PassThroughSetting, Predictor, Skill};
use concat_planner::{
    pruners_from_specs, JunctionSource, PlanConfig, Planner, StateGoal, Strategy,
};
use env_state::{Constraint, DimGoal, World, WorldJump};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{to_matrix, vector};
use crate::errors::{value_error, Error, Result};
use crate::model::PyModel;
use crate::wrap::Wrap;

/// Everything a plan needs, as plain values (built with the GIL held,
/// searched without it).
struct Request {
    skills: Option<Vec<Skill>>,
    start: Vec<f64>,
    goal: Option<Vec<f64>>,
    goal_dims: Option<Vec<(String, f64)>>,
    tol: f64,
    config: PlanConfig,
    prune: Vec<String>,
    constraints: Vec<String>,
    levels: Vec<(String, Vec<f64>)>,
    world_jump: Option<f64>,
    precision: cnmp_core::Precision,
}

enum Failure {
    Planner(concat_planner::Error),
    Env(env_state::Error),
    Input(String),
}

impl From<concat_planner::Error> for Failure {
    fn from(e: concat_planner::Error) -> Self {
        Failure::Planner(e)
    }
}

impl From<env_state::Error> for Failure {
    fn from(e: env_state::Error) -> Self {
        Failure::Env(e)
    }
}

/// What Python gets back.
struct Outcome {
    found: bool,
    plan: Vec<String>,
    cost: f64,
    expanded: u64,
    pruned: u64,
    leaves: u64,
    sequences_kept: u64,
    prune_counts: Vec<(String, u64)>,
    t: Vec<f64>,
    skill: Vec<String>,
    mean: Vec<f64>,
    std: Vec<f64>,
    names: Vec<String>,
    junction: JunctionSource,
    /// How many skills have a recorded start region the junction checks.
    start_regions: usize,
    reaches_goal: Option<bool>,
}

fn search<P: Predictor>(
    model: &Cnmp,
    planner: Planner<P>,
    r: &Request,
) -> Result<Outcome, Failure> {
    let mut planner = planner.with_names(model.info().value_names.clone())?;
    let names = planner.names().to_vec();
    if let Some(m) = cnmp_core::count_mismatch(r.start.len(), "values", &names) {
        return Err(Failure::Input(format!("start: {m}")));
    }
    let (pruners, junction) = pruners_from_specs(
        &r.prune,
        model.info(),
        &model
            .info()
            .pose_distance(None)
            .map_err(concat_planner::Error::from)?,
    )?;
    for p in pruners {
        planner = planner.prune(p);
    }
    let mut world = World::of_model(model.info())?;
    for (name, levels) in &r.levels {
        world = world.with_levels(&env_state::Levels {
            name: name.clone(),
            levels: levels.clone(),
        })?;
    }
    for c in &r.constraints {
        planner = planner.prune(Constraint::parse(&world, c)?);
    }
    if let Some(theta) = r.world_jump {
        planner = planner.prune(WorldJump::for_model(&world, model.info(), theta)?);
    }
    if let Some(dims) = &r.goal_dims {
        let dims: Vec<(&str, f64)> = dims.iter().map(|(n, v)| (n.as_str(), *v)).collect();
        planner = planner.goal(DimGoal::new(&world, &dims, r.tol)?);
    } else if let Some(goal) = &r.goal {
        if let Some(m) = cnmp_core::count_mismatch(goal.len(), "values", &names) {
            return Err(Failure::Input(format!("goal: {m}")));
        }
        planner = planner.goal(StateGoal::euclidean(goal.clone(), r.tol)?);
    }
    let planner = planner.config(r.config.clone());
    let plan = planner.plan(&r.start)?;
    let skills = planner.skills();
    let tr = &plan.trajectory;
    Ok(Outcome {
        found: plan.found,
        plan: plan.skills.clone(),
        cost: plan.cost,
        expanded: plan.stats.expanded,
        pruned: plan.stats.pruned,
        leaves: plan.stats.leaves,
        sequences_kept: plan.stats.sequences_kept,
        prune_counts: plan
            .stats
            .prune_counts
            .iter()
            .map(|(k, v)| (k.clone(), *v))
            .collect(),
        t: tr.t.clone(),
        skill: tr.skill.iter().map(|&i| skills[i].name.clone()).collect(),
        mean: tr.mean.clone(),
        std: tr.std.clone(),
        names,
        junction,
        start_regions: model.info().starts.len(),
        reaches_goal: plan.trajectory_reaches_goal,
    })
}

fn run(model: &Cnmp, r: &Request) -> Result<Outcome, Failure> {
    let skills = r
        .skills
        .clone()
        .unwrap_or_else(|| model.info().skills.clone());
    let predictor = cnmp_core::AnyCnmp::new(model.clone(), r.precision);
    search(model, Planner::new(predictor, skills)?, r)
}

fn parse_goal_dims(arg: &Bound<'_, PyAny>) -> PyResult<Vec<(String, f64)>> {
    if let Ok(text) = arg.extract::<String>() {
        return text
            .split(',')
            .map(|part| {
                let (n, v) = part
                    .split_once('=')
                    .ok_or_else(|| value_error(format!("goal_dims: `{part}` is not NAME=VALUE")))?;
                let v: f64 = v.trim().parse().map_err(|_| {
                    value_error(format!("goal_dims: `{}` is not a number", v.trim()))
                })?;
                Ok((n.trim().to_string(), v))
            })
            .collect();
    }
    let d = arg
        .cast::<PyDict>()
        .map_err(|_| value_error("goal_dims: expected a dict NAME -> VALUE or `NAME=VALUE,...`"))?;
    d.iter()
        .map(|(k, v)| {
            let name: String = k
                .extract()
                .map_err(|_| value_error("goal_dims: names must be strings"))?;
            let value: f64 = v
                .extract()
                .map_err(|_| value_error(format!("goal_dims: {name}: expected a number")))?;
            Ok((name, value))
        })
        .collect()
}

/// A dict NAME -> numbers (in its order), or a sequence of (NAME, numbers)
/// pairs, as `keyword` gives it; anything else a `TypeError` naming it.
fn named_lists(v: &Bound<'_, PyAny>, keyword: &str) -> PyResult<Vec<(String, Vec<f64>)>> {
    let pairs = match v.cast::<PyDict>() {
        Ok(d) => d.items().into_any(),
        Err(_) => v.clone(),
    };
    pairs.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "{keyword}: expected a dict NAME -> list of numbers, got {}",
            v.get_type()
                .name()
                .map_or_else(|_| "?".into(), |n| n.to_string())
        ))
    })
}

/// Chains the model's skills from `start` with a search tree.
///
/// start: the start state, one value per dimension (data units).
/// goal: a goal state (Euclidean distance within `tol`), or None.
/// goal_dims: a goal on some dimensions only, a dict NAME -> VALUE (or
///     "NAME=VALUE,..."), each within `tol` (a discrete dimension read at
///     its nearest level).
/// depth: the largest number of skills in a row.
/// strategy: "exhaustive", "bfs", "astar" or "beam:K"; default "bfs" with a
///     goal, "exhaustive" without.
/// prune: pruner specs "junction:THETA", "sequence:THETA", "std:S"; without
///     a junction spec, junctions are pruned by default at 0.1 of each
///     dimension's spread in the training demos; ["none"] turns every
///     pruner off.
/// constraints: forbidden states "NAME OP VALUE & ..." (OP =, !=, <, >).
/// levels: a dict NAME -> levels marking discrete world dimensions.
/// world_jump: prune a step whose start moves a world dimension by more.
/// skills: a dict NAME -> task parameters (default: the model's skills).
/// precision: "f32" (the model's single-precision copy) or "f64".
/// junctions: how the trajectory meets each skill's start: "auto" (each
///     skill bent through where the last one ended, by the model's
///     pass-through length: no jump at a junction), a kernel length, or
///     "off" (the skills as the search predicted them).
///
/// Returns a dict: "found", "plan" (skill names), "cost", "expanded",
/// "pruned", "leaves", "sequences_kept", "prune_counts", "junction" (where
/// the junction pruning came from), "trajectory_reaches_goal" (with a
/// goal: whether the trajectory's last row reaches it; else None), "t" (P,),
/// "skill" (P names), "trajectory" and "std" (P, d_y), "names".
#[pyfunction]
#[pyo3(signature = (model, start, goal=None, goal_dims=None, tol=0.05, depth=4, strategy=None, prune=None, constraints=None, levels=None, world_jump=None, skills=None, precision=Wrap(cnmp_core::Precision::F32), max_nodes=10_000_000, steps=200, junctions=Wrap(PassThroughSetting::Auto)))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn plan<'py>(
    py: Python<'py>,
    model: &PyModel,
    start: &Bound<'py, PyAny>,
    goal: Option<&Bound<'py, PyAny>>,
    goal_dims: Option<&Bound<'py, PyAny>>,
    tol: f64,
    depth: usize,
    strategy: Option<Wrap<Strategy>>,
    prune: Option<Vec<String>>,
    constraints: Option<Vec<String>>,
    levels: Option<&Bound<'py, PyAny>>,
    world_jump: Option<f64>,
    skills: Option<&Bound<'py, PyAny>>,
    precision: Wrap<cnmp_core::Precision>,
    max_nodes: u64,
    steps: usize,
    junctions: Wrap<PassThroughSetting>,
) -> Result<Bound<'py, PyDict>> {
    let goal = goal
        .filter(|g| !g.is_none())
        .map(|g| vector(g, "goal"))
        .transpose()?;
    let goal_dims = goal_dims
        .filter(|g| !g.is_none())
        .map(parse_goal_dims)
        .transpose()?;
    if goal.is_some() && goal_dims.is_some() {
        return Err(value_error("give goal or goal_dims, not both").into());
    }
    let strategy: Strategy = match strategy {
        Some(s) => s.0,
        None if goal.is_some() || goal_dims.is_some() => Strategy::Bfs,
        None => Strategy::Exhaustive,
    };
    let precision = precision.0;
    let skills = skills.map(|s| named_lists(s, "skills")).transpose()?;
    let levels = levels.map(|l| named_lists(l, "levels")).transpose()?;
    let r = Request {
        skills: skills.map(|s| s.into_iter().map(|(name, tp)| Skill { name, tp }).collect()),
        start: vector(start, "start")?,
        goal,
        goal_dims,
        tol,
        config: PlanConfig {
            depth,
            strategy,
            max_nodes,
            steps,
            junctions: junctions.0,
            ..PlanConfig::default()
        },
        prune: prune.unwrap_or_default(),
        constraints: constraints.unwrap_or_default(),
        levels: levels.unwrap_or_default(),
        world_jump,
        precision,
    };
    let m = std::sync::Arc::clone(&model.inner);
    let o = py.detach(|| run(&m, &r)).map_err(|e| match e {
        Failure::Planner(e) => Error::from(e),
        Failure::Env(e) => Error::from(e),
        Failure::Input(s) => value_error(s).into(),
    })?;
    let out = PyDict::new(py);
    out.set_item("found", o.found)?;
    out.set_item("plan", o.plan)?;
    out.set_item("cost", o.cost)?;
    out.set_item("expanded", o.expanded)?;
    out.set_item("pruned", o.pruned)?;
    out.set_item("leaves", o.leaves)?;
    out.set_item("sequences_kept", o.sequences_kept)?;
    let counts = PyDict::new(py);
    for (k, v) in o.prune_counts {
        counts.set_item(k, v)?;
    }
    out.set_item("prune_counts", counts)?;
    let (p, d) = (o.t.len(), o.names.len());
    out.set_item("t", numpy::PyArray1::from_vec(py, o.t))?;
    out.set_item("skill", o.skill)?;
    out.set_item("trajectory", to_matrix(py, p, d, o.mean)?)?;
    out.set_item("std", to_matrix(py, p, d, o.std)?)?;
    out.set_item("names", o.names)?;
    let junction = PyDict::new(py);
    let off = matches!(o.junction, JunctionSource::Off);
    match o.junction {
        JunctionSource::Off => junction.set_item("source", "none")?,
        JunctionSource::Given => junction.set_item("source", "given")?,
        JunctionSource::NoRanges => {
            junction.set_item("source", "none")?;
            junction.set_item("reason", "the model records no value ranges")?;
        }
        JunctionSource::Default {
            fraction,
            tolerance,
        } => {
            junction.set_item("source", "default")?;
            junction.set_item("fraction", fraction)?;
            junction.set_item("tolerance", tolerance)?;
        }
        JunctionSource::DefaultPose { fraction, theta } => {
            junction.set_item("source", "default")?;
            junction.set_item("fraction", fraction)?;
            junction.set_item("pose_distance", theta)?;
        }
        _ => junction.set_item("source", "unknown")?,
    }
    if !off {
        junction.set_item("start_regions", o.start_regions)?;
    }
    out.set_item("junction", junction)?;
    out.set_item("trajectory_reaches_goal", o.reaches_goal)?;
    Ok(out)
}
