//! The velocity-blended conditioning path ([`crate::PathKind::Follow`]) and
//! the speed of the thesis's path.
//!
//! Within a window `[t0, t1]` with mix `m(t)`, and `A`, `B` the two
//! conditions' predicted trajectories, the path is
//!
//! `Y(t) = (1 - m) A(t) + m B(t) - G(t) + m G(t1)`,
//! `G(t) = integral from t0 to t of (B - A) dm`.
//!
//! Its velocity is `(1 - m) A' + m B' + m' G(t1)`: the two skills'
//! velocities mixed (never faster than the faster one, per dimension), plus
//! what closing the gap left at the window's end needs, spread by the
//! schedule. `Y(t0) = A(t0)`, `Y(t1) = B(t1)`. Two trajectories that cross
//! in the middle of a symmetric window leave no gap (`G(t1) = 0`), two
//! parallel ones a constant gap, which the path then crosses as the plain
//! mix `(1 - m) A + m B` does.

use cnmp_core::PoseDistance;

use crate::schedule::Schedule;

/// Rounds of lowering an orientation group's component limits in
/// [`Follow::new`] (each lowers them by the factor the turn is too fast).
const MAX_TURN_ROUNDS: usize = 40;

/// Sub-steps of a window on which `G` is integrated and speeds measured.
const SUB_STEPS: usize = 400;

/// A trajectory predicted on `n` evenly spaced phases over [0, 1],
/// row-major `n x d`.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Grid {
    pub(crate) rows: Vec<f64>,
    pub(crate) n: usize,
    pub(crate) d: usize,
}

impl Grid {
    /// Linear interpolation at phase `t` (clamped to [0, 1]) into `out`.
    pub(crate) fn sample(&self, t: f64, out: &mut [f64]) {
        for (j, o) in out.iter_mut().enumerate() {
            *o = self.value(t, j);
        }
    }

    /// Dimension `j` of [`Grid::sample`].
    fn value(&self, t: f64, j: usize) -> f64 {
        let x = t.clamp(0.0, 1.0) * (self.n - 1) as f64;
        let i = (x.floor() as usize).min(self.n - 2);
        let f = x - i as f64;
        self.rows[i * self.d + j] * (1.0 - f) + self.rows[(i + 1) * self.d + j] * f
    }

    /// The trajectory at the [`SUB_STEPS`] + 1 evenly spaced phases of
    /// `window`, `(SUB_STEPS + 1) x d`.
    fn sub_steps(&self, window: [f64; 2]) -> Vec<f64> {
        let (d, k) = (self.d, SUB_STEPS);
        let mut out = vec![0.0; (k + 1) * d];
        for (i, row) in out.chunks_exact_mut(d.max(1)).enumerate() {
            self.sample(
                window[0] + (window[1] - window[0]) * i as f64 / k as f64,
                row,
            );
        }
        out
    }

    /// The fastest change per unit phase, per dimension, measured over
    /// spans of [`SPEED_SPAN`] of the phase (at least one grid step), so
    /// that a trained model's wiggle from one grid step to the next does
    /// not count as the skill's speed.
    pub(crate) fn speed(&self) -> Vec<f64> {
        let k = ((SPEED_SPAN * (self.n - 1) as f64).round() as usize).clamp(1, self.n - 1);
        let h = k as f64 / (self.n - 1) as f64;
        let d = self.d;
        let mut s = vec![0.0f64; d];
        for i in 0..self.n - k {
            for (j, sj) in s.iter_mut().enumerate() {
                let change = self.rows[(i + k) * d + j] - self.rows[i * d + j];
                *sj = sj.max(change.abs() / h);
            }
        }
        s
    }
}

impl Grid {
    /// The fastest turn per unit phase of orientation group `g` of
    /// `metric` (rad), measured as [`Grid::speed`] is, over spans of
    /// [`SPEED_SPAN`] of the phase.
    pub(crate) fn turn_speed(&self, metric: &PoseDistance, g: usize) -> f64 {
        let k = ((SPEED_SPAN * (self.n - 1) as f64).round() as usize).clamp(1, self.n - 1);
        let h = k as f64 / (self.n - 1) as f64;
        let row = |i: usize| &self.rows[i * self.d..(i + 1) * self.d];
        (0..self.n - k)
            .map(|i| metric.angle(g, row(i), row(i + k)) / h)
            .filter(|w| w.is_finite())
            .fold(0.0, f64::max)
    }
}

/// The fastest turn per unit phase of group `g` of `metric` along `path`
/// (`rows x d`, steps of `h` phase), from one row to the next.
fn path_turn_speed(path: &[f64], d: usize, h: f64, metric: &PoseDistance, g: usize) -> f64 {
    path.chunks_exact(d)
        .zip(path.chunks_exact(d).skip(1))
        .map(|(a, b)| metric.angle(g, a, b) / h)
        .filter(|w| w.is_finite())
        .fold(0.0, f64::max)
}

/// The turn limits of a blend of pose skills: the orientation groups of
/// the pose distance and each group's fastest turn per unit phase (rad).
#[derive(Clone, Copy, Debug)]
pub(crate) struct TurnLimit<'a> {
    pub(crate) metric: &'a PoseDistance,
    pub(crate) limit: &'a [f64],
}

/// The phase span over which [`Grid::speed`] measures a trajectory's speed.
const SPEED_SPAN: f64 = 0.05;

/// The path of one window, integrated on [`SUB_STEPS`] sub-steps.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Follow {
    t0: f64,
    t1: f64,
    /// The mix at each sub-step point, `SUB_STEPS + 1` of them.
    m: Vec<f64>,
    /// `B - A` at each sub-step point, `(SUB_STEPS + 1) x d`.
    gap: Vec<f64>,
    /// `G` at each sub-step point, same layout.
    g: Vec<f64>,
    /// The path at each sub-step point where some dimension was held to
    /// its speed limit (see [`Follow::new`]), same layout.
    held: Option<Vec<f64>>,
    /// The path's fastest change per unit phase, per dimension.
    speed: Vec<f64>,
    d: usize,
}

impl Follow {
    /// Integrates the path of `a` into `b` over `[t0, t1]` (`t1 > t0`).
    ///
    /// Where the path would move faster than `limit` (change per unit
    /// phase, per dimension) and the schedule has no jump, that dimension's
    /// velocity becomes `clamp(v_mix + lambda phi, -limit, limit)`, with
    /// `v_mix` the mixed skill velocity, `phi` the schedule's rate scaled
    /// to mean 1 over the window (the shape the gap is closed with), and
    /// `lambda` chosen so that the path still ends on `b`: the least change
    /// of the gap's share that keeps the speed, found by bisection. Where
    /// the limit cannot cover the distance in the window, the least speed
    /// that can (within 2 %) is the limit instead, and the plain path stays
    /// where it is slower still.
    ///
    /// An orientation group of `turn` whose (normalised) quaternion then
    /// still turns faster than its limit has its four components' limits
    /// lowered together, in proportion, until it turns no faster (or until
    /// the window is too short to turn as far that slowly): the group's
    /// components are limited one by one above, and their combined turn
    /// can be faster than any of theirs alone.
    pub(crate) fn new<S: Schedule + ?Sized>(
        a: &Grid,
        b: &Grid,
        window: [f64; 2],
        schedule: &S,
        limit: &[f64],
        turn: Option<TurnLimit<'_>>,
    ) -> Follow {
        let [t0, t1] = window;
        let d = a.d;
        let k = SUB_STEPS;
        let h = (t1 - t0) / k as f64;
        let m: Vec<f64> = (0..=k)
            .map(|i| schedule.mix_clamped(i as f64 / k as f64))
            .collect();
        let (ya, yb) = (a.sub_steps(window), b.sub_steps(window));
        let gap: Vec<f64> = yb.iter().zip(&ya).map(|(b, a)| b - a).collect();
        let mut g = vec![0.0; (k + 1) * d];
        for i in 1..=k {
            let dm = m[i] - m[i - 1];
            for j in 0..d {
                let mean_gap = 0.5 * (gap[(i - 1) * d + j] + gap[i * d + j]);
                g[i * d + j] = g[(i - 1) * d + j] + mean_gap * dm;
            }
        }
        let g_end = g[k * d..].to_vec();
        let mut path: Vec<f64> = (0..(k + 1) * d)
            .map(|x| {
                let (i, j) = (x / d, x % d);
                (1.0 - m[i]) * ya[x] + m[i] * yb[x] - g[x] + m[i] * g_end[j]
            })
            .collect();
        let speed_of = |path: &[f64], j: usize| {
            (1..=k)
                .map(|i| (path[i * d + j] - path[(i - 1) * d + j]).abs() / h)
                .fold(0.0, f64::max)
        };
        let mut speed: Vec<f64> = (0..d).map(|j| speed_of(&path, j)).collect();
        let jumps = m.windows(2).any(|w| (w[1] - w[0]).abs() > 0.25);
        let mut held = false;
        if !jumps {
            // The schedule's rate, mean 1 over the window (uniform where
            // the mix never rises).
            let rise: Vec<f64> = m.windows(2).map(|w| (w[1] - w[0]).max(0.0)).collect();
            let total: f64 = rise.iter().sum();
            let phi: Vec<f64> = if total > 0.0 {
                rise.iter().map(|r| r / total * k as f64).collect()
            } else {
                vec![1.0; k]
            };
            // Dimension `j` of the path held to `l`, if the window lets it;
            // its new speed.
            let hold = |path: &mut [f64], j: usize, l: f64, speed_j: f64| -> Option<f64> {
                let v: Vec<f64> = (0..k)
                    .map(|i| {
                        let mm = 0.5 * (m[i] + m[i + 1]);
                        let va = ya[(i + 1) * d + j] - ya[i * d + j];
                        let vb = yb[(i + 1) * d + j] - yb[i * d + j];
                        ((1.0 - mm) * va + mm * vb) / h
                    })
                    .collect();
                let distance = gap[k * d + j] + ya[k * d + j] - ya[j];
                // Where the limit cannot cover the distance in the window,
                // the least speed that can, if slower than the plain path.
                // At least the mean speed the distance needs (the limit 0
                // of a dimension that neither trajectory moves in, say).
                let mut l = l.max(distance.abs() / (t1 - t0) * (1.0 + 1e-6));
                let column = loop {
                    match hold_to_limit(&v, &phi, l, h, distance) {
                        Some(c) => break Some(c),
                        None if l < speed_j => l *= 1.02,
                        None => break None,
                    }
                }?;
                for (i, y) in column.iter().enumerate() {
                    path[i * d + j] = ya[j] + y;
                }
                Some(speed_of(path, j))
            };
            for j in 0..d {
                if speed[j] <= limit[j] * (1.0 + 1e-9) {
                    continue;
                }
                if let Some(s) = hold(&mut path, j, limit[j], speed[j]) {
                    speed[j] = s;
                    held = true;
                }
            }
            if let Some(TurnLimit {
                metric,
                limit: turn,
            }) = turn
            {
                for (g, (group, &w_max)) in metric.groups().iter().zip(turn).enumerate() {
                    let mut lims = group.map(|j| limit[j]);
                    for _ in 0..MAX_TURN_ROUNDS {
                        let w = path_turn_speed(&path, d, h, metric, g);
                        if w <= w_max * (1.0 + 1e-6) {
                            break;
                        }
                        let f = w_max / w;
                        let mut changed = false;
                        for (l, &j) in lims.iter_mut().zip(group) {
                            *l = l.min(speed[j] * f);
                            if let Some(s) = hold(&mut path, j, *l, speed[j]) {
                                changed |= s < speed[j];
                                speed[j] = s;
                                held = true;
                            }
                        }
                        if !changed {
                            break;
                        }
                    }
                }
            }
        }
        Follow {
            t0,
            t1,
            m,
            gap,
            g,
            held: held.then_some(path),
            speed,
            d,
        }
    }

    /// The path's values at query time `t` in the window, where the mix is
    /// `mix`, with `a` and `b` the two trajectories.
    pub(crate) fn at(&self, a: &Grid, b: &Grid, t: f64, mix: f64, out: &mut [f64]) {
        let d = self.d;
        if let Some(path) = &self.held {
            interpolate(path, d, [self.t0, self.t1], t, out);
            return;
        }
        let x = ((t - self.t0) / (self.t1 - self.t0)).clamp(0.0, 1.0) * SUB_STEPS as f64;
        let l = (x.floor() as usize).min(SUB_STEPS - 1);
        let g_end = &self.g[SUB_STEPS * d..];
        for (j, o) in out.iter_mut().enumerate() {
            let (ya, yb) = (a.value(t, j), b.value(t, j));
            // The trapezoid from the last sub-step point to t, with the
            // exact mix at t (a step schedule jumps inside one sub-step).
            let g_t = self.g[l * d + j] + 0.5 * (self.gap[l * d + j] + yb - ya) * (mix - self.m[l]);
            *o = (1.0 - mix) * ya + mix * yb - g_t + mix * g_end[j];
        }
    }

    /// The path's fastest change per unit phase over the window, per
    /// dimension, measured on the sub-steps.
    pub(crate) fn speed(&self) -> &[f64] {
        &self.speed
    }
}

/// One dimension's path held to `limit`: velocities
/// `clamp(v_i + lambda phi_i, -limit, limit)` over steps of `h`, `lambda`
/// such that they cover `distance`; the positions from 0, one more than
/// `v`. `None` where the limit cannot cover the distance.
fn hold_to_limit(v: &[f64], phi: &[f64], limit: f64, h: f64, distance: f64) -> Option<Vec<f64>> {
    let covered = |lambda: f64| -> f64 {
        v.iter()
            .zip(phi)
            .map(|(v, p)| (v + lambda * p).clamp(-limit, limit) * h)
            .sum()
    };
    let (reach_lo, reach_hi) = v.iter().zip(phi).fold((0.0, 0.0), |(lo, hi), (&v, &p)| {
        let c = v.clamp(-limit, limit);
        if p > 0.0 {
            (lo - limit * h, hi + limit * h)
        } else {
            (lo + c * h, hi + c * h)
        }
    });
    let margin = 1e-9 * (limit * h * v.len() as f64).max(1e-300);
    if !(distance > reach_lo + margin && distance < reach_hi - margin) {
        return None;
    }
    // Bracket, then bisect: `covered` does not decrease with lambda.
    let scale = v.iter().fold(limit, |s, v| s.max(v.abs())) + limit;
    let (mut lo, mut hi) = (-scale, scale);
    while covered(lo) > distance {
        lo *= 2.0;
    }
    while covered(hi) < distance {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if covered(mid) < distance {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-15 * scale {
            break;
        }
    }
    let lambda = 0.5 * (lo + hi);
    let mut y = Vec::with_capacity(v.len() + 1);
    y.push(0.0);
    for (v, p) in v.iter().zip(phi) {
        let last = y[y.len() - 1];
        y.push(last + (v + lambda * p).clamp(-limit, limit) * h);
    }
    // Spread what bisection left (rounding) so the path ends exactly.
    let left = distance - y[v.len()];
    let n = v.len() as f64;
    for (i, yi) in y.iter_mut().enumerate() {
        *yi += left * i as f64 / n;
    }
    Some(y)
}

/// How much faster than the limit a [`Hold`] lets the skill's own
/// prediction move before it clamps: the limit is measured over
/// [`SPEED_SPAN`] of the phase, which rounds a curved skill's peak speed
/// down a little (1 % for the `three-skills` sine), and a prediction that is
/// the skill's own should not be bent for that.
const HOLD_SLACK: f64 = 1.05;

/// The path before the first condition or after the last: that condition's
/// trajectory with each dimension's velocity clamped to the limit (with
/// [`HOLD_SLACK`]),
/// integrated from the condition, so the blend there is the skill's
/// prediction except where the prediction moves faster than the skills
/// (a trained model's local overshoot).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Hold {
    t0: f64,
    t1: f64,
    /// The path at the sub-step points, `(SUB_STEPS + 1) x d`.
    values: Vec<f64>,
    d: usize,
}

impl Hold {
    /// The held path of `a` over `span`, anchored at the condition's
    /// `values` at the span's end (`anchor_at_end`, before the first
    /// condition) or start (after the last); `None` where `a` never moves
    /// faster than `limit` there, or the span is empty.
    pub(crate) fn new(
        a: &Grid,
        span: [f64; 2],
        anchor_at_end: bool,
        values: &[f64],
        limit: &[f64],
    ) -> Option<Hold> {
        let [t0, t1] = span;
        if t1 <= t0 {
            return None;
        }
        let (d, k) = (a.d, SUB_STEPS);
        let h = (t1 - t0) / k as f64;
        let ya = a.sub_steps(span);
        let v = |i: usize, j: usize| (ya[(i + 1) * d + j] - ya[i * d + j]) / h;
        let limit: Vec<f64> = limit.iter().map(|l| l * HOLD_SLACK).collect();
        let too_fast = (0..k).any(|i| (0..d).any(|j| v(i, j).abs() > limit[j]));
        if !too_fast {
            return None;
        }
        let mut out = vec![0.0; (k + 1) * d];
        if anchor_at_end {
            out[k * d..].copy_from_slice(values);
            for i in (0..k).rev() {
                for j in 0..d {
                    out[i * d + j] = out[(i + 1) * d + j] - h * v(i, j).clamp(-limit[j], limit[j]);
                }
            }
        } else {
            out[..d].copy_from_slice(values);
            for i in 0..k {
                for j in 0..d {
                    out[(i + 1) * d + j] = out[i * d + j] + h * v(i, j).clamp(-limit[j], limit[j]);
                }
            }
        }
        Some(Hold {
            t0,
            t1,
            values: out,
            d,
        })
    }

    /// The path's values at phase `t` (clamped to the span).
    pub(crate) fn at(&self, t: f64, out: &mut [f64]) {
        interpolate(&self.values, self.d, [self.t0, self.t1], t, out);
    }
}

/// Linear interpolation at phase `t` (clamped to `window`) of `values`,
/// a row of `d` values at each of the [`SUB_STEPS`] + 1 sub-step points of
/// `window`.
fn interpolate(values: &[f64], d: usize, window: [f64; 2], t: f64, out: &mut [f64]) {
    let x = ((t - window[0]) / (window[1] - window[0])).clamp(0.0, 1.0) * SUB_STEPS as f64;
    let l = (x.floor() as usize).min(SUB_STEPS - 1);
    let f = x - l as f64;
    for (j, o) in out.iter_mut().enumerate() {
        *o = values[l * d + j] * (1.0 - f) + values[(l + 1) * d + j] * f;
    }
}

/// The fastest change per unit phase of the thesis path's values over a
/// window: they move from `start` to `end` with the mix.
pub(crate) fn lerp_speed<S: Schedule + ?Sized>(
    start: &[f64],
    end: &[f64],
    window: [f64; 2],
    schedule: &S,
) -> Vec<f64> {
    let h = (window[1] - window[0]) / SUB_STEPS as f64;
    let mut fastest_mix = 0.0f64;
    let mut prev = schedule.mix_clamped(0.0);
    for i in 1..=SUB_STEPS {
        let m = schedule.mix_clamped(i as f64 / SUB_STEPS as f64);
        fastest_mix = fastest_mix.max((m - prev).abs() / h);
        prev = m;
    }
    start
        .iter()
        .zip(end)
        .map(|(s, e)| (e - s).abs() * fastest_mix)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::schedule::{Linear, MinimumJerk};

    fn line(slope: f64, at_zero: f64, n: usize) -> Grid {
        let rows = (0..n)
            .map(|i| at_zero + slope * i as f64 / (n - 1) as f64)
            .collect();
        Grid { rows, n, d: 1 }
    }

    #[test]
    fn crossing_lines_turn_at_the_skills_speed() {
        // Up and down lines crossing at t = 0.6, a window centred there.
        let (a, b) = (line(0.5, -0.05, 200), line(-0.5, 0.55, 200));
        for schedule in [&Linear as &dyn Schedule, &MinimumJerk] {
            let f = Follow::new(&a, &b, [0.3, 0.9], schedule, &[0.5], None);
            assert!(f.held.is_none());
            let s = f.speed();
            assert!(s[0] <= 0.5 + 1e-9, "{s:?}");
            let mut y = [0.0];
            f.at(&a, &b, 0.3, 0.0, &mut y);
            assert!((y[0] - 0.1).abs() < 1e-12);
            f.at(&a, &b, 0.9, 1.0, &mut y);
            assert!((y[0] - 0.1).abs() < 1e-12);
        }
    }

    #[test]
    fn parallel_lines_are_the_plain_mix() {
        let (a, b) = (line(0.3, 0.0, 100), line(0.3, 1.0, 100));
        let f = Follow::new(&a, &b, [0.2, 0.8], &Linear, &[10.0], None);
        let mut y = [0.0];
        for t in [0.2, 0.35, 0.5, 0.8] {
            let m = Linear.mix_clamped((t - 0.1) / 0.8);
            f.at(&a, &b, t, m, &mut y);
            assert!((y[0] - (0.3 * t + m)).abs() < 1e-9, "{t}: {}", y[0]);
        }
        // Crossing the gap of 1 in 0.6 adds 1 / 0.6 to the skills' 0.3.
        let s = f.speed()[0];
        assert!((s - (0.3 + 1.0 / 0.6)).abs() < 1e-6, "{s}");
    }

    #[test]
    fn a_hold_clamps_only_where_the_trajectory_is_too_fast() {
        let a = line(0.5, 0.0, 200);
        assert!(Hold::new(&a, [0.0, 0.4], true, &[0.2], &[0.5]).is_none());
        // Within the slack it is the skill's own prediction.
        assert!(Hold::new(&a, [0.0, 0.4], true, &[0.2], &[0.49]).is_none());
        assert!(Hold::new(&a, [0.0, 0.4], true, &[0.2], &[0.45]).is_some());
        // Held to 0.25 before a condition at 0.4 (value 0.2): a line of
        // slope 0.25 ending there; after it, one starting there.
        let l = [0.25 / HOLD_SLACK];
        let before = Hold::new(&a, [0.0, 0.4], true, &[0.2], &l).unwrap();
        let after = Hold::new(&a, [0.4, 1.0], false, &[0.2], &l).unwrap();
        let mut y = [0.0];
        before.at(0.0, &mut y);
        assert!((y[0] - 0.1).abs() < 1e-9, "{y:?}");
        before.at(0.4, &mut y);
        assert!((y[0] - 0.2).abs() < 1e-12, "{y:?}");
        after.at(1.0, &mut y);
        assert!((y[0] - 0.35).abs() < 1e-9, "{y:?}");
        assert!(Hold::new(&a, [0.4, 0.4], false, &[0.2], &[0.25]).is_none());
    }

    #[test]
    fn a_path_too_fast_is_held_to_the_limit_and_still_ends_on_b() {
        // Crossing lines over a window not centred on the crossing: the
        // plain path picks up 0.1 / 0.6 of speed; held to 0.5 it ends on b.
        let (a, b) = (line(0.5, -0.05, 200), line(-0.5, 0.55, 200));
        for schedule in [&Linear as &dyn Schedule, &MinimumJerk] {
            let plain = Follow::new(&a, &b, [0.2, 0.8], schedule, &[10.0], None);
            assert!(plain.speed()[0] > 0.55, "{:?}", plain.speed());
            let f = Follow::new(&a, &b, [0.2, 0.8], schedule, &[0.5], None);
            assert!(f.speed()[0] <= 0.5 + 1e-9, "{:?}", f.speed());
            let mut y = [0.0];
            f.at(&a, &b, 0.2, 0.0, &mut y);
            assert!((y[0] - 0.05).abs() < 1e-12, "{y:?}");
            f.at(&a, &b, 0.8, 1.0, &mut y);
            assert!((y[0] - 0.15).abs() < 1e-12, "{y:?}");
        }
        // A distance the limit cannot cover: the least speed that can; a
        // limit of 0 (neither trajectory moves) too.
        let (a, b) = (line(0.0, 0.0, 100), line(0.0, 1.0, 100));
        for limit in [0.5, 0.0] {
            let f = Follow::new(&a, &b, [0.2, 0.8], &Linear, &[limit], None);
            assert!((f.speed()[0] - 1.0 / 0.6).abs() < 0.04, "{:?}", f.speed());
        }
    }

    /// `rot_y(offset) * rot_x(1 - cos(pi t))` on `n` phases, as a
    /// quaternion x, y, z, w: a turn about x, fastest (pi rad per unit
    /// phase) at t = 0.5, turned by `offset` about y.
    fn turning(offset: f64, n: usize) -> Grid {
        let mut rows = Vec::with_capacity(4 * n);
        let (sy, cy) = ((offset / 2.0).sin(), (offset / 2.0).cos());
        for i in 0..n {
            let a = 1.0 - (std::f64::consts::PI * i as f64 / (n - 1) as f64).cos();
            let (sx, cx) = ((a / 2.0).sin(), (a / 2.0).cos());
            // [0, sy, 0, cy] * [sx, 0, 0, cx]
            rows.extend([cy * sx, sy * cx, -sy * sx, cy * cx]);
        }
        Grid { rows, n, d: 4 }
    }

    #[test]
    fn a_pose_blend_turns_no_faster_than_its_turn_limit() {
        // Two skills turning about x, fastest in the middle, one of them
        // turned by 0.8 rad about y: each component of the plain path is
        // within the skills' own speeds, but closing the gap evenly adds
        // to the skills' fastest turn. Closing it where they turn slowly
        // keeps the path within the skills' turn.
        let metric = PoseDistance::new(4, vec![[0, 1, 2, 3]], 1.0).unwrap();
        let (a, b) = (turning(0.0, 400), turning(0.8, 400));
        let limit: Vec<f64> = a
            .speed()
            .iter()
            .zip(b.speed())
            .map(|(x, y)| x.max(y))
            .collect();
        let w_skills = a.turn_speed(&metric, 0).max(b.turn_speed(&metric, 0));
        assert!((w_skills - std::f64::consts::PI).abs() < 0.01, "{w_skills}");
        let h = 0.8 / SUB_STEPS as f64;
        let turn = |f: &Follow| {
            let mut path = Vec::new();
            let mut y = [0.0; 4];
            for i in 0..=SUB_STEPS {
                let t = 0.1 + 0.8 * i as f64 / SUB_STEPS as f64;
                f.at(&a, &b, t, Linear.mix_clamped((t - 0.1) / 0.8), &mut y);
                path.extend(y);
            }
            path_turn_speed(&path, 4, h, &metric, 0)
        };
        let plain = Follow::new(&a, &b, [0.1, 0.9], &Linear, &limit, None);
        let w_max = w_skills;
        assert!(turn(&plain) > 1.03 * w_max, "{}", turn(&plain));
        let limits = [w_max];
        let held = Follow::new(
            &a,
            &b,
            [0.1, 0.9],
            &Linear,
            &limit,
            Some(TurnLimit {
                metric: &metric,
                limit: &limits,
            }),
        );
        assert!(turn(&held) <= w_max * (1.0 + 1e-3), "{}", turn(&held));
        // It still starts on a and ends on b.
        let mut y = [0.0; 4];
        held.at(&a, &b, 0.1, 0.0, &mut y);
        let mut want = [0.0; 4];
        a.sample(0.1, &mut want);
        assert!(
            y.iter().zip(want).all(|(y, w)| (y - w).abs() < 1e-9),
            "{y:?} {want:?}"
        );
        held.at(&a, &b, 0.9, 1.0, &mut y);
        b.sample(0.9, &mut want);
        assert!(
            y.iter().zip(want).all(|(y, w)| (y - w).abs() < 1e-9),
            "{y:?} {want:?}"
        );
    }
}
