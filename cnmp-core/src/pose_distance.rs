//! The one distance between two states whose values hold orientations:
//! `|dp| + rho * sum_g angle(dq_g)`, the Euclidean distance over the
//! dimensions outside every orientation group plus, per group, the
//! geodesic angle between the two unit quaternions scaled by `rho`
//! (length per radian). Blend's closest points, its path and the
//! planner's junction and goal distances all measure with it, so that a
//! pose skill is compared the same way everywhere and `q` and `-q` are one
//! rotation.

use crate::error::{Error, Result};
use crate::rotation::Quat;

/// The pose distance of states of `d` values with orientation groups.
///
/// Without groups it is the Euclidean distance ([`crate::euclidean`]). A
/// metric: symmetric, zero for the same pose (`q` and `-q` included), and
/// it obeys the triangle inequality (a sum of metrics), so that an A*
/// search that measures with it stays admissible.
///
/// ```
/// use cnmp_core::PoseDistance;
/// // x, y, z and one quaternion (x, y, z, w); 0.5 m per radian.
/// let m = PoseDistance::new(7, vec![[3, 4, 5, 6]], 0.5)?;
/// let a = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
/// let half_turn_z = [0.3, 0.4, 0.0, 0.0, 0.0, 1.0, 0.0];
/// assert!((m.distance(&a, &half_turn_z) - (0.5 + 0.5 * std::f64::consts::PI)).abs() < 1e-12);
/// let minus: Vec<f64> = a.iter().enumerate().map(|(i, v)| if i >= 3 { -v } else { *v }).collect();
/// assert_eq!(m.distance(&a, &minus), 0.0);
/// # Ok::<(), cnmp_core::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct PoseDistance {
    d: usize,
    groups: Vec<[usize; 4]>,
    rho: f64,
    /// The dimensions outside every group.
    linear: Vec<usize>,
}

impl PoseDistance {
    /// States of `d` values; each group names the columns of one
    /// quaternion `x, y, z, w`; `rho` is the length (in the data's units)
    /// that one radian of turn counts as, finite and >= 0.
    pub fn new(d: usize, groups: Vec<[usize; 4]>, rho: f64) -> Result<Self> {
        if !(rho.is_finite() && rho >= 0.0) {
            return Err(Error::InvalidConfig {
                name: "rho",
                reason: format!("length per radian must be finite and >= 0, got {rho}"),
            });
        }
        let mut used = vec![false; d];
        for g in &groups {
            for &c in g {
                if c >= d {
                    return Err(Error::InvalidConfig {
                        name: "orientation",
                        reason: format!("column {c} of a group is outside the {d} values"),
                    });
                }
                if used[c] {
                    return Err(Error::InvalidConfig {
                        name: "orientation",
                        reason: format!("column {c} is in two orientation groups"),
                    });
                }
                used[c] = true;
            }
        }
        let linear = (0..d).filter(|i| !used[*i]).collect();
        Ok(PoseDistance {
            d,
            groups,
            rho,
            linear,
        })
    }

    /// The Euclidean distance over `d` values (no groups).
    pub fn euclidean(d: usize) -> Self {
        PoseDistance {
            d,
            groups: Vec::new(),
            rho: 0.0,
            linear: (0..d).collect(),
        }
    }

    /// The number of values of a state.
    pub fn dims(&self) -> usize {
        self.d
    }

    /// The orientation groups (columns `x, y, z, w`).
    pub fn groups(&self) -> &[[usize; 4]] {
        &self.groups
    }

    /// Length per radian.
    pub fn rho(&self) -> f64 {
        self.rho
    }

    /// The dimensions outside every group.
    pub fn linear(&self) -> &[usize] {
        &self.linear
    }

    /// Whether `dim` is in an orientation group.
    pub fn is_orientation(&self, dim: usize) -> bool {
        self.groups.iter().any(|g| g.contains(&dim))
    }

    /// The Euclidean distance over the dimensions outside the groups.
    pub fn position_distance(&self, a: &[f64], b: &[f64]) -> f64 {
        self.linear
            .iter()
            .map(|&i| (a[i] - b[i]) * (a[i] - b[i]))
            .sum::<f64>()
            .sqrt()
    }

    /// The geodesic angle (rad, in [0, pi]) between the quaternions of
    /// group `g` of `a` and `b`.
    pub fn angle(&self, g: usize, a: &[f64], b: &[f64]) -> f64 {
        let c = self.groups[g];
        quaternion_angle(c.map(|i| a[i]), c.map(|i| b[i]))
    }

    /// `|dp| + rho * sum_g angle_g`.
    pub fn distance(&self, a: &[f64], b: &[f64]) -> f64 {
        let turn: f64 = (0..self.groups.len()).map(|g| self.angle(g, a, b)).sum();
        self.position_distance(a, b) + self.rho * turn
    }
}

impl crate::meta::ModelInfo {
    /// The pose distance of this model's values: its orientation groups
    /// ([`ModelInfo::orientations`](crate::ModelInfo::orientations)) with
    /// `rho` when given, else the weight the model recorded from its
    /// training data ([`ModelInfo::pose_weight`](crate::ModelInfo::pose_weight));
    /// the Euclidean distance for a model without orientations.
    pub fn pose_distance(&self, rho: Option<f64>) -> Result<PoseDistance> {
        if self.orientations.is_empty() {
            return Ok(PoseDistance::euclidean(self.value_names.len()));
        }
        PoseDistance::new(
            self.value_names.len(),
            self.orientations.iter().map(|g| g.columns).collect(),
            rho.unwrap_or_else(|| self.pose_weight()),
        )
    }
}

/// The geodesic angle (rad, in [0, pi]) of the rotation between two
/// quaternions `x, y, z, w`, each scaled to unit norm first
/// ([`Quat::angle`]); NaN where one is zero or not finite.
fn quaternion_angle(a: [f64; 4], b: [f64; 4]) -> f64 {
    let unit = |q: [f64; 4]| {
        let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
        Quat::new(q.map(|v| v / n)).ok()
    };
    match (unit(a), unit(b)) {
        (Some(a), Some(b)) => a.angle(b),
        _ => f64::NAN,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn quat() -> impl Strategy<Value = [f64; 4]> {
        prop::array::uniform4(-1.0f64..1.0)
            .prop_filter("non-zero", |q| q.iter().map(|v| v * v).sum::<f64>() > 1e-3)
    }

    #[test]
    fn angles_of_known_rotations() {
        let id = [0.0, 0.0, 0.0, 1.0];
        let h = std::f64::consts::FRAC_PI_4;
        // 90 degrees about z.
        let z90 = [0.0, 0.0, h.sin(), h.cos()];
        assert!((quaternion_angle(id, z90) - 2.0 * h).abs() < 1e-15);
        assert_eq!(quaternion_angle(z90, z90.map(|v| -v)), 0.0);
        let tiny = [1e-9, 0.0, 0.0, 1.0];
        assert!((quaternion_angle(id, tiny) - 2e-9).abs() < 1e-20);
        // Scaled quaternions are the same rotations; a zero one is none.
        assert!((quaternion_angle(id.map(|v| 3.0 * v), z90) - 2.0 * h).abs() < 1e-15);
        assert!(quaternion_angle(id, [0.0; 4]).is_nan());
        assert!(PoseDistance::new(7, vec![[3, 4, 5, 7]], 1.0).is_err());
        assert!(PoseDistance::new(8, vec![[0, 1, 2, 3], [3, 4, 5, 6]], 1.0).is_err());
        assert!(PoseDistance::new(7, vec![[3, 4, 5, 6]], -1.0).is_err());
        let e = PoseDistance::euclidean(2);
        assert_eq!(e.distance(&[0.0, 0.0], &[3.0, 4.0]), 5.0);
    }

    proptest! {
        #[test]
        fn the_pose_distance_is_a_metric(
            p in prop::array::uniform3(prop::array::uniform3(-1.0f64..1.0)),
            q in prop::array::uniform3(quat()),
            rho in 0.0f64..2.0,
        ) {
            let m = PoseDistance::new(7, vec![[3, 4, 5, 6]], rho).unwrap();
            let s: Vec<Vec<f64>> = (0..3).map(|i| {
                let mut v = p[i].to_vec();
                v.extend(q[i]);
                v
            }).collect();
            let (a, b, c) = (&s[0], &s[1], &s[2]);
            prop_assert!((m.distance(a, b) - m.distance(b, a)).abs() < 1e-12);
            prop_assert!(m.distance(a, c) <= m.distance(a, b) + m.distance(b, c) + 1e-9);
            let mut flipped = a.clone();
            flipped[3..].iter_mut().for_each(|v| *v = -*v);
            prop_assert_eq!(m.distance(a, &flipped), 0.0);
            prop_assert_eq!(m.distance(a, a), 0.0);
            let angle = m.angle(0, a, b);
            prop_assert!((0.0..=std::f64::consts::PI + 1e-12).contains(&angle));
        }
    }
}
