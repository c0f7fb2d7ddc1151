use serde::{Deserialize, Serialize};

use crate::error::{same_len, Error, Result};
use crate::orientation::{Chart, OrientationGroup};

/// The fallback pass-through kernel length (phase): a tenth of the motion,
/// short enough to leave the rest of the trajectory to the model. A model
/// trained by this build records a length chosen from its training demos
/// ([`ModelInfo::pass_through`]); this one serves models that record none
/// (files of older builds, data with no two demos of one task) and the
/// benchmarks and blends whose settings were measured with it.
pub const DEFAULT_PASS_THROUGH: f64 = 0.1;

/// A named skill: a task-parameter vector stored with the model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Skill {
    /// The skill's name (for example `up`).
    pub name: String,
    /// Its task parameters.
    pub tp: Vec<f64>,
}

/// Names that travel with a model: output dimensions, task parameters and skills.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct ModelInfo {
    /// One name per output dimension.
    pub value_names: Vec<String>,
    /// One name per task parameter.
    pub tp_names: Vec<String>,
    /// The skills the data named, if any.
    pub skills: Vec<Skill>,
    /// The output dimensions that describe the world rather than the robot
    /// (env-state), by name.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub world: Vec<String>,
    /// Discrete output dimensions and their levels, by name.
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub levels: std::collections::BTreeMap<String, Vec<f64>>,
    /// The fastest change per unit phase of each skill's training
    /// demonstrations, per output dimension, by skill name (training
    /// records it; a blend holds its speed to it).
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub speeds: std::collections::BTreeMap<String, Vec<f64>>,
    /// The fastest turn per unit phase of each skill's training
    /// demonstrations, per orientation group (radians of geodesic angle
    /// between consecutive rows over their phase step), by skill name
    /// (training records it; a blend of pose skills turns no faster).
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub turn_speeds: std::collections::BTreeMap<String, Vec<f64>>,
    /// Where each skill's training demonstrations start: per output
    /// dimension the lowest and the highest value of their first rows, by
    /// skill name (training records it; the planner's world-jump pruner
    /// refuses a skill in a world none of its demos started in).
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub starts: std::collections::BTreeMap<String, Vec<[f64; 2]>>,
    /// The spread (largest minus smallest value) of each output dimension
    /// over the training demonstrations; empty when not recorded (training
    /// records it; the planner derives its default junction tolerance from
    /// it).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub ranges: Vec<f64>,
    /// The pass-through kernel length (phase units) chosen from the
    /// training demonstrations when the model was trained (training records
    /// it; see `cnmp_train::Dataset::pass_through_length`); `None` in files
    /// of older builds and for data that cannot tell (no two demos of one
    /// task), where predictions use [`DEFAULT_PASS_THROUGH`] instead
    /// ([`ModelInfo::pass_through_length`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pass_through: Option<f64>,
    /// The observation noise the model was trained with, as a fraction of
    /// each value dimension's standard deviation over the training demos
    /// (training records it, chosen from the demos unless a fixed level
    /// was asked for; see `cnmp_train::Profile`); `None` in files of older
    /// builds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub obs_noise: Option<f64>,
    /// The probability with which a training task observed its demo's
    /// start first (training records it); `None` in files of older builds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_obs: Option<f64>,
    /// The orientation groups: which four value dimensions form one unit
    /// quaternion, and the reference of the chart the network learns it in
    /// ([`Chart`], module docs of `orientation`); empty for a model
    /// without orientations and in files of older builds.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub orientations: Vec<OrientationGroup>,
    /// The pose distance weight `rho` (value units per radian) of
    /// `|dp| + rho * angle(dq)`, chosen from the training data's ranges
    /// (`cnmp_train::Dataset::pose_weight`); `None` for a model without
    /// orientations and in files of older builds ([`ModelInfo::pose_weight`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rho: Option<f64>,
}

impl ModelInfo {
    /// Default names `y0, y1, ...` and `tp0, ...` with no skills.
    pub fn unnamed(d_tp: usize, d_y: usize) -> Self {
        ModelInfo {
            value_names: (0..d_y).map(|i| format!("y{i}")).collect(),
            tp_names: (0..d_tp).map(|i| format!("tp{i}")).collect(),
            ..Default::default()
        }
    }

    /// Checks the names and records against a network of `d_tp` task
    /// parameters and `d_y` value columns (three per orientation group).
    pub(crate) fn check(&self, d_tp: usize, d_y: usize) -> Result<()> {
        // Four value dimensions per group, three network columns.
        let d_y = d_y + self.orientations.len();
        same_len("value names", d_y, self.value_names.len())?;
        Chart::new(d_y, &self.orientations)?;
        if let Some(rho) = self.rho {
            if !(rho > 0.0 && rho.is_finite()) {
                return Err(Error::InvalidConfig {
                    name: "pose weight",
                    reason: format!("the recorded rho {rho} is not positive and finite"),
                });
            }
        }
        same_len("task-parameter names", d_tp, self.tp_names.len())?;
        for s in &self.skills {
            same_len("skill task parameters", d_tp, s.tp.len())?;
        }
        let bad = |reason: String| {
            Err(Error::InvalidConfig {
                name: "world dimensions",
                reason,
            })
        };
        for name in self.world.iter().chain(self.levels.keys()) {
            if !self.value_names.contains(name) {
                return bad(format!("`{name}` is not one of the value names"));
            }
        }
        for (name, l) in &self.levels {
            if l.is_empty() || l.iter().any(|v| !v.is_finite()) {
                return bad(format!("`{name}` needs at least one finite level"));
            }
        }
        if !self.ranges.is_empty() {
            same_len("value ranges", d_y, self.ranges.len())?;
            if self.ranges.iter().any(|x| !(x.is_finite() && *x >= 0.0)) {
                return Err(Error::InvalidConfig {
                    name: "value ranges",
                    reason: "ranges must be finite and >= 0".into(),
                });
            }
        }
        if let Some(l) = self.pass_through {
            if !(l > 0.0 && l.is_finite()) {
                return Err(Error::InvalidConfig {
                    name: "pass-through length",
                    reason: format!("the recorded length {l} is not a positive finite phase span"),
                });
            }
        }
        if let Some(f) = self.obs_noise {
            if !(f >= 0.0 && f.is_finite()) {
                return Err(Error::InvalidConfig {
                    name: "observation noise",
                    reason: format!("the recorded level {f} is not a finite fraction >= 0"),
                });
            }
        }
        if let Some(p) = self.start_obs {
            if !(0.0..=1.0).contains(&p) {
                return Err(Error::InvalidConfig {
                    name: "start observation",
                    reason: format!("the recorded probability {p} is not in [0, 1]"),
                });
            }
        }
        for (name, v) in &self.speeds {
            if self.skill(name).is_none() {
                return Err(Error::InvalidConfig {
                    name: "skill speeds",
                    reason: format!("`{name}` is not one of the skills"),
                });
            }
            same_len("skill speeds", d_y, v.len())?;
            if v.iter().any(|x| !(x.is_finite() && *x >= 0.0)) {
                return Err(Error::InvalidConfig {
                    name: "skill speeds",
                    reason: format!("`{name}`: speeds must be finite and >= 0"),
                });
            }
        }
        Ok(())
    }

    /// The chart between the value dimensions and the network's columns
    /// ([`Chart`]; the identity without orientation groups).
    pub fn chart(&self) -> Result<Chart> {
        Chart::new(self.value_names.len(), &self.orientations)
    }

    /// The pose distance weight `rho` in value units per radian: the
    /// recorded [`ModelInfo::rho`], or 1 when the model records none.
    pub fn pose_weight(&self) -> f64 {
        self.rho.unwrap_or(1.0)
    }

    /// The kernel length a prediction passes through its observations with
    /// unless told otherwise: the recorded [`ModelInfo::pass_through`], or
    /// [`DEFAULT_PASS_THROUGH`] when the model records none.
    pub fn pass_through_length(&self) -> f64 {
        self.pass_through.unwrap_or(DEFAULT_PASS_THROUGH)
    }

    /// The recorded [`ModelInfo::speeds`] of the skill with exactly these
    /// task parameters, if any.
    pub fn speed_of(&self, tp: &[f64]) -> Option<&[f64]> {
        let skill = self.skills.iter().find(|s| s.tp == tp)?;
        self.speeds.get(&skill.name).map(Vec::as_slice)
    }

    /// The recorded [`ModelInfo::turn_speeds`] of the skill with exactly
    /// these task parameters, if any.
    pub fn turn_speed_of(&self, tp: &[f64]) -> Option<&[f64]> {
        let skill = self.skills.iter().find(|s| s.tp == tp)?;
        self.turn_speeds.get(&skill.name).map(Vec::as_slice)
    }

    /// The recorded [`ModelInfo::starts`] of the skill with exactly these
    /// task parameters, if any.
    pub fn start_of(&self, tp: &[f64]) -> Option<&[[f64; 2]]> {
        let skill = self.skills.iter().find(|s| s.tp == tp)?;
        self.starts.get(&skill.name).map(Vec::as_slice)
    }

    /// The skill of that name.
    pub fn skill(&self, name: &str) -> Option<&Skill> {
        self.skills.iter().find(|s| s.name == name)
    }
}

/// Per-dimension affine normalisation of the values: the network sees
/// `(y - shift) / scale`; predictions are mapped back to data units.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Normaliser {
    /// Subtracted from each dimension.
    pub shift: Vec<f64>,
    /// Each dimension is divided by this (positive).
    pub scale: Vec<f64>,
}

impl Normaliser {
    /// The identity for `d_y` dimensions.
    pub fn identity(d_y: usize) -> Self {
        Normaliser {
            shift: vec![0.0; d_y],
            scale: vec![1.0; d_y],
        }
    }

    /// Mean and standard deviation of each dimension over the rows given.
    /// A dimension that never changes keeps scale 1.
    pub fn fit<'a>(d_y: usize, rows: impl IntoIterator<Item = &'a [f64]>) -> Self {
        let mut n = 0usize;
        let mut sum = vec![0.0; d_y];
        let mut sq = vec![0.0; d_y];
        for r in rows {
            n += 1;
            for d in 0..d_y {
                sum[d] += r[d];
                sq[d] += r[d] * r[d];
            }
        }
        if n == 0 {
            return Self::identity(d_y);
        }
        let nf = n as f64;
        let shift: Vec<f64> = sum.iter().map(|s| s / nf).collect();
        let scale = (0..d_y)
            .map(|d| {
                let var = (sq[d] / nf - shift[d] * shift[d]).max(0.0);
                let sd = var.sqrt();
                if sd > 1e-12 * (1.0 + shift[d].abs()) {
                    sd
                } else {
                    1.0
                }
            })
            .collect();
        Normaliser { shift, scale }
    }

    pub(crate) fn check(&self, d_y: usize) -> Result<()> {
        for (what, v) in [
            ("normaliser shift", &self.shift),
            ("normaliser scale", &self.scale),
        ] {
            same_len(what, d_y, v.len())?;
        }
        if let Some(index) = self.scale.iter().position(|s| !(s.is_finite() && *s > 0.0)) {
            return Err(Error::InvalidConfig {
                name: "normaliser",
                reason: format!("scale of dimension {index} must be finite and positive"),
            });
        }
        if let Some(index) = self.shift.iter().position(|s| !s.is_finite()) {
            return Err(Error::NonFinite {
                what: "normaliser shift",
                index,
            });
        }
        Ok(())
    }
}
