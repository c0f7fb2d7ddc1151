//! The scene of the thesis's Cartesian Baxter experiment (section 6.2.2)
//! and a seeded generator of its demonstrations: three pick-and-place
//! skills of Baxter's left arm, demonstrated separately, recorded as a
//! real Baxter recorder would have recorded them.
//!
//! Every demonstration is made the way a kinesthetic demo comes about:
//! a designed tool path (position and orientation) through the scene,
//! varied per demo (where the box stands, how high it is lifted, how it is
//! turned, how fast each part goes, how long the teacher pauses), solved
//! to joints by Baxter's IK (warm-started along the path, so every pose is
//! reachable or the generator fails), joint-encoder noise added, and the
//! pose columns computed by FK from the noisy joints. The quaternion of
//! each row is written with the sign the controller reports: `w >= 0` for
//! some demos and `w <= 0` for others (as two driver versions did), which
//! flips the sign wherever `w` crosses 0 within a demo, as real
//! recordings do.

use std::f64::consts::PI;

use nalgebra::{UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robots::{Arm, IkConfig, JointTrajectory, Pose, Recording, SafetyCheck, Side};

/// Controller rate of the recordings (Hz).
pub(crate) const RATE_HZ: f64 = 10.0;
/// Demonstrations per skill (the last one of each is the validation demo).
pub(crate) const DEMOS_PER_SKILL: usize = 6;
/// Joint encoder noise (rad, one standard deviation).
pub(crate) const JOINT_NOISE: f64 = 2e-4;

/// One skill: where the box starts and ends, and how it travels.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Skill {
    /// File-name prefix and skill name.
    pub name: &'static str,
    /// Box centre at the start (m, Baxter's base frame).
    pub from: [f64; 3],
    /// Box centre at the end.
    pub to: [f64; 3],
    /// Yaw of the grasp about the vertical at the start and end (rad;
    /// chosen so that Baxter's last wrist joint stays mid-range).
    pub yaw: [f64; 2],
    /// Height of the lift above the straight line (m).
    pub lift: f64,
    /// Largest tilt of the tool while carrying (rad).
    pub tilt: f64,
}

/// The three skills: table -> green block, green -> yellow block, yellow
/// -> over the blue obstacle -> a new place on the table.
pub(crate) const SKILLS: [Skill; 3] = [
    Skill {
        name: "table_to_green",
        from: [0.60, 0.70, -0.15],
        to: [0.78, 0.50, -0.09],
        yaw: [2.5, 3.0],
        lift: 0.10,
        tilt: 0.10,
    },
    Skill {
        name: "green_to_yellow",
        from: [0.78, 0.50, -0.09],
        to: [0.62, 0.32, -0.07],
        yaw: [3.0, 3.5],
        lift: 0.08,
        tilt: 0.12,
    },
    Skill {
        name: "over_blue",
        from: [0.62, 0.32, -0.07],
        to: [0.72, 0.02, -0.15],
        yaw: [3.5, 2.8],
        lift: 0.30,
        tilt: 0.25,
    },
];

/// The grasp orientation: gripper pointing down, turned by `yaw` about the
/// vertical, tilted by `tilt` about the horizontal axis `axis_yaw`.
pub(crate) fn grasp(yaw: f64, tilt: f64, axis_yaw: f64) -> UnitQuaternion<f64> {
    let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI);
    let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw);
    let axis = Vector3::new(axis_yaw.cos(), axis_yaw.sin(), 0.0);
    let lean = UnitQuaternion::from_scaled_axis(axis * tilt);
    lean * turn * down
}

/// Minimum-jerk profile on [0, 1].
fn min_jerk(s: f64) -> f64 {
    s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
}

/// One demonstration's variation of a skill.
#[derive(Clone, Debug)]
struct Variation {
    from: Vector3<f64>,
    to: Vector3<f64>,
    yaw: [f64; 2],
    lift: f64,
    tilt: f64,
    /// Phase warp amplitude (timing of the move's parts).
    warp: f64,
    /// Duration of the move (s).
    duration: f64,
    /// Still rows before and after the move.
    still: [usize; 2],
    /// The sign convention of the recorded quaternion (`w >= 0` or `<= 0`).
    w_positive: bool,
}

fn vary(s: &Skill, rng: &mut ChaCha8Rng) -> Variation {
    let mut jitter = |v: [f64; 3], r: f64| {
        Vector3::new(
            v[0] + rng.random_range(-r..=r),
            v[1] + rng.random_range(-r..=r),
            v[2] + rng.random_range(-0.003..=0.003),
        )
    };
    let from = jitter(s.from, 0.012);
    let to = jitter(s.to, 0.012);
    Variation {
        from,
        to,
        yaw: [
            s.yaw[0] + rng.random_range(-0.06..=0.06),
            s.yaw[1] + rng.random_range(-0.06..=0.06),
        ],
        lift: s.lift * rng.random_range(0.85..=1.15),
        tilt: s.tilt * rng.random_range(0.7..=1.3),
        warp: rng.random_range(-0.35..=0.35),
        duration: rng.random_range(6.0..=9.0),
        still: [rng.random_range(0..=4), rng.random_range(0..=4)],
        w_positive: rng.random_bool(0.5),
    }
}

/// The designed (noise-free) tool pose at phase `s` of the move.
fn pose_at(v: &Variation, s: f64) -> Pose {
    let m = min_jerk(s);
    let bump = (PI * s).sin().powi(2);
    let p = v.from + (v.to - v.from) * m + Vector3::z() * (v.lift * bump);
    let d = v.to - v.from;
    // Tilt about the horizontal axis across the direction of travel.
    let across = d.y.atan2(d.x) + PI / 2.0;
    let q = grasp(v.yaw[0] + (v.yaw[1] - v.yaw[0]) * m, v.tilt * bump, across);
    let c = q.coords;
    Pose {
        position: [p.x, p.y, p.z],
        orientation: [c[0], c[1], c[2], c[3]],
    }
}

/// One generated demonstration: the recording and what it holds.
#[derive(Debug)]
pub(crate) struct Demo {
    /// Skill name.
    pub skill: &'static str,
    /// The recorder file's contents.
    pub recording: Recording,
    /// Rows whose quaternion sign differs from the previous row's.
    pub sign_flips: usize,
}

/// Every demonstration of every skill, from `seed`.
///
/// Fails when a pose is out of Baxter's reach (IK), or a demo would not
/// pass the safety check.
pub(crate) fn generate(seed: u64) -> Result<Vec<Demo>, robots::Error> {
    let arm = Arm::baxter(Side::Left);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let ik = IkConfig::default();
    let check = SafetyCheck::new(&arm);
    let mut out = Vec::new();
    for skill in &SKILLS {
        for _ in 0..DEMOS_PER_SKILL {
            let v = vary(skill, &mut rng);
            let n_move = (v.duration * RATE_HZ).round() as usize;
            let mut phases = vec![0.0; v.still[0]];
            phases.extend((0..=n_move).map(|k| {
                let u = k as f64 / n_move as f64;
                // Monotone warp: 1 + warp cos(2 pi u) > 0.
                u + v.warp * (2.0 * PI * u).sin() / (2.0 * PI)
            }));
            phases.extend(std::iter::repeat_n(1.0, v.still[1]));
            let poses: Vec<Pose> = phases.iter().map(|&s| pose_at(&v, s)).collect();
            let joints = arm.ik_path(&poses, arm.home(), &ik)?;
            let noisy: Vec<Vec<f64>> = joints
                .iter()
                .map(|q| {
                    q.iter()
                        .map(|x| {
                            let g: f64 = (0..12).map(|_| rng.random::<f64>()).sum::<f64>() - 6.0;
                            round(x + JOINT_NOISE * g, 1e6)
                        })
                        .collect()
                })
                .collect();
            let times: Vec<f64> = (0..noisy.len()).map(|k| k as f64 / RATE_HZ).collect();
            let mut traj = JointTrajectory::new(arm.joint_names().to_vec(), &times, noisy)?;
            for p in &mut traj.points {
                p.gripper = Some(12.0);
            }
            check.check(&traj, None)?;
            let mut recording = Recording::from_trajectory(&arm, &traj)?;
            let mut flips = 0;
            let mut last: Option<[f64; 4]> = None;
            for s in &mut recording.samples {
                let pose = &mut s.arms[0].pose;
                let w = pose[6];
                let flip = if v.w_positive { w < 0.0 } else { w > 0.0 };
                let sign = if flip { -1.0 } else { 1.0 };
                for x in pose.iter_mut().take(3) {
                    *x = round(*x, 1e7);
                }
                for x in pose.iter_mut().skip(3) {
                    *x = round(sign * *x, 1e7);
                }
                let q = [pose[3], pose[4], pose[5], pose[6]];
                if last.is_some_and(|l| (0..4).map(|k| l[k] * q[k]).sum::<f64>() < 0.0) {
                    flips += 1;
                }
                last = Some(q);
            }
            out.push(Demo {
                skill: skill.name,
                recording,
                sign_flips: flips,
            });
        }
    }
    Ok(out)
}

fn round(x: f64, scale: f64) -> f64 {
    (x * scale).round() / scale
}

/// The file name of each demo: `<skill>_<k>.csv`, k from 1.
pub(crate) fn file_names(demos: &[Demo]) -> Vec<String> {
    let mut count = std::collections::BTreeMap::<&str, usize>::new();
    demos
        .iter()
        .map(|d| {
            let k = count.entry(d.skill).or_default();
            *k += 1;
            format!("{}_{k}.csv", d.skill)
        })
        .collect()
}

/// The manifest of the demos: the pose columns as values, the quaternion
/// columns as one orientation group, a one-hot task parameter per skill,
/// the last demo of each skill for validation.
pub(crate) fn manifest(demos: &[Demo]) -> String {
    let names = robots::POSE_COLUMNS.map(|c| format!("\"{c}\"")).join(", ");
    let skills: Vec<&str> = SKILLS.iter().map(|s| s.name).collect();
    let mut m = String::from(
        "# Synthetic Baxter pick-and-place demonstrations (see README.md);\n\
         # written by `cargo run -p robots --example baxter_boxes`.\n",
    );
    m += "time = \"Time\"\n";
    m += &format!("values = [{names}]\n");
    m += &format!(
        "task_parameters = [{}]\n",
        skills
            .iter()
            .map(|s| format!("\"{s}\""))
            .collect::<Vec<_>>()
            .join(", ")
    );
    for ((file, demo), k) in file_names(demos).iter().zip(demos).zip(0..) {
        let i = skills.iter().position(|s| *s == demo.skill).unwrap_or(0);
        let tp: Vec<&str> = (0..skills.len())
            .map(|j| if j == i { "1.0" } else { "0.0" })
            .collect();
        m += &format!(
            "\n[[demo]]\nfile = \"{file}\"\nskill = \"{}\"\ntp = [{}]\n",
            demo.skill,
            tp.join(", ")
        );
        if k % DEMOS_PER_SKILL == DEMOS_PER_SKILL - 1 {
            m += "validation = true\n";
        }
    }
    m
}
