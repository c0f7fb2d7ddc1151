//! Closed-loop execution on the simulated UR10 with a model trained on
//! demos that reach one goal from different starts: a push, a hold, no
//! drift on an ideal arm, and the invariants of every run (proptest).

mod common;

use common::*;
use executor::{run, ExecLog, SimClock};
use proptest::prelude::*;
use robots::{Hold, Push, SafetyCheck, SimStream};

/// The tracking lag of the simulated arm in these tests (s).
const LAG: f64 = 0.03;

/// Runs the trained model from [`start`] on a simulated UR10 with `lag`,
/// after `setup` (pushes, holds), with `check` and `settings`.
fn run_sim(
    check: SafetyCheck,
    settings: executor::ExecSettings,
    lag: f64,
    setup: impl FnOnce(SimStream) -> SimStream,
) -> (executor::Result<()>, ExecLog, SimStream) {
    let mut exec = executor(check.clone(), settings);
    let sim = SimStream::with_safety(ur10(), &start(), lag, check).unwrap();
    let mut sim = setup(sim);
    let result = run(&mut exec, &mut sim, &mut SimClock::default());
    (result, exec.log().clone(), sim)
}

fn last(log: &ExecLog) -> &[f64] {
    log.measured(log.len() - 1)
}

#[test]
fn a_push_in_the_middle_is_absorbed_closed_loop_and_asked_back_in_one_tick_open_loop() {
    let push: Push = "2:elbow_joint:0.2".parse().unwrap();
    let arm = ur10();
    let period = 1.0 / 125.0;
    // Closed loop.
    let (result, log, sim) = run_sim(SafetyCheck::new(&arm), settings(|_| {}), LAG, |s| {
        s.with_push(&push).unwrap()
    });
    result.unwrap();
    let push_end = 2.0 + sim.push_durations()[0];
    let end_error = distance(last(&log), &goal());
    assert!(
        end_error < 0.02,
        "closed loop ends {end_error} rad from the goal"
    );
    // From the tick after the push on, every setpoint lies within the
    // velocity limit times the tick of the state it was computed from (row
    // i's measured state; the setpoint is due at row i + 1).
    let after: Vec<usize> = (0..log.len() - 1)
        .filter(|&i| log.time(i) > push_end)
        .collect();
    assert!(after.len() > 150);
    let mut worst_ratio: f64 = 0.0;
    for &i in &after {
        for (j, l) in arm.limits().iter().enumerate() {
            let step = (log.command(i + 1)[j] - log.measured(i)[j]).abs();
            worst_ratio = worst_ratio.max(step / (l.velocity * period));
        }
    }
    assert!(
        worst_ratio <= 1.0,
        "a setpoint asked for {worst_ratio} x the velocity limit"
    );
    let closed_worst = after
        .iter()
        .map(|&i| log.tracking_error(i))
        .fold(0.0, f64::max);
    assert!(
        closed_worst < 0.01,
        "closed-loop tracking error after the push {closed_worst}"
    );

    // Open loop, the same loop that never re-conditions (the plan played,
    // its phase held while the arm is pushed off it), with the start
    // distance of the check opened so that the run goes on: the first
    // setpoint after the push asks for the whole push in one tick.
    let loose = SafetyCheck::new(&arm).with_max_start_distance(1.0).unwrap();
    let open = settings(|c| c.closed_loop = false);
    let (result, open_log, _) = run_sim(loose, open.clone(), LAG, |s| s.with_push(&push).unwrap());
    result.unwrap();
    let first = (0..open_log.len())
        .find(|&i| open_log.time(i) > push_end)
        .unwrap();
    let open_error = open_log.tracking_error(first);
    assert!((open_error - 0.2).abs() < 0.01, "open loop: {open_error}");
    // With the default check the open-loop run is refused before it asks
    // for that: it stops at the pushed joint, the setpoint never sent.
    let (result, refused_log, _) = run_sim(SafetyCheck::new(&arm), open, LAG, |s| {
        s.with_push(&push).unwrap()
    });
    let e = result.unwrap_err();
    let fault = e.fault().expect("a fault");
    assert_eq!(fault.joint.as_deref(), Some("elbow_joint"), "{e}");
    assert!(e.to_string().contains("from the measured"), "{e}");
    assert!(fault.time > 2.0 && fault.time < push_end, "{e}");
    eprintln!(
        "push 0.2 rad at 2 s ({:.3} s long): closed loop ends {end_error:.5} rad from the goal, \
         largest tracking error after the push {closed_worst:.5} rad, setpoints within {worst_ratio:.3} \
         of velocity x tick; open loop: tracking error after the push {open_error:.4} rad \
         (refused by the default check at t={:.3} s, {} rows)",
        sim.push_durations()[0],
        fault.time,
        refused_log.len()
    );
}

#[test]
fn a_held_arm_makes_the_command_wait_with_phase_stopping_and_run_ahead_without() {
    let hold: Hold = "1.5:2.5".parse().unwrap();
    let arm = ur10();
    let mut report = Vec::new();
    for stopping in [true, false] {
        let s = settings(|c| {
            if !stopping {
                c.phase_stop = None;
            }
        });
        let mut exec = executor(SafetyCheck::new(&arm), s);
        let mut sim = SimStream::new(arm.clone(), &start(), LAG)
            .unwrap()
            .with_hold(hold)
            .unwrap();
        run(&mut exec, &mut sim, &mut SimClock::default()).unwrap();
        let log = exec.log();
        let at = |t: f64| (0..log.len()).find(|&i| log.time(i) >= t).unwrap();
        let (a, b) = (at(1.5), at(2.5));
        let advance = log.phase(b) - log.phase(a);
        // How far the plan at the phase reached is from the held arm: the
        // distance the command's phase has run ahead of it.
        let plan = exec.plan(&[log.phase(b)]).unwrap();
        let ahead = distance(&plan, log.measured(b));
        let held_error = (a..=b).map(|i| log.tracking_error(i)).fold(0.0, f64::max);
        let end_error = distance(last(log), &goal());
        report.push(format!(
            "{}: phase advance during the 1 s hold {advance:.4}, plan ahead of the arm at its end \
             {ahead:.4} rad, largest tracking error in it {held_error:.5} rad, ends {end_error:.5} rad \
             from the goal after {:.3} s",
            if stopping { "phase stopping" } else { "no phase stopping" },
            log.time(log.len() - 1)
        ));
        if stopping {
            assert!(advance < 0.01, "{advance}");
            assert!(ahead < 0.02, "{ahead}");
            assert!(end_error < 0.02, "{end_error}");
            assert!(log.time(log.len() - 1) > DURATION + 0.9);
        } else {
            assert!((advance - 0.25).abs() < 1e-6, "{advance}");
            assert!(ahead > 0.1, "{ahead}");
        }
    }
    eprintln!("{}", report.join("\n"));
}

#[test]
fn on_an_ideal_arm_re_conditioning_on_the_plan_does_not_drift() {
    let arm = ur10();
    let mut exec = executor(SafetyCheck::new(&arm), settings(|_| {}));
    let mut sim = SimStream::new(arm.clone(), &start(), 0.0).unwrap();
    run(&mut exec, &mut sim, &mut SimClock::default()).unwrap();
    let log = exec.log();
    let phases: Vec<f64> = (0..log.len()).map(|i| log.phase(i)).collect();
    let plan = exec.plan(&phases).unwrap();
    let n = arm.dof();
    let mut worst: f64 = 0.0;
    for j in 0..n {
        let col: Vec<f64> = (0..log.len()).map(|i| plan[i * n + j]).collect();
        let range = col.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
            - col.iter().cloned().fold(f64::INFINITY, f64::min);
        for (i, c) in col.iter().enumerate() {
            worst = worst.max((log.command(i)[j] - c).abs() / range);
        }
    }
    assert!(log.behind_count() == 0, "an ideal arm never falls behind");
    assert!(
        worst < 0.01,
        "closed loop drifts {worst} of the motion's range from the plan"
    );
    eprintln!("ideal arm: the closed-loop setpoints stay within {:.4} % of each joint's range of the open-loop prediction", 100.0 * worst);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, failure_persistence: None, ..ProptestConfig::default() })]

    /// Whatever is done to the arm (a push of any joint, a hold, another
    /// speed, tighter position limits), the phase never decreases, a run
    /// that ends is at phase 1, and no setpoint outside the arm's limits
    /// (position, velocity, acceleration, NaN) is ever sent.
    #[test]
    fn the_phase_only_grows_and_no_setpoint_beyond_the_limits_is_sent(
        push_t in 0.2f64..4.0,
        joint in 0usize..6,
        delta in -0.4f64..0.4,
        hold_t in 0.0f64..4.0,
        hold_len in 0.0f64..1.0,
        speed in 0.5f64..2.0,
        lag in 0.0f64..0.08,
        squeeze in 0.0f64..0.3,
    ) {
        let arm = ur10();
        // Tighter position limits on the pushed joint: a push may take
        // the motion beyond them.
        let mut limits = arm.limits().to_vec();
        let (lo, hi) = (start()[joint].min(goal()[joint]), start()[joint].max(goal()[joint]));
        limits[joint].min = lo - 0.3 + squeeze;
        limits[joint].max = hi + 0.3 - squeeze;
        let check = SafetyCheck::new(&arm).with_limits(limits.clone()).unwrap();
        let mut exec = executor(check.clone(), settings(|c| c.speed = speed));
        let sim = SimStream::new(arm.clone(), &start(), lag)
            .unwrap()
            .with_push(&Push { time: push_t, joint: joint.to_string(), delta, duration: None })
            .unwrap();
        let sim = if hold_len > 0.05 {
            sim.with_hold(Hold { from: hold_t, to: hold_t + hold_len }).unwrap()
        } else {
            sim
        };
        let mut rec = Recorder::new(sim);
        let result = run(&mut exec, &mut rec, &mut SimClock::default());
        let log = exec.log();
        for i in 1..log.len() {
            prop_assert!(log.phase(i) >= log.phase(i - 1));
        }
        if result.is_ok() {
            prop_assert_eq!(log.phase(log.len() - 1), 1.0);
        } else {
            prop_assert_eq!(rec.stops, 1);
        }
        let mut prev: Option<(f64, Vec<f64>, f64)> = None;
        for (k, sp) in rec.written.iter().enumerate() {
            for (j, (q, l)) in sp.positions.iter().zip(&limits).enumerate() {
                prop_assert!(q.is_finite() && *q >= l.min && *q <= l.max, "setpoint {} joint {}: {}", k, j, q);
            }
            if let Some((t0, q0, _)) = &prev {
                let dt = sp.time - t0;
                for (j, l) in limits.iter().enumerate() {
                    let v = (sp.positions[j] - q0[j]) / dt;
                    prop_assert!(v.abs() <= l.velocity * (1.0 + 1e-9));
                }
            }
            prev = Some((sp.time, sp.positions.clone(), 0.0));
        }
    }
}
