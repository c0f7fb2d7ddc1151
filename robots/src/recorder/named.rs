//! Recordings from rows of named columns: a prediction, a blend, a plan
//! or a training demo, in joint space or as poses.

use super::*;

/// The longest recording written from phases (s): 10^6 s (11.6 days),
/// so that every time keeps sub-millisecond steps and the ROS stamps
/// (whole seconds and nanoseconds) stay exact.
pub const MAX_RECORDING_SECONDS: f64 = 1e6;

/// Checks a recording's duration (s): positive, finite, at most
/// [`MAX_RECORDING_SECONDS`]; the reason says the range.
pub fn check_duration(seconds: f64) -> std::result::Result<(), String> {
    if seconds > 0.0 && seconds <= MAX_RECORDING_SECONDS {
        Ok(())
    } else {
        Err(format!(
            "must be in (0, {MAX_RECORDING_SECONDS:e}] seconds, got {}",
            cnmp_core::short_number(seconds)
        ))
    }
}

/// Times mapped to phase [0, 1] (first to last), as training maps a demo.
fn phase_of(times: &[f64]) -> Result<Vec<f64>> {
    let (Some(&first), Some(&last)) = (times.first(), times.last()) else {
        return Err(Error::InvalidTrajectory {
            reason: "no rows".into(),
        });
    };
    let span = last - first;
    if !(span > 0.0 && span.is_finite()) {
        return Err(Error::InvalidTrajectory {
            reason: format!("time does not increase (from {first} to {last})"),
        });
    }
    Ok(times.iter().map(|t| (t - first) / span).collect())
}

impl Recording {
    /// A recording of `arm` from rows of named columns at `times_s` (s):
    /// the columns are `arm`'s joints (poses by FK) or the seven pose
    /// columns (joints by IK from home), optionally `gripper_position`;
    /// `<name>_mean` columns of a `cnmp predict` output count as `<name>`.
    /// This is what a command writing `--format recorder` needs.
    pub fn from_named_rows(
        arm: &Arm,
        times_s: &[f64],
        names: &[String],
        rows: &[Vec<f64>],
        ik: &IkConfig,
    ) -> Result<Recording> {
        if times_s.len() != rows.len() {
            return Err(Error::DimensionMismatch {
                expected: times_s.len(),
                found: rows.len(),
                what: "rows (one per time)",
            });
        }
        if let Some(r) = rows.iter().find(|r| r.len() != names.len()) {
            return Err(Error::DimensionMismatch {
                expected: names.len(),
                found: r.len(),
                what: "values in a row (one per name)",
            });
        }
        let phase = phase_of(times_s)?;
        let span = times_s[times_s.len() - 1] - times_s[0];
        Recording::from_phases(arm, &phase, &rows.concat(), names, span, ik)
    }

    /// A recording of `arm` from rows at phases `phase` in [0, 1] (a
    /// training demo's or a prediction's), `values` row-major with one
    /// value per name of `value_names`: joint names (pose by FK) or the
    /// seven pose columns (joints by IK seeded from home), optionally with
    /// `gripper_position`. Phase is stretched to `duration_s` seconds.
    pub fn from_phases(
        arm: &Arm,
        phase: &[f64],
        values: &[f64],
        value_names: &[String],
        duration_s: f64,
        ik: &IkConfig,
    ) -> Result<Recording> {
        check_duration(duration_s).map_err(|reason| Error::InvalidSetting {
            name: "duration",
            reason,
        })?;
        let (n, d) = (phase.len(), value_names.len());
        if values.len() != n * d {
            return Err(Error::DimensionMismatch {
                expected: n * d,
                found: values.len(),
                what: "demo values (rows x named dimensions)",
            });
        }
        let row = move |i: usize| &values[i * d..(i + 1) * d];
        // A name matches itself, its padded or unpadded form, or the
        // `<name>_mean` column of a `cnmp predict` output.
        let find = |n: &str| {
            value_names.iter().position(|v| {
                v == n
                    || strip(v) == strip(n)
                    || v.strip_suffix("_mean")
                        .is_some_and(|m| strip(m) == strip(n))
            })
        };
        let gripper = find(GRIPPER_POSITION_COLUMN);
        let joint_idx: Option<Vec<usize>> = arm.joint_names().iter().map(|n| find(n)).collect();
        let pose_idx: Option<Vec<usize>> = POSE_COLUMNS.iter().map(|n| find(n)).collect();
        let times: Vec<f64> = phase.iter().map(|p| p * duration_s).collect();
        let positions: Vec<Vec<f64>> = if let Some(idx) = joint_idx {
            (0..n)
                .map(|i| idx.iter().map(|&k| row(i)[k]).collect())
                .collect()
        } else if let Some(idx) = pose_idx {
            let poses: Vec<Pose> = (0..n)
                .map(|i| {
                    let r = row(i);
                    Pose::from_array([
                        r[idx[0]], r[idx[1]], r[idx[2]], r[idx[3]], r[idx[4]], r[idx[5]], r[idx[6]],
                    ])
                })
                .collect();
            arm.ik_path(&poses, arm.home(), ik)?
        } else {
            return Err(Error::InvalidTrajectory {
                reason: format!(
                    "values [{}] are neither the joints of {} nor the seven pose columns",
                    value_names.join(", "),
                    arm
                ),
            });
        };
        let mut traj = JointTrajectory::new(arm.joint_names().to_vec(), &times, positions)?;
        if let Some(g) = gripper {
            for (i, p) in traj.points.iter_mut().enumerate() {
                p.gripper = Some(row(i)[g]);
            }
        }
        Recording::from_trajectory(arm, &traj)
    }
}
