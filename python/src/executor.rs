//! `cnmp.Executor`: closed-loop execution of a skill in the caller's own
//! control loop.

use std::sync::Arc;

use cnmp_core::{Batch, Cnmp, Prediction, Predictor};
use executor::{Conditions, ExecConfig, Executor, PhaseStop};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use robots::{SafetyCheck, SimArm};

use crate::arms::arm_of;
use crate::convert::{matrix, to_matrix, vector};
use crate::errors::{self, value_error};
use crate::model::{task_parameters, PyModel};

create_exception!(
    cnmp,
    ExecutionFault,
    PyRuntimeError,
    "A fault that stopped a closed-loop run (a missing, non-finite or jumping joint state, a refused setpoint, late ticks); `tick`, `time` and `joint` say where."
);

/// The model of a Python `Model`, shared (no copy of the weights).
#[derive(Debug, Clone)]
struct Shared(Arc<Cnmp>);

impl Predictor for Shared {
    fn d_tp(&self) -> usize {
        self.0.d_tp()
    }
    fn d_y(&self) -> usize {
        self.0.d_y()
    }
    fn predict_into(&self, batch: &Batch, out: &mut Prediction) -> cnmp_core::Result<()> {
        self.0.predict_into(batch, out)
    }
}

/// The keyword of an executor setting.
fn keyword(name: &str) -> &str {
    match name {
        "phase_stop.threshold" | "phase_stop.floor" | "phase_stop.creep" => "phase_stop",
        other => other,
    }
}

/// An executor error as a Python exception: a fault is an
/// `ExecutionFault` with `tick`, `time` and `joint`; a setting a
/// `ValueError` naming its keyword.
fn exec_err(py: Python<'_>, e: executor::Error) -> PyErr {
    match e {
        executor::Error::Fault(f) => {
            let err = ExecutionFault::new_err(f.to_string());
            let value = err.value(py);
            // Setting attributes on a fresh exception instance cannot fail
            // short of memory exhaustion; the message holds the same facts.
            let _ = value.setattr("tick", f.tick);
            let _ = value.setattr("time", f.time);
            let _ = value.setattr("joint", f.joint.clone());
            err
        }
        executor::Error::InvalidSetting { name, reason } => {
            value_error(format!("{}: {reason}", keyword(name)))
        }
        executor::Error::Core(e) => errors::core(e),
        executor::Error::Robot(e) => errors::robot(py, e),
        e => PyValueError::new_err(e.to_string()),
    }
}

/// Runs a skill tick by tick on an arm the caller reads and commands,
/// re-conditioning the model on the measured joint state at every tick.
///
/// model: a `Model` whose values are the robot's joints, in its order.
/// robot: a `cnmp.robots.Arm`, a built-in arm's name ("ur10",
///     "baxter-left", "baxter-right") or a URDF file (joint names and limits).
/// duration: seconds from phase 0 to 1 at speed 1.
/// rate: the control rate in Hz (default: the robot's, UR10 125, Baxter 100,
///     a URDF arm 100).
/// tp: task parameters (numbers or a skill's name).
/// goal: the joint positions at phase 1.
/// via: via-points, rows of (phase, joints...).
/// speed: the speed factor at the start (0 to 10).
/// phase_stop: whether the phase waits while the arm falls behind.
/// closed_loop: False plays the plan of the start, goal and via-points.
/// pass_through: the kernel length with which predictions meet their
///     observations (default: the model's own).
///
/// Call `start(measured)` with the arm's joints, then `step(t, measured)`
/// once per tick (t in seconds from the start; measured None when no
/// joint state arrived) and send each returned setpoint (to be reached one
/// period later; `velocity` holds its feed-forward) until `done`. A fault
/// raises `ExecutionFault`: stop the arm; `log()` holds the run so far.
#[pyclass(name = "Executor", module = "cnmp")]
#[derive(Debug)]
pub(crate) struct PyExecutor {
    inner: Executor<Shared>,
    dof: usize,
}

fn setpoint<'py>(py: Python<'py>, ex: &Executor<Shared>) -> Bound<'py, numpy::PyArray1<f64>> {
    numpy::PyArray1::from_slice(py, &ex.setpoint().positions)
}

#[pymethods]
impl PyExecutor {
    #[new]
    #[pyo3(signature = (model, robot, duration, rate=None, tp=None, goal=None, via=None, speed=1.0, phase_stop=true, closed_loop=true, pass_through=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        model: &PyModel,
        robot: &Bound<'_, PyAny>,
        duration: f64,
        rate: Option<f64>,
        tp: Option<&Bound<'_, PyAny>>,
        goal: Option<&Bound<'_, PyAny>>,
        via: Option<&Bound<'_, PyAny>>,
        speed: f64,
        phase_stop: bool,
        closed_loop: bool,
        pass_through: Option<f64>,
    ) -> PyResult<Self> {
        let arm = arm_of(py, robot)?;
        let m = &model.inner;
        if m.info().value_names.as_slice() != arm.joint_names() {
            return Err(value_error(format!(
                "model: its values [{}] are not the joints of {} [{}] in order",
                m.info().value_names.join(", "),
                arm.name(),
                arm.joint_names().join(", ")
            )));
        }
        let mut conditions = Conditions::new(task_parameters(m, tp, "tp")?);
        if let Some(g) = goal.filter(|g| !g.is_none()) {
            conditions = conditions.with_goal(vector(g, "goal")?);
        }
        if let Some(v) = via.filter(|v| !v.is_none()) {
            let (rows, cols, values) = matrix(v, "via")?;
            if cols != arm.dof() + 1 {
                return Err(value_error(format!(
                    "via: {cols} columns, expected {} (the phase and {} joints)",
                    arm.dof() + 1,
                    arm.dof()
                )));
            }
            for r in 0..rows {
                let row = &values[r * cols..(r + 1) * cols];
                conditions = conditions.with_via(row[0], row[1..].to_vec());
            }
        }
        let settings = ExecConfig {
            duration,
            rate: rate.unwrap_or(SimArm::rate_of(&arm)),
            speed,
            phase_stop: phase_stop.then(PhaseStop::default),
            closed_loop,
            pass_through: pass_through.unwrap_or(m.info().pass_through_length()),
            ..ExecConfig::default()
        }
        .check()
        .map_err(|e| exec_err(py, e))?;
        let inner = Executor::new(
            Shared(Arc::clone(m)),
            SafetyCheck::new(&arm),
            conditions,
            settings,
        )
        .map_err(|e| match e {
            executor::Error::DimensionMismatch {
                what: "task parameters",
                expected,
                found,
            } => value_error(format!(
                "tp: {found} task parameters, the model has {expected}"
            )),
            e => exec_err(py, e),
        })?;
        Ok(PyExecutor {
            inner,
            dof: arm.dof(),
        })
    }

    /// Starts the run at the arm's joints `measured` at time `t` (s):
    /// returns the first setpoint, to be reached one period later.
    #[pyo3(signature = (measured, t=0.0))]
    fn start<'py>(
        &mut self,
        py: Python<'py>,
        measured: &Bound<'py, PyAny>,
        t: f64,
    ) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        let q = vector(measured, "measured")?;
        self.inner.start(t, &q).map_err(|e| exec_err(py, e))?;
        Ok(setpoint(py, &self.inner))
    }

    /// One tick at time `t` (s) with the arm's joints `measured` (None: no
    /// joint state arrived): returns the next setpoint.
    #[pyo3(signature = (t, measured))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        t: f64,
        measured: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        let q = measured
            .filter(|m| !m.is_none())
            .map(|m| vector(m, "measured"))
            .transpose()?;
        let inner = &mut self.inner;
        py.detach(|| inner.step(t, q.as_deref()).map(|_| ()))
            .map_err(|e| exec_err(py, e))?;
        Ok(setpoint(py, &self.inner))
    }

    /// The speed factor (settable at any tick, 0 to 10; 0 pauses).
    #[getter]
    fn speed(&self) -> f64 {
        self.inner.speed()
    }

    #[setter]
    fn set_speed(&mut self, py: Python<'_>, speed: f64) -> PyResult<()> {
        self.inner.set_speed(speed).map_err(|e| exec_err(py, e))
    }

    /// The phase now, in [0, 1].
    #[getter]
    fn phase(&self) -> f64 {
        self.inner.phase()
    }

    /// Whether the run has ended (phase 1, the setpoints at rest).
    #[getter]
    fn done(&self) -> bool {
        self.inner.is_done()
    }

    /// Whether the arm fell behind at the last tick (the phase creeps).
    #[getter]
    fn behind(&self) -> bool {
        self.inner.is_behind()
    }

    /// The last setpoint's velocity feed-forward (rad/s).
    #[getter]
    fn velocity<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        numpy::PyArray1::from_slice(py, &self.inner.setpoint().velocities)
    }

    /// The joint names, in the order of every array.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.inner.joint_names().to_vec()
    }

    /// The open-loop plan (the start, goal and via-points) at `phases`, a
    /// (P, joints) array; after `start`.
    fn plan<'py>(
        &self,
        py: Python<'py>,
        phases: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let ts = vector(phases, "phases")?;
        if let Some(t) = ts.iter().find(|t| !(0.0..=1.0).contains(*t)) {
            return Err(value_error(format!("phases: {t} is outside [0, 1]")));
        }
        let plan = self.inner.plan(&ts).map_err(|e| exec_err(py, e))?;
        to_matrix(py, ts.len(), self.dof, plan)
    }

    /// What was commanded and measured, per tick: a dict of arrays `time`
    /// (N,), `phase` (N,), `command` (N, joints: the setpoint due then),
    /// `measured` (N, joints), `tracking_error` (N,: the largest joint
    /// distance between the two), `behind` (N,, bool), and `joint_names`.
    fn log<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let log = self.inner.log();
        let n = log.len();
        let column = |f: &dyn Fn(usize) -> f64| (0..n).map(f).collect::<Vec<f64>>();
        let d = PyDict::new(py);
        d.set_item(
            "time",
            numpy::PyArray1::from_vec(py, column(&|i| log.time(i))),
        )?;
        d.set_item(
            "phase",
            numpy::PyArray1::from_vec(py, column(&|i| log.phase(i))),
        )?;
        let command = (0..n).flat_map(|i| log.command(i).to_vec()).collect();
        let measured = (0..n).flat_map(|i| log.measured(i).to_vec()).collect();
        d.set_item("command", to_matrix(py, n, self.dof, command)?)?;
        d.set_item("measured", to_matrix(py, n, self.dof, measured)?)?;
        d.set_item(
            "tracking_error",
            numpy::PyArray1::from_vec(py, column(&|i| log.tracking_error(i))),
        )?;
        d.set_item(
            "behind",
            (0..n).map(|i| log.behind(i)).collect::<Vec<bool>>(),
        )?;
        d.set_item("joint_names", log.joint_names().to_vec())?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "Executor(joints=[{}], phase={:.4}, speed={}, ticks={}, done={})",
            self.inner.joint_names().join(", "),
            self.inner.phase(),
            self.inner.speed(),
            self.inner.log().len(),
            if self.inner.is_done() {
                "True"
            } else {
                "False"
            }
        )
    }
}
