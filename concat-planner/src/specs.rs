//! The pruners a front end names (`--prune` specs, Python's `prune=[...]`),
//! with the planner's default junction pruning from the data's ranges.

use crate::error::{Error, Result};
use crate::goal::Tolerance;
use crate::pruner::{parse_pruner, split_spec, Junction, Pruner, DEFAULT_JUNCTION_FRACTION};
use cnmp_core::{ModelInfo, PoseDistance};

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
    /// The default of pose skills: the pose distance within `fraction`
    /// of the spread of the positions in the training demos (the
    /// Euclidean norm of the ranges outside the orientation groups).
    DefaultPose {
        /// The fraction of the positions' spread.
        fraction: f64,
        /// The largest pose distance of a junction.
        theta: f64,
    },
}

/// The pruners `specs` name, plus the default junction pruner built from
/// `info`'s ranges ([`cnmp_core::ModelInfo::ranges`]) unless a spec names
/// a junction pruner or `none` turns every pruner off. With orientation
/// groups in `metric`, a junction (given or default) measures with the
/// pose distance; without, per dimension. Every junction also refuses a
/// skill applied where none of its demos started
/// ([`Junction::with_starts`] of [`cnmp_core::ModelInfo::starts`]).
///
/// ```
/// use concat_planner::{pruners_from_specs, JunctionSource};
/// let info = cnmp_core::ModelInfo {
///     ranges: vec![1.0, 2.0],
///     ..Default::default()
/// };
/// let plain = cnmp_core::PoseDistance::euclidean(2);
/// let (pruners, source) = pruners_from_specs(&["std:0.5"], &info, &plain)?;
/// assert_eq!(pruners.len(), 2);
/// assert!(matches!(source, JunctionSource::Default { .. }));
/// let (none, off) = pruners_from_specs(&["none"], &info, &plain)?;
/// assert!(none.is_empty() && off == JunctionSource::Off);
/// # Ok::<(), concat_planner::Error>(())
/// ```
pub fn pruners_from_specs<S: AsRef<str>>(
    specs: &[S],
    info: &ModelInfo,
    metric: &PoseDistance,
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
    let ranges = &info.ranges;
    let pose = !metric.groups().is_empty();
    let with_starts = |j: Junction| Box::new(j.with_starts(info.starts.clone())) as Box<dyn Pruner>;
    let mut pruners = specs
        .iter()
        .map(|s| match split_spec(s.as_ref())? {
            ("junction", theta) => {
                let j = if pose {
                    Junction::pose(metric.clone(), theta)?
                } else {
                    Junction::new(theta)?
                };
                Ok(with_starts(j))
            }
            _ => parse_pruner(s.as_ref()),
        })
        .collect::<Result<Vec<_>>>()?;
    let given = specs
        .iter()
        .any(|s| s.as_ref().trim().starts_with("junction"));
    let source = if given {
        JunctionSource::Given
    } else if ranges.is_empty() {
        JunctionSource::NoRanges
    } else if pose {
        let spread = metric
            .linear()
            .iter()
            .filter_map(|&i| ranges.get(i))
            .map(|r| r * r)
            .sum::<f64>()
            .sqrt();
        let theta = spread * DEFAULT_JUNCTION_FRACTION;
        pruners.push(with_starts(Junction::pose(metric.clone(), theta)?));
        JunctionSource::DefaultPose {
            fraction: DEFAULT_JUNCTION_FRACTION,
            theta,
        }
    } else {
        let j = Junction::from_ranges(ranges, DEFAULT_JUNCTION_FRACTION)?;
        let tolerance = match j.tolerance() {
            Tolerance::PerDim(v) => v.clone(),
            _ => Vec::new(),
        };
        pruners.push(with_starts(j));
        JunctionSource::Default {
            fraction: DEFAULT_JUNCTION_FRACTION,
            tolerance,
        }
    };
    Ok((pruners, source))
}
