//! Forward and inverse kinematics per point, on the built-in 7-DoF Baxter
//! arm and the 6-DoF UR10 (and the Panda of `../shared/urdf` when it is
//! there), beside `k`'s own chain (FK) and `k`'s `JacobianIkSolver` (IK)
//! on the same configurations; and on the UR10, its closed-form IK against
//! the numerical solver (`IkConfig::closed_form = false`) on the same
//! poses: along the 200-point path, warm-started; 200 random poses each
//! from a seed 0.3 to 0.5 rad away per joint; the same from the home pose.
//!
//! `cargo bench -p robots --bench kinematics [-- ur10_ik]`; results land
//! in `target/criterion/<group>/<id>/`.

// criterion's macros generate undocumented public functions.
#![allow(missing_docs)]

use std::f64::consts::PI;
use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use k::InverseKinematicsSolver;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robots::{Arm, IkConfig, Pose, RobotKind};

fn configs(arm: &Arm, n: usize) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    (0..n)
        .map(|_| {
            arm.limits()
                .iter()
                .map(|l| rng.random_range(l.min.max(-PI)..=l.max.min(PI)))
                .collect()
        })
        .collect()
}

/// A smooth 200-point joint path (every joint swinging by 0.3 rad).
fn path(arm: &Arm) -> Vec<Vec<f64>> {
    (0..200)
        .map(|i| {
            let t = i as f64 * 0.05;
            arm.home()
                .iter()
                .zip(arm.limits())
                .enumerate()
                .map(|(j, (h, l))| l.clamp(h + 0.3 * (0.7 * t + j as f64).sin()))
                .collect()
        })
        .collect()
}

fn arms() -> Vec<(String, Arm, String)> {
    let mut out = vec![
        (
            "baxter_left".to_string(),
            RobotKind::BaxterLeft.arm(),
            robots_urdf("baxter.urdf"),
        ),
        (
            "ur10".to_string(),
            RobotKind::Ur10.arm(),
            robots_urdf("ur10.urdf"),
        ),
    ];
    let panda =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/urdf/panda.urdf");
    if panda.exists() {
        let arm = Arm::from_urdf_file(&panda, None, Some("panda_link8")).unwrap();
        out.push(("panda".into(), arm, panda.display().to_string()));
    } else {
        println!("panda: {} is absent, not benchmarked", panda.display());
    }
    out
}

fn robots_urdf(name: &str) -> String {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("urdf")
        .join(name)
        .display()
        .to_string()
}

/// `k`'s serial chain of the same file, from the arm's base to its tip.
fn k_chain(arm: &Arm, file: &str) -> k::SerialChain<f64> {
    let robot = urdf_rs::read_file(file).unwrap();
    let tree = k::Chain::<f64>::from(&robot);
    let tip = tree.find_link(arm.tip()).unwrap();
    let base = tree.find_link(arm.base()).unwrap();
    let chain = k::SerialChain::from_end_to_root(tip, base);
    assert_eq!(chain.dof(), arm.dof());
    chain
}

fn kinematics(c: &mut Criterion) {
    let mut g = c.benchmark_group("kinematics");
    for (name, arm, file) in arms() {
        let qs = configs(&arm, 1000);
        println!(
            "fk_{name}: FK of 1,000 configurations of {} joints (per iteration)",
            arm.dof()
        );
        g.bench_function(format!("fk_{name}_x1000"), |b| {
            b.iter(|| {
                for q in &qs {
                    black_box(arm.fk(black_box(q)).unwrap());
                }
            })
        });
        let chain = k_chain(&arm, &file);
        g.bench_function(format!("k_fk_{name}_x1000"), |b| {
            b.iter(|| {
                for q in &qs {
                    chain.set_joint_positions_unchecked(black_box(q));
                    black_box(chain.end_transform());
                }
            })
        });
        let p = path(&arm);
        let poses: Vec<Pose> = p.iter().map(|q| arm.fk(q).unwrap()).collect();
        let config = IkConfig::default();
        println!("ik_path_{name}: IK along a 200-point path, warm-started (per iteration)");
        g.bench_function(format!("ik_path_{name}_x200"), |b| {
            b.iter(|| black_box(arm.ik_path(black_box(&poses), &p[0], &config).unwrap()))
        });
        // k's Jacobian solver along the same path, warm-started the same way.
        let solver = k::JacobianIkSolver::new(1e-9, 1e-9, 0.5, 100);
        let targets: Vec<_> = poses.iter().map(Pose::iso).collect();
        let (mut ok, mut n) = (0, 0);
        chain.set_joint_positions_unchecked(&p[0]);
        for t in &targets {
            n += 1;
            ok += usize::from(solver.solve(&chain, t).is_ok());
        }
        println!("k_ik_path_{name}: k's JacobianIkSolver (1e-9 m and rad, 100 tries) solved {ok} of {n} points");
        g.bench_function(format!("k_ik_path_{name}_x200"), |b| {
            b.iter(|| {
                chain.set_joint_positions_unchecked(&p[0]);
                for t in &targets {
                    let _ = black_box(solver.solve(&chain, t));
                }
            })
        });
    }
    g.finish();
}

/// Random reachable poses of `arm` and, for each, a seed 0.3 to 0.5 rad
/// away per joint (within the limits).
fn far_seeded(arm: &Arm, n: usize) -> (Vec<Pose>, Vec<Vec<f64>>) {
    let mut rng = ChaCha8Rng::seed_from_u64(24);
    let qs = configs(arm, n);
    let seeds = qs
        .iter()
        .map(|q| {
            q.iter()
                .zip(arm.limits())
                .map(|(v, l)| {
                    let d = rng.random_range(0.3..0.5);
                    let s = if rng.random_bool(0.5) { v + d } else { v - d };
                    l.clamp(s)
                })
                .collect()
        })
        .collect();
    (qs.iter().map(|q| arm.fk(q).unwrap()).collect(), seeds)
}

/// How many of `poses` each setting solves to 1e-6 m and rad from its
/// seed, printed.
fn solved(arm: &Arm, what: &str, poses: &[Pose], seeds: &[Vec<f64>], config: &IkConfig) {
    let ok = poses
        .iter()
        .zip(seeds)
        .filter(|(p, s)| {
            arm.ik(p, s, config).is_ok_and(|q| {
                let got = arm.fk(&q).unwrap();
                got.position_distance(p) <= 1e-6 && got.orientation_distance(p) <= 1e-6
            })
        })
        .count();
    println!(
        "ur10_ik/{what}: {ok} of {} poses solved to 1e-6 m and rad",
        poses.len()
    );
}

fn ur10_ik(c: &mut Criterion) {
    let arm = Arm::ur10();
    assert!(arm.has_closed_form_ik());
    let closed = IkConfig::default();
    let numerical = IkConfig {
        closed_form: false,
        ..IkConfig::default()
    };
    let mut g = c.benchmark_group("ur10_ik");
    let p = path(&arm);
    let poses: Vec<Pose> = p.iter().map(|q| arm.fk(q).unwrap()).collect();
    println!("ur10_ik/*_path_x200: IK along the 200-point path, warm-started (per iteration)");
    for (name, config) in [("closed_form", &closed), ("numerical", &numerical)] {
        g.bench_function(format!("{name}_path_x200"), |b| {
            b.iter(|| black_box(arm.ik_path(black_box(&poses), &p[0], config).unwrap()))
        });
    }
    let (targets, seeds) = far_seeded(&arm, 200);
    println!("ur10_ik/*_far_x200: IK of 200 random poses, each from a seed 0.3-0.5 rad away per joint (per iteration)");
    for (name, config) in [("closed_form", &closed), ("numerical", &numerical)] {
        solved(&arm, &format!("{name}_far_x200"), &targets, &seeds, config);
        g.bench_function(format!("{name}_far_x200"), |b| {
            b.iter(|| {
                for (t, s) in targets.iter().zip(&seeds) {
                    let _ = black_box(arm.ik(black_box(t), s, config));
                }
            })
        });
    }
    // The same poses from one seed for all (the home pose), as a user who
    // knows nothing of the arm's state: the numerical solver needs its
    // restarts for the far ones.
    let home = vec![arm.home().to_vec(); targets.len()];
    println!("ur10_ik/*_home_x200: the same 200 poses, each from the home pose (per iteration)");
    for (name, config) in [("closed_form", &closed), ("numerical", &numerical)] {
        solved(&arm, &format!("{name}_home_x200"), &targets, &home, config);
        g.bench_function(format!("{name}_home_x200"), |b| {
            b.iter(|| {
                for t in &targets {
                    let _ = black_box(arm.ik(black_box(t), arm.home(), config));
                }
            })
        });
    }
    g.finish();
}

criterion_group!(benches, kinematics, ur10_ik);
criterion_main!(benches);
