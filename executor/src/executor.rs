//! The executor: one skill run tick by tick, re-conditioned on the
//! measured state.

use cnmp_core::{Batch, Prediction, Predictor, SAME_PHASE};
use robots::{JointLimit, SafetyCheck, Setpoint, StreamCheck};

use crate::bend::Bend;
use crate::conditions::{self, Conditions};
use crate::config::{check_speed, ExecSettings, LATE_MARGIN, MAX_RUN_TICKS};
use crate::error::{Error, Fault, FaultReason, Result};
use crate::limiter::Limiter;
use crate::log::ExecLog;

/// Intervals of the phase grid on which the start makes the open-loop
/// plan (linear interpolation between its points is within about 1e-6 rad
/// of the model's prediction for smooth motions).
pub const NOMINAL_GRID: usize = 512;

/// Where a run stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Stage {
    Ready,
    Running,
    Done,
    /// A fault stopped the run.
    Stopped,
}

/// Runs a skill tick by tick on a measured arm, re-conditioning the model
/// on what the arm does.
///
/// At the start ([`Executor::start`]) the measured state is the observation
/// at phase 0, besides the goal (at phase 1) and the via-points of the
/// [`Conditions`]; the prediction of these alone, bent through each of them
/// with a kernel of the `pass_through` length, is the open-loop plan
/// ([`Executor::plan`], made on a grid of [`NOMINAL_GRID`] intervals). At
/// every tick ([`Executor::step`]) the executor
///
/// 1. checks the measured state: a state missing for `missing_ticks` ticks,
///    a non-finite position, or a position farther from the last one than
///    the joint's velocity limit allows is a [`Fault`]; so are
///    `late_ticks` ticks in a row that come more than half a period late;
/// 2. advances the phase by the elapsed time times `speed / duration`, or
///    at the creep rate while the arm falls behind its setpoints (phase
///    stopping, [`crate::PhaseStop`]);
/// 3. observes the measured state at the new phase (replacing the previous
///    online observation; the start, the goal and the via-points stay; an
///    online observation within [`SAME_PHASE`] of one of them is left out,
///    so that they win);
/// 4. predicts the setpoint at the next tick's phase and its velocity (the
///    derivative times the phase rate, the feed-forward): the plan there
///    plus what the online observation changes in the model's prediction
///    against an observation on the plan at the same phase, so that an
///    arm that follows the plan gets the plan (no drift) and a pushed one
///    a motion from where it is;
/// 5. limits it to the joints' velocity and acceleration limits (a target
///    within them is taken as it is) and runs the [`StreamCheck`] on it: a
///    refused setpoint is a fault and is never returned.
///
/// It ends when the phase has reached 1 and the setpoints have come to rest
/// on the end (or `settle` seconds later). Open loop (`closed_loop:
/// false`) is the same loop that never observes the measured state.
///
/// The model's values must be the arm's joints, in the arm's order.
///
/// ```
/// use cnmp_core::{Cnmp, CnmpConfig};
/// use executor::{Conditions, ExecConfig, Executor};
/// use robots::{Arm, JointStream, SafetyCheck, SimStream};
///
/// let arm = Arm::ur10();
/// let model = Cnmp::new(CnmpConfig { d_tp: 0, d_y: 6, ..Default::default() }, 1)?;
/// let settings = ExecConfig { duration: 2.0, ..ExecConfig::default() }.check()?;
/// let mut exec = Executor::new(&model, SafetyCheck::new(&arm), Conditions::default(), settings)?;
/// let mut sim = SimStream::new(arm.clone(), arm.home(), 0.0)?;
/// let mut clock = executor::SimClock::default();
/// executor::run(&mut exec, &mut sim, &mut clock)?;
/// assert_eq!(exec.phase(), 1.0);
/// assert!(exec.log().len() > 250);
/// # Ok::<(), executor::Error>(())
/// ```
#[derive(Debug)]
pub struct Executor<P> {
    model: P,
    settings: ExecSettings,
    names: Vec<String>,
    limits: Vec<JointLimit>,
    check: StreamCheck,
    tp: Vec<f64>,
    /// The via-points and the goal, in phase order.
    fixed: Vec<(f64, Vec<f64>)>,
    start: Vec<f64>,
    online: Option<(f64, Vec<f64>)>,
    /// The open-loop plan at `NOMINAL_GRID + 1` evenly spaced phases,
    /// row-major, made at the start.
    grid: Vec<f64>,
    batch: Batch,
    pred: Prediction,
    speed: f64,
    phase: f64,
    stage: Stage,
    tick: usize,
    time: f64,
    measured: Vec<f64>,
    measured_time: f64,
    /// The measured state the last setpoint was computed from.
    from: Vec<f64>,
    /// The setpoint before the last one, and the state it was computed
    /// from (phase stopping's window), once there is one.
    before_sp: Vec<f64>,
    before_from: Vec<f64>,
    have_before: bool,
    setpoint: Setpoint,
    limiter: Limiter,
    target: Vec<f64>,
    limited: Vec<f64>,
    /// The end target, fixed when the phase reaches 1.
    end: Option<Vec<f64>>,
    end_time: Option<f64>,
    /// The last setpoint rests on the end.
    settled: bool,
    missing: usize,
    late: usize,
    behind: bool,
    log: ExecLog,
}

impl<P: Predictor> Executor<P> {
    /// An executor of `model` (values: the joints of `check`'s arm, in its
    /// order) on the arm of `check`, for the task `conditions`.
    pub fn new(
        model: P,
        check: SafetyCheck,
        conditions: Conditions,
        settings: ExecSettings,
    ) -> Result<Executor<P>> {
        let names = check.joint_names().to_vec();
        let limits = check.limits().to_vec();
        let n = names.len();
        if model.d_y() != n {
            return Err(Error::DimensionMismatch {
                expected: n,
                found: model.d_y(),
                what: "model values (one per joint of the arm)",
            });
        }
        conditions::check(&conditions, model.d_tp(), &limits, &names)?;
        let c = settings.config();
        let rows = ((c.duration + c.settle) * c.rate) as usize + 8;
        let setpoint = Setpoint {
            time: 0.0,
            positions: vec![0.0; n],
            velocities: vec![0.0; n],
        };
        Ok(Executor {
            batch: Batch::new(model.d_tp(), n),
            model,
            speed: c.speed,
            log: ExecLog::new(names.clone(), rows),
            limiter: Limiter::new(limits.clone()),
            check: StreamCheck::new(check),
            fixed: conditions.observations(),
            tp: conditions.tp,
            names,
            limits,
            settings,
            start: vec![0.0; n],
            online: None,
            grid: Vec::new(),
            pred: Prediction::default(),
            phase: 0.0,
            stage: Stage::Ready,
            tick: 0,
            time: 0.0,
            measured: vec![0.0; n],
            measured_time: 0.0,
            from: vec![0.0; n],
            before_sp: vec![0.0; n],
            before_from: vec![0.0; n],
            have_before: false,
            setpoint,
            target: vec![0.0; n],
            limited: vec![0.0; n],
            end: None,
            end_time: None,
            settled: false,
            missing: 0,
            late: 0,
            behind: false,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &ExecSettings {
        &self.settings
    }

    /// The joint names, in the order of every state and setpoint.
    pub fn joint_names(&self) -> &[String] {
        &self.names
    }

    /// The phase now, in [0, 1].
    pub fn phase(&self) -> f64 {
        self.phase
    }

    /// The speed factor (1: the motion takes its duration).
    pub fn speed(&self) -> f64 {
        self.speed
    }

    /// Sets the speed factor (in [0, 10]; 0 pauses) from the next tick on.
    pub fn set_speed(&mut self, speed: f64) -> Result<()> {
        check_speed(speed)?;
        self.speed = speed;
        Ok(())
    }

    /// The tick the last start or step was (0: the start).
    pub fn tick(&self) -> usize {
        self.tick
    }

    /// Whether the run has ended (phase 1, the setpoints at rest on the end).
    pub fn is_done(&self) -> bool {
        self.stage == Stage::Done
    }

    /// Whether the arm fell behind its setpoint at the last tick (the phase creeps).
    pub fn is_behind(&self) -> bool {
        self.behind
    }

    /// The last setpoint returned.
    pub fn setpoint(&self) -> &Setpoint {
        &self.setpoint
    }

    /// What was commanded and measured so far.
    pub fn log(&self) -> &ExecLog {
        &self.log
    }

    fn fault(&self, joint: Option<usize>, reason: FaultReason) -> Error {
        Fault {
            tick: self.tick,
            time: self.time,
            joint: joint.map(|j| self.names[j].clone()),
            reason,
        }
        .into()
    }

    /// The open-loop plan: the prediction of the start, the goal and the
    /// via-points alone, through each of them (a kernel of the
    /// `pass_through` length), at `phases`, row-major; after
    /// [`Executor::start`].
    pub fn plan(&self, phases: &[f64]) -> Result<Vec<f64>> {
        if self.stage == Stage::Ready {
            return Err(Error::State("the plan needs the start: call start first"));
        }
        let n = self.names.len();
        let obs: Vec<(f64, &[f64])> = std::iter::once((0.0, &self.start[..]))
            .chain(self.fixed.iter().map(|(t, y)| (*t, &y[..])))
            .collect();
        let mut batch = Batch::new(self.tp.len(), n);
        batch.begin_set();
        for (t, y) in &obs {
            batch.observe(*t, &self.tp, y)?;
        }
        for &t in phases.iter().chain(obs.iter().map(|(t, _)| t)) {
            batch.query(t, &self.tp)?;
        }
        let raw = self.model.predict(&batch)?;
        let m = phases.len();
        let ts: Vec<f64> = obs.iter().map(|(t, _)| *t).collect();
        let misses: Vec<f64> = obs
            .iter()
            .enumerate()
            .flat_map(|(i, (_, y))| y.iter().zip(raw.mean(m + i)).map(|(a, b)| a - b))
            .collect();
        let bend = Bend::fit(self.settings.config().pass_through, &ts, &misses, n);
        let mut out = Vec::with_capacity(m * n);
        for (q, &t) in phases.iter().enumerate() {
            out.extend((0..n).map(|j| raw.mean(q)[j] + bend.at(t, j)));
        }
        Ok(out)
    }

    /// Starts the run at the measured joint positions `measured` at `time`
    /// (s): returns the first setpoint, to be reached one period later.
    pub fn start(&mut self, time: f64, measured: &[f64]) -> Result<&Setpoint> {
        match self.stage {
            Stage::Ready => {}
            Stage::Stopped => return Err(Error::State("the run was stopped by a fault")),
            _ => return Err(Error::State("the run has started already")),
        }
        let r = self.start_inner(time, measured);
        self.stop_on_fault(r)
    }

    /// A fault stops the run: later starts and steps are refused.
    fn stop_on_fault(&mut self, r: Result<()>) -> Result<&Setpoint> {
        match r {
            Ok(()) => Ok(&self.setpoint),
            Err(e) => {
                if matches!(e, Error::Fault(_)) {
                    self.stage = Stage::Stopped;
                }
                Err(e)
            }
        }
    }

    fn start_inner(&mut self, time: f64, measured: &[f64]) -> Result<()> {
        self.time = time;
        if !time.is_finite() {
            return Err(self.fault(
                None,
                FaultReason::TimeNotIncreasing {
                    previous: time,
                    this: time,
                },
            ));
        }
        self.check_state(measured, None)?;
        for (j, (q, l)) in measured.iter().zip(&self.limits).enumerate() {
            if *q < l.min || *q > l.max {
                return Err(self.fault(
                    Some(j),
                    FaultReason::Refused(robots::Fault::Position {
                        value: *q,
                        min: l.min,
                        max: l.max,
                    }),
                ));
            }
        }
        self.check.start(time, measured)?;
        self.limiter.start(time, measured);
        self.start.copy_from_slice(measured);
        self.measured.copy_from_slice(measured);
        self.measured_time = time;
        self.setpoint.time = time;
        self.setpoint.positions.copy_from_slice(measured);
        self.log.push(time, 0.0, measured, measured, false);
        self.stage = Stage::Running;
        let phases: Vec<f64> = (0..=NOMINAL_GRID)
            .map(|i| i as f64 / NOMINAL_GRID as f64)
            .collect();
        let plan = self
            .plan(&phases)
            .map_err(|e| self.fault(None, FaultReason::Prediction(e.to_string())))?;
        if let Some(j) = plan.iter().position(|v| !v.is_finite()) {
            return Err(self.fault(
                Some(j % self.names.len()),
                FaultReason::Prediction("the plan is not finite".into()),
            ));
        }
        self.grid = plan;
        self.next_setpoint()
    }

    /// One tick at `time` (s) with the measured joint positions (`None`:
    /// no state arrived): returns the setpoint to be reached one period
    /// later. A fault stops the run ([`Error::Fault`]; later steps are
    /// refused); after the end, the setpoint holds the end.
    pub fn step(&mut self, time: f64, measured: Option<&[f64]>) -> Result<&Setpoint> {
        self.step_at(time, measured.map(|m| (time, m)))
    }

    /// [`Executor::step`] with the time the state was measured (s, the
    /// same clock, at most `time`): the state-jump check judges the change
    /// over the time between the states, not between the ticks, so that a
    /// tick that comes early after a late one, or a state that arrived late,
    /// is not taken for a jump. A state time that does not increase, or is
    /// more than half a period after `time` (a stream's clock a little off
    /// the run's is allowed), falls back to the tick's.
    pub fn step_at(&mut self, time: f64, measured: Option<(f64, &[f64])>) -> Result<&Setpoint> {
        match self.stage {
            Stage::Ready => return Err(Error::State("step before start")),
            Stage::Done => return Err(Error::State("the run has ended")),
            Stage::Stopped => return Err(Error::State("the run was stopped by a fault")),
            Stage::Running => {}
        }
        let r = self.step_inner(time, measured);
        self.stop_on_fault(r)
    }

    fn step_inner(&mut self, time: f64, measured: Option<(f64, &[f64])>) -> Result<()> {
        self.tick += 1;
        let previous = self.time;
        self.time = time;
        if self.tick > MAX_RUN_TICKS {
            return Err(self.fault(
                None,
                FaultReason::TooLong {
                    ticks: MAX_RUN_TICKS,
                },
            ));
        }
        let dt = time - previous;
        if dt.is_nan() || dt <= 0.0 {
            return Err(self.fault(
                None,
                FaultReason::TimeNotIncreasing {
                    previous,
                    this: time,
                },
            ));
        }
        let config = self.settings.config();
        let period = self.settings.period();
        if dt > period * (1.0 + LATE_MARGIN) {
            self.late += 1;
            if self.late >= config.late_ticks {
                return Err(self.fault(
                    None,
                    FaultReason::Late {
                        count: self.late,
                        interval: dt,
                        period,
                    },
                ));
            }
        } else {
            self.late = 0;
        }
        let fresh = match measured {
            None => {
                self.missing += 1;
                if self.missing >= config.missing_ticks {
                    return Err(self.fault(
                        None,
                        FaultReason::Missing {
                            ticks: self.missing,
                        },
                    ));
                }
                false
            }
            Some((at, m)) => {
                let at = if at > self.measured_time && at <= time + 0.5 * period {
                    at
                } else {
                    time
                };
                self.check_state(m, Some(at - self.measured_time))?;
                self.missing = 0;
                self.measured.copy_from_slice(m);
                self.measured_time = at;
                true
            }
        };
        if let (true, Some(stop)) = (fresh, config.phase_stop) {
            self.behind = self.missed_of_asked(stop.threshold, stop.floor);
        }
        let rate = self.speed / config.duration * self.creep();
        self.phase = (self.phase + rate * dt).min(1.0);
        if fresh && config.closed_loop {
            let near = |t: f64| (t - self.phase).abs() < SAME_PHASE;
            self.online = if near(0.0) || self.fixed.iter().any(|(t, _)| near(*t)) {
                None
            } else {
                Some((self.phase, self.measured.clone()))
            };
        }
        self.log.push(
            time,
            self.phase,
            &self.setpoint.positions,
            &self.measured,
            self.behind,
        );
        if self.phase >= 1.0 {
            let since = time - *self.end_time.get_or_insert(time);
            if self.settled || since >= config.settle {
                self.stage = Stage::Done;
            }
        }
        self.next_setpoint()
    }

    /// The open-loop plan at phase `p` into `value`, and its slope (per
    /// unit of phase) into `slope`: linear between the grid's points.
    fn plan_at(&self, p: f64, value: &mut [f64], slope: &mut [f64]) {
        let n = self.names.len();
        let x = p.clamp(0.0, 1.0) * NOMINAL_GRID as f64;
        let i = (x.floor() as usize).min(NOMINAL_GRID - 1);
        let w = x - i as f64;
        let (a, b) = (
            &self.grid[i * n..(i + 1) * n],
            &self.grid[(i + 1) * n..(i + 2) * n],
        );
        for j in 0..n {
            value[j] = a[j] + w * (b[j] - a[j]);
            slope[j] = (b[j] - a[j]) * NOMINAL_GRID as f64;
        }
    }

    /// The phase rate factor: the creep while the arm falls behind.
    fn creep(&self) -> f64 {
        match self.settings.config().phase_stop {
            Some(stop) if self.behind => stop.creep,
            _ => 1.0,
        }
    }

    /// Checks a measured state: its length, finite positions, and (after
    /// `elapsed` seconds since the last state) no joint farther from the
    /// last state than its velocity limit allows.
    fn check_state(&self, m: &[f64], elapsed: Option<f64>) -> Result<()> {
        if m.len() != self.names.len() {
            return Err(self.fault(
                None,
                FaultReason::JointCount {
                    expected: self.names.len(),
                    found: m.len(),
                },
            ));
        }
        if let Some(j) = m.iter().position(|q| !q.is_finite()) {
            return Err(self.fault(Some(j), FaultReason::NotFinite { value: m[j] }));
        }
        if let Some(elapsed) = elapsed {
            let margin = 1.0 + self.settings.config().jump_margin;
            for (j, (q, l)) in m.iter().zip(&self.limits).enumerate() {
                let change = (q - self.measured[j]).abs();
                let limit = l.velocity * elapsed * margin + 1e-9;
                if change > limit {
                    return Err(self.fault(Some(j), FaultReason::Jump { change, limit }));
                }
            }
        }
        Ok(())
    }

    /// Predicts, limits and checks the setpoint for the next tick.
    ///
    /// The target is the open-loop plan at the setpoint's phase `p'` plus
    /// what observing the measured state at the phase `p` changes in the
    /// prediction there, against observing the plan's own state at `p`:
    ///
    /// `target = plan(p') + F(p' | measured at p) - F(p' | plan(p) at p)`
    ///
    /// (`F`: the model conditioned on the start, the via-points, the goal
    /// and the one online observation, bent through the online observation
    /// and the via-points and goal ahead of it). At `p' = p` this is the
    /// measured state; on an arm that follows the plan the two predictions
    /// are the same and the target is the plan. Observing the measured
    /// state alone would not do: a CNMP conditioned on a point of its own
    /// prediction predicts a slightly different motion (its mean moves
    /// with every observation), and re-conditioning at every tick
    /// integrates that difference into a drift of several percent of the
    /// motion over a run. The velocity feed-forward is the same
    /// combination's derivative (a difference over one full-rate step)
    /// times the phase rate.
    fn next_setpoint(&mut self) -> Result<()> {
        let config = self.settings.config();
        let period = self.settings.period();
        let n = self.names.len();
        let rate = self.speed / config.duration;
        let factor = self.creep();
        let p_next = (self.phase + rate * factor * period).min(1.0);
        let mut ff = vec![0.0; n];
        match &self.end {
            Some(end) => self.target.copy_from_slice(end),
            None => {
                let (mut plan, mut slope) = (vec![0.0; n], vec![0.0; n]);
                self.plan_at(p_next, &mut plan, &mut slope);
                self.target.copy_from_slice(&plan);
                if let Some((p, y)) = self.online.clone() {
                    let mut at_p = vec![0.0; n];
                    self.plan_at(p, &mut at_p, &mut vec![0.0; n]);
                    // The second phase of the derivative: one full-rate step
                    // on (back from the end).
                    let h = (rate * period).max(1e-6);
                    let q = if p_next + h <= 1.0 {
                        p_next + h
                    } else {
                        p_next - h
                    };
                    let [(a_here, a_there), (b_here, b_there)] = self
                        .through_online(p, [&y, &at_p], [p_next, q])
                        .map_err(|e| self.fault(None, FaultReason::Prediction(e.to_string())))?;
                    for j in 0..n {
                        let here = a_here[j] - b_here[j];
                        let there = a_there[j] - b_there[j];
                        self.target[j] += here;
                        slope[j] += (there - here) / (q - p_next);
                    }
                }
                if let Some(j) = self.target.iter().position(|v| !v.is_finite()) {
                    return Err(self.fault(
                        Some(j),
                        FaultReason::Prediction("the mean is not finite".into()),
                    ));
                }
                if p_next < 1.0 {
                    for (f, s) in ff.iter_mut().zip(&slope) {
                        *f = s * rate * factor;
                    }
                }
                if self.phase >= 1.0 {
                    self.end = Some(self.target.clone());
                }
            }
        }
        let time = self.time + period;
        let mut velocities = vec![0.0; n];
        let exact = self
            .limiter
            .next(time, &self.target, &mut self.limited, &mut velocities);
        if exact {
            for ((v, f), l) in velocities.iter_mut().zip(&ff).zip(&self.limits) {
                *v = f.clamp(-l.velocity, l.velocity);
            }
        }
        let setpoint = Setpoint {
            time,
            positions: self.limited.clone(),
            velocities,
        };
        self.settled = self.end.as_deref() == Some(&setpoint.positions[..])
            && setpoint.positions == self.setpoint.positions;
        if let Err(e) = self
            .check
            .check(&setpoint, &self.measured, self.measured_time)
        {
            return Err(match e {
                robots::Error::Unsafe { joint, fault, .. } => Fault {
                    tick: self.tick,
                    time: self.time,
                    joint,
                    reason: FaultReason::Refused(fault),
                }
                .into(),
                e => Error::Robot(e),
            });
        }
        // The setpoint replaced and its state: the window phase stopping
        // judges at the next tick but one (none before the first tick).
        self.before_sp.copy_from_slice(&self.setpoint.positions);
        self.before_from.copy_from_slice(&self.from);
        self.have_before = self.tick > 0;
        self.from.copy_from_slice(&self.measured);
        self.setpoint = setpoint;
        Ok(())
    }

    /// Whether the arm falls behind ([`crate::PhaseStop`]): it has made
    /// less than `1 - threshold` of the step the setpoint before last asked
    /// for (from the state it was computed from), or it is farther than
    /// `threshold` of that step from the path from the setpoint before
    /// last through the last one (a pushed joint; an arm beyond the last
    /// setpoint along that path is ahead, not behind: a lagging arm's
    /// velocity feed-forward can carry it a hair past a creeping command,
    /// and counting that as off the path kept the phase creeping for
    /// good); `floor` added to both. The
    /// arm gets two ticks for each step: a tick of transport delay (a state
    /// published before the last setpoint arrived, as over ROS 2) does not
    /// count as falling behind; a held or pushed arm still does. Before
    /// there is a setpoint before last, the last one and its step alone.
    /// An arm at the last setpoint (within `floor`) is never behind, even
    /// where that setpoint turned back short of the one before (a smooth
    /// command slowing into its goal can).
    fn missed_of_asked(&self, threshold: f64, floor: f64) -> bool {
        let b = &self.setpoint.positions;
        let at_last = b
            .iter()
            .zip(&self.measured)
            .map(|(s, m)| (s - m) * (s - m))
            .sum::<f64>()
            .sqrt();
        if at_last <= floor {
            return false;
        }
        let (a, from) = if self.have_before {
            (&self.before_sp, &self.before_from)
        } else {
            (b, &self.from)
        };
        let m = &self.measured;
        let dot = |u: &dyn Fn(usize) -> f64, v: &dyn Fn(usize) -> f64| -> f64 {
            (0..b.len()).map(|j| u(j) * v(j)).sum()
        };
        let ask = |j: usize| a[j] - from[j];
        let asked = dot(&ask, &ask).sqrt();
        let progress = if asked > 0.0 {
            dot(&|j| m[j] - from[j], &ask) / asked
        } else {
            0.0
        };
        let short = (asked - progress).max(0.0);
        let ab = |j: usize| b[j] - a[j];
        let len2 = dot(&ab, &ab);
        let t = if len2 > 0.0 {
            (dot(&|j| m[j] - a[j], &ab) / len2).max(0.0)
        } else {
            0.0
        };
        let off = dot(&|j| m[j] - a[j] - t * ab(j), &|j| m[j] - a[j] - t * ab(j)).sqrt();
        short.max(off) > threshold * asked + floor
    }

    /// The prediction at `phases` for each of two values `ys` of the online
    /// observation at phase `p` (besides the start, the via-points and the
    /// goal), bent through the online observation and the via-points and
    /// goal still ahead of `p`: `[(at phases[0], at phases[1]); 2]`.
    ///
    /// The observations behind `p` (the start, via-points passed) condition
    /// the model but are not bent through: a kernel through both the start
    /// and an online observation just after it would extrapolate the line
    /// between them, and a deviation from the plan early in the motion
    /// would grow with every tick.
    fn through_online(
        &mut self,
        p: f64,
        ys: [&[f64]; 2],
        phases: [f64; 2],
    ) -> cnmp_core::Result<[(Vec<f64>, Vec<f64>); 2]> {
        let n = self.names.len();
        let ahead: Vec<usize> = (0..self.fixed.len())
            .filter(|&i| self.fixed[i].0 > p)
            .collect();
        let b = &mut self.batch;
        b.clear();
        for y in ys {
            b.begin_set();
            b.observe(0.0, &self.tp, &self.start)?;
            for (tf, yf) in &self.fixed {
                b.observe(*tf, &self.tp, yf)?;
            }
            b.observe(p, &self.tp, y)?;
            for t in phases
                .iter()
                .chain([p].iter())
                .chain(ahead.iter().map(|&i| &self.fixed[i].0))
            {
                b.query(*t, &self.tp)?;
            }
        }
        self.model.predict_into(b, &mut self.pred)?;
        // The misses at the bend's points, the two sets side by side.
        let per_set = 3 + ahead.len();
        let ts: Vec<f64> = [p]
            .into_iter()
            .chain(ahead.iter().map(|&i| self.fixed[i].0))
            .collect();
        let mut misses = Vec::with_capacity(ts.len() * 2 * n);
        for k in 0..ts.len() {
            for (s, y) in ys.iter().enumerate() {
                let want: &[f64] = if k == 0 {
                    y
                } else {
                    &self.fixed[ahead[k - 1]].1
                };
                let got = self.pred.mean(s * per_set + 2 + k);
                misses.extend(want.iter().zip(got).map(|(a, b)| a - b));
            }
        }
        let bend = Bend::fit(self.settings.config().pass_through, &ts, &misses, 2 * n);
        let at = |s: usize, q: usize| -> Vec<f64> {
            let raw = self.pred.mean(s * per_set + q);
            (0..n)
                .map(|j| raw[j] + bend.at(phases[q], s * n + j))
                .collect()
        };
        Ok([(at(0, 0), at(0, 1)), (at(1, 0), at(1, 1))])
    }
}
