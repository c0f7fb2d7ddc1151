//! Goals on a subset of the named dimensions.

use concat_planner::Goal;

use crate::error::{Error, Result};
use crate::world::World;

/// One goal term: dimension, value, tolerance.
#[derive(Clone, Debug, PartialEq)]
struct Term {
    dim: usize,
    name: String,
    value: f64,
    tol: f64,
}

/// A goal on some dimensions ("the object at 2"), each within its own
/// tolerance; the other dimensions are free. A discrete dimension is read at
/// its nearest level before the tolerance applies, so a tolerance below the
/// gap between levels asks for that level exactly.
#[derive(Clone, Debug, PartialEq)]
pub struct DimGoal {
    world: World,
    terms: Vec<Term>,
}

impl DimGoal {
    /// Every `(name, value)` within `tol`. Unknown names, values outside a
    /// discrete dimension's levels and negative tolerances are errors.
    pub fn new(world: &World, dims: &[(&str, f64)], tol: f64) -> Result<Self> {
        let mut g = DimGoal {
            world: world.clone(),
            terms: Vec::new(),
        };
        for (name, value) in dims {
            g = g.with(name, *value, tol)?;
        }
        Ok(g)
    }

    /// Parses `NAME=VALUE[,NAME=VALUE...]`, each within `tol`.
    pub fn parse(world: &World, text: &str, tol: f64) -> Result<Self> {
        let bad = |reason: String| Error::Malformed {
            what: "goal",
            text: text.to_string(),
            reason,
        };
        let mut g = DimGoal::new(world, &[], tol)?;
        let mut named: Vec<&str> = Vec::new();
        for part in text.split(',') {
            let (name, value) = part
                .split_once('=')
                .ok_or_else(|| bad(format!("`{part}` is not NAME=VALUE")))?;
            if named.contains(&name.trim()) {
                return Err(bad(format!("`{}` is named twice", name.trim())));
            }
            named.push(name.trim());
            let value: f64 = value
                .trim()
                .parse()
                .map_err(|_| bad(format!("`{}` is not a number", value.trim())))?;
            g = g.with(name.trim(), value, tol)?;
        }
        Ok(g)
    }

    /// Adds (or replaces) the term `name` within `tol` of `value`.
    pub fn with(mut self, name: &str, value: f64, tol: f64) -> Result<Self> {
        if tol.is_nan() || tol < 0.0 {
            return Err(Error::InvalidSetting {
                name: "tolerance",
                reason: format!("{tol} must be at least 0"),
            });
        }
        let dim = self.world.index(name)?;
        self.world.check_value(dim, value)?;
        self.terms.retain(|t| t.dim != dim);
        self.terms.push(Term {
            dim,
            name: name.to_string(),
            value,
            tol,
        });
        Ok(self)
    }

    /// The `(dimension index, value, tolerance)` of each term.
    pub fn terms(&self) -> Vec<(usize, f64, f64)> {
        self.terms.iter().map(|t| (t.dim, t.value, t.tol)).collect()
    }

    /// How far the raw value `v` of term `t` may stray: its tolerance, or
    /// for a discrete dimension the half-gap to the next level plus it.
    fn reach(&self, t: &Term) -> f64 {
        let g = self.world.half_gap(t.dim, t.value);
        if g.is_finite() {
            g + t.tol
        } else {
            t.tol
        }
    }
}

impl Goal for DimGoal {
    fn reached(&self, state: &[f64]) -> bool {
        self.terms.iter().all(|t| {
            state
                .get(t.dim)
                .is_some_and(|v| (self.world.read_dim(t.dim, *v) - t.value).abs() <= t.tol)
        })
    }

    /// Largest excess of a raw value over the region that reads as reached
    /// (a lower bound of what remains to move).
    fn distance(&self, state: &[f64]) -> f64 {
        self.terms
            .iter()
            .map(|t| {
                let v = state.get(t.dim).copied().unwrap_or(t.value);
                ((v - t.value).abs() - self.reach(t)).max(0.0)
            })
            .fold(0.0, f64::max)
    }

    fn step_length(&self, from: &[f64], to: &[f64]) -> f64 {
        self.terms
            .iter()
            .map(|t| match (from.get(t.dim), to.get(t.dim)) {
                (Some(a), Some(b)) => (a - b).abs(),
                _ => 0.0,
            })
            .fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn object_at_two() {
        let w = World::two_arms();
        let g = DimGoal::parse(&w, "object=2", 0.1).unwrap();
        assert!(g.reached(&[0.0, 1.8, 2.0]));
        assert!(!g.reached(&[0.0, 1.4, 2.0]));
        assert_eq!(g.distance(&[0.0, 1.8, 0.0]), 0.0);
        assert!(g.distance(&[0.0, 0.0, 0.0]) > 1.0);
        assert!(matches!(
            DimGoal::parse(&w, "cup=2", 0.1),
            Err(Error::UnknownDimension { .. })
        ));
        assert!(matches!(
            DimGoal::parse(&w, "object=3", 0.1),
            Err(Error::NotALevel { .. })
        ));
        assert!(matches!(
            DimGoal::parse(&w, "object", 0.1),
            Err(Error::Malformed { .. })
        ));
        assert!(DimGoal::parse(&w, "object=2", -1.0).is_err());
    }
}
