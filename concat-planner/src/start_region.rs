//! Where a skill's demonstrations started, as a region of states, and the
//! state of that region nearest a given one: the junction pruner's check
//! that a skill is applied only where it was shown
//! ([`Junction::with_starts`](crate::Junction::with_starts)).

use crate::goal::Tolerance;

/// The state nearest `from` in the box `region` (per dimension the lowest
/// and highest first value of a skill's demos, as
/// [`cnmp_core::ModelInfo::starts`] records it).
///
/// Outside orientation groups each value is clamped into its interval:
/// the nearest point of the box in every metric the planner uses. With a
/// pose tolerance each group's quaternion is first taken in the hemisphere
/// of the box's centre (`q` and `-q` are one rotation; demos are recorded
/// with either sign), clamped per component and normalised again, so the
/// result is a rotation inside (or on the edge of) the box; a quaternion
/// inside the box is returned as it is. `None` when the region does not
/// have one interval per value.
pub(crate) fn nearest_start(
    from: &[f64],
    region: &[[f64; 2]],
    tol: &Tolerance,
) -> Option<Vec<f64>> {
    if region.len() != from.len() {
        return None;
    }
    let mut near: Vec<f64> = from
        .iter()
        .zip(region)
        .map(|(&v, &interval)| into(v, interval))
        .collect();
    if let Tolerance::Pose { metric, .. } = tol {
        for group in metric.groups() {
            let centre = group.map(|i| 0.5 * (region[i][0] + region[i][1]));
            let q = group.map(|i| from[i]);
            let dot: f64 = q.iter().zip(&centre).map(|(a, b)| a * b).sum();
            let sign = if dot < 0.0 { -1.0 } else { 1.0 };
            let clamped: [f64; 4] = std::array::from_fn(|k| into(sign * q[k], region[group[k]]));
            let norm = clamped.iter().map(|v| v * v).sum::<f64>().sqrt();
            let unit = if norm > 1e-12 {
                clamped.map(|v| v / norm)
            } else {
                q
            };
            for (k, &i) in group.iter().enumerate() {
                near[i] = unit[k];
            }
        }
    }
    Some(near)
}

/// `v` clamped into the interval (its ends in either order). Never
/// panics: a model file's record is read as it is, and `f64::clamp`
/// would panic on a NaN end (here two NaN ends clamp nothing, one NaN end
/// leaves the other as the interval).
fn into(v: f64, [lo, hi]: [f64; 2]) -> f64 {
    v.max(lo.min(hi)).min(hi.max(lo))
}

#[cfg(test)]
mod tests {
    use super::*;
    use cnmp_core::PoseDistance;

    fn pose_tol() -> Tolerance {
        Tolerance::Pose {
            metric: PoseDistance::new(7, vec![[3, 4, 5, 6]], 0.5).unwrap(),
            tol: 0.01,
        }
    }

    /// A box around the gripper pointing down (q = (0, 1, 0, 0)), turned a
    /// little about the vertical.
    fn region() -> Vec<[f64; 2]> {
        vec![
            [0.5, 0.6],
            [0.1, 0.2],
            [-0.1, -0.05],
            [-0.05, 0.05],
            [0.995, 1.0],
            [-0.01, 0.01],
            [-0.01, 0.01],
        ]
    }

    #[test]
    fn a_state_inside_is_its_own_nearest_start_with_either_sign() {
        let inside = [0.55, 0.15, -0.07, 0.0, 1.0, 0.0, 0.0];
        let tol = pose_tol();
        assert_eq!(nearest_start(&inside, &region(), &tol).unwrap(), inside);
        let flipped = [0.55, 0.15, -0.07, -0.0, -1.0, -0.0, -0.0];
        let near = nearest_start(&flipped, &region(), &tol).unwrap();
        let Tolerance::Pose { metric, .. } = &tol else {
            unreachable!()
        };
        assert_eq!(metric.distance(&near, &flipped), 0.0);
    }

    #[test]
    fn a_state_outside_is_measured_to_the_edge_of_the_box() {
        let tol = pose_tol();
        let Tolerance::Pose { metric, .. } = &tol else {
            unreachable!()
        };
        // 0.3 beyond x's interval, same rotation: the distance is 0.3.
        let outside = [0.9, 0.15, -0.07, 0.0, 1.0, 0.0, 0.0];
        let near = nearest_start(&outside, &region(), &tol).unwrap();
        assert!((metric.distance(&near, &outside) - 0.3).abs() < 1e-12);
        // A quarter turn about the vertical: far outside the box's turn.
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let turned = [0.55, 0.15, -0.07, h, h, 0.0, 0.0];
        let near = nearest_start(&turned, &region(), &tol).unwrap();
        let angle = metric.angle(0, &near, &turned);
        assert!(
            angle > 1.4 && angle < std::f64::consts::FRAC_PI_2,
            "{angle}"
        );
        let unit: f64 = near[3..].iter().map(|v| v * v).sum::<f64>();
        assert!((unit - 1.0).abs() < 1e-12);
    }

    #[test]
    fn per_dimension_states_are_clamped_and_a_wrong_length_has_no_start() {
        let tol = Tolerance::PerDim(vec![0.1, 0.1]);
        let r = [[0.0, 1.0], [2.0, 3.0]];
        assert_eq!(
            nearest_start(&[1.5, 2.5], &r, &tol).unwrap(),
            vec![1.0, 2.5]
        );
        assert!(nearest_start(&[1.5], &r, &tol).is_none());
        // NaN ends (a hostile file) do not panic: an interval of two NaN
        // ends clamps nothing, one NaN end leaves the other as the point.
        let nan = [[f64::NAN, f64::NAN], [2.0, f64::NAN]];
        assert_eq!(
            nearest_start(&[1.5, 2.5], &nan, &tol).unwrap(),
            vec![1.5, 2.0]
        );
    }
}
