//! The pruners a front end names (`--prune` specs, Python's `prune=[...]`),
//! with the planner's default junction pruning from the data's ranges.

use crate::error::{Error, Result};
use crate::goal::Tolerance;
use crate::pruner::{parse_pruner, Junction, Pruner, DEFAULT_JUNCTION_FRACTION};

/// Where the junction pruning of a plan came from.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum JunctionSource {
    /// `none` turned every pruner off.
    Off,
    /// A `junction:THETA` spec was given.
    Given,
    /// The model records no value ranges (trained by an older build), so
    /// no default junction pruning.
    NoRanges,
    /// The default: each dimension within `fraction` of its spread in the
    /// training demos (`tolerance` per dimension; infinite for a dimension
    /// that never varied).
    Default {
        /// The fraction of each dimension's spread.
        fraction: f64,
        /// The per-dimension tolerance.
        tolerance: Vec<f64>,
    },
}

/// The pruners `specs` name, plus the default junction pruner built from
/// `ranges` (a model's [`cnmp_core::ModelInfo::ranges`]) unless a spec
/// names a junction pruner or `none` turns every pruner off.
///
/// ```
/// use concat_planner::{pruners_from_specs, JunctionSource};
/// let (pruners, source) = pruners_from_specs(&["std:0.5"], &[1.0, 2.0])?;
/// assert_eq!(pruners.len(), 2);
/// assert!(matches!(source, JunctionSource::Default { .. }));
/// let (none, off) = pruners_from_specs(&["none"], &[1.0, 2.0])?;
/// assert!(none.is_empty() && off == JunctionSource::Off);
/// # Ok::<(), concat_planner::Error>(())
/// ```
pub fn pruners_from_specs<S: AsRef<str>>(
    specs: &[S],
    ranges: &[f64],
) -> Result<(Vec<Box<dyn Pruner>>, JunctionSource)> {
    let none = specs.iter().any(|s| s.as_ref().trim() == "none");
    if none {
        if specs.len() > 1 {
            return Err(Error::InvalidSetting {
                name: "prune",
                reason: "`none` turns every pruner off; give it alone".into(),
            });
        }
        return Ok((Vec::new(), JunctionSource::Off));
    }
    let mut pruners = specs
        .iter()
        .map(|s| parse_pruner(s.as_ref()))
        .collect::<Result<Vec<_>>>()?;
    let given = specs
        .iter()
        .any(|s| s.as_ref().trim().starts_with("junction"));
    let source = if given {
        JunctionSource::Given
    } else if ranges.is_empty() {
        JunctionSource::NoRanges
    } else {
        let j = Junction::from_ranges(ranges, DEFAULT_JUNCTION_FRACTION)?;
        let tolerance = match j.tolerance() {
            Tolerance::PerDim(v) => v.clone(),
            _ => Vec::new(),
        };
        pruners.push(Box::new(j));
        JunctionSource::Default {
            fraction: DEFAULT_JUNCTION_FRACTION,
            tolerance,
        }
    };
    Ok((pruners, source))
}
