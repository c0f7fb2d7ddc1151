//! The planner: a builder over a predictor, its skills, pruners, goal and
//! heuristic, and the stitched trajectory of a plan.

use std::fmt;

use cnmp_core::{
    AnyCnmp, Batch, Cnmp, PassThrough, PassThroughSetting, Precision, Prediction, Predictor, Skill,
};
use ordered_float::OrderedFloat;

use crate::error::{Error, Result};
use crate::goal::Goal;
use crate::heuristic::{Heuristic, StepCost, StepsToGoal, UnitCost};
use crate::plan::Plan;
use crate::pruner::Pruner;
use crate::search::{run, Setup};
use crate::settings::{PlanConfig, Strategy};
use crate::trajectory::Trajectory;
use crate::tree::{NodeId, SearchTree};

/// Chains skills of a model into plans.
///
/// Applying a skill from a state conditions the model on that state at
/// t = 0 with the skill's task parameters; the end state is the prediction at
/// t = 1. Built with [`Planner::new`] or [`Planner::for_model`], then set up
/// with the builder methods, then run with [`Planner::plan`].
pub struct Planner<P> {
    pub(crate) predictor: P,
    pub(crate) skills: Vec<Skill>,
    pub(crate) names: Vec<String>,
    pub(crate) pruners: Vec<Box<dyn Pruner>>,
    pub(crate) goal: Option<Box<dyn Goal>>,
    pub(crate) heuristic: Box<dyn Heuristic>,
    pub(crate) cost: Box<dyn StepCost>,
    pub(crate) config: PlanConfig,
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

impl Planner<AnyCnmp> {
    /// A planner over a trained model in `precision`, with its stored
    /// skills and dimension names. [`Precision::F32`] searches faster than
    /// [`Precision::F64`], its states within f32's rounding of the data's
    /// scale of the `f64` model's (docs/RESULTS.md has the timings).
    pub fn for_model(model: &Cnmp, precision: Precision) -> Result<Self> {
        let skills = model.info().skills.clone();
        let names = model.info().value_names.clone();
        Planner::new(AnyCnmp::new(model.clone(), precision), skills)?.with_names(names)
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
        check_memory(bound, self.predictor.d_y(), cnmp_core::available_memory())?;
        let (tree, stats, kept) = run(self.setup(), start)?;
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
            Some(b) => {
                let skills = tree.skills_to(b);
                let trajectory = match (self.config.trajectory, self.junction_length()) {
                    (false, _) => Trajectory::default(),
                    (true, None) => self.trajectory_of(&tree, b)?,
                    (true, Some(_)) => self.stitch(start, &skills)?,
                };
                (skills, trajectory, tree.node(b).cost)
            }
            None => (Vec::new(), Trajectory::default(), 0.0),
        };
        // The goal test of the trajectory as written: with its junctions
        // closed, each skill starts where the last one ended, and so ends a
        // little elsewhere than the search's chain of predictions.
        let trajectory_reaches_goal = match (&self.goal, trajectory.len()) {
            (Some(goal), n) if n > 0 => Some(goal.reached(trajectory.mean(n - 1))),
            _ => None,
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
            trajectory_reaches_goal,
            tree,
            stats,
        })
    }

    /// What the search reads of this planner.
    fn setup(&self) -> Setup<'_, P> {
        Setup {
            predictor: &self.predictor,
            skills: &self.skills,
            names: &self.names,
            pruners: &self.pruners,
            goal: self.goal.as_deref(),
            heuristic: &*self.heuristic,
            cost: &*self.cost,
            config: &self.config,
        }
    }

    fn phases(&self) -> Vec<f64> {
        // At least 2 steps, so the grid always exists.
        cnmp_core::phases(self.config.steps.max(2)).unwrap_or_default()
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

    /// The pass-through length that closes the plan's junctions
    /// ([`PlanConfig::junctions`]), `None` when they stay open.
    pub fn junction_length(&self) -> Option<f64> {
        match (self.config.junctions, self.predictor.info()) {
            // A predictor without model info has no length of its own.
            (PassThroughSetting::Auto, None) => None,
            (setting, info) => setting.length(info),
        }
    }

    /// The trajectory of `skills` (indices) chained from `start`, each
    /// conditioned on the end of the one before (one prediction call per
    /// skill) and, with [`PlanConfig::junctions`] not `off`, bent through
    /// it by a [`PassThrough`] of [`Planner::junction_length`]: every skill
    /// then starts exactly where the last one ended (the first where
    /// `start` is), as a robot there would run it, and the trajectory has
    /// no jump at a junction.
    pub fn stitch(&self, start: &[f64], skills: &[usize]) -> Result<Trajectory> {
        match self.junction_length() {
            Some(l) => self.chain(&PassThrough::new(&self.predictor, l)?, start, skills),
            None => self.chain(&self.predictor, start, skills),
        }
    }

    fn chain(
        &self,
        predictor: &impl Predictor,
        start: &[f64],
        skills: &[usize],
    ) -> Result<Trajectory> {
        self.check_state(start, "start state")?;
        let phases = self.phases();
        let mut tr = Trajectory {
            d_y: predictor.d_y(),
            ..Default::default()
        };
        let mut state = start.to_vec();
        let mut batch = Batch::new(predictor.d_tp(), predictor.d_y());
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
            predictor.predict_into(&batch, &mut pred)?;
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

/// Estimated bytes of one node of the search tree with `d_y` dimensions:
/// the node (four state vectors on the heap, with the allocator's
/// overhead), the graph's links and its edge, and a prune reason's text.
pub(crate) fn node_bytes(d_y: usize) -> u64 {
    let node = std::mem::size_of::<crate::tree::Node>() as u64;
    let vectors = 4 * (8 * d_y as u64 + 16);
    node + vectors + 64 + 64
}

/// Refuses a tree of up to `bound` nodes that would not fit in `available`
/// bytes (no check where the system does not say).
pub(crate) fn check_memory(bound: u64, d_y: usize, available: Option<u64>) -> Result<()> {
    let Some(available) = available else {
        return Ok(());
    };
    let node_bytes = node_bytes(d_y);
    let need = bound.saturating_mul(node_bytes);
    if need > available {
        return Err(Error::Memory {
            bound,
            node_bytes,
            need_mb: need >> 20,
            available_mb: available >> 20,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn memory_is_checked_against_what_the_system_says() {
        let per = node_bytes(3);
        assert!(per >= 4 * 3 * 8, "{per}");
        assert!(check_memory(1000, 3, None).is_ok());
        assert!(check_memory(u64::MAX, 3, None).is_ok());
        assert!(check_memory(1000, 3, Some(1000 * per)).is_ok());
        for (bound, available) in [
            (1001, 1000 * per),
            (u64::MAX, u64::MAX - 1),
            (1 << 40, 1 << 30),
        ] {
            let e = check_memory(bound, 3, Some(available)).unwrap_err();
            assert!(matches!(e, Error::Memory { .. }), "{e}");
        }
    }
}
