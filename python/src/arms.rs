//! `cnmp.robots`: forward and inverse kinematics and the safety check of
//! the UR10 and the Baxter's arms, on NumPy arrays.

use pyo3::prelude::*;
use robots::{Arm, IkConfig, JointTrajectory, Pose, RobotKind, SafetyCheck};

use crate::convert::{matrix, to_matrix, vector};
use crate::errors::{self, value_error};

fn arm(py: Python<'_>, robot: &str) -> PyResult<Arm> {
    robot
        .parse::<RobotKind>()
        .map(RobotKind::arm)
        .map_err(|e| errors::robot(py, e))
}

/// Joint rows `(P, dof)` of `arm`, checked.
fn joints(arm: &Arm, q: &Bound<'_, PyAny>, what: &str) -> PyResult<(usize, Vec<f64>)> {
    let (rows, cols, v) = matrix(q, what)?;
    if cols != arm.dof() {
        return Err(value_error(format!(
            "{what}: {cols} columns, {} has {} joints ({})",
            arm.name(),
            arm.dof(),
            arm.joint_names().join(", ")
        )));
    }
    Ok((rows, v))
}

/// Forward kinematics: joints (P, dof) in rad -> poses (P, 7): position
/// x, y, z in m and orientation quaternion x, y, z, w.
#[pyfunction]
pub(crate) fn fk<'py>(
    py: Python<'py>,
    robot: &str,
    joints: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
    let arm = arm(py, robot)?;
    let (rows, q) = self::joints(&arm, joints, "joints")?;
    let dof = arm.dof();
    let mut out = Vec::with_capacity(rows * 7);
    for r in 0..rows {
        let pose = arm
            .fk(&q[r * dof..(r + 1) * dof])
            .map_err(|e| value_error(format!("joints: row {r}: {}", errors::robot(py, e))))?;
        out.extend(pose.to_array());
    }
    to_matrix(py, rows, 7, out)
}

/// Inverse kinematics: poses (P, 7) -> joints (P, dof), each row solved
/// from the previous solution (the first from `seed`, default the arm's
/// home position), within the joint limits.
#[pyfunction]
#[pyo3(signature = (robot, poses, seed=None))]
pub(crate) fn ik<'py>(
    py: Python<'py>,
    robot: &str,
    poses: &Bound<'py, PyAny>,
    seed: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
    let arm = arm(py, robot)?;
    let (rows, cols, p) = matrix(poses, "poses")?;
    if cols != 7 {
        return Err(value_error(format!(
            "poses: {cols} columns, expected 7 (x, y, z, qx, qy, qz, qw)"
        )));
    }
    let seed = match seed.filter(|s| !s.is_none()) {
        Some(s) => vector(s, "seed")?,
        None => arm.home().to_vec(),
    };
    let poses: Vec<Pose> = (0..rows)
        .map(|r| {
            let mut a = [0.0; 7];
            a.copy_from_slice(&p[r * 7..(r + 1) * 7]);
            Pose::from_array(a)
        })
        .collect();
    let q = py
        .detach(|| arm.ik_path(&poses, &seed, &IkConfig::default()))
        .map_err(|e| errors::robot(py, e))?;
    let dof = arm.dof();
    to_matrix(py, rows, dof, q.into_iter().flatten().collect())
}

/// The safety check every motion passes before it reaches a robot: joint
/// limits, velocities, accelerations, the largest step and (with
/// `current`) the distance of the first point from the current state.
/// Raises `cnmp.UnsafeTrajectory` naming the point and joint (also as its
/// `point` and `joint` attributes); returns None for a safe trajectory.
#[pyfunction]
#[pyo3(signature = (robot, joints, times, current=None, max_step=SafetyCheck::DEFAULT_MAX_STEP))]
pub(crate) fn check(
    py: Python<'_>,
    robot: &str,
    joints: &Bound<'_, PyAny>,
    times: &Bound<'_, PyAny>,
    current: Option<&Bound<'_, PyAny>>,
    max_step: f64,
) -> PyResult<()> {
    let arm = arm(py, robot)?;
    let (rows, q) = self::joints(&arm, joints, "joints")?;
    let t = vector(times, "times")?;
    if t.len() != rows {
        return Err(value_error(format!(
            "times: {} entries for {rows} joint rows",
            t.len()
        )));
    }
    let dof = arm.dof();
    let positions = (0..rows)
        .map(|r| q[r * dof..(r + 1) * dof].to_vec())
        .collect();
    let traj = JointTrajectory::new(arm.joint_names().to_vec(), &t, positions)
        .map_err(|e| errors::robot(py, e))?;
    let current = current
        .filter(|c| !c.is_none())
        .map(|c| vector(c, "current"))
        .transpose()?;
    let check = SafetyCheck::new(&arm)
        .with_max_step(max_step)
        .map_err(|e| errors::robot(py, e))?;
    check
        .check(&traj, current.as_deref())
        .map_err(|e| errors::robot(py, e))
}

/// Joint names of `robot` ("ur10", "baxter-left", "baxter-right").
#[pyfunction]
pub(crate) fn joint_names(py: Python<'_>, robot: &str) -> PyResult<Vec<String>> {
    Ok(arm(py, robot)?.joint_names().to_vec())
}
