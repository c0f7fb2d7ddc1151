//! The text form of a discrete dimension's levels, `NAME=L1:L2:...`, as
//! `cnmp plan --levels` writes it.

use std::str::FromStr;

use crate::error::{Error, Result};
use crate::world::{Kind, World};

/// A dimension marked discrete with these levels.
///
/// ```
/// use env_state::{Levels, World};
/// let l: Levels = "object=0:1:2".parse()?;
/// assert_eq!((l.name.as_str(), l.levels.as_slice()), ("object", &[0.0, 1.0, 2.0][..]));
/// let world = World::new(["arm", "object"])?.with_levels(&l)?;
/// assert!(world.names().contains(&"object".to_string()));
/// # Ok::<(), env_state::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Levels {
    /// The dimension's name.
    pub name: String,
    /// Its levels.
    pub levels: Vec<f64>,
}

impl FromStr for Levels {
    type Err = Error;

    fn from_str(spec: &str) -> Result<Self> {
        let bad = |reason: String| Error::Malformed {
            what: "levels",
            text: spec.to_string(),
            reason,
        };
        let (name, ls) = spec
            .split_once('=')
            .ok_or_else(|| bad("expected NAME=L1:L2:..., for example object=0:1:2".into()))?;
        if name.trim().is_empty() {
            return Err(bad("the name is empty".into()));
        }
        let levels = ls
            .split(':')
            .map(|l| {
                l.trim()
                    .parse::<f64>()
                    .map_err(|_| bad(format!("`{l}` is not a number")))
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Levels {
            name: name.trim().to_string(),
            levels,
        })
    }
}

impl World {
    /// Marks the named dimension as a discrete world dimension with these
    /// levels ([`World::mark`] with [`Kind::Discrete`]).
    pub fn with_levels(self, l: &Levels) -> Result<Self> {
        self.mark(&l.name, Kind::Discrete(l.levels.clone()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_parse() {
        let l: Levels = " object = 0 : 1:2".parse().unwrap();
        assert_eq!(l.name, "object");
        assert_eq!(l.levels, [0.0, 1.0, 2.0]);
        for bad in ["object", "object=", "object=0:x", "=1"] {
            assert!(bad.parse::<Levels>().is_err(), "{bad}");
        }
    }
}
