//! The safety check refuses every injected fault, passes the clean
//! trajectory, and guards every robot.

use robots::{Arm, Error, Fault, JointTrajectory, Limited, Robot, RobotKind, SafetyCheck, SimArm};

/// A smooth trajectory from the arm's home: each joint moves by
/// `0.3 sin(pi t / T)`-like bumps, 4 s at 50 Hz, well within limits.
fn clean(arm: &Arm) -> JointTrajectory {
    let dt = 0.02;
    let n = 201;
    let times: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
    let rows = times
        .iter()
        .map(|t| {
            arm.home()
                .iter()
                .enumerate()
                .map(|(j, q)| {
                    let s = (std::f64::consts::PI * t / 4.0).sin();
                    q + 0.2 * (1.0 + j as f64 * 0.1) * s * s
                })
                .collect()
        })
        .collect();
    JointTrajectory::new(arm.joint_names().to_vec(), &times, rows).unwrap()
}

fn refused(
    check: &SafetyCheck,
    tr: &JointTrajectory,
    current: Option<&[f64]>,
) -> (usize, Option<String>, Fault) {
    match check.check(tr, current) {
        Err(Error::Unsafe {
            point,
            joint,
            fault,
        }) => (point, joint, fault),
        other => panic!("expected a refusal, got {other:?}"),
    }
}

fn arms() -> Vec<Arm> {
    RobotKind::ALL.iter().map(|k| k.arm()).collect()
}

#[test]
fn clean_trajectory_passes() {
    for arm in arms() {
        let check = SafetyCheck::new(&arm);
        check.check(&clean(&arm), Some(arm.home())).unwrap();
        check.check(&clean(&arm), None).unwrap();
    }
}

#[test]
fn jump_is_refused_at_its_point_and_joint() {
    for arm in arms() {
        let check = SafetyCheck::new(&arm);
        for (point, joint) in [(1, 0), (57, 2), (200, arm.dof() - 1)] {
            let mut tr = clean(&arm);
            // A jump of 0.2 rad with the time unchanged: too large a step.
            let v = tr.points[point].positions[joint];
            tr.points[point].positions[joint] = v + if v > 0.0 { -0.2 } else { 0.2 };
            let (p, j, f) = refused(&check, &tr, Some(arm.home()));
            assert_eq!(p, point);
            assert_eq!(j.as_deref(), Some(arm.joint_names()[joint].as_str()));
            assert!(matches!(f, Fault::Step { .. }), "{f:?}");
        }
    }
}

#[test]
fn position_limit_is_refused() {
    for arm in arms() {
        let check = SafetyCheck::new(&arm);
        for (point, joint) in [(30, 1), (120, 3)] {
            let mut tr = clean(&arm);
            let max = arm.limits()[joint].max;
            // Just past the limit, so that it is the limit and no other
            // rule that fails first. Set every point on from there.
            for p in &mut tr.points[point..] {
                p.positions[joint] = max + 1e-3;
            }
            // Make the approach legal: ramp from point - 1 ... not needed,
            // the position rule is checked before any difference.
            let (p, j, f) = refused(&check, &tr, None);
            assert_eq!(p, point);
            assert_eq!(j.as_deref(), Some(arm.joint_names()[joint].as_str()));
            assert!(matches!(f, Fault::Position { .. }), "{f:?}");
        }
    }
}

#[test]
fn nan_is_refused() {
    for arm in arms() {
        let check = SafetyCheck::new(&arm);
        let mut tr = clean(&arm);
        tr.points[77].positions[4] = f64::NAN;
        let (p, j, f) = refused(&check, &tr, Some(arm.home()));
        assert_eq!((p, j.as_deref()), (77, Some(arm.joint_names()[4].as_str())));
        assert!(matches!(f, Fault::NotFinite { .. }));
        let mut tr = clean(&arm);
        tr.points[12].time = f64::NAN;
        let (p, j, _) = refused(&check, &tr, None);
        assert_eq!((p, j), (12, None));
        let mut tr = clean(&arm);
        tr.points[3].gripper = Some(f64::INFINITY);
        let (p, j, _) = refused(&check, &tr, None);
        assert_eq!((p, j.as_deref()), (3, Some("gripper")));
    }
}

/// A sensor fault in the arm's state (NaN or infinite joint positions, in
/// any joint) is refused before the start-distance comparison, which a NaN
/// would otherwise pass; also by the slow approach.
#[test]
fn non_finite_current_state_is_refused() {
    for arm in arms() {
        let check = SafetyCheck::new(&arm);
        let tr = clean(&arm);
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for joint in [0, arm.dof() - 1] {
                let mut now = arm.home().to_vec();
                now[joint] = bad;
                let (p, j, f) = refused(&check, &tr, Some(&now));
                assert_eq!(
                    (p, j.as_deref()),
                    (0, Some(arm.joint_names()[joint].as_str()))
                );
                assert!(matches!(f, Fault::CurrentNotFinite { .. }), "{f:?}");
                match check.approach(&now, &tr, 0.5) {
                    Err(Error::Unsafe {
                        point: 0,
                        fault: Fault::CurrentNotFinite { .. },
                        ..
                    }) => {}
                    r => panic!("approach from {now:?}: {r:?}"),
                }
            }
        }
        let mut now = arm.home().to_vec();
        now[1] = f64::NAN;
        let e = check.check(&tr, Some(&now)).unwrap_err().to_string();
        assert!(e.contains("current joint state is NaN"), "{e}");
    }
}

/// Limits and settings that cannot bound a motion are refused where they
/// are set, and limits that reach the check another way (an arm built with
/// them) are refused by the check itself.
#[test]
fn non_finite_limits_and_settings_are_refused() {
    let arm = Arm::ur10();
    let check = SafetyCheck::new(&arm);
    for (field, bad) in [
        ("min", f64::NAN),
        ("max", f64::NAN),
        ("velocity", f64::INFINITY),
        ("velocity", f64::NAN),
        ("acceleration", f64::INFINITY),
        ("acceleration", 0.0),
    ] {
        let mut limits = arm.limits().to_vec();
        let l = &mut limits[2];
        match field {
            "min" => l.min = bad,
            "max" => l.max = bad,
            "velocity" => l.velocity = bad,
            _ => l.acceleration = bad,
        }
        let e = check.clone().with_limits(limits.clone()).unwrap_err();
        assert!(
            matches!(e, Error::InvalidSetting { name: "limits", .. }),
            "{field} = {bad}: {e}"
        );
        assert!(e.to_string().contains("elbow_joint"), "{e}");
        let odd = SafetyCheck::new(&arm.clone().with_limits(limits).unwrap());
        let e = odd.check(&clean(&arm), None).unwrap_err();
        assert!(
            matches!(e, Error::InvalidSetting { name: "limits", .. }),
            "{field} = {bad}: {e}"
        );
    }
    // A continuous joint's infinite position bounds are limits.
    let mut limits = arm.limits().to_vec();
    limits[5].min = f64::NEG_INFINITY;
    limits[5].max = f64::INFINITY;
    let open = check.clone().with_limits(limits).unwrap();
    open.check(&clean(&arm), Some(arm.home())).unwrap();
    for bad in [f64::NAN, f64::INFINITY, 0.0] {
        assert!(check.clone().with_max_step(bad).is_err(), "max_step {bad}");
    }
    for bad in [f64::NAN, f64::INFINITY, -1.0] {
        assert!(
            check.clone().with_max_start_distance(bad).is_err(),
            "max_start_distance {bad}"
        );
    }
}

#[test]
fn non_increasing_time_is_refused() {
    for arm in arms() {
        let check = SafetyCheck::new(&arm);
        let mut tr = clean(&arm);
        tr.points[40].time = tr.points[39].time;
        let (p, j, f) = refused(&check, &tr, None);
        assert_eq!((p, j), (40, None));
        assert!(matches!(f, Fault::TimeNotIncreasing { .. }));
        let mut tr = clean(&arm);
        tr.points[90].time -= 0.05;
        let (p, _, f) = refused(&check, &tr, None);
        assert_eq!(p, 90);
        assert!(matches!(f, Fault::TimeNotIncreasing { .. }));
    }
}

#[test]
fn velocity_and_acceleration_limits_are_refused() {
    for arm in arms() {
        let check = SafetyCheck::new(&arm);
        // The clean trajectory played 20 times faster breaks a limit.
        let mut tr = clean(&arm);
        for p in &mut tr.points {
            p.time /= 20.0;
        }
        let (_, j, f) = refused(&check, &tr, None);
        assert!(j.is_some());
        assert!(
            matches!(f, Fault::Velocity { .. } | Fault::Acceleration { .. }),
            "{f:?}"
        );
        // A velocity step without any per-step jump: acceleration.
        let mut tr = clean(&arm);
        let v = arm.limits()[0].velocity * 0.9;
        let mut q = tr.points[99].positions[0];
        for (k, p) in tr.points[100..].iter_mut().enumerate() {
            if k < 10 {
                q -= v * 0.02;
            }
            p.positions[0] = q;
        }
        assert!(arm.within_limits(&tr.points[200].positions));
        let (p, j, f) = refused(&check, &tr, None);
        assert_eq!(j.as_deref(), Some(arm.joint_names()[0].as_str()));
        assert!((100..=102).contains(&p), "{p}");
        assert!(matches!(f, Fault::Acceleration { .. }), "{f:?}");
    }
}

#[test]
fn far_first_point_is_refused_then_approached_slowly() {
    for arm in arms() {
        let check = SafetyCheck::new(&arm);
        let tr = clean(&arm);
        let mut here = arm.home().to_vec();
        here[1] += 0.4;
        let (p, j, f) = refused(&check, &tr, Some(&here));
        assert_eq!((p, j.as_deref()), (0, Some(arm.joint_names()[1].as_str())));
        assert!(matches!(f, Fault::FarFromCurrent { .. }));
        let full = check.approach(&here, &tr, 0.2).unwrap();
        check.check(&full, Some(&here)).unwrap();
        assert!(full.len() > tr.len());
        // A simulated arm there goes through the approach too.
        let mut sim = SimArm::new(arm.clone(), SimArm::rate_of(&arm)).unwrap();
        sim.set_positions(&here).unwrap();
        assert!(sim.execute(&tr).is_err());
        sim.execute_from_here(&check, &tr, 0.2).unwrap();
        let end = sim.joint_state().unwrap().positions;
        let want = &tr.points.last().unwrap().positions;
        assert!(end.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-6));
    }
}

#[test]
fn refusal_message_names_point_and_joint() {
    let arm = Arm::ur10();
    let mut tr = clean(&arm);
    tr.points[57].positions[2] += 0.3;
    let msg = SafetyCheck::new(&arm)
        .check(&tr, None)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("point 57") && msg.contains("elbow_joint"),
        "{msg}"
    );
}

#[test]
fn sim_refuses_and_does_not_move() {
    let arm = Arm::ur10();
    let mut sim = SimArm::new(arm.clone(), SimArm::rate_of(&arm)).unwrap();
    let mut tr = clean(&arm);
    tr.points[10].positions[0] = f64::NAN;
    assert!(matches!(
        sim.execute(&tr),
        Err(Error::Unsafe { point: 10, .. })
    ));
    assert_eq!(sim.executed().len(), 1);
    assert_eq!(sim.joint_state().unwrap().positions, arm.home());
}

#[test]
fn sim_executes_at_controller_rate_and_records() {
    let arm = Arm::baxter(robots::Side::Left);
    let mut sim = SimArm::new(arm.clone(), 100.0).unwrap();
    let tr = clean(&arm);
    sim.execute(&tr).unwrap();
    let ex = sim.executed();
    // 4 s at 100 Hz: 400 ticks after the initial state.
    assert_eq!(ex.len(), 401);
    for w in ex.points.windows(2) {
        assert!((w[1].time - w[0].time - 0.01).abs() < 1e-9);
    }
    // Tracks the command closely (within limits, so no clamping).
    for p in &ex.points {
        let want = tr.sample(p.time).unwrap();
        let err = p
            .positions
            .iter()
            .zip(&want.positions)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-3, "t {}: {err}", p.time);
    }
    let rec = sim.recording().unwrap();
    assert_eq!(rec.samples.len(), 401);
    assert_eq!(sim.commands().len(), 1);
}

#[test]
fn limited_wrapper_enforces_tighter_limits() {
    let arm = Arm::ur10();
    let sim = SimArm::new(arm.clone(), SimArm::rate_of(&arm)).unwrap();
    let mut limited = Limited::scaled(sim, &arm, 0.05).unwrap();
    let tr = clean(&arm);
    // The clean trajectory is fine for the arm but not at 5% of its limits.
    let e = limited.execute(&tr).unwrap_err();
    assert!(matches!(e, Error::Unsafe { .. }), "{e}");
    assert_eq!(limited.inner().executed().len(), 1);
    let mut slow = clean(&arm);
    for p in &mut slow.points {
        p.time *= 15.0;
    }
    limited.execute(&slow).unwrap();
    assert!(limited.inner().executed().len() > 1);
    limited.stop().unwrap();
}
