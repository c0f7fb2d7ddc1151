//! Inverse kinematics by damped least squares (Levenberg-Marquardt), within
//! joint limits, seeded from a previous solution.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::arm::{Arm, Pose};
use crate::error::{Error, Result};
use crate::math::{self, Iso};

/// Settings of the IK solver. `Default` reaches 1e-7 m and 1e-7 rad.
#[derive(Clone, Debug, PartialEq)]
pub struct IkConfig {
    /// Iterations per attempt.
    pub max_iterations: usize,
    /// Largest accepted position error (m).
    pub position_tolerance: f64,
    /// Largest accepted orientation error (rad).
    pub orientation_tolerance: f64,
    /// Initial damping (lambda^2 of `J J^T + lambda^2 I`); adapted per step.
    pub damping: f64,
    /// Largest joint change of one iteration (rad, Euclidean norm).
    pub max_step: f64,
    /// Extra attempts from random configurations when the seed does not
    /// converge (0 = only the seed).
    pub restarts: usize,
    /// Seed of the random restarts.
    pub seed: u64,
}

impl Default for IkConfig {
    fn default() -> Self {
        IkConfig {
            max_iterations: 300,
            position_tolerance: 1e-7,
            orientation_tolerance: 1e-7,
            damping: 1e-3,
            max_step: 0.5,
            restarts: 20,
            seed: 0,
        }
    }
}

impl IkConfig {
    /// Checks every setting; [`Arm::ik`](crate::Arm::ik) calls it first.
    pub fn validate(&self) -> Result<()> {
        let bad = |name: &'static str, reason: &str| {
            Err(Error::InvalidSetting {
                name,
                reason: reason.to_string(),
            })
        };
        if self.max_iterations == 0 {
            return bad("max_iterations", "must be at least 1");
        }
        if !(self.position_tolerance > 0.0 && self.orientation_tolerance > 0.0) {
            return bad("tolerance", "tolerances must be positive");
        }
        if !(self.damping > 0.0 && self.damping.is_finite()) {
            return bad("damping", "must be positive and finite");
        }
        if self.max_step.is_nan() || self.max_step <= 0.0 {
            return bad("max_step", "must be positive");
        }
        Ok(())
    }
}

/// Task-space error `[position; rotation vector]` from current to target.
fn pose_error(target: &Iso, current: &Iso) -> [f64; 6] {
    let w = math::log_so3(&math::mat_mul(&target.rot, &math::transpose(&current.rot)));
    [
        target.trans[0] - current.trans[0],
        target.trans[1] - current.trans[1],
        target.trans[2] - current.trans[2],
        w[0],
        w[1],
        w[2],
    ]
}

struct Attempt {
    q: Vec<f64>,
    pos_err: f64,
    rot_err: f64,
    iterations: usize,
}

impl Attempt {
    fn cost(&self) -> f64 {
        self.pos_err * self.pos_err + self.rot_err * self.rot_err
    }
}

fn attempt(arm: &Arm, target: &Iso, seed: &[f64], s: &IkConfig) -> Attempt {
    let n = arm.dof();
    let limits = arm.limits();
    let mut q: Vec<f64> = seed.iter().zip(limits).map(|(v, l)| l.clamp(*v)).collect();
    let (mut t, mut j) = arm.jacobian(&q);
    let mut e = pose_error(target, &t);
    let mut cost = math::norm(&e);
    let mut lambda = s.damping;
    let mut it = 0;
    let errs = |e: &[f64; 6]| (math::norm(&e[..3]), math::norm(&e[3..]));
    while it < s.max_iterations {
        let (pe, re) = errs(&e);
        if pe <= s.position_tolerance && re <= s.orientation_tolerance {
            break;
        }
        it += 1;
        // A = J J^T + lambda I (6 x 6).
        let mut a = [0.0; 36];
        for r in 0..6 {
            for c in 0..6 {
                let mut sum = 0.0;
                for k in 0..n {
                    sum += j[r * n + k] * j[c * n + k];
                }
                a[r * 6 + c] = sum + if r == c { lambda } else { 0.0 };
            }
        }
        let Some(y) = math::solve_spd(&a, &e, 6) else {
            lambda *= 10.0;
            continue;
        };
        let mut dq: Vec<f64> = (0..n)
            .map(|k| (0..6).map(|r| j[r * n + k] * y[r]).sum())
            .collect();
        let step = math::norm(&dq);
        if step > s.max_step {
            dq.iter_mut().for_each(|d| *d *= s.max_step / step);
        }
        let cand: Vec<f64> = q
            .iter()
            .zip(&dq)
            .zip(limits)
            .map(|((v, d), l)| l.clamp(v + d))
            .collect();
        let (ct, cj) = arm.jacobian(&cand);
        let ce = pose_error(target, &ct);
        let ccost = math::norm(&ce);
        if ccost < cost {
            q = cand;
            t = ct;
            j = cj;
            e = ce;
            cost = ccost;
            lambda = (lambda / 3.0).max(1e-12);
        } else {
            lambda *= 4.0;
            if lambda > 1e6 {
                break;
            }
        }
    }
    let _ = t;
    let (pos_err, rot_err) = errs(&e);
    Attempt {
        q,
        pos_err,
        rot_err,
        iterations: it,
    }
}

impl Arm {
    /// Joint positions reaching `target`, starting from `seed` (the previous
    /// solution along a trajectory, or the current state). Stays within the
    /// joint limits. When the seed does not converge, tries
    /// `settings.restarts` random configurations (seeded) and returns the
    /// first that converges.
    pub fn ik(&self, target: &Pose, seed: &[f64], settings: &IkConfig) -> Result<Vec<f64>> {
        self.ik_at(target, seed, settings, None)
    }

    fn ik_at(
        &self,
        target: &Pose,
        seed: &[f64],
        settings: &IkConfig,
        point: Option<usize>,
    ) -> Result<Vec<f64>> {
        settings.validate()?;
        self.check_len(seed, "IK seed")?;
        let t = target.iso();
        if t.trans
            .iter()
            .chain(target.orientation.iter())
            .any(|v| !v.is_finite())
        {
            return Err(Error::InvalidTrajectory {
                reason: "IK target is not finite".into(),
            });
        }
        let ok = |a: &Attempt| {
            a.pos_err <= settings.position_tolerance && a.rot_err <= settings.orientation_tolerance
        };
        let mut best = attempt(self, &t, seed, settings);
        let mut total = best.iterations;
        if ok(&best) {
            return Ok(best.q);
        }
        let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
        for _ in 0..settings.restarts {
            let start: Vec<f64> = self
                .limits()
                .iter()
                .map(|l| {
                    rng.random_range(
                        l.min.max(-std::f64::consts::PI)..=l.max.min(std::f64::consts::PI),
                    )
                })
                .collect();
            let a = attempt(self, &t, &start, settings);
            total += a.iterations;
            if ok(&a) {
                return Ok(a.q);
            }
            if a.cost() < best.cost() {
                best = a;
            }
        }
        Err(Error::IkFailed {
            point,
            position_error: best.pos_err,
            orientation_error: best.rot_err,
            iterations: total,
        })
    }

    /// Joint positions for a sequence of poses, each solved from the
    /// previous solution (the first from `seed`).
    pub fn ik_path(
        &self,
        poses: &[Pose],
        seed: &[f64],
        settings: &IkConfig,
    ) -> Result<Vec<Vec<f64>>> {
        let mut prev = seed.to_vec();
        let mut out = Vec::with_capacity(poses.len());
        for (i, p) in poses.iter().enumerate() {
            let q = self.ik_at(p, &prev, settings, Some(i))?;
            prev.clone_from(&q);
            out.push(q);
        }
        Ok(out)
    }
}
