//! Unit quaternions for orientations: scalar last, `[x, y, z, w]`, as in
//! ROS `geometry_msgs/Quaternion`.
//!
//! A [`Quat`] is always of unit norm (its constructors normalise or refuse).
//! `q` and `-q` are one rotation: [`Quat::angle`] (the geodesic angle, in
//! radians, in `[0, pi]`) is exactly 0 between them, and sequences are
//! made sign-continuous ([`make_continuous`]) and put in one hemisphere
//! ([`align_hemisphere`]) before anything averages or learns their numbers.
//! [`Quat::log`] and [`Quat::exp`] map between a rotation and its rotation
//! vector (axis times angle, radians), stable near 0 and near pi;
//! [`markley_mean`] is the rotation average of Markley et al. (2007), the
//! eigenvector of the largest eigenvalue of `sum w_i q_i q_i^T`, which does
//! not depend on the signs of the samples; [`Quat::slerp`] interpolates on
//! the shorter arc.

use std::fmt;

/// A norm further than this from 1 is refused by [`Quat::new`]: such four
/// numbers are not a rotation with rounding noise but something else (a
/// wrong column, a scaled or truncated quaternion).
pub const QUAT_NORM_TOLERANCE: f64 = 0.1;

/// Why four numbers are not accepted as a unit quaternion.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RotationError {
    /// A component is NaN or infinite.
    #[error("quaternion component {index} is not finite")]
    NonFinite {
        /// The component's index in `[x, y, z, w]`.
        index: usize,
    },
    /// The norm is 0 or further than [`QUAT_NORM_TOLERANCE`] from 1.
    #[error("quaternion norm {norm} is not 1 (accepted: within {QUAT_NORM_TOLERANCE} of 1)")]
    Norm {
        /// The norm found.
        norm: f64,
    },
    /// An average of no quaternions, or with weights that do not fit.
    #[error("cannot average: {0}")]
    Mean(&'static str),
}

/// A unit quaternion `[x, y, z, w]` (scalar last): one orientation, with
/// `q` and `-q` the same rotation.
#[derive(Clone, Copy, PartialEq)]
pub struct Quat([f64; 4]);

impl fmt::Debug for Quat {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let [x, y, z, w] = self.0;
        write!(f, "Quat[x={x}, y={y}, z={z}, w={w}]")
    }
}

impl Default for Quat {
    fn default() -> Self {
        Quat::IDENTITY
    }
}

impl std::ops::Neg for Quat {
    type Output = Quat;
    fn neg(self) -> Quat {
        let [x, y, z, w] = self.0;
        Quat([-x, -y, -z, -w])
    }
}

impl std::ops::Mul for Quat {
    type Output = Quat;
    /// The Hamilton product: `a * b` rotates by `b`, then by `a`.
    fn mul(self, b: Quat) -> Quat {
        Quat::unit(hamilton(self.0, b.0))
    }
}

fn hamilton(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    let [ax, ay, az, aw] = a;
    let [bx, by, bz, bw] = b;
    [
        aw * bx + ax * bw + (ay * bz - az * by),
        aw * by + ay * bw + (az * bx - ax * bz),
        aw * bz + az * bw + (ax * by - ay * bx),
        aw * bw - (ax * bx + ay * by + az * bz),
    ]
}

fn norm4(q: [f64; 4]) -> f64 {
    let [x, y, z, w] = q;
    (x * x + y * y + z * z + w * w).sqrt()
}

impl Quat {
    /// The identity rotation `[0, 0, 0, 1]`.
    pub const IDENTITY: Quat = Quat([0.0, 0.0, 0.0, 1.0]);

    /// Four numbers `[x, y, z, w]` as a unit quaternion, normalised; a
    /// non-finite component, a norm of 0 or one further than
    /// [`QUAT_NORM_TOLERANCE`] from 1 is refused.
    pub fn new(xyzw: [f64; 4]) -> Result<Quat, RotationError> {
        if let Some(index) = xyzw.iter().position(|v| !v.is_finite()) {
            return Err(RotationError::NonFinite { index });
        }
        let norm = norm4(xyzw);
        if norm == 0.0 || (norm - 1.0).abs() > QUAT_NORM_TOLERANCE {
            return Err(RotationError::Norm { norm });
        }
        Ok(Quat::unit(xyzw))
    }

    /// Four finite numbers of any non-zero norm, normalised (for values
    /// that are a rotation up to scale by construction, such as an
    /// eigenvector).
    fn unit(xyzw: [f64; 4]) -> Quat {
        let n = norm4(xyzw);
        let [x, y, z, w] = xyzw;
        let q = [x / n, y / n, z / n, w / n];
        // One more pass takes the norm to 1 within an ulp or two.
        let n = norm4(q);
        Quat([q[0] / n, q[1] / n, q[2] / n, q[3] / n])
    }

    /// The rotation of `angle` radians about `axis` (any non-zero length).
    pub fn from_axis_angle(axis: [f64; 3], angle: f64) -> Result<Quat, RotationError> {
        let n = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
        if n == 0.0 || !n.is_finite() || !angle.is_finite() {
            return Err(RotationError::Norm { norm: n });
        }
        Ok(Quat::exp([
            axis[0] / n * angle,
            axis[1] / n * angle,
            axis[2] / n * angle,
        ]))
    }

    /// The components `[x, y, z, w]`.
    pub fn xyzw(self) -> [f64; 4] {
        self.0
    }

    /// The scalar part `w`.
    pub fn w(self) -> f64 {
        self.0[3]
    }

    /// The inverse rotation (the conjugate of a unit quaternion).
    pub fn conjugate(self) -> Quat {
        let [x, y, z, w] = self.0;
        Quat([-x, -y, -z, w])
    }

    /// The four-dimensional dot product: its sign says whether `self` and
    /// `other` lie in one hemisphere, `|dot| = cos(angle / 2)`.
    pub fn dot(self, other: Quat) -> f64 {
        let (a, b) = (self.0, other.0);
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
    }

    /// `self` or `-self`, whichever lies in the hemisphere of `reference`
    /// (dot product >= 0); the flag says whether the sign was flipped.
    pub fn aligned_to(self, reference: Quat) -> (Quat, bool) {
        if self.dot(reference) < 0.0 {
            (-self, true)
        } else {
            (self, false)
        }
    }

    /// The geodesic angle between two orientations in radians, in
    /// `[0, pi]`: the angle of the rotation that takes one to the other.
    /// Exactly 0 for `q` and `q` or `-q`, exactly symmetric, computed with
    /// `atan2` so that it is accurate near 0 and near pi.
    pub fn angle(self, other: Quat) -> f64 {
        let (a, b) = (self.0, other.0);
        let [ax, ay, az, aw] = a;
        let [bx, by, bz, bw] = b;
        // The vector part of conj(a) * b, each product paired with the one
        // that cancels it exactly when b = +-a, and negated exactly when a
        // and b swap.
        let vx = (aw * bx - bw * ax) - (ay * bz - az * by);
        let vy = (aw * by - bw * ay) - (az * bx - ax * bz);
        let vz = (aw * bz - bw * az) - (ax * by - ay * bx);
        let s = (vx * vx + vy * vy + vz * vz).sqrt();
        let c = self.dot(other).abs();
        2.0 * s.atan2(c)
    }

    /// The rotation vector (axis times angle, radians, angle in
    /// `[0, pi]`): the logarithm map at the identity. `q` and `-q` give
    /// the same vector (up to the sign ambiguity of a half turn).
    pub fn log(self) -> [f64; 3] {
        let [mut x, mut y, mut z, mut w] = self.0;
        if w < 0.0 {
            (x, y, z, w) = (-x, -y, -z, -w);
        }
        let s = (x * x + y * y + z * z).sqrt();
        // angle / s, with angle = 2 atan2(s, w); for tiny s the series of
        // atan(u)/u with u = s / w avoids 0 / 0.
        let factor = if s < 1e-8 {
            let u2 = (s / w) * (s / w);
            2.0 / w * (1.0 - u2 / 3.0)
        } else {
            2.0 * s.atan2(w) / s
        };
        [x * factor, y * factor, z * factor]
    }

    /// The rotation of a rotation vector (axis times angle, radians; any
    /// length): the exponential map at the identity, of unit norm within
    /// an ulp or two, stable near 0.
    pub fn exp(v: [f64; 3]) -> Quat {
        let theta = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let half = 0.5 * theta;
        // sin(theta / 2) / theta, by its series near 0.
        let k = if theta < 1e-6 {
            0.5 * (1.0 - theta * theta / 24.0)
        } else {
            half.sin() / theta
        };
        Quat::unit([v[0] * k, v[1] * k, v[2] * k, half.cos()])
    }

    /// The rotation vector of `self` in the tangent space at `base`:
    /// `log(conj(base) * self)`, the rotation that takes `base` to `self`
    /// in `base`'s frame.
    pub fn log_at(self, base: Quat) -> [f64; 3] {
        (base.conjugate() * self).log()
    }

    /// The inverse of [`log_at`](Quat::log_at): `base * exp(v)`.
    pub fn exp_at(base: Quat, v: [f64; 3]) -> Quat {
        base * Quat::exp(v)
    }

    /// Spherical linear interpolation on the shorter arc: `self` at
    /// `t = 0`, `other` (or `-other`) at `t = 1`, at constant angular
    /// speed; any real `t` extrapolates along the same great circle.
    pub fn slerp(self, other: Quat, t: f64) -> Quat {
        let v = other.log_at(self);
        Quat::exp_at(self, [v[0] * t, v[1] * t, v[2] * t])
    }

    /// `self` or `-self`, whichever has `w > 0` (for `w = 0`: the first
    /// non-zero of `z`, `y`, `x` positive): one fixed representative of
    /// the rotation.
    pub fn canonical(self) -> Quat {
        let first = self.0.iter().rev().copied().find(|v| *v != 0.0);
        match first {
            Some(v) if v < 0.0 => -self,
            _ => self,
        }
    }

    /// `v` rotated by `self`.
    pub fn rotate(self, v: [f64; 3]) -> [f64; 3] {
        let p = hamilton(
            hamilton(self.0, [v[0], v[1], v[2], 0.0]),
            self.conjugate().0,
        );
        [p[0], p[1], p[2]]
    }
}

/// Makes a sequence sign-continuous: each quaternion whose dot product
/// with the one before it is negative is negated (so that neighbouring
/// samples of a trajectory never jump from `q` to about `-q`). Returns the
/// number of samples flipped.
pub fn make_continuous(qs: &mut [Quat]) -> usize {
    let mut flipped = 0;
    for i in 1..qs.len() {
        let (q, f) = qs[i].aligned_to(qs[i - 1]);
        qs[i] = q;
        flipped += usize::from(f);
    }
    flipped
}

/// Puts every quaternion in the hemisphere of `reference` (dot product
/// >= 0). Idempotent. Returns the number of samples flipped.
pub fn align_hemisphere(qs: &mut [Quat], reference: Quat) -> usize {
    let mut flipped = 0;
    for q in qs.iter_mut() {
        let (a, f) = q.aligned_to(reference);
        *q = a;
        flipped += usize::from(f);
    }
    flipped
}

/// Markley's quaternion average (Markley, Cheng, Crassidis and Oshman,
/// "Averaging quaternions", 2007): the unit eigenvector of the largest
/// eigenvalue of `M = sum_i w_i q_i q_i^T`, the rotation that minimises
/// the weighted sum of squared chordal distances. It does not depend on
/// the signs of the samples. `weights` is `None` (all 1) or one finite
/// non-negative weight per sample with a positive sum. The result is
/// [`canonical`](Quat::canonical).
pub fn markley_mean(qs: &[Quat], weights: Option<&[f64]>) -> Result<Quat, RotationError> {
    if qs.is_empty() {
        return Err(RotationError::Mean("no quaternions"));
    }
    if let Some(w) = weights {
        if w.len() != qs.len() {
            return Err(RotationError::Mean("one weight per quaternion is needed"));
        }
        if w.iter().any(|v| !v.is_finite() || *v < 0.0) || w.iter().sum::<f64>() <= 0.0 {
            return Err(RotationError::Mean(
                "weights must be finite, >= 0 and not all 0",
            ));
        }
    }
    let mut m = [[0.0f64; 4]; 4];
    for (i, q) in qs.iter().enumerate() {
        let wi = weights.map_or(1.0, |w| w[i]);
        for (r, row) in m.iter_mut().enumerate() {
            for (c, cell) in row.iter_mut().enumerate() {
                *cell += wi * q.0[r] * q.0[c];
            }
        }
    }
    let mat = faer::Mat::<f64>::from_fn(4, 4, |r, c| m[r][c]);
    let eig = mat
        .self_adjoint_eigen(faer::Side::Lower)
        .map_err(|_| RotationError::Mean("the eigendecomposition did not converge"))?;
    // Eigenvalues come in non-decreasing order: the last column is the mean.
    let u = eig.U();
    let v = [u[(0, 3)], u[(1, 3)], u[(2, 3)], u[(3, 3)]];
    if v.iter().any(|x| !x.is_finite()) || norm4(v) == 0.0 {
        return Err(RotationError::Mean(
            "the eigendecomposition did not converge",
        ));
    }
    Ok(Quat::unit(v).canonical())
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::f64::consts::PI;

    fn quat() -> impl Strategy<Value = Quat> {
        (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0)
            .prop_filter("not near 0", |(x, y, z, w)| {
                x * x + y * y + z * z + w * w > 1e-3
            })
            .prop_map(|(x, y, z, w)| Quat::unit([x, y, z, w]))
    }

    fn norm(q: Quat) -> f64 {
        norm4(q.0)
    }

    #[test]
    fn new_normalises_and_refuses_far_norms() {
        let q = Quat::new([0.0, 0.0, 0.0, 1.05]).unwrap();
        assert_eq!(q, Quat::IDENTITY);
        assert_eq!(
            Quat::new([0.0, 0.0, 0.0, 0.0]),
            Err(RotationError::Norm { norm: 0.0 })
        );
        assert!(matches!(
            Quat::new([0.3, 0.0, 0.0, 0.0]),
            Err(RotationError::Norm { .. })
        ));
        assert_eq!(
            Quat::new([0.0, f64::NAN, 0.0, 1.0]),
            Err(RotationError::NonFinite { index: 1 })
        );
    }

    #[test]
    fn known_angles() {
        let a = Quat::from_axis_angle([0.0, 0.0, 1.0], 0.3).unwrap();
        let b = Quat::from_axis_angle([0.0, 0.0, 1.0], 1.0).unwrap();
        assert!((a.angle(b) - 0.7).abs() < 1e-15);
        let half = Quat::from_axis_angle([1.0, 0.0, 0.0], PI).unwrap();
        assert!((Quat::IDENTITY.angle(half) - PI).abs() < 1e-15);
        // A tiny angle keeps its digits (acos of the dot product would not).
        let tiny = Quat::from_axis_angle([0.0, 1.0, 0.0], 1e-10).unwrap();
        assert!((Quat::IDENTITY.angle(tiny) - 1e-10).abs() < 1e-24);
        // Rotating x by a quarter turn about z gives y.
        let quarter = Quat::from_axis_angle([0.0, 0.0, 1.0], PI / 2.0).unwrap();
        let y = quarter.rotate([1.0, 0.0, 0.0]);
        assert!((y[0]).abs() < 1e-15 && (y[1] - 1.0).abs() < 1e-15);
    }

    #[test]
    fn log_exp_near_zero_and_pi() {
        for theta in [0.0, 1e-300, 1e-12, 1e-7, 1e-3, 1.0, PI - 1e-9, PI] {
            let v = [theta * 0.6, -theta * 0.8, 0.0];
            let q = Quat::exp(v);
            assert!((norm(q) - 1.0).abs() < 1e-15, "theta {theta}");
            let back = q.log();
            for k in 0..3 {
                assert!((back[k] - v[k]).abs() < 1e-12, "theta {theta}: {back:?}");
            }
            assert!((Quat::IDENTITY.angle(q) - theta).abs() < 1e-12);
        }
    }

    #[test]
    fn continuity_and_hemisphere_count_flips() {
        let a = Quat::from_axis_angle([0.0, 0.0, 1.0], 0.1).unwrap();
        let b = Quat::from_axis_angle([0.0, 0.0, 1.0], 0.2).unwrap();
        let mut seq = [a, -b, -b, a, -a];
        assert_eq!(make_continuous(&mut seq), 3);
        assert!(seq.windows(2).all(|p| p[0].dot(p[1]) > 0.0));
        assert_eq!(seq[4], a);
        let mut seq = [a, -b];
        assert_eq!(align_hemisphere(&mut seq, -Quat::IDENTITY), 1);
        assert_eq!(seq, [-a, -b]);
    }

    #[test]
    fn markley_mean_ignores_signs() {
        let axis = [0.3, -0.5, 0.8];
        let qs: Vec<Quat> = [0.1, 0.2, 0.3, 0.4]
            .iter()
            .map(|t| Quat::from_axis_angle(axis, *t).unwrap())
            .collect();
        let mean = markley_mean(&qs, None).unwrap();
        let mid = Quat::from_axis_angle(axis, 0.25).unwrap();
        assert!(mean.angle(mid) < 1e-12, "{}", mean.angle(mid));
        let flipped: Vec<Quat> = qs
            .iter()
            .enumerate()
            .map(|(i, q)| if i % 2 == 0 { -*q } else { *q })
            .collect();
        let again = markley_mean(&flipped, None).unwrap();
        assert!(again.angle(mean) < 1e-12);
        let weighted = markley_mean(&qs, Some(&[1.0, 0.0, 0.0, 0.0])).unwrap();
        assert!(weighted.angle(qs[0]) < 1e-7);
        assert!(markley_mean(&[], None).is_err());
        assert!(markley_mean(&qs, Some(&[1.0])).is_err());
        assert!(markley_mean(&qs, Some(&[0.0; 4])).is_err());
    }

    #[test]
    fn slerp_ends_and_middle() {
        let a = Quat::from_axis_angle([1.0, 0.0, 0.0], 0.2).unwrap();
        let b = Quat::from_axis_angle([1.0, 0.0, 0.0], 1.2).unwrap();
        assert!(a.slerp(b, 0.0).angle(a) < 1e-15);
        assert!(a.slerp(-b, 1.0).angle(b) < 1e-12);
        let mid = Quat::from_axis_angle([1.0, 0.0, 0.0], 0.7).unwrap();
        assert!(a.slerp(-b, 0.5).angle(mid) < 1e-12);
    }

    proptest! {
        #[test]
        fn angle_is_zero_exactly_for_q_and_minus_q(q in quat()) {
            prop_assert_eq!(q.angle(q), 0.0);
            prop_assert_eq!(q.angle(-q), 0.0);
        }

        #[test]
        fn angle_is_symmetric_and_bounded(a in quat(), b in quat()) {
            prop_assert_eq!(a.angle(b), b.angle(a));
            prop_assert_eq!(a.angle(b), a.angle(-b));
            prop_assert!((0.0..=PI).contains(&a.angle(b)));
        }

        #[test]
        fn angle_obeys_the_triangle_inequality(a in quat(), b in quat(), c in quat()) {
            prop_assert!(a.angle(c) <= a.angle(b) + b.angle(c) + 1e-12);
        }

        #[test]
        fn hemisphere_alignment_is_idempotent(
            qs in proptest::collection::vec(quat(), 1..20),
            r in quat(),
        ) {
            let mut once = qs.clone();
            align_hemisphere(&mut once, r);
            let mut twice = once.clone();
            prop_assert_eq!(align_hemisphere(&mut twice, r), 0);
            prop_assert_eq!(&once, &twice);
            prop_assert!(once.iter().all(|q| q.dot(r) >= 0.0));
            for (q, a) in qs.iter().zip(&once) {
                prop_assert_eq!(q.angle(*a), 0.0);
            }
        }

        #[test]
        fn log_then_exp_is_the_same_rotation(q in quat()) {
            let v = q.log();
            let back = Quat::exp(v);
            prop_assert!((norm(back) - 1.0).abs() < 1e-15);
            prop_assert!(back.angle(q) < 1e-12);
            let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            prop_assert!(n <= PI + 1e-12);
        }

        #[test]
        fn log_at_then_exp_at(q in quat(), base in quat()) {
            let v = q.log_at(base);
            prop_assert!(Quat::exp_at(base, v).angle(q) < 1e-12);
        }

        #[test]
        fn products_and_exp_stay_unit(a in quat(), b in quat(), v in proptest::array::uniform3(-10.0f64..10.0)) {
            prop_assert!((norm(a * b) - 1.0).abs() < 1e-15);
            prop_assert!((norm(Quat::exp(v)) - 1.0).abs() < 1e-15);
        }

        #[test]
        fn slerp_moves_at_constant_speed(a in quat(), b in quat(), t in 0.0f64..1.0) {
            let total = a.angle(b);
            let s = a.slerp(b, t);
            prop_assert!((a.angle(s) - t * total).abs() < 1e-9);
            prop_assert!((s.angle(b) - (1.0 - t) * total).abs() < 1e-9);
        }

        #[test]
        fn markley_mean_is_unit_and_sign_free(
            qs in proptest::collection::vec(quat(), 1..12),
            flips in proptest::collection::vec(any::<bool>(), 12),
        ) {
            let m = markley_mean(&qs, None).unwrap();
            prop_assert!((norm(m) - 1.0).abs() < 1e-15);
            let flipped: Vec<Quat> = qs.iter().zip(&flips).map(|(q, f)| if *f { -*q } else { *q }).collect();
            let m2 = markley_mean(&flipped, None).unwrap();
            // The same rotation unless the largest eigenvalue is (nearly) repeated.
            let cost = |c: Quat| qs.iter().map(|q| q.dot(c).powi(2)).sum::<f64>();
            prop_assert!((cost(m) - cost(m2)).abs() < 1e-9);
        }
    }
}
