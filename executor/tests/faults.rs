//! Faults stop a run safely: a NaN joint state, a frozen state stream, a
//! state jump, a refused setpoint, late ticks (injected, and real ones of
//! a model too slow for its rate), a failing backend. Each ends the run
//! with one line naming the tick, the joint and the reason; the stream is
//! stopped once; the log holds every tick before the fault; a refused
//! setpoint is never written.
//!
//! The model is untrained: none of this depends on what it learned (the
//! plan from the start to the goal is the bend through both).

mod common;

use cnmp_core::{Cnmp, CnmpConfig};
use common::{distance, Recorder};
use executor::{run, Clock, Conditions, ExecConfig, Executor, FaultReason, SimClock, WallClock};
use robots::{Arm, JointState, JointStream, Push, SafetyCheck, Setpoint, SimFault, SimStream};

fn model(width: usize) -> Cnmp {
    let config = CnmpConfig {
        d_tp: 0,
        d_y: 6,
        encoder_hidden: vec![width],
        representation: width,
        decoder_hidden: vec![width],
        ..Default::default()
    };
    Cnmp::new(config, 3).unwrap()
}

fn goal() -> Vec<f64> {
    Arm::ur10().home().iter().map(|q| q + 0.4).collect()
}

fn executor(model: &Cnmp, f: impl FnOnce(&mut ExecConfig)) -> Executor<&Cnmp> {
    let mut c = ExecConfig {
        duration: 2.0,
        ..ExecConfig::default()
    };
    f(&mut c);
    let arm = Arm::ur10();
    Executor::new(
        model,
        SafetyCheck::new(&arm),
        Conditions::default().with_goal(goal()),
        c.check().unwrap(),
    )
    .unwrap()
}

/// Runs on the simulated UR10 (ideal, from home) after `setup`; returns
/// the error, the executor and the recorder.
fn faulty_run(
    exec: &mut Executor<&Cnmp>,
    setup: impl FnOnce(SimStream) -> SimStream,
    clock: &mut dyn Clock,
) -> (executor::Error, Recorder<SimStream>) {
    let arm = Arm::ur10();
    let sim = setup(SimStream::new(arm.clone(), arm.home(), 0.0).unwrap());
    let mut rec = Recorder::new(sim);
    let e = run(exec, &mut rec, clock).unwrap_err();
    (e, rec)
}

/// What every fault shares: one line naming the tick (and the joint, if
/// given), the stream stopped once, a log row per tick before it (and
/// one for the fault's tick when its state was sound: a refused setpoint)
/// and a setpoint written per tick before it (the fault's tick wrote none).
fn stopped_safely(
    e: &executor::Error,
    exec: &Executor<&Cnmp>,
    rec: &Recorder<SimStream>,
    joint: Option<&str>,
) -> usize {
    let text = e.to_string();
    let fault = e.fault().unwrap_or_else(|| panic!("not a fault: {text}"));
    assert_eq!(text.lines().count(), 1, "{text}");
    assert!(
        text.starts_with(&format!("tick {} (t=", fault.tick)),
        "{text}"
    );
    assert_eq!(fault.joint.as_deref(), joint, "{text}");
    if let Some(j) = joint {
        assert!(text.contains(&format!("joint `{j}`")), "{text}");
    }
    assert_eq!(rec.stops, 1, "the stream is stopped once");
    let refused = matches!(fault.reason, FaultReason::Refused(_));
    assert_eq!(
        exec.log().len(),
        fault.tick + usize::from(refused),
        "{text}"
    );
    assert_eq!(rec.written.len(), fault.tick, "{text}");
    fault.tick
}

#[test]
fn a_nan_joint_state_stops_the_run_at_its_tick() {
    let m = model(32);
    let mut exec = executor(&m, |_| {});
    let (e, rec) = faulty_run(
        &mut exec,
        |s| {
            s.with_fault(&"nan:1:wrist_1_joint".parse().unwrap())
                .unwrap()
        },
        &mut SimClock::default(),
    );
    let tick = stopped_safely(&e, &exec, &rec, Some("wrist_1_joint"));
    assert_eq!(tick, 125);
    assert!(e.to_string().contains("measured position is NaN"), "{e}");
    // A stopped run stays stopped.
    let arm = Arm::ur10();
    let home = arm.home();
    let again = exec.step(10.0, Some(home)).unwrap_err();
    assert!(again.to_string().contains("stopped by a fault"), "{again}");
    assert!(!exec.is_done());
}

#[test]
fn a_frozen_state_stream_stops_the_run_after_three_ticks() {
    let m = model(32);
    let mut exec = executor(&m, |_| {});
    let (e, rec) = faulty_run(
        &mut exec,
        |s| s.with_fault(&SimFault::Freeze { time: 1.0 }).unwrap(),
        &mut SimClock::default(),
    );
    let tick = stopped_safely(&e, &exec, &rec, None);
    assert_eq!(tick, 127);
    assert!(e.to_string().ends_with("no joint state for 3 ticks"), "{e}");
    // Frozen from the start: no first state, no motion at all.
    let mut exec = executor(&m, |_| {});
    let (e, rec) = faulty_run(
        &mut exec,
        |s| s.with_fault(&SimFault::Freeze { time: 0.0 }).unwrap(),
        &mut SimClock::default(),
    );
    assert_eq!(e.fault().unwrap().tick, 0, "{e}");
    assert!(rec.written.is_empty());
}

#[test]
fn a_state_jump_stops_the_run_naming_the_joint() {
    let m = model(32);
    let mut exec = executor(&m, |_| {});
    let jump: Push = "1:elbow_joint:0.1:0".parse().unwrap();
    let (e, rec) = faulty_run(
        &mut exec,
        |s| s.with_push(&jump).unwrap(),
        &mut SimClock::default(),
    );
    let tick = stopped_safely(&e, &exec, &rec, Some("elbow_joint"));
    assert_eq!(tick, 125);
    assert!(e.to_string().contains("measured state jumped 0.09"), "{e}");
}

#[test]
fn a_refused_setpoint_is_never_sent() {
    // Open loop, the arm pushed off the plan: the plan's next setpoint is
    // too far from the measured state, and the check refuses it.
    let m = model(32);
    let mut exec = executor(&m, |c| c.closed_loop = false);
    let push: Push = "1:elbow_joint:0.2".parse().unwrap();
    let (e, rec) = faulty_run(
        &mut exec,
        |s| s.with_push(&push).unwrap(),
        &mut SimClock::default(),
    );
    let tick = stopped_safely(&e, &exec, &rec, Some("elbow_joint"));
    let fault = e.fault().unwrap();
    assert!(
        matches!(
            fault.reason,
            FaultReason::Refused(robots::Fault::FarFromMeasured { .. })
        ),
        "{e}"
    );
    assert!(e.to_string().contains("setpoint refused"), "{e}");
    // Every setpoint written was within the check's distance of the state.
    let check = SafetyCheck::new(&Arm::ur10());
    for (k, sp) in rec.written.iter().enumerate() {
        let limit = check.limits()[2].velocity / 125.0 + check.max_start_distance();
        let m = exec.log().measured(k);
        assert!(
            (sp.positions[2] - m[2]).abs() <= limit + 1e-12,
            "setpoint {k}"
        );
    }
    assert!(tick > 125);
}

/// A clock on which each tick's work takes `work` seconds once `from` has
/// passed: a tick starts at its deadline or when the last one's work is
/// done, whichever is later.
struct SlowClock {
    from: f64,
    work: f64,
    last: f64,
}

impl Clock for SlowClock {
    fn wait_until(&mut self, deadline: f64) -> f64 {
        let busy = if self.last >= self.from {
            self.work
        } else {
            0.0
        };
        self.last = deadline.max(self.last + busy);
        self.last
    }
}

#[test]
fn late_ticks_in_a_row_stop_the_run() {
    let m = model(32);
    let mut exec = executor(&m, |_| {});
    // After 1 s each tick's work takes 1.6 periods: five late ticks in a row.
    let mut clock = SlowClock {
        from: 1.0,
        work: 1.6 / 125.0,
        last: 0.0,
    };
    let (e, rec) = faulty_run(&mut exec, |s| s, &mut clock);
    stopped_safely(&e, &exec, &rec, None);
    assert!(
        matches!(
            e.fault().unwrap().reason,
            FaultReason::Late { count: 5, .. }
        ),
        "{e}"
    );
    assert!(
        e.to_string()
            .contains("5 ticks in a row overran the 8.000 ms period"),
        "{e}"
    );
    // Four late ticks, then one on time: no fault.
    let mut exec = executor(&m, |c| c.late_ticks = 5);
    struct Burst(usize);
    impl Clock for Burst {
        fn wait_until(&mut self, deadline: f64) -> f64 {
            self.0 += 1;
            let late = if (100..104).contains(&self.0) {
                0.01
            } else {
                0.0
            };
            deadline + late
        }
    }
    let arm = Arm::ur10();
    let mut sim = SimStream::new(arm.clone(), arm.home(), 0.0).unwrap();
    run(&mut exec, &mut sim, &mut Burst(0)).unwrap();
}

#[test]
fn one_tick_far_late_does_not_trap_the_run() {
    // One tick comes 0.9 s late (a starved control loop): the first one,
    // or one while the arm moves, on an arm with the CLI's default lag.
    // The run goes on to the goal, later by about the gap. Before: after a
    // late first tick, phase stopping held the phase at its creep for
    // thousands of ticks (the lagging arm, carried a hair past each
    // creeping setpoint by its feed-forward, counted as off the path),
    // until a setpoint was refused as far from the measured state.
    struct OneLate {
        call: usize,
        late: usize,
    }
    impl Clock for OneLate {
        fn wait_until(&mut self, deadline: f64) -> f64 {
            self.call += 1;
            deadline + if self.call == self.late { 0.9 } else { 0.0 }
        }
    }
    let m = model(32);
    let arm = Arm::ur10();
    let mut on_time = 0.0;
    // Call 0 never comes: the run on time, for its end.
    for late in [0, 2, 60] {
        let mut exec = executor(&m, |_| {});
        let mut sim = SimStream::new(arm.clone(), arm.home(), 0.03).unwrap();
        run(&mut exec, &mut sim, &mut OneLate { call: 0, late }).unwrap();
        let log = exec.log();
        let end = log.time(log.len() - 1);
        assert!(distance(log.command(log.len() - 1), &goal()) < 1e-6);
        if late == 0 {
            on_time = end;
        } else {
            assert!(
                end <= on_time + 0.9 + 0.1,
                "late call {late}: {end} vs {on_time}"
            );
        }
    }
}

#[test]
fn a_model_too_slow_for_its_rate_overruns_in_real_time() {
    // A 1024-wide network at 2 kHz: each tick takes milliseconds, the
    // period is 0.5 ms. Measured on the wall clock, not injected.
    let m = model(1024);
    let mut exec = executor(&m, |c| c.rate = 2000.0);
    let (e, rec) = faulty_run(&mut exec, |s| s, &mut WallClock::default());
    stopped_safely(&e, &exec, &rec, None);
    assert!(
        matches!(e.fault().unwrap().reason, FaultReason::Late { .. }),
        "{e}"
    );
    assert!(e.fault().unwrap().tick < 20, "{e}");
}

/// A stream whose writes fail from the `fail`-th on.
struct Failing {
    inner: SimStream,
    writes: usize,
    fail: usize,
}

impl JointStream for Failing {
    fn joint_names(&self) -> &[String] {
        self.inner.joint_names()
    }
    fn read(&mut self, time: f64) -> robots::Result<Option<JointState>> {
        self.inner.read(time)
    }
    fn write(&mut self, setpoint: &Setpoint) -> robots::Result<()> {
        self.writes += 1;
        if self.writes >= self.fail {
            return Err(robots::Error::Backend {
                reason: "controller gone".into(),
            });
        }
        self.inner.write(setpoint)
    }
    fn stop(&mut self) -> robots::Result<()> {
        self.inner.stop()
    }
}

#[test]
fn a_failing_backend_and_another_arm_are_refused_with_their_reason() {
    let m = model(32);
    let mut exec = executor(&m, |_| {});
    let arm = Arm::ur10();
    let mut failing = Failing {
        inner: SimStream::new(arm.clone(), arm.home(), 0.0).unwrap(),
        writes: 0,
        fail: 50,
    };
    let e = run(&mut exec, &mut failing, &mut SimClock::default()).unwrap_err();
    assert!(
        e.to_string()
            .contains("tick 49 (t=0.400 s): robot backend: controller gone"),
        "{e}"
    );
    assert_eq!(e.fault().unwrap().tick, 49, "{e}");
    // The arm the stream drives must be the executor's.
    let mut exec = executor(&m, |_| {});
    let baxter = Arm::baxter(robots::Side::Left);
    let mut other = SimStream::new(baxter.clone(), baxter.home(), 0.0).unwrap();
    let e = run(&mut exec, &mut other, &mut SimClock::default()).unwrap_err();
    assert!(e.to_string().contains("not the executor's"), "{e}");
    // A run without faults ends on the goal, and the arm, holding the
    // last setpoint, comes to rest there (the run ends when the setpoints
    // rest on the end, not when a lagging arm does).
    let mut exec = executor(&m, |_| {});
    let mut sim = SimStream::new(arm.clone(), arm.home(), 0.02).unwrap();
    run(&mut exec, &mut sim, &mut SimClock::default()).unwrap();
    let log = exec.log();
    assert!(distance(log.command(log.len() - 1), &goal()) < 1e-6);
    let rest = sim.read(log.time(log.len() - 1) + 1.0).unwrap().unwrap();
    assert!(distance(&rest.positions, &goal()) < 1e-3);
}
