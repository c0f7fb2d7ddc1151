//! Timed joint trajectories and resampling to a controller rate.

use crate::error::{Error, Result};

/// The most points a resampled trajectory (one controller run) may have:
/// 1e7, about 17 minutes at the largest rate ([`crate::MAX_RATE_HZ`]) and
/// 22 hours at the UR10's 125 Hz.
pub const MAX_TICKS: usize = 10_000_000;

/// One point of a joint trajectory.
#[derive(Clone, Debug, PartialEq)]
pub struct TrajPoint {
    /// Time from the start of the trajectory (s).
    pub time: f64,
    /// Joint positions (rad), in the trajectory's joint order.
    pub positions: Vec<f64>,
    /// Gripper command (the recorder's `gripper_position` units), if any.
    pub gripper: Option<f64>,
}

/// A timed joint trajectory with named joints.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct JointTrajectory {
    /// Joint names, one per position of each point.
    pub joint_names: Vec<String>,
    /// The points, in time order.
    pub points: Vec<TrajPoint>,
}

impl JointTrajectory {
    /// A trajectory from names, times (s) and positions (one row per time).
    pub fn new(joint_names: Vec<String>, times: &[f64], positions: Vec<Vec<f64>>) -> Result<Self> {
        if times.len() != positions.len() {
            return Err(Error::DimensionMismatch {
                expected: times.len(),
                found: positions.len(),
                what: "trajectory rows (one per time)",
            });
        }
        let points = times
            .iter()
            .zip(positions)
            .map(|(t, p)| TrajPoint {
                time: *t,
                positions: p,
                gripper: None,
            })
            .collect();
        Ok(JointTrajectory {
            joint_names,
            points,
        })
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether there is no point.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Duration from the first to the last point (s); 0 when empty.
    pub fn duration(&self) -> f64 {
        match (self.points.first(), self.points.last()) {
            (Some(a), Some(b)) => b.time - a.time,
            _ => 0.0,
        }
    }

    /// The state at time `t` (s), linearly interpolated, held at the ends.
    /// The gripper is interpolated when both neighbours have one, else held.
    pub fn sample(&self, t: f64) -> Option<TrajPoint> {
        let pts = &self.points;
        let first = pts.first()?;
        let last = pts.last()?;
        if t <= first.time {
            return Some(TrajPoint {
                time: t,
                ..first.clone()
            });
        }
        if t >= last.time {
            return Some(TrajPoint {
                time: t,
                ..last.clone()
            });
        }
        // First point with time > t.
        let k = pts.partition_point(|p| p.time <= t);
        let (a, b) = (&pts[k - 1], &pts[k]);
        let span = b.time - a.time;
        let w = if span > 0.0 { (t - a.time) / span } else { 1.0 };
        let positions = a
            .positions
            .iter()
            .zip(&b.positions)
            .map(|(x, y)| x + w * (y - x))
            .collect();
        let gripper = match (a.gripper, b.gripper) {
            (Some(x), Some(y)) => Some(x + w * (y - x)),
            (g, None) | (None, g) => g,
        };
        Some(TrajPoint {
            time: t,
            positions,
            gripper,
        })
    }

    /// The trajectory resampled at `rate_hz` (points at `t0 + k / rate`),
    /// ending exactly at the last point's time. The times must increase
    /// (run the safety check first). More than [`MAX_TICKS`] points (the
    /// duration times the rate) is an error before anything is allocated.
    pub fn resample(&self, rate_hz: f64) -> Result<JointTrajectory> {
        if !(rate_hz > 0.0 && rate_hz.is_finite()) {
            return Err(Error::InvalidSetting {
                name: "rate",
                reason: format!("controller rate must be positive, got {rate_hz}"),
            });
        }
        let (Some(first), Some(last)) = (self.points.first(), self.points.last()) else {
            return Err(Error::InvalidTrajectory {
                reason: "no point to resample".into(),
            });
        };
        let (t0, t1) = (first.time, last.time);
        let dt = 1.0 / rate_hz;
        let steps = ((t1 - t0) / dt - 1e-9).ceil().max(0.0);
        if steps >= MAX_TICKS as f64 {
            return Err(Error::InvalidTrajectory {
                reason: format!(
                    "{:.3} s at {rate_hz} Hz is {steps:.0} controller ticks, more than the {MAX_TICKS} a run may hold in memory (lower the rate or split the trajectory)",
                    t1 - t0
                ),
            });
        }
        let steps = steps as usize;
        let mut points = Vec::with_capacity(steps + 1);
        for k in 0..steps {
            let t = t0 + k as f64 * dt;
            points.extend(self.sample(t));
        }
        points.push(last.clone());
        Ok(JointTrajectory {
            joint_names: self.joint_names.clone(),
            points,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resample_hits_both_ends_and_interpolates() {
        let tr = JointTrajectory::new(
            vec!["a".into()],
            &[0.0, 1.0, 2.5],
            vec![vec![0.0], vec![1.0], vec![4.0]],
        )
        .unwrap();
        let r = tr.resample(2.0).unwrap();
        let times: Vec<f64> = r.points.iter().map(|p| p.time).collect();
        assert_eq!(times, vec![0.0, 0.5, 1.0, 1.5, 2.0, 2.5]);
        assert!((r.points[1].positions[0] - 0.5).abs() < 1e-12);
        assert!((r.points[3].positions[0] - 1.0 - 3.0 / 1.5 * 0.5).abs() < 1e-12);
        assert_eq!(r.points[5].positions[0], 4.0);
        assert!(tr.resample(0.0).is_err());
    }

    #[test]
    fn resampling_more_than_max_ticks_is_refused_before_allocating() {
        for (end, rate) in [(1e9, 125.0), (1e12, 1.0), (1001.0, 10_000.0), (1e300, 0.5)] {
            let tr =
                JointTrajectory::new(vec!["a".into()], &[0.0, end], vec![vec![0.0], vec![1.0]])
                    .unwrap();
            let e = tr.resample(rate).unwrap_err().to_string();
            assert!(e.contains("controller ticks"), "{end} s at {rate} Hz: {e}");
        }
        let tr = JointTrajectory::new(vec!["a".into()], &[0.0, 100.0], vec![vec![0.0], vec![1.0]])
            .unwrap();
        assert_eq!(tr.resample(1000.0).unwrap().points.len(), 100_001);
    }
}
