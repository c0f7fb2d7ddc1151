//! What a run is conditioned on besides the measured state.

use crate::error::{Error, Result};

/// The task of a run: its task parameters, and the goal and via-points the
/// motion must pass (besides the start, which is the measured state).
///
/// ```
/// let c = executor::Conditions::new(vec![1.0]).with_goal(vec![0.3, -0.2]).with_via(0.5, vec![0.1, 0.0]);
/// assert_eq!(c.observations(), vec![(0.5, vec![0.1, 0.0]), (1.0, vec![0.3, -0.2])]);
/// ```
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Conditions {
    /// Task parameters, one per the model's task parameter.
    pub tp: Vec<f64>,
    /// The joint positions at phase 1, if given.
    pub goal: Option<Vec<f64>>,
    /// Via-points: a phase in (0, 1] and the joint positions there.
    pub vias: Vec<(f64, Vec<f64>)>,
}

impl Conditions {
    /// Conditions with task parameters `tp` and no goal or via-point.
    pub fn new(tp: Vec<f64>) -> Conditions {
        Conditions {
            tp,
            ..Conditions::default()
        }
    }

    /// The same with a goal.
    pub fn with_goal(mut self, goal: Vec<f64>) -> Conditions {
        self.goal = Some(goal);
        self
    }

    /// The same with one more via-point.
    pub fn with_via(mut self, t: f64, y: Vec<f64>) -> Conditions {
        self.vias.push((t, y));
        self
    }

    /// The via-points and the goal (at phase 1), in phase order.
    pub fn observations(&self) -> Vec<(f64, Vec<f64>)> {
        let mut obs = self.vias.clone();
        obs.extend(self.goal.iter().map(|g| (1.0, g.clone())));
        obs.sort_by(|a, b| a.0.total_cmp(&b.0));
        obs
    }
}

/// Checks `conditions` for a model of `d_tp` task parameters and an arm
/// of `limits`: counts, finite values, phases in (0, 1], positions within
/// the joint limits.
pub(crate) fn check(
    conditions: &Conditions,
    d_tp: usize,
    limits: &[robots::JointLimit],
    names: &[String],
) -> Result<()> {
    if conditions.tp.len() != d_tp {
        return Err(Error::DimensionMismatch {
            expected: d_tp,
            found: conditions.tp.len(),
            what: "task parameters",
        });
    }
    if let Some(v) = conditions.tp.iter().find(|v| !v.is_finite()) {
        return Err(Error::InvalidSetting {
            name: "tp",
            reason: format!("{v} is not finite"),
        });
    }
    for (t, y) in conditions.observations() {
        let what = if t == 1.0 && conditions.goal.as_ref() == Some(&y) {
            "goal".to_string()
        } else {
            format!("via-point at phase {t}")
        };
        let name = if what == "goal" { "goal" } else { "via" };
        if !(t > 0.0 && t <= 1.0) {
            return Err(Error::InvalidSetting {
                name,
                reason: format!(
                    "{what}: the phase must lie in (0, 1] (phase 0 is the measured start)"
                ),
            });
        }
        if y.len() != limits.len() {
            return Err(Error::InvalidSetting {
                name,
                reason: format!(
                    "{what}: {} values, the arm has {} joints",
                    y.len(),
                    limits.len()
                ),
            });
        }
        for ((q, l), n) in y.iter().zip(limits).zip(names) {
            if !(q.is_finite() && *q >= l.min && *q <= l.max) {
                return Err(Error::InvalidSetting {
                    name,
                    reason: format!(
                        "{what}: joint `{n}` at {q} is outside [{}, {}]",
                        l.min, l.max
                    ),
                });
            }
        }
    }
    Ok(())
}
