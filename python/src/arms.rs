//! `cnmp.robots`: arms (built in or of a URDF file), their forward and
//! inverse kinematics and the safety check, on NumPy arrays.

use std::ffi::CString;
use std::path::PathBuf;

use numpy::{IntoPyArray, PyArray1};
use pyo3::exceptions::PyUserWarning;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use robots::{Arm, IkConfig, JointTrajectory, Pose, SafetyCheck};

use crate::convert::{array, fmt_shape, to_matrix, vector};
use crate::errors::{self, value_error};

/// An arm: the chain of a URDF file from `base` to `tip` (defaults: the
/// URDF's root, and the one leaf reached through the most movable joints),
/// or a built-in arm by name ("ur10", "baxter-left", "baxter-right").
/// `acceleration` (rad/s^2) sets every joint's acceleration limit (URDF
/// has none; default: the built-in's, or twice each velocity limit per
/// second). Untrusted URDF velocity limits are reported as warnings and in
/// `limit_notes`.
#[pyclass(name = "Arm", module = "cnmp.robots", frozen)]
pub(crate) struct PyArm {
    arm: Arm,
}

/// The arm an argument names: an `Arm`, or a built-in name or URDF path.
pub(crate) fn arm_of(py: Python<'_>, robot: &Bound<'_, PyAny>) -> PyResult<Arm> {
    if let Ok(a) = robot.cast::<PyArm>() {
        return Ok(a.get().arm.clone());
    }
    let name = robot_name(robot)?;
    Arm::load(&name, None, None).map_err(|e| errors::robot(py, e))
}

fn robot_name(robot: &Bound<'_, PyAny>) -> PyResult<String> {
    if robot.is_instance_of::<PyString>() {
        return robot.extract();
    }
    let path: PathBuf = robot.extract().map_err(|_| {
        value_error("robot: expected an Arm, a built-in name or the path of a URDF file")
    })?;
    path.to_str()
        .map(str::to_string)
        .ok_or_else(|| value_error("robot: the path is not valid UTF-8"))
}

/// Joint rows of `arm`: `(rows, values, was 1-D)`.
fn joint_rows(arm: &Arm, q: &Bound<'_, PyAny>, what: &str) -> PyResult<(usize, Vec<f64>, bool)> {
    let (shape, v) = array(q, what)?;
    let (rows, cols, flat) = match shape.as_slice() {
        [c] => (1, *c, true),
        [r, c] => (*r, *c, false),
        _ => {
            return Err(value_error(format!(
                "{what}: expected (dof,) or (P, dof), got shape {}",
                fmt_shape(&shape)
            )))
        }
    };
    if cols != arm.dof() {
        return Err(value_error(format!(
            "{what}: {cols} columns, {} has {} joints ({})",
            arm.name(),
            arm.dof(),
            arm.joint_names().join(", ")
        )));
    }
    Ok((rows, v, flat))
}

fn out<'py>(
    py: Python<'py>,
    rows: usize,
    cols: usize,
    v: Vec<f64>,
    flat: bool,
) -> PyResult<Bound<'py, PyAny>> {
    if flat {
        Ok(v.into_pyarray(py).into_any())
    } else {
        Ok(to_matrix(py, rows, cols, v)?.into_any())
    }
}

fn fk_of<'py>(
    py: Python<'py>,
    arm: &Arm,
    joints: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let (rows, q, flat) = joint_rows(arm, joints, "joints")?;
    if let Some(i) = q.iter().position(|v| !v.is_finite()) {
        return Err(value_error(format!(
            "joints: row {}, joint `{}` is {}",
            i / arm.dof(),
            arm.joint_names()[i % arm.dof()],
            q[i]
        )));
    }
    let mut poses = Vec::new();
    py.detach(|| arm.fk_many(&q, &mut poses))
        .map_err(|e| errors::robot(py, e))?;
    out(py, rows, 7, poses, flat)
}

fn ik_of<'py>(
    py: Python<'py>,
    arm: &Arm,
    poses: &Bound<'py, PyAny>,
    seed: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let (shape, p) = array(poses, "poses")?;
    let (rows, flat) = match shape.as_slice() {
        [7] => (1, true),
        [r, 7] => (*r, false),
        _ => {
            return Err(value_error(format!(
                "poses: expected (7,) or (P, 7) (x, y, z, qx, qy, qz, qw), got shape {}",
                fmt_shape(&shape)
            )))
        }
    };
    let seed = match seed.filter(|s| !s.is_none()) {
        Some(s) => {
            let v = vector(s, "seed")?;
            if v.len() != arm.dof() {
                return Err(value_error(format!(
                    "seed: {} values, {} has {} joints",
                    v.len(),
                    arm.name(),
                    arm.dof()
                )));
            }
            v
        }
        None => arm.home().to_vec(),
    };
    let poses: Vec<Pose> = p
        .chunks_exact(7)
        .map(|r| Pose::from_array([r[0], r[1], r[2], r[3], r[4], r[5], r[6]]))
        .collect();
    let q = py
        .detach(|| arm.ik_path(&poses, &seed, &IkConfig::default()))
        .map_err(|e| errors::robot(py, e))?;
    out(py, rows, arm.dof(), q.into_iter().flatten().collect(), flat)
}

fn check_of(
    py: Python<'_>,
    arm: &Arm,
    joints: &Bound<'_, PyAny>,
    times: &Bound<'_, PyAny>,
    current: Option<&Bound<'_, PyAny>>,
    max_step: f64,
) -> PyResult<()> {
    let (rows, q, _) = joint_rows(arm, joints, "joints")?;
    let t = vector(times, "times")?;
    if t.len() != rows {
        return Err(value_error(format!(
            "times: {} entries for {rows} joint rows",
            t.len()
        )));
    }
    let positions = q.chunks_exact(arm.dof()).map(<[f64]>::to_vec).collect();
    let traj = JointTrajectory::new(arm.joint_names().to_vec(), &t, positions)
        .map_err(|e| errors::robot(py, e))?;
    let current = current
        .filter(|c| !c.is_none())
        .map(|c| vector(c, "current"))
        .transpose()?;
    let check = SafetyCheck::new(arm)
        .with_max_step(max_step)
        .map_err(|e| errors::robot(py, e))?;
    check
        .check(&traj, current.as_deref())
        .map_err(|e| errors::robot(py, e))
}

#[pymethods]
impl PyArm {
    #[new]
    #[pyo3(signature = (robot, base=None, tip=None, acceleration=None))]
    fn new(
        py: Python<'_>,
        robot: &Bound<'_, PyAny>,
        base: Option<&str>,
        tip: Option<&str>,
        acceleration: Option<f64>,
    ) -> PyResult<PyArm> {
        let name = robot_name(robot)?;
        let mut arm = Arm::load(&name, base, tip).map_err(|e| errors::robot(py, e))?;
        if let Some(a) = acceleration {
            arm = arm.with_acceleration(a).map_err(|e| errors::robot(py, e))?;
        }
        for n in arm.limit_notes() {
            let msg = CString::new(format!("{}: {n}", arm.name()))
                .map_err(|_| value_error("limit note with a NUL byte"))?;
            PyErr::warn(py, &py.get_type::<PyUserWarning>(), &msg, 1)?;
        }
        Ok(PyArm { arm })
    }

    /// Forward kinematics: joints (P, dof) or (dof,) in rad -> poses
    /// (P, 7) or (7,): position x, y, z in m and quaternion x, y, z, w.
    fn fk<'py>(&self, py: Python<'py>, joints: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        fk_of(py, &self.arm, joints)
    }

    /// Inverse kinematics: poses (P, 7) or (7,) -> joints (P, dof) or
    /// (dof,), each row solved from the previous solution (the first from
    /// `seed`, default the arm's home), within the joint limits.
    #[pyo3(signature = (poses, seed=None))]
    fn ik<'py>(
        &self,
        py: Python<'py>,
        poses: &Bound<'py, PyAny>,
        seed: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        ik_of(py, &self.arm, poses, seed)
    }

    /// The safety check (see `cnmp.robots.check`).
    #[pyo3(signature = (joints, times, current=None, max_step=SafetyCheck::DEFAULT_MAX_STEP))]
    fn check(
        &self,
        py: Python<'_>,
        joints: &Bound<'_, PyAny>,
        times: &Bound<'_, PyAny>,
        current: Option<&Bound<'_, PyAny>>,
        max_step: f64,
    ) -> PyResult<()> {
        check_of(py, &self.arm, joints, times, current, max_step)
    }

    /// The URDF joint names, in chain order.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.arm.joint_names().to_vec()
    }

    /// Limits as a dict of arrays (one entry per joint): `lower`, `upper`
    /// (infinite for a continuous joint), `velocity`, `acceleration`.
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let l = self.arm.limits();
        let col = |f: fn(&robots::JointLimit) -> f64| -> Bound<'py, PyArray1<f64>> {
            l.iter().map(f).collect::<Vec<_>>().into_pyarray(py)
        };
        d.set_item("lower", col(|l| l.min))?;
        d.set_item("upper", col(|l| l.max))?;
        d.set_item("velocity", col(|l| l.velocity))?;
        d.set_item("acceleration", col(|l| l.acceleration))?;
        Ok(d)
    }

    /// The untrusted URDF velocity limits and what is used instead.
    #[getter]
    fn limit_notes(&self) -> Vec<String> {
        self.arm
            .limit_notes()
            .iter()
            .map(|n| n.to_string())
            .collect()
    }

    /// The home configuration.
    #[getter]
    fn home<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.arm.home().to_vec().into_pyarray(py)
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.arm.dof()
    }

    /// The base link (poses are in its frame).
    #[getter]
    fn base(&self) -> &str {
        self.arm.base()
    }

    /// The tip link (whose pose FK gives).
    #[getter]
    fn tip(&self) -> &str {
        self.arm.tip()
    }

    /// Whether `ik` solves this arm in closed form (a chain with the
    /// geometry of a Universal Robots arm); else damped least squares.
    #[getter]
    fn closed_form_ik(&self) -> bool {
        self.arm.has_closed_form_ik()
    }

    /// The built-in's name or the URDF file.
    #[getter]
    fn name(&self) -> &str {
        self.arm.name()
    }

    fn __repr__(&self) -> String {
        format!(
            "Arm('{}', base='{}', tip='{}', dof={}, joints=[{}])",
            self.arm.name(),
            self.arm.base(),
            self.arm.tip(),
            self.arm.dof(),
            self.arm.joint_names().join(", ")
        )
    }
}

/// Forward kinematics of `robot` (an `Arm`, a built-in name or a URDF
/// file): joints (P, dof) or (dof,) in rad -> poses (P, 7) or (7,).
#[pyfunction]
pub(crate) fn fk<'py>(
    py: Python<'py>,
    robot: &Bound<'py, PyAny>,
    joints: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    fk_of(py, &arm_of(py, robot)?, joints)
}

/// Inverse kinematics of `robot`: poses (P, 7) -> joints (P, dof), each
/// row solved from the previous solution (the first from `seed`, default
/// the arm's home position), within the joint limits.
#[pyfunction]
#[pyo3(signature = (robot, poses, seed=None))]
pub(crate) fn ik<'py>(
    py: Python<'py>,
    robot: &Bound<'py, PyAny>,
    poses: &Bound<'py, PyAny>,
    seed: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    ik_of(py, &arm_of(py, robot)?, poses, seed)
}

/// The safety check every motion passes before it reaches a robot: joint
/// limits, velocities, accelerations, the largest step and (with
/// `current`) the distance of the first point from the current state.
/// Raises `cnmp.UnsafeTrajectory` naming the point and the URDF joint
/// (also as its `point` and `joint` attributes); returns None for a safe
/// trajectory.
#[pyfunction]
#[pyo3(signature = (robot, joints, times, current=None, max_step=SafetyCheck::DEFAULT_MAX_STEP))]
pub(crate) fn check(
    py: Python<'_>,
    robot: &Bound<'_, PyAny>,
    joints: &Bound<'_, PyAny>,
    times: &Bound<'_, PyAny>,
    current: Option<&Bound<'_, PyAny>>,
    max_step: f64,
) -> PyResult<()> {
    check_of(py, &arm_of(py, robot)?, joints, times, current, max_step)
}

/// Joint names of `robot` (an `Arm`, a built-in name or a URDF file).
#[pyfunction]
pub(crate) fn joint_names(py: Python<'_>, robot: &Bound<'_, PyAny>) -> PyResult<Vec<String>> {
    Ok(arm_of(py, robot)?.joint_names().to_vec())
}
