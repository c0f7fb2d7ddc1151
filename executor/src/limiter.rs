//! The rate limiter between the model's targets and the setpoints sent.

use robots::JointLimit;

/// Relative margin kept below the velocity and acceleration limits, so that
/// the safety check (which allows 1e-9 above them) never refuses a limited
/// setpoint for rounding.
const MARGIN: f64 = 1e-9;

/// Brings each joint's setpoint to its target within the velocity and
/// acceleration limits, judged as the safety check judges them (finite
/// differences of consecutive setpoints at their times), as libfranka's
/// `limitRate` limits commands from the last commanded values.
///
/// A target reachable within the limits is taken as it is (the normal case:
/// a smooth prediction). Otherwise the joint moves towards the target's own
/// motion at the largest acceleration, and no faster than it can still stop
/// at the target (`sqrt(2 a e)` for a gap `e`, relative to the target's
/// velocity), so that a target that stops short (a held arm) or jumps is
/// approached without running past it far.
#[derive(Clone, Debug)]
pub(crate) struct Limiter {
    limits: Vec<JointLimit>,
    /// The last setpoint's time and positions.
    time: f64,
    cmd: Vec<f64>,
    /// The velocity of the last interval, and its length (the span of the
    /// next acceleration is half the two intervals).
    vel: Vec<f64>,
    last_dt: Option<f64>,
    /// The last target and its time.
    target_time: f64,
    target: Vec<f64>,
}

impl Limiter {
    pub(crate) fn new(limits: Vec<JointLimit>) -> Limiter {
        let n = limits.len();
        Limiter {
            limits,
            time: 0.0,
            cmd: vec![0.0; n],
            vel: vec![0.0; n],
            last_dt: None,
            target_time: 0.0,
            target: vec![0.0; n],
        }
    }

    /// Starts at rest at `positions` at `time`.
    pub(crate) fn start(&mut self, time: f64, positions: &[f64]) {
        self.time = time;
        self.target_time = time;
        self.cmd.copy_from_slice(positions);
        self.target.copy_from_slice(positions);
        self.vel.iter_mut().for_each(|v| *v = 0.0);
        self.last_dt = None;
    }

    /// The setpoint for `time` towards `target`, into `out`; its velocity
    /// into `vel`. Returns whether every joint took its target as it is.
    pub(crate) fn next(
        &mut self,
        time: f64,
        target: &[f64],
        out: &mut [f64],
        vel: &mut [f64],
    ) -> bool {
        let dt = time - self.time;
        // The safety check's acceleration span: half the two intervals
        // (from rest, the first is as long as this one).
        let span = 0.5 * (dt + self.last_dt.unwrap_or(dt));
        let target_dt = time - self.target_time;
        let mut exact = true;
        for j in 0..self.limits.len() {
            let l = self.limits[j];
            let (vmax, dv) = (
                l.velocity * (1.0 - MARGIN),
                l.acceleration * span * (1.0 - MARGIN),
            );
            let (c, v0, x) = (self.cmd[j], self.vel[j], target[j]);
            let want = (x - c) / dt;
            let w = if (want - v0).abs() <= dv && want.abs() <= vmax {
                want
            } else {
                exact = false;
                // The target's own velocity, and the gap left if the
                // setpoint moved with it.
                let u = if target_dt > 0.0 {
                    (x - self.target[j]) / target_dt
                } else {
                    0.0
                };
                let gap = x - (c + u * dt);
                let close = (gap.abs() / dt).min((2.0 * l.acceleration * gap.abs()).sqrt());
                (u + close.copysign(gap))
                    .clamp(v0 - dv, v0 + dv)
                    .clamp(-vmax, vmax)
            };
            out[j] = if w == want { x } else { c + w * dt };
            // The velocity as the safety check computes it.
            vel[j] = (out[j] - c) / dt;
        }
        self.last_dt = Some(dt);
        self.time = time;
        self.cmd.copy_from_slice(out);
        self.vel.copy_from_slice(vel);
        self.target_time = time;
        self.target.copy_from_slice(target);
        exact
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A limiter of one joint (1 rad/s, 4 rad/s^2) started at rest at 0.
    fn at_rest() -> Limiter {
        let mut l = Limiter::new(vec![JointLimit {
            min: -10.0,
            max: 10.0,
            velocity: 1.0,
            acceleration: 4.0,
        }]);
        l.start(0.0, &[0.0]);
        l
    }

    #[test]
    fn a_feasible_target_is_taken_and_a_jump_is_approached_within_limits() {
        let dt = 0.01;
        let mut l = at_rest();
        let (mut out, mut vel) = ([0.0], [0.0]);
        // 0.03 rad/s^2 ... feasible: taken exactly.
        assert!(l.next(dt, &[1e-5], &mut out, &mut vel));
        assert_eq!(out[0], 1e-5);
        // A jump to 0.5: approached, never faster than the limits, and it
        // settles on the target without running far past it.
        let (mut prev_v, mut peak, mut over) = (vel[0], 0.0f64, 0.0f64);
        for k in 2..400 {
            let exact = l.next(k as f64 * dt, &[0.5], &mut out, &mut vel);
            assert!(vel[0].abs() <= 1.0 && (vel[0] - prev_v).abs() <= 4.0 * dt * (1.0 + 1e-12));
            peak = peak.max(vel[0].abs());
            over = over.max(out[0] - 0.5);
            prev_v = vel[0];
            if k > 150 {
                assert!(exact && out[0] == 0.5, "{k}: {}", out[0]);
            }
        }
        assert!(peak > 0.99, "{peak}");
        assert!(over < 0.01, "{over}");
    }

    #[test]
    fn a_target_that_stops_short_is_braked_for() {
        // Moving at 0.8 rad/s along a target that stops dead: the setpoint
        // brakes at the acceleration limit and comes back to the target.
        let dt = 0.008;
        let mut l = at_rest();
        let (mut out, mut vel) = ([0.0], [0.0]);
        let mut x: f64 = 0.0;
        let mut t = 0.0;
        let mut v: f64 = 0.0;
        for _ in 0..100 {
            t += dt;
            v = (v + 3.0 * dt).min(0.8);
            x += v * dt;
            assert!(l.next(t, &[x], &mut out, &mut vel));
        }
        let stop = x;
        let mut over: f64 = 0.0;
        for _ in 0..200 {
            t += dt;
            l.next(t, &[stop], &mut out, &mut vel);
            over = over.max(out[0] - stop);
        }
        // 0.8^2 / (2 * 4) = 0.08 rad to stop from 0.8 rad/s.
        assert!(over > 0.05 && over < 0.1, "{over}");
        assert!((out[0] - stop).abs() < 1e-9, "{}", out[0] - stop);
    }
}
