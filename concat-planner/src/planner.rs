//! The planner: settings, strategies and the batched expansion.

use std::cmp::Ordering;
use std::collections::{BTreeMap, BinaryHeap};
use std::fmt;

use cnmp_core::{Batch, Cnmp, CnmpF32, Prediction, Predictor, Skill};
use ordered_float::OrderedFloat;

use crate::error::{Error, Result};
use crate::goal::{max_abs, Goal};
use crate::heuristic::{Heuristic, StepCost, StepsToGoal, UnitCost};
use crate::pruner::{Candidate, Decision, Pruner};
use crate::trajectory::Trajectory;
use crate::tree::{Node, NodeId, NodeStatus, SearchTree};

/// How the tree is searched.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Strategy {
    /// Depth-first to the full depth (the thesis's `n_a^d` sequences), with
    /// an early stop at the first goal reached.
    #[default]
    Exhaustive,
    /// Breadth-first, stopping at the first depth where a goal is reached:
    /// a plan with the fewest skills.
    Bfs,
    /// A* with a [`Heuristic`]; needs a goal.
    AStar,
    /// Breadth-first keeping the `k` best nodes of each depth (by cost plus
    /// heuristic, then smoothness).
    Beam(usize),
}

impl Strategy {
    /// The name used on the command line (`beam` for any width).
    pub fn name(&self) -> &'static str {
        match self {
            Strategy::Exhaustive => "exhaustive",
            Strategy::Bfs => "bfs",
            Strategy::AStar => "astar",
            Strategy::Beam(_) => "beam",
        }
    }
}

impl fmt::Display for Strategy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Strategy::Beam(k) => write!(f, "beam:{k}"),
            s => f.write_str(s.name()),
        }
    }
}

impl std::str::FromStr for Strategy {
    type Err = Error;

    /// `exhaustive`, `bfs`, `astar` or `beam:K`.
    fn from_str(s: &str) -> Result<Self> {
        let bad = |reason: String| Error::InvalidSetting {
            name: "strategy",
            reason,
        };
        match s.trim() {
            "exhaustive" | "dfs" => Ok(Strategy::Exhaustive),
            "bfs" => Ok(Strategy::Bfs),
            "astar" | "a*" => Ok(Strategy::AStar),
            other => match other.strip_prefix("beam:") {
                Some(k) => match k.trim().parse::<usize>() {
                    Ok(k) if k >= 1 => Ok(Strategy::Beam(k)),
                    _ => Err(bad(format!(
                        "`{other}`: the beam width must be a whole number of at least 1"
                    ))),
                },
                None => Err(bad(format!(
                    "unknown strategy `{other}` (expected exhaustive, bfs, astar or beam:K)"
                ))),
            },
        }
    }
}

/// Settings of a search. `Default` gives the thesis example's values.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanConfig {
    /// Largest number of skills in a sequence (thesis: 3, its `max_depth=2`
    /// counting from 0).
    pub depth: usize,
    /// How the tree is searched.
    pub strategy: Strategy,
    /// Largest number of nodes a search may build; a search whose tree could
    /// grow past it is refused before any work.
    pub max_nodes: u64,
    /// Points per skill of the whole trajectories (the plan's, and those of
    /// pruners that ask for them).
    pub steps: usize,
    /// Largest number of condition sets in one prediction call; the children
    /// of a frontier are predicted in as few calls as this allows.
    pub batch: usize,
    /// Whether the search ends at the first goal reached.
    pub stop_at_goal: bool,
    /// Whether to predict the plan's stitched trajectory ([`Plan::trajectory`]
    /// stays empty without it; [`Planner::trajectory_of`] gives it later).
    pub trajectory: bool,
}

impl Default for PlanConfig {
    fn default() -> Self {
        PlanConfig {
            depth: 3,
            strategy: Strategy::Exhaustive,
            max_nodes: 10_000_000,
            steps: 200,
            batch: 8192,
            stop_at_goal: true,
            trajectory: true,
        }
    }
}

/// Largest search depth (skills in a row).
pub const MAX_DEPTH: usize = 1024;
/// Largest number of trajectory points per skill.
pub const MAX_STEPS: usize = 100_000;

impl PlanConfig {
    /// Checks every setting.
    pub fn validate(&self) -> Result<()> {
        let bad = |name, reason: &str| {
            Err(Error::InvalidSetting {
                name,
                reason: reason.to_string(),
            })
        };
        if self.depth == 0 {
            return bad(
                "depth",
                "must be at least 1 (the number of skills in a row)",
            );
        }
        if self.depth > MAX_DEPTH {
            return Err(Error::InvalidSetting {
                name: "depth",
                reason: format!(
                    "{} is outside 1..={MAX_DEPTH} (the number of skills in a row)",
                    self.depth
                ),
            });
        }
        if !(2..=MAX_STEPS).contains(&self.steps) {
            return Err(Error::InvalidSetting {
                name: "steps",
                reason: format!(
                    "{} is outside 2..={MAX_STEPS} (points per skill in the trajectory)",
                    self.steps
                ),
            });
        }
        if self.batch == 0 {
            return bad("batch", "must be at least 1");
        }
        if self.strategy == Strategy::Beam(0) {
            return bad("strategy", "the beam width must be at least 1");
        }
        Ok(())
    }

    /// Upper bound of the number of nodes (root included) a search with
    /// `n_skills` skills can build, saturating at `u64::MAX`.
    pub fn node_bound(&self, n_skills: usize) -> u64 {
        let n = n_skills as u64;
        let mut total: u64 = 1;
        let mut level: u64 = 1;
        for d in 0..self.depth {
            let parents = match self.strategy {
                Strategy::Beam(k) if level > 1 => level.min(k as u64),
                _ => level,
            };
            let next = parents.saturating_mul(n);
            if next == level || total == u64::MAX {
                // Every remaining level has `level` nodes (a beam, one
                // skill, none) or the count is saturated: no need to loop
                // through a depth of up to usize::MAX.
                let rest = (self.depth - d) as u64;
                return total.saturating_add(next.saturating_mul(rest));
            }
            level = next;
            total = total.saturating_add(level);
        }
        total
    }
}

/// Counts of a search.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Stats {
    /// Skill applications predicted: children generated, pruned ones
    /// included (3 skills to depth 8 unpruned: 9,840).
    pub expanded: u64,
    /// Children removed by a pruner.
    pub pruned: u64,
    /// Sequences ruled on: kept nodes at the full depth, goal nodes, and for
    /// each pruned node the full-depth sequences it stands for. With no goal
    /// and no stop this is `n_skills^depth`.
    pub leaves: u64,
    /// Sequences kept: goal nodes with a goal, unpruned full-depth nodes
    /// without.
    pub sequences_kept: u64,
    /// Children kept by the pruners but cut by a beam.
    pub out_of_beam: u64,
    /// Prediction calls made.
    pub batches: u64,
    /// Whether a pruner stopped the search.
    pub stopped: bool,
    /// Number of prunes per pruner name.
    pub prune_counts: BTreeMap<String, u64>,
}

/// The result of a search.
#[derive(Clone, Debug)]
pub struct Plan {
    /// Whether a plan was found (a goal reached, or with no goal a kept
    /// full-depth sequence).
    pub found: bool,
    /// The skills of the plan, in order (empty when none was found, or when
    /// the start already reaches the goal).
    pub skills: Vec<String>,
    /// Their indices in [`Planner::skills`].
    pub skill_indices: Vec<usize>,
    /// The plan's cost.
    pub cost: f64,
    /// The plan's last node.
    pub best: Option<NodeId>,
    /// Every kept sequence's last node (goal nodes with a goal, kept
    /// full-depth nodes without), in the order found.
    pub kept: Vec<NodeId>,
    /// The plan's stitched trajectory, `steps` rows per skill.
    pub trajectory: Trajectory,
    /// The tree built, pruned nodes included.
    pub tree: SearchTree,
    /// Counts.
    pub stats: Stats,
}

/// Chains skills of a model into plans.
///
/// Applying a skill from a state conditions the model on that state at
/// t = 0 with the skill's task parameters; the end state is the prediction at
/// t = 1. Built with [`Planner::new`] or [`Planner::for_model`], then set up
/// with the builder methods, then run with [`Planner::plan`].
pub struct Planner<P> {
    predictor: P,
    skills: Vec<Skill>,
    names: Vec<String>,
    pruners: Vec<Box<dyn Pruner>>,
    goal: Option<Box<dyn Goal>>,
    heuristic: Box<dyn Heuristic>,
    cost: Box<dyn StepCost>,
    config: PlanConfig,
}

impl<P> fmt::Debug for Planner<P> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Planner")
            .field("skills", &self.skills)
            .field("names", &self.names)
            .field("pruners", &self.pruners.len())
            .field("goal", &self.goal.is_some())
            .field("config", &self.config)
            .finish_non_exhaustive()
    }
}

impl<'m> Planner<&'m Cnmp> {
    /// A planner over a trained model, with its stored skills and dimension
    /// names.
    pub fn for_model(model: &'m Cnmp) -> Result<Self> {
        Planner::new(model, model.info().skills.clone())?
            .with_names(model.info().value_names.clone())
    }
}

impl Planner<CnmpF32> {
    /// A planner over the single-precision copy of a trained model
    /// ([`Cnmp::to_f32`]), with its stored skills and dimension names: the
    /// same search at about twice the speed of [`Planner::for_model`], its
    /// states within about `1e-6` of the data's scale of the `f64` model's.
    pub fn for_model_f32(model: &Cnmp) -> Result<Self> {
        Planner::new(model.to_f32(), model.info().skills.clone())?
            .with_names(model.info().value_names.clone())
    }
}

impl<P: Predictor> Planner<P> {
    /// A planner over any predictor with these skills; dimensions are
    /// named `y0, y1, ...` until [`Planner::with_names`].
    pub fn new(predictor: P, skills: Vec<Skill>) -> Result<Self> {
        let d_y = predictor.d_y();
        let mut p = Planner {
            predictor,
            skills: Vec::new(),
            names: (0..d_y).map(|i| format!("y{i}")).collect(),
            pruners: Vec::new(),
            goal: None,
            heuristic: Box::new(StepsToGoal),
            cost: Box::new(UnitCost),
            config: PlanConfig::default(),
        };
        p.set_skills(skills)?;
        Ok(p)
    }

    fn set_skills(&mut self, skills: Vec<Skill>) -> Result<()> {
        if skills.is_empty() {
            return Err(Error::NoSkills);
        }
        let d_tp = self.predictor.d_tp();
        for (i, s) in skills.iter().enumerate() {
            if s.tp.len() != d_tp {
                return Err(Error::DimensionMismatch {
                    what: format!("task parameters of skill `{}`", s.name),
                    expected: d_tp,
                    found: s.tp.len(),
                });
            }
            if s.tp.iter().any(|v| !v.is_finite()) {
                return Err(Error::NonFinite {
                    what: "skill task parameters",
                    index: i,
                });
            }
            if skills[..i].iter().any(|o| o.name == s.name) {
                return Err(Error::DuplicateSkill {
                    name: s.name.clone(),
                });
            }
        }
        self.skills = skills;
        Ok(())
    }

    /// Replaces the skills.
    pub fn with_skills(mut self, skills: Vec<Skill>) -> Result<Self> {
        self.set_skills(skills)?;
        Ok(self)
    }

    /// Names the state dimensions.
    pub fn with_names(mut self, names: Vec<String>) -> Result<Self> {
        if names.len() != self.predictor.d_y() {
            return Err(Error::DimensionMismatch {
                what: "dimension names".into(),
                expected: self.predictor.d_y(),
                found: names.len(),
            });
        }
        self.names = names;
        Ok(self)
    }

    /// Adds a pruner; a candidate is pruned when any pruner prunes it.
    pub fn prune(mut self, pruner: impl Pruner + 'static) -> Self {
        self.pruners.push(Box::new(pruner));
        self
    }

    /// Sets the goal.
    pub fn goal(mut self, goal: impl Goal + 'static) -> Self {
        self.goal = Some(Box::new(goal));
        self
    }

    /// Sets the A* heuristic (default [`StepsToGoal`]).
    pub fn heuristic(mut self, h: impl Heuristic + 'static) -> Self {
        self.heuristic = Box::new(h);
        self
    }

    /// Sets the cost of a step (default [`UnitCost`]).
    pub fn cost(mut self, c: impl StepCost + 'static) -> Self {
        self.cost = Box::new(c);
        self
    }

    /// Replaces all the search settings.
    pub fn config(mut self, config: PlanConfig) -> Self {
        self.config = config;
        self
    }

    /// Sets the depth.
    pub fn depth(mut self, depth: usize) -> Self {
        self.config.depth = depth;
        self
    }

    /// Sets the strategy.
    pub fn strategy(mut self, s: Strategy) -> Self {
        self.config.strategy = s;
        self
    }

    /// The skills.
    pub fn skills(&self) -> &[Skill] {
        &self.skills
    }

    /// The names of the state dimensions.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The search settings.
    pub fn settings(&self) -> &PlanConfig {
        &self.config
    }

    /// The predictor.
    pub fn predictor(&self) -> &P {
        &self.predictor
    }

    /// Index of the state dimension called `name`.
    pub fn dim(&self, name: &str) -> Result<usize> {
        self.names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| Error::UnknownDimension {
                name: name.to_string(),
                known: self.names.join(", "),
            })
    }

    /// Index of the skill called `name`.
    pub fn skill_index(&self, name: &str) -> Result<usize> {
        self.skills
            .iter()
            .position(|s| s.name == name)
            .ok_or_else(|| Error::UnknownSkill {
                name: name.to_string(),
                known: self
                    .skills
                    .iter()
                    .map(|s| s.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }

    fn check_state(&self, state: &[f64], what: &'static str) -> Result<()> {
        let d = self.predictor.d_y();
        if state.len() != d {
            return Err(Error::DimensionMismatch {
                what: format!("{what} ({})", self.names.join(", ")),
                expected: d,
                found: state.len(),
            });
        }
        if let Some(index) = state.iter().position(|v| !v.is_finite()) {
            return Err(Error::NonFinite { what, index });
        }
        Ok(())
    }

    /// Searches from `start` and returns the plan with its tree and counts.
    pub fn plan(&self, start: &[f64]) -> Result<Plan> {
        self.config.validate()?;
        self.check_state(start, "start state")?;
        if self.config.strategy == Strategy::AStar && self.goal.is_none() {
            return Err(Error::GoalRequired { strategy: "astar" });
        }
        let bound = self.config.node_bound(self.skills.len());
        if bound > self.config.max_nodes {
            return Err(Error::NodeBudget {
                bound,
                budget: self.config.max_nodes,
                skills: self.skills.len(),
                depth: self.config.depth,
            });
        }
        let mut s = Search::new(self, start);
        match self.config.strategy {
            Strategy::AStar => s.astar()?,
            strategy => {
                if !s.root_reaches_goal() {
                    match strategy {
                        Strategy::Exhaustive => s.exhaustive()?,
                        Strategy::Bfs => s.bfs()?,
                        Strategy::Beam(k) => s.beam(k)?,
                        Strategy::AStar => unreachable!("handled above"),
                    }
                }
            }
        }
        let Search {
            tree, stats, kept, ..
        } = s;
        let best = kept.iter().copied().min_by(|&a, &b| {
            let (na, nb) = (tree.node(a), tree.node(b));
            (
                OrderedFloat(na.cost),
                OrderedFloat(na.worst_gap),
                na.depth,
                a,
            )
                .cmp(&(
                    OrderedFloat(nb.cost),
                    OrderedFloat(nb.worst_gap),
                    nb.depth,
                    b,
                ))
        });
        let (skill_indices, trajectory, cost) = match best {
            Some(b) => (
                tree.skills_to(b),
                if self.config.trajectory {
                    self.trajectory_of(&tree, b)?
                } else {
                    Trajectory::default()
                },
                tree.node(b).cost,
            ),
            None => (Vec::new(), Trajectory::default(), 0.0),
        };
        Ok(Plan {
            found: best.is_some(),
            skills: skill_indices
                .iter()
                .map(|&i| self.skills[i].name.clone())
                .collect(),
            skill_indices,
            cost,
            best,
            kept,
            trajectory,
            tree,
            stats,
        })
    }

    fn phases(&self) -> Vec<f64> {
        let n = self.config.steps.max(2);
        (0..n).map(|i| i as f64 / (n - 1) as f64).collect()
    }

    /// The stitched trajectory of the path from the root of `tree` to `node`:
    /// each skill conditioned on the state its parent node holds, in one
    /// prediction call.
    pub fn trajectory_of(&self, tree: &SearchTree, node: NodeId) -> Result<Trajectory> {
        Ok(self
            .trajectories_of(tree, &[node])?
            .pop()
            .unwrap_or_default())
    }

    /// The stitched trajectories of many nodes of `tree`, in one prediction
    /// call.
    pub fn trajectories_of(&self, tree: &SearchTree, nodes: &[NodeId]) -> Result<Vec<Trajectory>> {
        let phases = self.phases();
        let mut batch = Batch::new(self.predictor.d_tp(), self.predictor.d_y());
        let paths: Vec<Vec<NodeId>> = nodes.iter().map(|&n| tree.path(n)).collect();
        for path in &paths {
            for w in path.windows(2) {
                let skill = &self.skills[tree.node(w[1]).skill.expect("child has a skill")];
                batch.begin_set();
                batch.observe(0.0, &skill.tp, &tree.node(w[0]).state)?;
                for &t in &phases {
                    batch.query(t, &skill.tp)?;
                }
            }
        }
        let pred = if batch.n_sets() > 0 {
            self.predictor.predict(&batch)?
        } else {
            Prediction::default()
        };
        let mut set = 0;
        let mut out = Vec::with_capacity(paths.len());
        for path in &paths {
            let mut tr = Trajectory {
                d_y: self.predictor.d_y(),
                ..Default::default()
            };
            for (i, w) in path.windows(2).enumerate() {
                let skill = tree.node(w[1]).skill.expect("child has a skill");
                for (q, &t) in pred.set_range(set).zip(&phases) {
                    tr.push_row(i as f64 + t, skill, pred.mean(q), pred.std(q));
                }
                if i > 0 {
                    tr.junctions.push(i as f64);
                }
                set += 1;
            }
            out.push(tr);
        }
        Ok(out)
    }

    /// The trajectory of `skills` (indices) chained from `start`, each
    /// conditioned on the predicted end of the one before (one prediction
    /// call per skill).
    pub fn stitch(&self, start: &[f64], skills: &[usize]) -> Result<Trajectory> {
        self.check_state(start, "start state")?;
        let phases = self.phases();
        let mut tr = Trajectory {
            d_y: self.predictor.d_y(),
            ..Default::default()
        };
        let mut state = start.to_vec();
        let mut batch = Batch::new(self.predictor.d_tp(), self.predictor.d_y());
        let mut pred = Prediction::default();
        for (i, &si) in skills.iter().enumerate() {
            let skill = self.skills.get(si).ok_or_else(|| Error::InvalidSetting {
                name: "skills",
                reason: format!("skill index {si} out of range ({})", self.skills.len()),
            })?;
            batch.clear();
            batch.begin_set();
            batch.observe(0.0, &skill.tp, &state)?;
            for &t in &phases {
                batch.query(t, &skill.tp)?;
            }
            self.predictor.predict_into(&batch, &mut pred)?;
            for (q, &t) in phases.iter().enumerate() {
                tr.push_row(i as f64 + t, si, pred.mean(q), pred.std(q));
            }
            if i > 0 {
                tr.junctions.push(i as f64);
            }
            state = pred.mean(phases.len() - 1).to_vec();
        }
        Ok(tr)
    }
}

/// What a generated child turned out to be.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Class {
    Goal,
    Leaf,
    Open,
}

struct Search<'p, P> {
    planner: &'p Planner<P>,
    tree: SearchTree,
    stats: Stats,
    kept: Vec<NodeId>,
    batch: Batch,
    pred: Prediction,
    phases: Vec<f64>,
    needs_traj: bool,
    max_step: f64,
    /// `n_skills^(depth - d)` for each depth `d`, saturating.
    below: Vec<u64>,
}

impl<'p, P: Predictor> Search<'p, P> {
    fn new(planner: &'p Planner<P>, start: &[f64]) -> Self {
        let needs_traj = planner.pruners.iter().any(|p| p.needs_trajectory());
        let phases = if needs_traj {
            planner.phases()
        } else {
            vec![0.0, 1.0]
        };
        let depth = planner.config.depth;
        let n = planner.skills.len() as u64;
        let below = (0..=depth)
            .map(|d| (0..depth - d).fold(1u64, |acc, _| acc.saturating_mul(n)))
            .collect();
        Search {
            planner,
            tree: SearchTree::new(start),
            stats: Stats::default(),
            kept: Vec::new(),
            batch: Batch::new(planner.predictor.d_tp(), planner.predictor.d_y()),
            pred: Prediction::default(),
            phases,
            needs_traj,
            max_step: 0.0,
            below,
        }
    }

    fn goal(&self) -> Option<&dyn Goal> {
        self.planner.goal.as_deref()
    }

    fn root_reaches_goal(&mut self) -> bool {
        let root = self.tree.root();
        if self
            .goal()
            .is_some_and(|g| g.reached(&self.tree.node(root).state))
        {
            self.mark(root, Class::Goal);
            true
        } else {
            false
        }
    }

    fn parents_per_call(&self) -> usize {
        (self.planner.config.batch / self.planner.skills.len()).max(1)
    }

    /// Generates every child of `parents` in one prediction call; returns
    /// those no pruner removed, in order (parent by parent, skill by skill).
    fn expand(&mut self, parents: &[NodeId]) -> Result<Vec<NodeId>> {
        let planner = self.planner;
        let skills = &planner.skills;
        let d = planner.predictor.d_y();
        self.batch.clear();
        for &p in parents {
            for skill in skills {
                self.batch.begin_set();
                self.batch
                    .observe(0.0, &skill.tp, &self.tree.node(p).state)?;
                for &t in &self.phases {
                    self.batch.query(t, &skill.tp)?;
                }
            }
        }
        planner
            .predictor
            .predict_into(&self.batch, &mut self.pred)?;
        self.stats.batches += 1;
        let mut kept = Vec::with_capacity(parents.len() * skills.len());
        let mut set = 0;
        for &p in parents {
            self.tree.set_status(p, NodeStatus::Expanded);
            for (si, skill) in skills.iter().enumerate() {
                let r = self.pred.set_range(set);
                set += 1;
                let (q0, q1) = (r.start, r.end - 1);
                let parent = self.tree.node(p);
                let cand = Candidate {
                    tree: &self.tree,
                    parent: p,
                    skill_index: si,
                    skill,
                    depth: parent.depth + 1,
                    from: &parent.state,
                    start_mean: self.pred.mean(q0),
                    start_std: self.pred.std(q0),
                    end_mean: self.pred.mean(q1),
                    end_std: self.pred.std(q1),
                    segment: self
                        .needs_traj
                        .then(|| &self.pred.mean[q0 * d..(q1 + 1) * d]),
                    names: &planner.names,
                };
                self.stats.expanded += 1;
                if let Some(g) = planner.goal.as_deref() {
                    self.max_step = self.max_step.max(g.step_length(cand.from, cand.end_mean));
                }
                let decision = planner.pruners.decide(&cand);
                let step_cost = match decision {
                    Decision::Keep => {
                        let c = planner.cost.cost(&cand);
                        if !(c >= 0.0 && c.is_finite()) {
                            return Err(Error::InvalidSetting {
                                name: "cost",
                                reason: format!(
                                    "step cost {c} of skill `{}` is not finite and at least 0",
                                    skill.name
                                ),
                            });
                        }
                        c
                    }
                    _ => 0.0,
                };
                let gap = max_abs(cand.start_mean, cand.from);
                let node = Node {
                    state: cand.end_mean.to_vec(),
                    skill: Some(si),
                    depth: cand.depth,
                    cost: parent.cost + step_cost,
                    start_mean: cand.start_mean.to_vec(),
                    start_std: cand.start_std.to_vec(),
                    end_std: cand.end_std.to_vec(),
                    junction_gap: gap,
                    worst_gap: parent.worst_gap.max(gap),
                    status: NodeStatus::Open,
                };
                match decision {
                    Decision::Keep => kept.push(self.tree.add_child(p, node)),
                    Decision::Prune(reason) => {
                        self.stats.pruned += 1;
                        self.stats.leaves =
                            self.stats.leaves.saturating_add(self.below[node.depth]);
                        *self
                            .stats
                            .prune_counts
                            .entry(reason.pruner.clone())
                            .or_default() += 1;
                        let id = self.tree.add_child(p, node);
                        self.tree.set_status(id, NodeStatus::Pruned(reason));
                    }
                    Decision::Stop => {
                        self.stats.stopped = true;
                        return Ok(kept);
                    }
                }
            }
        }
        Ok(kept)
    }

    fn classify(&mut self, id: NodeId) -> Class {
        let node = self.tree.node(id);
        let class = if self.goal().is_some_and(|g| g.reached(&node.state)) {
            Class::Goal
        } else if node.depth >= self.planner.config.depth {
            Class::Leaf
        } else {
            Class::Open
        };
        self.mark(id, class);
        class
    }

    fn mark(&mut self, id: NodeId, class: Class) {
        match class {
            Class::Goal => {
                self.tree.set_status(id, NodeStatus::Goal);
                self.stats.leaves = self.stats.leaves.saturating_add(1);
                self.kept.push(id);
                self.stats.sequences_kept += 1;
            }
            Class::Leaf => {
                self.tree.set_status(id, NodeStatus::Leaf);
                self.stats.leaves = self.stats.leaves.saturating_add(1);
                if self.goal().is_none() {
                    self.kept.push(id);
                    self.stats.sequences_kept += 1;
                }
            }
            Class::Open => {}
        }
    }

    fn stop_now(&self, found: bool) -> bool {
        self.stats.stopped || (found && self.planner.config.stop_at_goal)
    }

    fn exhaustive(&mut self) -> Result<()> {
        let per_call = self.parents_per_call();
        let mut stack = vec![self.tree.root()];
        let mut next = Vec::new();
        while !stack.is_empty() {
            let take = per_call.min(stack.len());
            let parents: Vec<NodeId> = (0..take).filter_map(|_| stack.pop()).collect();
            let children = self.expand(&parents)?;
            let mut found = false;
            next.clear();
            for c in children {
                match self.classify(c) {
                    Class::Goal => {
                        found = true;
                        if self.planner.config.stop_at_goal {
                            break;
                        }
                    }
                    Class::Leaf => {}
                    Class::Open => next.push(c),
                }
            }
            if self.stop_now(found) {
                return Ok(());
            }
            // Deepest first, and the first skill of the first parent on top.
            stack.extend(next.iter().rev());
        }
        Ok(())
    }

    /// Expands every node of `level` (in batched calls) and returns the
    /// open children, or `None` when the search must stop.
    fn expand_level(&mut self, level: &[NodeId]) -> Result<Option<Vec<NodeId>>> {
        let per_call = self.parents_per_call();
        let mut open = Vec::new();
        for chunk in level.chunks(per_call) {
            let children = self.expand(chunk)?;
            let mut found = false;
            for c in children {
                match self.classify(c) {
                    Class::Goal => found = true,
                    Class::Leaf => {}
                    Class::Open => open.push(c),
                }
            }
            if self.stop_now(found) {
                return Ok(None);
            }
        }
        Ok(Some(open))
    }

    fn bfs(&mut self) -> Result<()> {
        let mut level = vec![self.tree.root()];
        while !level.is_empty() {
            match self.expand_level(&level)? {
                Some(next) => level = next,
                None => return Ok(()),
            }
        }
        Ok(())
    }

    fn f_value(&self, id: NodeId) -> f64 {
        let node = self.tree.node(id);
        let h = self.goal().map_or(0.0, |g| {
            self.planner
                .heuristic
                .estimate(&node.state, g, self.max_step)
        });
        node.cost + h
    }

    fn beam(&mut self, k: usize) -> Result<()> {
        let mut level = vec![self.tree.root()];
        while !level.is_empty() {
            let Some(open) = self.expand_level(&level)? else {
                return Ok(());
            };
            let mut scored: Vec<(OrderedFloat<f64>, OrderedFloat<f64>, NodeId)> = open
                .iter()
                .map(|&c| {
                    (
                        OrderedFloat(self.f_value(c)),
                        OrderedFloat(self.tree.node(c).worst_gap),
                        c,
                    )
                })
                .collect();
            scored.sort_unstable();
            for &(_, _, c) in scored.iter().skip(k) {
                self.tree.set_status(c, NodeStatus::OutOfBeam);
                self.stats.out_of_beam += 1;
            }
            level = scored.iter().take(k).map(|e| e.2).collect();
        }
        Ok(())
    }

    fn astar(&mut self) -> Result<()> {
        let mut heap = BinaryHeap::new();
        let mut counter = 0u64;
        let root = self.tree.root();
        heap.push(Entry {
            f: self.f_value(root),
            g: 0.0,
            seq: counter,
            id: root,
            max_step: self.max_step,
        });
        while let Some(e) = heap.pop() {
            if e.max_step != self.max_step {
                // The heuristic knows a longer step now: re-rank if it grew.
                let f = self.f_value(e.id);
                if f > e.f + 1e-12 {
                    counter += 1;
                    heap.push(Entry {
                        f,
                        seq: counter,
                        max_step: self.max_step,
                        ..e
                    });
                    continue;
                }
            }
            match self.classify(e.id) {
                Class::Goal => {
                    if self.stop_now(true) {
                        return Ok(());
                    }
                    continue;
                }
                Class::Leaf => continue,
                Class::Open => {}
            }
            let children = self.expand(&[e.id])?;
            if self.stats.stopped {
                return Ok(());
            }
            for c in children {
                counter += 1;
                heap.push(Entry {
                    f: self.f_value(c),
                    g: self.tree.node(c).cost,
                    seq: counter,
                    id: c,
                    max_step: self.max_step,
                });
            }
        }
        Ok(())
    }
}

/// A* queue entry: the smallest f first, then the largest g (deeper nodes
/// finish sooner), then first in first out.
#[derive(Clone, Copy, Debug)]
struct Entry {
    f: f64,
    g: f64,
    seq: u64,
    id: NodeId,
    max_step: f64,
}

impl Entry {
    fn key(&self) -> (OrderedFloat<f64>, OrderedFloat<f64>, u64) {
        (OrderedFloat(self.f), OrderedFloat(-self.g), self.seq)
    }
}

impl PartialEq for Entry {
    fn eq(&self, other: &Self) -> bool {
        self.key() == other.key()
    }
}

impl Eq for Entry {}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        // BinaryHeap is a max-heap: reverse.
        other.key().cmp(&self.key())
    }
}
