//! Inverse kinematics for any chain by damped least squares
//! (Levenberg-Marquardt on the geometric Jacobian), position and
//! orientation, within joint limits, seeded from a previous solution.
//!
//! Along a trajectory each point starts from the previous solution, its
//! restarts stay near it first, and every solution is moved by whole turns
//! to the equivalent configuration nearest its seed (continuous joints,
//! and revolute joints whose range exceeds a turn), so that consecutive
//! points never flip between solutions or jump by 2 pi.
//!
//! An arm with the geometry of a Universal Robots arm
//! ([`Arm::has_closed_form_ik`]) is solved in closed form first
//! ([`crate::closed_form`]): of its up to eight solutions, moved by whole
//! turns to the nearest the seed within the limits, the one nearest the
//! seed that reaches the tolerance (polished by the iteration above when
//! the URDF's geometry is exact only to its rounding). When none does
//! (the pose is out of reach, or every solution is beyond a limit) the
//! numerical solver runs and reports the point as it does for any arm.

use std::f64::consts::{PI, TAU};

use nalgebra::{Isometry3, Matrix6, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::arm::{Arm, Pose};
use crate::closed_form::UrGeometry;
use crate::error::{Error, Result};

/// Settings of the IK solver. `Default` reaches 1e-9 m and 1e-9 rad.
#[derive(Clone, Debug, PartialEq)]
pub struct IkConfig {
    /// Iterations per attempt.
    pub max_iterations: usize,
    /// Largest accepted position error (m).
    pub position_tolerance: f64,
    /// Largest accepted orientation error (rad).
    pub orientation_tolerance: f64,
    /// Initial damping (lambda of `J J^T + lambda I`); adapted per step.
    pub damping: f64,
    /// Largest joint change of one iteration (rad, Euclidean norm).
    pub max_step: f64,
    /// Extra attempts when the seed does not converge (0 = only the
    /// seed): the first half near the seed, the rest anywhere within the
    /// limits.
    pub restarts: usize,
    /// Seed of the random restarts.
    pub seed: u64,
    /// Solve an arm with the UR geometry in closed form
    /// ([`Arm::has_closed_form_ik`]); `false` uses the numerical solver
    /// for every arm.
    pub closed_form: bool,
}

impl Default for IkConfig {
    fn default() -> Self {
        IkConfig {
            max_iterations: 100,
            position_tolerance: 1e-9,
            orientation_tolerance: 1e-9,
            damping: 1e-3,
            max_step: 0.5,
            restarts: 40,
            seed: 0,
            closed_form: true,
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
fn pose_error(target: &Isometry3<f64>, current: &Isometry3<f64>) -> Vector6<f64> {
    let p = target.translation.vector - current.translation.vector;
    let w = (target.rotation * current.rotation.inverse()).scaled_axis();
    Vector6::new(p[0], p[1], p[2], w[0], w[1], w[2])
}

fn errs(e: &Vector6<f64>) -> (f64, f64) {
    (e.fixed_rows::<3>(0).norm(), e.fixed_rows::<3>(3).norm())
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

/// Scratch space of one solve.
struct Work {
    j: Vec<f64>,
    cj: Vec<f64>,
    dq: Vec<f64>,
    cand: Vec<f64>,
    /// The closed form's solutions, then those within the limits with
    /// their squared distance from the seed.
    solutions: Vec<[f64; 6]>,
    ranked: Vec<(f64, [f64; 6])>,
}

fn attempt(
    arm: &Arm,
    target: &Isometry3<f64>,
    seed: &[f64],
    pull: Option<&[f64]>,
    s: &IkConfig,
    w: &mut Work,
) -> Attempt {
    let n = arm.dof();
    let limits = arm.limits();
    let mut q: Vec<f64> = seed.iter().zip(limits).map(|(v, l)| l.clamp(*v)).collect();
    let t = arm.jacobian(&q, &mut w.j);
    let mut e = pose_error(target, &t);
    let mut cost = e.norm_squared();
    let mut lambda = s.damping;
    let mut it = 0;
    while it < s.max_iterations {
        let (pe, re) = errs(&e);
        if pe <= s.position_tolerance && re <= s.orientation_tolerance {
            break;
        }
        it += 1;
        // A = J J^T + lambda I (6 x 6).
        let j = &w.j;
        let mut a = Matrix6::<f64>::zeros();
        for r in 0..6 {
            for c in r..6 {
                let mut sum = 0.0;
                for k in 0..n {
                    sum += j[r * n + k] * j[c * n + k];
                }
                a[(r, c)] = sum;
                a[(c, r)] = sum;
            }
            a[(r, r)] += lambda;
        }
        let Some(chol) = a.cholesky() else {
            lambda *= 10.0;
            continue;
        };
        let y = chol.solve(&e);
        w.dq.clear();
        w.dq.extend((0..n).map(|k| (0..6).map(|r| j[r * n + k] * y[r]).sum::<f64>()));
        if let Some(pull) = pull.filter(|_| n > 6) {
            // A redundant arm: also move towards `pull` (the caller's
            // seed) within the null space, z - J^T A^-1 J z with
            // z = (pull - q) / 2, so that a warm-started solution stays on
            // the seed's side of the self-motion instead of drifting along
            // it. (With damping the projection leaks into the task: far
            // targets are left to the restarts without the pull.)
            let z: Vec<f64> = pull.iter().zip(&q).map(|(s, v)| 0.5 * (s - v)).collect();
            let jz = Vector6::from_fn(|r, _| (0..n).map(|k| j[r * n + k] * z[k]).sum::<f64>());
            let u = chol.solve(&jz);
            for (k, d) in w.dq.iter_mut().enumerate() {
                *d += z[k] - (0..6).map(|r| j[r * n + k] * u[r]).sum::<f64>();
            }
        }
        let step = w.dq.iter().map(|d| d * d).sum::<f64>().sqrt();
        if step > s.max_step {
            let f = s.max_step / step;
            w.dq.iter_mut().for_each(|d| *d *= f);
        }
        w.cand.clear();
        w.cand.extend(
            q.iter()
                .zip(&w.dq)
                .zip(limits)
                .map(|((v, d), l)| l.clamp(v + d)),
        );
        let ct = arm.jacobian(&w.cand, &mut w.cj);
        let ce = pose_error(target, &ct);
        let ccost = ce.norm_squared();
        if ccost < cost {
            std::mem::swap(&mut q, &mut w.cand);
            std::mem::swap(&mut w.j, &mut w.cj);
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
    let (pos_err, rot_err) = errs(&e);
    Attempt {
        q,
        pos_err,
        rot_err,
        iterations: it,
    }
}

/// `q` with each joint moved by whole turns to the value nearest `seed`
/// that stays within its limits (the same pose, no 2 pi jumps).
fn nearest_turn(arm: &Arm, q: &mut [f64], seed: &[f64]) {
    for ((v, s), l) in q.iter_mut().zip(seed).zip(arm.limits()) {
        if l.max - l.min <= PI {
            continue;
        }
        let turns = ((*s - *v) / TAU).round();
        if turns == 0.0 {
            continue;
        }
        // Try the nearest first, then one turn less towards the value.
        for k in [turns, turns - turns.signum()] {
            let moved = *v + k * TAU;
            if k != 0.0 && moved >= l.min && moved <= l.max {
                *v = moved;
                break;
            }
        }
    }
}

/// `v` moved by whole turns to the value nearest `seed` within
/// `[min, max]`; `false` when no such value is within them.
fn turn_towards(v: &mut f64, seed: f64, min: f64, max: f64) -> bool {
    let lo = ((min - *v) / TAU).ceil();
    let hi = ((max - *v) / TAU).floor();
    if lo > hi || lo.is_nan() || hi.is_nan() {
        return false;
    }
    *v += ((seed - *v) / TAU).round().clamp(lo, hi) * TAU;
    true
}

impl Arm {
    /// Joint positions reaching `target`, starting from `seed` (the previous
    /// solution along a trajectory, or the current state). Stays within the
    /// joint limits and, among configurations a whole turn apart, returns
    /// the one nearest the seed. When the seed does not converge, tries
    /// `settings.restarts` seeded random configurations (the first half
    /// near the seed) and returns the first that converges.
    ///
    /// An arm with the UR geometry ([`Arm::has_closed_form_ik`]) is solved
    /// in closed form instead (unless `settings.closed_form` is `false`):
    /// the solution nearest the seed of its up to eight, within the
    /// limits; the numerical solver runs only when none reaches the pose.
    pub fn ik(&self, target: &Pose, seed: &[f64], settings: &IkConfig) -> Result<Vec<f64>> {
        let mut work = self.work();
        self.ik_at(target, seed, settings, None, &mut work)
    }

    fn work(&self) -> Work {
        let n = self.dof();
        Work {
            j: Vec::with_capacity(6 * n),
            cj: Vec::with_capacity(6 * n),
            dq: Vec::with_capacity(n),
            cand: Vec::with_capacity(n),
            solutions: Vec::new(),
            ranked: Vec::new(),
        }
    }

    fn ik_at(
        &self,
        target: &Pose,
        seed: &[f64],
        settings: &IkConfig,
        point: Option<usize>,
        work: &mut Work,
    ) -> Result<Vec<f64>> {
        settings.validate()?;
        self.check_len(seed, "IK seed")?;
        if target
            .position
            .iter()
            .chain(target.orientation.iter())
            .any(|v| !v.is_finite())
            || target.orientation.iter().all(|v| *v == 0.0)
        {
            return Err(Error::InvalidTrajectory {
                reason: format!(
                    "IK target{} is not a finite pose with a non-zero quaternion",
                    point.map(|p| format!(" at point {p}")).unwrap_or_default()
                ),
            });
        }
        if seed.iter().any(|v| !v.is_finite()) {
            return Err(Error::InvalidSetting {
                name: "seed",
                reason: "IK seed is not finite".into(),
            });
        }
        let t = target.iso();
        let ok = |a: &Attempt| {
            a.pos_err <= settings.position_tolerance && a.rot_err <= settings.orientation_tolerance
        };
        let done = |mut a: Attempt| {
            nearest_turn(self, &mut a.q, seed);
            a.q
        };
        if let Some(ur) = self.ur_geometry().filter(|_| settings.closed_form) {
            if let Some(q) = self.closed_form(ur, &t, seed, settings, work) {
                return Ok(q);
            }
        }
        let mut best = attempt(self, &t, seed, Some(seed), settings, work);
        let mut total = best.iterations;
        if ok(&best) {
            return Ok(done(best));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
        let near = settings.restarts / 2;
        for r in 0..settings.restarts {
            // Near the seed the pull keeps the seed's branch; from a random
            // start there is no branch to keep.
            let pull = (r < near).then_some(seed);
            let start: Vec<f64> = if r < near {
                // Near the seed first, ever wider: a solution on the same
                // branch if there is one.
                let width = 0.25 * (r + 1) as f64;
                seed.iter()
                    .zip(self.limits())
                    .map(|(s, l)| l.clamp(s + rng.random_range(-width..=width)))
                    .collect()
            } else {
                self.limits()
                    .iter()
                    .map(|l| rng.random_range(l.min.max(-PI)..=l.max.min(PI)))
                    .collect()
            };
            let a = attempt(self, &t, &start, pull, settings, work);
            total += a.iterations;
            if ok(&a) {
                return Ok(done(a));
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

    /// The closed-form solution nearest `seed` within the limits that
    /// reaches the tolerance; `None` when there is none.
    fn closed_form(
        &self,
        ur: &UrGeometry,
        t: &Isometry3<f64>,
        seed: &[f64],
        settings: &IkConfig,
        work: &mut Work,
    ) -> Option<Vec<f64>> {
        ur.solve(t, seed, &mut work.solutions);
        work.ranked.clear();
        for sol in &work.solutions {
            let mut q = *sol;
            if !q
                .iter_mut()
                .zip(seed)
                .zip(self.limits())
                .all(|((v, s), l)| turn_towards(v, *s, l.min, l.max))
            {
                continue;
            }
            let d = q
                .iter()
                .zip(seed)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>();
            work.ranked.push((d, q));
        }
        work.ranked.sort_by(|a, b| a.0.total_cmp(&b.0));
        let ranked = std::mem::take(&mut work.ranked);
        let mut found = None;
        for (_, q) in &ranked {
            let (pe, re) = errs(&pose_error(t, &self.fk_iso(q)));
            if pe <= settings.position_tolerance && re <= settings.orientation_tolerance {
                found = Some(q.to_vec());
                break;
            }
            // An inexact URDF (pi/2 rounded): polish.
            let mut a = attempt(self, t, q, None, settings, work);
            if a.pos_err <= settings.position_tolerance
                && a.rot_err <= settings.orientation_tolerance
            {
                nearest_turn(self, &mut a.q, seed);
                found = Some(a.q);
                break;
            }
        }
        work.ranked = ranked;
        found
    }

    /// Joint positions for a sequence of poses, each solved from the
    /// previous solution (the first from `seed`). A point that cannot be
    /// reached is an [`Error::IkFailed`] naming its index and the
    /// remaining position and orientation error.
    pub fn ik_path(
        &self,
        poses: &[Pose],
        seed: &[f64],
        settings: &IkConfig,
    ) -> Result<Vec<Vec<f64>>> {
        let mut work = self.work();
        let mut prev = seed.to_vec();
        let mut out = Vec::with_capacity(poses.len());
        for (i, p) in poses.iter().enumerate() {
            let q = self.ik_at(p, &prev, settings, Some(i), &mut work)?;
            prev.clone_from(&q);
            out.push(q);
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ur10_closed_form_has_eight_distinct_exact_solutions() {
        let arm = Arm::ur10();
        let q = [0.4, -1.1, 1.3, -0.9, 1.2, 0.5];
        let t = arm.fk_iso(&q);
        let mut out = Vec::new();
        arm.ur_geometry().unwrap().solve(&t, &q, &mut out);
        assert_eq!(out.len(), 8, "{out:?}");
        for (i, s) in out.iter().enumerate() {
            let (pe, re) = errs(&pose_error(&t, &arm.fk_iso(s)));
            assert!(pe < 1e-12 && re < 1e-12, "{s:?}: {pe} m, {re} rad");
            for o in &out[..i] {
                let d = s
                    .iter()
                    .zip(o)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                assert!(d > 1e-3, "{s:?} twice");
            }
        }
        assert!(out
            .iter()
            .any(|s| s.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-12)));
    }

    #[test]
    fn whole_turns_move_towards_the_seed_within_limits() {
        let arm = Arm::ur10();
        let mut q = vec![3.0, 0.0, 0.0, 0.0, 0.0, -3.0];
        let seed = [-3.0, 0.0, 0.0, 0.0, 0.0, 3.0];
        nearest_turn(&arm, &mut q, &seed);
        assert!((q[0] - (3.0 - TAU)).abs() < 1e-12);
        assert!((q[5] - (-3.0 + TAU)).abs() < 1e-12);
        // Beyond the limit: stays.
        let mut q = vec![-6.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        nearest_turn(&arm, &mut q, &[6.2, 0.0, 0.0, 0.0, 0.0, 0.0]);
        assert!((q[0] - (-6.0 + TAU)).abs() < 1e-12);
    }
}
