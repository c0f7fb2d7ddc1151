//! World dimensions: named, continuous or discrete, appended to the values.

use std::fmt;

use crate::error::{Error, Result};

/// Slack when matching a value to a level (levels are written as decimals).
const LEVEL_EPS: f64 = 1e-9;

/// What values a dimension takes.
#[derive(Clone, Debug, PartialEq)]
pub enum Kind {
    /// Any real value.
    Continuous,
    /// One of these levels (sorted, distinct); a prediction is read at the
    /// nearest one.
    Discrete(Vec<f64>),
}

/// One named state dimension.
#[derive(Clone, Debug, PartialEq)]
pub struct Dimension {
    /// Its name (a value column of the data).
    pub name: String,
    /// Continuous or discrete.
    pub kind: Kind,
    /// Whether it describes the world (appended after the sensorimotor
    /// values) rather than the robot.
    pub world: bool,
}

/// The named dimensions of a state: the sensorimotor values, then the world
/// dimensions appended to them.
#[derive(Clone, Debug, PartialEq)]
pub struct World {
    dims: Vec<Dimension>,
}

impl fmt::Display for World {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let parts: Vec<String> = self
            .dims
            .iter()
            .map(|d| match &d.kind {
                Kind::Continuous => d.name.clone(),
                Kind::Discrete(l) => format!("{}{{{}}}", d.name, join(l)),
            })
            .collect();
        f.write_str(&parts.join(", "))
    }
}

fn join(levels: &[f64]) -> String {
    levels
        .iter()
        .map(f64::to_string)
        .collect::<Vec<_>>()
        .join(", ")
}

impl World {
    /// Continuous sensorimotor dimensions with these names and no world
    /// dimension yet.
    pub fn new<S: Into<String>>(names: impl IntoIterator<Item = S>) -> Result<Self> {
        let mut w = World { dims: Vec::new() };
        for n in names {
            w.push(n.into(), Kind::Continuous, false)?;
        }
        Ok(w)
    }

    /// The dimensions of a trained model: its value names, each discrete
    /// when its data gave levels for it and a world dimension when its data
    /// marked it so (the manifest's `world` and `levels`, or a built-in
    /// set such as `two-arms`).
    pub fn of_model(info: &cnmp_core::ModelInfo) -> Result<Self> {
        let mut w = World { dims: Vec::new() };
        for n in &info.value_names {
            let kind = match info.levels.get(n) {
                Some(l) => Kind::Discrete(l.clone()),
                None => Kind::Continuous,
            };
            w.push(n.clone(), kind, info.world.contains(n))?;
        }
        Ok(w)
    }

    /// Appends a world dimension after the existing ones.
    pub fn with_world(mut self, name: impl Into<String>, kind: Kind) -> Result<Self> {
        self.push(name.into(), kind, true)?;
        Ok(self)
    }

    /// Appends a discrete world dimension with these levels.
    pub fn with_discrete(self, name: impl Into<String>, levels: Vec<f64>) -> Result<Self> {
        self.with_world(name, Kind::Discrete(levels))
    }

    /// Marks an existing dimension as a world dimension of this kind, as a
    /// manifest does with `world = ["object"]` and
    /// `levels = { object = [0, 1, 2] }`.
    pub fn mark(mut self, name: &str, kind: Kind) -> Result<Self> {
        let i = self.index(name)?;
        let kind = check_kind(name, kind)?;
        self.dims[i].kind = kind;
        self.dims[i].world = true;
        Ok(self)
    }

    /// The thesis's two-arm world: `[left_arm, object, right_arm]`, each
    /// discrete at 0 (left), 1 (centre) or 2 (right); the object is the
    /// world dimension, the arms are the robot's, discrete too.
    pub fn two_arms() -> Self {
        let levels = vec![0.0, 1.0, 2.0];
        World {
            dims: ["left_arm", "object", "right_arm"]
                .iter()
                .map(|n| Dimension {
                    name: (*n).into(),
                    kind: Kind::Discrete(levels.clone()),
                    world: *n == "object",
                })
                .collect(),
        }
    }

    fn push(&mut self, name: String, kind: Kind, world: bool) -> Result<()> {
        if name.trim().is_empty() {
            return Err(Error::InvalidSetting {
                name: "dimension name",
                reason: "must not be empty".into(),
            });
        }
        if self.dims.iter().any(|d| d.name == name) {
            return Err(Error::DuplicateDimension { name });
        }
        let kind = check_kind(&name, kind)?;
        self.dims.push(Dimension { name, kind, world });
        Ok(())
    }

    /// Number of dimensions.
    pub fn len(&self) -> usize {
        self.dims.len()
    }

    /// Whether there is no dimension.
    pub fn is_empty(&self) -> bool {
        self.dims.is_empty()
    }

    /// The dimensions, in state order.
    pub fn dims(&self) -> &[Dimension] {
        &self.dims
    }

    /// Their names, in state order (for [`concat_planner::Planner::with_names`]).
    pub fn names(&self) -> Vec<String> {
        self.dims.iter().map(|d| d.name.clone()).collect()
    }

    /// Indices of the world dimensions.
    pub fn world_indices(&self) -> Vec<usize> {
        (0..self.dims.len())
            .filter(|&i| self.dims[i].world)
            .collect()
    }

    /// Index of the dimension called `name`.
    pub fn index(&self, name: &str) -> Result<usize> {
        self.dims
            .iter()
            .position(|d| d.name == name)
            .ok_or_else(|| Error::UnknownDimension {
                name: name.to_string(),
                known: self.names().join(", "),
            })
    }

    /// Checks that `value` is allowed in dimension `i`: finite, and one of the
    /// levels of a discrete dimension.
    pub fn check_value(&self, i: usize, value: f64) -> Result<()> {
        let d = &self.dims[i];
        if !value.is_finite() {
            return Err(Error::InvalidSetting {
                name: "value",
                reason: format!("{value} in `{}` is not finite", d.name),
            });
        }
        if let Kind::Discrete(levels) = &d.kind {
            if !levels.iter().any(|l| (l - value).abs() <= LEVEL_EPS) {
                return Err(Error::NotALevel {
                    name: d.name.clone(),
                    value,
                    levels: join(levels),
                });
            }
        }
        Ok(())
    }

    /// Dimension `i` of a state as the world reads it: a discrete dimension
    /// at its nearest level, a continuous one as it is.
    pub fn read_dim(&self, i: usize, value: f64) -> f64 {
        match &self.dims[i].kind {
            Kind::Continuous => value,
            Kind::Discrete(levels) => nearest(levels, value),
        }
    }

    /// A whole state as the world reads it (see [`World::read_dim`]).
    pub fn read(&self, state: &[f64]) -> Vec<f64> {
        state
            .iter()
            .enumerate()
            .map(|(i, v)| {
                if i < self.dims.len() {
                    self.read_dim(i, *v)
                } else {
                    *v
                }
            })
            .collect()
    }

    /// Half the gap from `value`'s nearest level to the next one: how far a
    /// prediction can stray and still read as that level. Infinite for a
    /// continuous dimension or a single level.
    pub(crate) fn half_gap(&self, i: usize, value: f64) -> f64 {
        match &self.dims[i].kind {
            Kind::Continuous => f64::INFINITY,
            Kind::Discrete(levels) => levels
                .iter()
                .filter(|l| (*l - value).abs() > LEVEL_EPS)
                .map(|l| (l - value).abs() / 2.0)
                .fold(f64::INFINITY, f64::min),
        }
    }

    /// Checks that a state has one entry per dimension.
    pub fn check_state(&self, state: &[f64]) -> Result<()> {
        if state.len() != self.dims.len() {
            return Err(Error::InvalidSetting {
                name: "state",
                reason: format!(
                    "{} values for the {} dimensions {}",
                    state.len(),
                    self.dims.len(),
                    self.names().join(", ")
                ),
            });
        }
        Ok(())
    }

    /// A full state from the sensorimotor values and the world values
    /// appended to them, each world value checked against its levels.
    pub fn append(&self, values: &[f64], world: &[f64]) -> Result<Vec<f64>> {
        let w = self.world_indices();
        if values.len() + world.len() != self.dims.len() || world.len() != w.len() {
            return Err(Error::InvalidSetting {
                name: "state",
                reason: format!(
                    "{} values and {} world values for {} dimensions of which {} are world ones",
                    values.len(),
                    world.len(),
                    self.dims.len(),
                    w.len()
                ),
            });
        }
        let out: Vec<f64> = values.iter().chain(world).copied().collect();
        for (i, v) in out.iter().enumerate() {
            if self.dims[i].world {
                self.check_value(i, *v)?;
            }
        }
        Ok(out)
    }
}

fn nearest(levels: &[f64], v: f64) -> f64 {
    levels
        .iter()
        .copied()
        .min_by(|a, b| (a - v).abs().total_cmp(&(b - v).abs()))
        .unwrap_or(v)
}

fn check_kind(name: &str, kind: Kind) -> Result<Kind> {
    match kind {
        Kind::Continuous => Ok(Kind::Continuous),
        Kind::Discrete(mut levels) => {
            let bad = |reason: &str| Error::BadLevels {
                name: name.to_string(),
                reason: reason.to_string(),
            };
            if levels.is_empty() {
                return Err(bad("no level given"));
            }
            if levels.iter().any(|l| !l.is_finite()) {
                return Err(bad("levels must be finite"));
            }
            levels.sort_by(f64::total_cmp);
            if levels.windows(2).any(|w| w[1] - w[0] <= LEVEL_EPS) {
                return Err(bad("levels must be distinct"));
            }
            Ok(Kind::Discrete(levels))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_at_nearest_level() {
        let w = World::two_arms();
        assert_eq!(w.read(&[0.4, 1.6, 2.3]), vec![0.0, 2.0, 2.0]);
        assert!(w.check_value(1, 3.0).is_err());
        assert!(w.check_value(1, 1.0).is_ok());
        assert_eq!(w.world_indices(), vec![1]);
        assert_eq!(w.half_gap(1, 1.0), 0.5);
    }

    #[test]
    fn builds_and_refuses() {
        let w = World::new(["x", "y"])
            .unwrap()
            .with_discrete("door", vec![1.0, 0.0])
            .unwrap();
        assert_eq!(w.names(), ["x", "y", "door"]);
        assert_eq!(w.append(&[0.5, 0.2], &[1.0]).unwrap(), [0.5, 0.2, 1.0]);
        assert!(matches!(
            w.append(&[0.5, 0.2], &[0.5]),
            Err(Error::NotALevel { .. })
        ));
        assert!(matches!(w.index("z"), Err(Error::UnknownDimension { .. })));
        assert!(World::new(["x", "x"]).is_err());
        assert!(World::new(["x"])
            .unwrap()
            .with_discrete("d", vec![])
            .is_err());
        let m = World::new(["a", "b"])
            .unwrap()
            .mark("b", Kind::Discrete(vec![0.0, 1.0]))
            .unwrap();
        assert_eq!(m.world_indices(), vec![1]);
    }
}
