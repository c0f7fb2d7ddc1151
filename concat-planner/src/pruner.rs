//! Pruners: decide for each candidate child whether the search keeps it.

use std::collections::BTreeMap;
use std::fmt;

use crate::candidate::Candidate;
use crate::error::{Error, Result};
use crate::goal::Tolerance;
use crate::start_region::nearest_start;
use crate::tree::PruneReason;

/// A pruner's decision for one candidate (modelled on petgraph's `Control`).
#[derive(Clone, Debug, PartialEq)]
pub enum Decision {
    /// Keep the candidate.
    Keep,
    /// Remove it (and so its whole subtree).
    Prune(PruneReason),
    /// End the whole search now; the candidate is not added.
    Stop,
}

impl Decision {
    /// A prune by `pruner`, with what it measured.
    pub fn prune(pruner: impl Into<String>, detail: impl Into<String>) -> Self {
        Decision::Prune(PruneReason {
            pruner: pruner.into(),
            detail: detail.into(),
        })
    }

    /// [`Decision::Keep`] unless `cond`, then a prune by `pruner`.
    pub fn prune_if(cond: bool, pruner: &str, detail: impl FnOnce() -> String) -> Self {
        if cond {
            Decision::prune(pruner, detail())
        } else {
            Decision::Keep
        }
    }
}

/// Decides for a candidate child: keep it, prune it, or stop the search.
///
/// One required method. Pruners compose with [`all_of`] and [`any_of`], and
/// any `Fn(&Candidate) -> Decision + Send + Sync` closure is one.
pub trait Pruner: Send + Sync {
    /// The decision for `c`.
    fn decide(&self, c: &Candidate<'_>) -> Decision;

    /// Whether [`Candidate::segment`] must be filled (costs a whole
    /// trajectory per candidate instead of two points).
    fn needs_trajectory(&self) -> bool {
        false
    }
}

impl<F> Pruner for F
where
    F: Fn(&Candidate<'_>) -> Decision + Send + Sync,
{
    fn decide(&self, c: &Candidate<'_>) -> Decision {
        self(c)
    }
}

impl Pruner for Box<dyn Pruner> {
    fn decide(&self, c: &Candidate<'_>) -> Decision {
        (**self).decide(c)
    }
    fn needs_trajectory(&self) -> bool {
        (**self).needs_trajectory()
    }
}

impl<P: Pruner> Pruner for Vec<P> {
    /// A list acts as [`any_of`].
    fn decide(&self, c: &Candidate<'_>) -> Decision {
        any_decision(self.iter(), c)
    }
    fn needs_trajectory(&self) -> bool {
        self.iter().any(Pruner::needs_trajectory)
    }
}

fn any_decision<'p, P: Pruner + 'p>(
    ps: impl Iterator<Item = &'p P>,
    c: &Candidate<'_>,
) -> Decision {
    for p in ps {
        match p.decide(c) {
            Decision::Keep => {}
            d => return d,
        }
    }
    Decision::Keep
}

/// Prunes when any of its pruners prunes (the first, in order, gives the
/// reason); stops when one stops before that. The usual way to combine.
#[derive(Default)]
pub struct AnyOf(pub Vec<Box<dyn Pruner>>);

/// Prunes only when every one of its pruners prunes (reasons joined); stops
/// when any stops. An empty `AllOf` keeps everything.
#[derive(Default)]
pub struct AllOf(pub Vec<Box<dyn Pruner>>);

impl fmt::Debug for AnyOf {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "AnyOf({} pruners)", self.0.len())
    }
}

impl fmt::Debug for AllOf {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "AllOf({} pruners)", self.0.len())
    }
}

/// Combines pruners: prune when any prunes. See [`AnyOf`].
pub fn any_of(pruners: Vec<Box<dyn Pruner>>) -> AnyOf {
    AnyOf(pruners)
}

/// Combines pruners: prune only when all prune. See [`AllOf`].
pub fn all_of(pruners: Vec<Box<dyn Pruner>>) -> AllOf {
    AllOf(pruners)
}

impl Pruner for AnyOf {
    fn decide(&self, c: &Candidate<'_>) -> Decision {
        any_decision(self.0.iter(), c)
    }
    fn needs_trajectory(&self) -> bool {
        self.0.iter().any(|p| p.needs_trajectory())
    }
}

impl Pruner for AllOf {
    fn decide(&self, c: &Candidate<'_>) -> Decision {
        if self.0.is_empty() {
            return Decision::Keep;
        }
        let mut reasons = Vec::new();
        let mut keep = false;
        for p in &self.0 {
            match p.decide(c) {
                Decision::Stop => return Decision::Stop,
                Decision::Keep => keep = true,
                Decision::Prune(r) => reasons.push(r),
            }
        }
        if keep {
            return Decision::Keep;
        }
        Decision::Prune(PruneReason {
            pruner: reasons
                .iter()
                .map(|r| r.pruner.as_str())
                .collect::<Vec<_>>()
                .join("&"),
            detail: reasons
                .iter()
                .map(|r| r.detail.as_str())
                .collect::<Vec<_>>()
                .join("; "),
        })
    }
    fn needs_trajectory(&self) -> bool {
        self.0.iter().any(|p| p.needs_trajectory())
    }
}

fn check_threshold(name: &'static str, v: f64) -> Result<f64> {
    if v.is_nan() || v < 0.0 {
        Err(Error::InvalidSetting {
            name,
            reason: format!("threshold {v} must be at least 0"),
        })
    } else {
        Ok(v)
    }
}

/// `junction:THETA`: prunes a skill whose predicted start differs from the
/// state it was conditioned on by more than the tolerance. A model that
/// cannot extrapolate past its demonstrations shows an infeasible chain as
/// a jump here.
///
/// A smooth network conditioned on a state none of a skill's demos started
/// in may instead follow the observation, and then no jump shows. Where the
/// model recorded where each skill's demos start
/// ([`Junction::with_starts`] of [`cnmp_core::ModelInfo::starts`], what
/// every front end plans with), the junction also prunes a skill applied
/// at a state farther than the tolerance from that region: a skill is
/// chained only where it was shown.
#[derive(Clone, Debug, PartialEq)]
pub struct Junction {
    tol: Tolerance,
    /// Per skill name, per state dimension, where its demos start.
    starts: BTreeMap<String, Vec<[f64; 2]>>,
}

impl Junction {
    /// Every dimension within `theta`.
    pub fn new(theta: f64) -> Result<Self> {
        Ok(Junction {
            tol: Tolerance::MaxAbs(check_threshold("junction", theta)?),
            starts: BTreeMap::new(),
        })
    }

    /// The pose distance `metric` ([`cnmp_core::PoseDistance`]) within
    /// `theta`: the junction of pose skills, orientations by their angle.
    pub fn pose(metric: cnmp_core::PoseDistance, theta: f64) -> Result<Self> {
        let d = metric.dims();
        let tol = check_threshold("junction", theta)?;
        Self::with_tolerance(Tolerance::Pose { metric, tol }, d)
    }

    /// Any tolerance, for example per dimension (world dimensions of
    /// env-state can have their own; an infinite entry ignores a dimension).
    pub fn with_tolerance(tol: Tolerance, d: usize) -> Result<Self> {
        tol.validate(d, "junction")?;
        Ok(Junction {
            tol,
            starts: BTreeMap::new(),
        })
    }

    /// Also prunes a skill applied at a state farther than the tolerance
    /// from where its demos started (`starts`: per skill name, per state
    /// dimension, the lowest and highest first value; a model's
    /// [`cnmp_core::ModelInfo::starts`]). The distance is the tolerance's
    /// own, to the nearest state of that box (orientations: q and -q
    /// alike). A skill with no record, or a record of another length, is
    /// checked by its jump alone.
    pub fn with_starts(mut self, starts: BTreeMap<String, Vec<[f64; 2]>>) -> Self {
        self.starts = starts;
        self
    }

    /// The tolerance.
    pub fn tolerance(&self) -> &Tolerance {
        &self.tol
    }

    /// The default junction check: dimension `d` within `fraction` of its
    /// spread `ranges[d]` over the training demonstrations (as a model
    /// records it in [`cnmp_core::ModelInfo::ranges`]); a dimension that
    /// never varied is not checked.
    pub fn from_ranges(ranges: &[f64], fraction: f64) -> Result<Self> {
        let fraction = check_threshold("junction", fraction)?;
        let tol = ranges
            .iter()
            .map(|r| {
                if *r > 0.0 {
                    r * fraction
                } else {
                    f64::INFINITY
                }
            })
            .collect();
        Self::with_tolerance(Tolerance::PerDim(tol), ranges.len())
    }
}

/// The fraction of each dimension's spread in the training demos that a
/// junction may jump by before `cnmp plan` prunes it by default.
pub const DEFAULT_JUNCTION_FRACTION: f64 = 0.1;

impl Junction {
    /// How far `near` is from the candidate's state, in words: the pose
    /// distance, or the worst dimension.
    fn gap(&self, c: &Candidate<'_>, near: &[f64]) -> String {
        if let Tolerance::Pose { metric, .. } = &self.tol {
            return format!(
                "{:.4} away from the state (pose distance)",
                metric.distance(near, c.from)
            );
        }
        let (d, gap) = worst_dim(near, c.from);
        format!("{gap:.4} away from the state in {}", c.dim_name(d))
    }
}

impl Pruner for Junction {
    fn decide(&self, c: &Candidate<'_>) -> Decision {
        if !self.tol.within(c.start_mean, c.from) {
            return Decision::prune(
                "junction",
                format!("start of {} is {}", c.skill.name, self.gap(c, c.start_mean)),
            );
        }
        let near = self
            .starts
            .get(&c.skill.name)
            .and_then(|region| nearest_start(c.from, region, &self.tol));
        match near {
            Some(near) if !self.tol.within(&near, c.from) => Decision::prune(
                "junction",
                format!("{}'s demos start {}", c.skill.name, self.gap(c, &near)),
            ),
            _ => Decision::Keep,
        }
    }
}

fn worst_dim(a: &[f64], b: &[f64]) -> (usize, f64) {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .enumerate()
        .fold((0, 0.0), |acc, (i, v)| if v > acc.1 { (i, v) } else { acc })
}

/// `sequence:THETA`: prunes when any consecutive difference of the whole
/// concatenated trajectory (junctions included) exceeds `theta` in some
/// dimension, the filter of the thesis (listing 5.15). Needs whole
/// trajectories.
#[derive(Clone, Debug, PartialEq)]
pub struct Sequence {
    theta: f64,
}

impl Sequence {
    /// Consecutive differences at most `theta`.
    pub fn new(theta: f64) -> Result<Self> {
        Ok(Sequence {
            theta: check_threshold("sequence", theta)?,
        })
    }
}

impl Pruner for Sequence {
    fn decide(&self, c: &Candidate<'_>) -> Decision {
        match c.max_sequence_step() {
            Some(step) => Decision::prune_if(step > self.theta, "sequence", || {
                format!("step of {step:.4} in {}", c.skill.name)
            }),
            None => Decision::Keep,
        }
    }
    fn needs_trajectory(&self) -> bool {
        true
    }
}

/// `std:S`: prunes when the predicted std at the skill's start or end
/// exceeds `S` in some dimension (the model is unsure there).
#[derive(Clone, Debug, PartialEq)]
pub struct StdLimit {
    max: f64,
}

impl StdLimit {
    /// Stds at most `max`.
    pub fn new(max: f64) -> Result<Self> {
        Ok(StdLimit {
            max: check_threshold("std", max)?,
        })
    }
}

impl Pruner for StdLimit {
    fn decide(&self, c: &Candidate<'_>) -> Decision {
        let worst = c
            .start_std
            .iter()
            .chain(c.end_std)
            .copied()
            .fold(0.0, f64::max);
        Decision::prune_if(worst > self.max, "std", || {
            format!("std {worst:.4} in {}", c.skill.name)
        })
    }
}

/// State bounds (workspace limits): prunes when the predicted start or end,
/// or any point of the segment when one is computed, leaves the box.
#[derive(Clone, Debug, PartialEq)]
pub struct Bounds {
    lower: Vec<f64>,
    upper: Vec<f64>,
}

impl Bounds {
    /// The box `lower <= state <= upper`; use infinities for free dimensions.
    pub fn new(lower: Vec<f64>, upper: Vec<f64>) -> Result<Self> {
        if lower.len() != upper.len() {
            return Err(Error::DimensionMismatch {
                what: "bounds".into(),
                expected: lower.len(),
                found: upper.len(),
            });
        }
        if let Some(i) =
            (0..lower.len()).find(|&i| lower[i].partial_cmp(&upper[i]).is_none_or(|o| o.is_gt()))
        {
            return Err(Error::InvalidSetting {
                name: "bounds",
                reason: format!(
                    "lower bound {} above upper bound {} in dimension {i}",
                    lower[i], upper[i]
                ),
            });
        }
        Ok(Bounds { lower, upper })
    }

    fn outside(&self, s: &[f64]) -> Option<usize> {
        (0..s.len().min(self.lower.len())).find(|&i| s[i] < self.lower[i] || s[i] > self.upper[i])
    }
}

impl Pruner for Bounds {
    fn decide(&self, c: &Candidate<'_>) -> Decision {
        let seg = c.segment.into_iter().flat_map(|s| s.chunks_exact(c.d_y()));
        for p in [c.start_mean, c.end_mean].into_iter().chain(seg) {
            if let Some(d) = self.outside(p) {
                return Decision::prune(
                    "bounds",
                    format!(
                        "{} = {:.4} outside [{}, {}] in {}",
                        c.dim_name(d),
                        p[d],
                        self.lower[d],
                        self.upper[d],
                        c.skill.name
                    ),
                );
            }
        }
        Decision::Keep
    }
}

/// Parses a pruner as the command line writes it: `junction:THETA`,
/// `sequence:THETA` or `std:S`.
pub fn parse_pruner(spec: &str) -> Result<Box<dyn Pruner>> {
    let (kind, v) = split_spec(spec)?;
    Ok(match kind {
        "junction" => Box::new(Junction::new(v)?),
        "sequence" => Box::new(Sequence::new(v)?),
        "std" => Box::new(StdLimit::new(v)?),
        other => {
            return Err(Error::InvalidSetting {
                name: "prune",
                reason: format!("unknown pruner `{other}` (expected junction, sequence or std)"),
            })
        }
    })
}

/// A pruner spec `KIND:VALUE` as its kind (trimmed) and its number; the
/// error names the spec.
pub(crate) fn split_spec(spec: &str) -> Result<(&str, f64)> {
    let bad = |reason: String| Error::InvalidSetting {
        name: "prune",
        reason,
    };
    let (kind, value) = spec.split_once(':').ok_or_else(|| {
        bad(format!(
            "`{spec}`: expected junction:THETA, sequence:THETA or std:S"
        ))
    })?;
    let v: f64 = value
        .trim()
        .parse()
        .map_err(|_| bad(format!("`{spec}`: `{value}` is not a number")))?;
    Ok((kind.trim(), v))
}
