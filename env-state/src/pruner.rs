//! Pruners on world dimensions: abrupt world changes and forbidden states.

use std::fmt;
use std::sync::Arc;

use cnmp_core::ModelInfo;
use concat_planner::{Candidate, Decision, Pruner};

use crate::error::{Error, Result};
use crate::world::World;

/// `world-jump:THETA`: prunes an action that expects a world that is not
/// there (picking an object that is not where the gripper goes), in some
/// world dimension by more than `theta`: its predicted start differs from
/// the state it was conditioned on (a model that learned the world only as
/// the demos showed it jumps to the world it expects), or, where the model
/// recorded where each skill's demos start ([`WorldJump::with_starts`]),
/// the state lies farther outside that range. The record does not depend
/// on how a network extrapolates: a smooth network conditioned on a world
/// its demos never showed may follow the observation instead of jumping.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldJump {
    dims: Vec<(usize, String)>,
    theta: f64,
    /// Per skill name, per state dimension, where its demos start.
    starts: std::collections::BTreeMap<String, Vec<[f64; 2]>>,
}

impl WorldJump {
    /// On every world dimension of `world`.
    pub fn new(world: &World, theta: f64) -> Result<Self> {
        let dims = world.world_indices();
        Self::build(world, dims, theta)
    }

    /// On every world dimension of `world`, with where `info`'s skills
    /// started in its demos ([`WorldJump::with_starts`] of
    /// [`ModelInfo::starts`]): what every front end plans with.
    pub fn for_model(world: &World, info: &ModelInfo, theta: f64) -> Result<Self> {
        Ok(Self::new(world, theta)?.with_starts(info.starts.clone()))
    }

    /// On the named dimensions only (world or not).
    pub fn on(world: &World, names: &[&str], theta: f64) -> Result<Self> {
        let dims = names
            .iter()
            .map(|n| world.index(n))
            .collect::<Result<Vec<_>>>()?;
        Self::build(world, dims, theta)
    }

    fn build(world: &World, dims: Vec<usize>, theta: f64) -> Result<Self> {
        if theta.is_nan() || theta < 0.0 {
            return Err(Error::InvalidSetting {
                name: "world_jump",
                reason: format!("{theta} must be at least 0"),
            });
        }
        let names = world.names();
        Ok(WorldJump {
            dims: dims.into_iter().map(|i| (i, names[i].clone())).collect(),
            theta,
            starts: Default::default(),
        })
    }

    /// Also prunes a skill conditioned on a world outside where its demos
    /// started (`starts`: per skill name, per state dimension, the lowest
    /// and highest start; a model's `ModelInfo::starts`).
    pub fn with_starts(
        mut self,
        starts: std::collections::BTreeMap<String, Vec<[f64; 2]>>,
    ) -> Self {
        self.starts = starts;
        self
    }
}

impl Pruner for WorldJump {
    fn decide(&self, c: &Candidate<'_>) -> Decision {
        for (i, name) in &self.dims {
            let (Some(s), Some(f)) = (c.start_mean.get(*i), c.from.get(*i)) else {
                continue;
            };
            let gap = (s - f).abs();
            if gap > self.theta {
                return Decision::prune(
                    "world-jump",
                    format!(
                        "{} expects {name} = {s:.3}, the world has {f:.3}",
                        c.skill.name
                    ),
                );
            }
            let Some(&[lo, hi]) = self.starts.get(&c.skill.name).and_then(|r| r.get(*i)) else {
                continue;
            };
            if lo - f > self.theta || f - hi > self.theta {
                return Decision::prune(
                    "world-jump",
                    format!(
                        "{}'s demos start with {name} in [{lo:.3}, {hi:.3}], the world has {f:.3}",
                        c.skill.name
                    ),
                );
            }
        }
        Decision::Keep
    }
}

/// One clause of a parsed constraint: dimension, comparison, value.
#[derive(Clone, Debug, PartialEq)]
enum Op {
    Eq,
    Ne,
    Lt,
    Gt,
}

type Predicate = Arc<dyn Fn(&[f64]) -> bool + Send + Sync>;

/// A forbidden set of states: prunes an action whose predicted start or end
/// (and whole segment, with [`Constraint::along_segment`]) lies in it.
///
/// Written on the command line as a conjunction of clauses that must not all
/// hold at once, `NAME OP VALUE [& NAME OP VALUE ...]` with `OP` one of `=`,
/// `!=`, `<`, `>`: `"left_arm=1 & right_arm=1"` forbids both arms in the
/// centre. Discrete dimensions are read at their nearest level; on a
/// continuous one `=` means within the constraint's tolerance (default
/// 1e-6, [`Constraint::parse_with`]). Any predicate on the raw state is
/// one too ([`Constraint::predicate`]).
#[derive(Clone)]
pub struct Constraint {
    label: String,
    forbidden: Predicate,
    segment: bool,
}

impl fmt::Debug for Constraint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Constraint")
            .field("label", &self.label)
            .field("segment", &self.segment)
            .finish_non_exhaustive()
    }
}

impl Constraint {
    /// Forbids the states where `forbidden` holds; `label` names it in prune
    /// reasons.
    pub fn predicate(
        label: impl Into<String>,
        forbidden: impl Fn(&[f64]) -> bool + Send + Sync + 'static,
    ) -> Self {
        Constraint {
            label: label.into(),
            forbidden: Arc::new(forbidden),
            segment: false,
        }
    }

    /// Parses a forbidden conjunction (see [`Constraint`]).
    pub fn parse(world: &World, text: &str) -> Result<Self> {
        Self::parse_with(world, text, 1e-6)
    }

    /// [`Constraint::parse`] with `tol` for `=` on continuous dimensions.
    pub fn parse_with(world: &World, text: &str, tol: f64) -> Result<Self> {
        let bad = |reason: String| Error::Malformed {
            what: "constraint",
            text: text.to_string(),
            reason: format!(
                "{reason} (expected NAME OP VALUE [& NAME OP VALUE ...], OP one of =, !=, <, >)"
            ),
        };
        if text.trim().is_empty() {
            return Err(bad("empty".into()));
        }
        let mut clauses = Vec::new();
        for part in text.split('&') {
            let part = part.trim();
            let (name, op, value) = ["!=", "=", "<", ">"]
                .iter()
                .find_map(|op| part.split_once(op).map(|(n, v)| (n, *op, v)))
                .ok_or_else(|| bad(format!("`{part}` has no comparison")))?;
            let name = name.trim();
            if name.is_empty() {
                return Err(bad(format!("`{part}` has no dimension name")));
            }
            let value: f64 = value
                .trim()
                .parse()
                .map_err(|_| bad(format!("`{}` is not a number", value.trim())))?;
            let dim = world.index(name)?;
            let op = match op {
                "=" => Op::Eq,
                "!=" => Op::Ne,
                "<" => Op::Lt,
                _ => Op::Gt,
            };
            if matches!(op, Op::Eq | Op::Ne) {
                world.check_value(dim, value)?;
            }
            clauses.push((dim, op, value));
        }
        let w = world.clone();
        let label = text.trim().to_string();
        Ok(Constraint::predicate(label, move |s: &[f64]| {
            clauses.iter().all(|(d, op, v)| {
                let Some(x) = s.get(*d).map(|x| w.read_dim(*d, *x)) else {
                    return false;
                };
                match op {
                    Op::Eq => (x - v).abs() <= tol,
                    Op::Ne => (x - v).abs() > tol,
                    Op::Lt => x < *v,
                    Op::Gt => x > *v,
                }
            })
        }))
    }

    /// Also checks every point of the action's predicted segment (costs a
    /// whole trajectory per candidate).
    pub fn along_segment(mut self) -> Self {
        self.segment = true;
        self
    }

    /// Whether `state` is forbidden.
    pub fn forbids(&self, state: &[f64]) -> bool {
        (self.forbidden)(state)
    }

    /// The constraint as written.
    pub fn label(&self) -> &str {
        &self.label
    }
}

impl Pruner for Constraint {
    fn decide(&self, c: &Candidate<'_>) -> Decision {
        let seg = c
            .segment
            .filter(|_| self.segment)
            .into_iter()
            .flat_map(|s| s.chunks_exact(c.d_y()));
        for (i, p) in [c.start_mean, c.end_mean]
            .into_iter()
            .chain(seg)
            .enumerate()
        {
            if self.forbids(p) {
                let at = match i {
                    0 => "start",
                    1 => "end",
                    _ => "segment",
                };
                return Decision::prune(
                    "constraint",
                    format!("{} breaks `{}` at its {at}", c.skill.name, self.label),
                );
            }
        }
        Decision::Keep
    }

    fn needs_trajectory(&self) -> bool {
        self.segment
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_forbidden_conjunctions() {
        let w = World::two_arms();
        let c = Constraint::parse(&w, "left_arm=1 & right_arm=1").unwrap();
        assert!(c.forbids(&[1.1, 0.0, 0.9]));
        assert!(!c.forbids(&[1.0, 1.0, 2.0]));
        let c = Constraint::parse(&w, "object != 1 & left_arm<0.5").unwrap();
        assert!(c.forbids(&[0.0, 2.0, 2.0]));
        for bad in ["", "left_arm", "=1", "left_arm=x", "left_arm=1 &"] {
            assert!(
                matches!(Constraint::parse(&w, bad), Err(Error::Malformed { .. })),
                "{bad}"
            );
        }
        assert!(matches!(
            Constraint::parse(&w, "head=1"),
            Err(Error::UnknownDimension { .. })
        ));
        assert!(matches!(
            Constraint::parse(&w, "object=5"),
            Err(Error::NotALevel { .. })
        ));
    }
}
