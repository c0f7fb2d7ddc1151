//! The search tree: nodes are states reached by a sequence of skills, edges
//! are skills, stored in a petgraph [`DiGraph`].

use std::fmt;

use petgraph::graph::{DiGraph, NodeIndex};
use petgraph::Direction;

/// Why a node was pruned: the pruner's name and what it measured.
#[derive(Clone, Debug, PartialEq)]
pub struct PruneReason {
    /// Name of the pruner (`junction`, `sequence`, `std`, `bounds`, ...).
    pub pruner: String,
    /// What it measured, for people.
    pub detail: String,
}

impl fmt::Display for PruneReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.detail.is_empty() {
            f.write_str(&self.pruner)
        } else {
            write!(f, "{}: {}", self.pruner, self.detail)
        }
    }
}

/// Index of a node in a [`SearchTree`].
pub type NodeId = NodeIndex;

/// What became of a node.
#[derive(Clone, Debug, PartialEq)]
pub enum NodeStatus {
    /// Generated and kept, not expanded (the search ended first).
    Open,
    /// Its children were generated.
    Expanded,
    /// It reaches the goal; goal nodes are not expanded.
    Goal,
    /// It is at the full depth (and, with a goal, does not reach it).
    Leaf,
    /// A pruner removed it; its subtree was never built.
    Pruned(PruneReason),
    /// Kept by every pruner but cut by the beam's width.
    OutOfBeam,
}

/// One state of the search.
#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    /// The state: the predicted end (t = 1) of the skill that led here, or the
    /// start state at the root.
    pub state: Vec<f64>,
    /// Index of the skill that led here (`None` at the root).
    pub skill: Option<usize>,
    /// Number of skills from the root.
    pub depth: usize,
    /// Cost of the path from the root.
    pub cost: f64,
    /// Predicted mean at the skill's start (t = 0); the start state at the root.
    pub start_mean: Vec<f64>,
    /// Predicted std at the skill's start (zeros at the root).
    pub start_std: Vec<f64>,
    /// Predicted std at the skill's end (zeros at the root).
    pub end_std: Vec<f64>,
    /// Largest absolute difference, over the dimensions, between the
    /// predicted start and the state the skill was conditioned on.
    pub junction_gap: f64,
    /// Largest [`Node::junction_gap`] along the path from the root.
    pub worst_gap: f64,
    /// What became of it.
    pub status: NodeStatus,
}

/// An edge of the tree: the skill applied.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Edge {
    /// Index of the skill.
    pub skill: usize,
}

/// The tree a search built, with pruned nodes kept in it (marked with their
/// reason) so that it can be drawn.
#[derive(Clone, Debug)]
pub struct SearchTree {
    graph: DiGraph<Node, Edge>,
    root: NodeId,
}

impl SearchTree {
    pub(crate) fn new(start: &[f64]) -> Self {
        let mut graph = DiGraph::new();
        let zeros = vec![0.0; start.len()];
        let root = graph.add_node(Node {
            state: start.to_vec(),
            skill: None,
            depth: 0,
            cost: 0.0,
            start_mean: start.to_vec(),
            start_std: zeros.clone(),
            end_std: zeros,
            junction_gap: 0.0,
            worst_gap: 0.0,
            status: NodeStatus::Open,
        });
        SearchTree { graph, root }
    }

    pub(crate) fn add_child(&mut self, parent: NodeId, node: Node) -> NodeId {
        let skill = node.skill.expect("a child has a skill");
        let id = self.graph.add_node(node);
        self.graph.add_edge(parent, id, Edge { skill });
        id
    }

    pub(crate) fn set_status(&mut self, id: NodeId, status: NodeStatus) {
        self.graph[id].status = status;
    }

    /// The petgraph graph, for any petgraph algorithm or for drawing.
    pub fn graph(&self) -> &DiGraph<Node, Edge> {
        &self.graph
    }

    /// The root (the start state).
    pub fn root(&self) -> NodeId {
        self.root
    }

    /// Number of nodes, root included.
    pub fn len(&self) -> usize {
        self.graph.node_count()
    }

    /// Whether the tree holds only its root.
    pub fn is_empty(&self) -> bool {
        self.len() <= 1
    }

    /// The node `id`.
    pub fn node(&self, id: NodeId) -> &Node {
        &self.graph[id]
    }

    /// The parent of `id` (`None` at the root).
    pub fn parent(&self, id: NodeId) -> Option<NodeId> {
        self.graph
            .neighbors_directed(id, Direction::Incoming)
            .next()
    }

    /// The children of `id`, in the order they were generated.
    pub fn children(&self, id: NodeId) -> Vec<NodeId> {
        let mut c: Vec<NodeId> = self
            .graph
            .neighbors_directed(id, Direction::Outgoing)
            .collect();
        c.sort_unstable();
        c
    }

    /// The nodes from the root to `id`, both included.
    pub fn path(&self, id: NodeId) -> Vec<NodeId> {
        let mut p = vec![id];
        let mut cur = id;
        while let Some(up) = self.parent(cur) {
            p.push(up);
            cur = up;
        }
        p.reverse();
        p
    }

    /// The skill indices applied from the root to reach `id`.
    pub fn skills_to(&self, id: NodeId) -> Vec<usize> {
        self.path(id)
            .into_iter()
            .filter_map(|n| self.graph[n].skill)
            .collect()
    }

    /// Every node, in the order they were generated.
    pub fn nodes(&self) -> impl Iterator<Item = (NodeId, &Node)> {
        self.graph.node_indices().map(move |i| (i, &self.graph[i]))
    }

    /// The pruned nodes with the reason of each prune.
    pub fn pruned(&self) -> impl Iterator<Item = (NodeId, &PruneReason)> {
        self.nodes().filter_map(|(i, n)| match &n.status {
            NodeStatus::Pruned(r) => Some((i, r)),
            _ => None,
        })
    }
}
