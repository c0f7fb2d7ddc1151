//! The search: the batched expansion of the tree under each strategy.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use cnmp_core::{Batch, Prediction, Predictor, Skill};
use ordered_float::OrderedFloat;

use crate::candidate::Candidate;
use crate::error::{Error, Result};
use crate::goal::{max_abs, Goal};
use crate::heuristic::{Heuristic, StepCost};
use crate::plan::Stats;
use crate::pruner::{Decision, Pruner};
use crate::settings::{PlanConfig, Strategy};
use crate::tree::{Node, NodeId, NodeStatus, SearchTree};

/// Runs `planner`'s strategy from `start`: the tree built, the counts and
/// the kept nodes.
pub(crate) fn run<P: Predictor>(
    planner: Setup<'_, P>,
    start: &[f64],
) -> Result<(SearchTree, Stats, Vec<NodeId>)> {
    let mut s = Search::new(planner, start);
    match planner.config.strategy {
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
    Ok((s.tree, s.stats, s.kept))
}

/// What a search reads of its planner.
pub(crate) struct Setup<'p, P> {
    pub(crate) predictor: &'p P,
    pub(crate) skills: &'p [Skill],
    pub(crate) names: &'p [String],
    pub(crate) pruners: &'p Vec<Box<dyn Pruner>>,
    pub(crate) goal: Option<&'p dyn Goal>,
    pub(crate) heuristic: &'p dyn Heuristic,
    pub(crate) cost: &'p dyn StepCost,
    pub(crate) config: &'p PlanConfig,
}

impl<P> Clone for Setup<'_, P> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<P> Copy for Setup<'_, P> {}

/// What a generated child turned out to be.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Class {
    Goal,
    Leaf,
    Open,
}

struct Search<'p, P> {
    planner: Setup<'p, P>,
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
    fn new(planner: Setup<'p, P>, start: &[f64]) -> Self {
        let needs_traj = planner.pruners.iter().any(|p| p.needs_trajectory());
        let phases = if needs_traj {
            // At least 2 steps, so the grid always exists.
            cnmp_core::phases(planner.config.steps.max(2)).unwrap_or_default()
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
        self.planner.goal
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
        let skills = planner.skills;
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
                    names: planner.names,
                };
                self.stats.expanded += 1;
                if let Some(g) = planner.goal {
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
