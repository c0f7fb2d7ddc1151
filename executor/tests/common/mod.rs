//! What the executor's tests share: a model trained on the built-in
//! `reach` demos (a UR10 reaching one goal from different starts; seeded,
//! a fixed number of steps), a start none of the demos had, and a stream
//! that records what it was sent.

#![allow(dead_code)]

use std::sync::OnceLock;

use cnmp_core::Cnmp;
use cnmp_train::{train, Dataset, TrainConfig};
use executor::{Conditions, ExecConfig, ExecSettings, Executor};
use robots::{Arm, JointState, JointStream, SafetyCheck, Setpoint};

/// Duration of the motion (s): the demos' own.
pub(crate) const DURATION: f64 = 4.0;

/// The trained model, once per test binary.
pub(crate) fn model() -> &'static Cnmp {
    static MODEL: OnceLock<Cnmp> = OnceLock::new();
    MODEL.get_or_init(|| {
        let data = Dataset::builtin("reach").expect("the built-in set");
        let config = TrainConfig {
            steps: 3000,
            validate_every: 3000,
            seed: 1,
            ..TrainConfig::default()
        };
        train(&data, &config, &mut |_| {}).expect("training").model
    })
}

/// The goal every demo reaches.
pub(crate) fn goal() -> Vec<f64> {
    let data = Dataset::builtin("reach").expect("the built-in set");
    let d = &data.demos[0];
    d.row(d.len() - 1).to_vec()
}

/// A start 0.05 rad from the first demo's on every joint.
pub(crate) fn start() -> Vec<f64> {
    let data = Dataset::builtin("reach").expect("the built-in set");
    data.demos[0].row(0).iter().map(|q| q + 0.05).collect()
}

/// Settings: the demos' duration, the UR10's rate, `f` applied.
pub(crate) fn settings(f: impl FnOnce(&mut ExecConfig)) -> ExecSettings {
    let mut c = ExecConfig {
        duration: DURATION,
        pass_through: model().info().pass_through_length(),
        ..ExecConfig::default()
    };
    f(&mut c);
    c.check().expect("valid settings")
}

/// An executor of the trained model on the UR10 towards the goal.
pub(crate) fn executor(check: SafetyCheck, settings: ExecSettings) -> Executor<&'static Cnmp> {
    Executor::new(
        model(),
        check,
        Conditions::default().with_goal(goal()),
        settings,
    )
    .expect("an executor")
}

/// The largest joint distance between two states.
pub(crate) fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// The UR10.
pub(crate) fn ur10() -> Arm {
    Arm::ur10()
}

/// A stream that passes everything to `inner` and records every setpoint
/// written and every stop.
#[derive(Debug)]
pub(crate) struct Recorder<S> {
    pub(crate) inner: S,
    pub(crate) written: Vec<Setpoint>,
    pub(crate) stops: usize,
}

impl<S> Recorder<S> {
    pub(crate) fn new(inner: S) -> Self {
        Recorder {
            inner,
            written: Vec::new(),
            stops: 0,
        }
    }
}

impl<S: JointStream> JointStream for Recorder<S> {
    fn joint_names(&self) -> &[String] {
        self.inner.joint_names()
    }
    fn read(&mut self, time: f64) -> robots::Result<Option<JointState>> {
        self.inner.read(time)
    }
    fn write(&mut self, setpoint: &Setpoint) -> robots::Result<()> {
        self.written.push(setpoint.clone());
        self.inner.write(setpoint)
    }
    fn stop(&mut self) -> robots::Result<()> {
        self.stops += 1;
        self.inner.stop()
    }
}
