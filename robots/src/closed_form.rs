//! Closed-form inverse kinematics of arms with the geometry of the
//! Universal Robots family (UR3, UR5, UR10, their e-Series and UR16e):
//! six revolute joints, the first perpendicular to the second, the second,
//! third and fourth parallel (shoulder, elbow and first wrist joint), the
//! fifth perpendicular to the fourth, and the sixth perpendicular to the
//! fifth and meeting it in one point. In Denavit-Hartenberg terms, the
//! arms whose only parameters are d1, a2, a3, d4, d5 and d6 (the solution
//! below needs only the conditions listed, so offsets between the first
//! and second axes or the fourth and fifth, which UR arms do not have,
//! are solved too); the URDF's
//! own frames may differ (ur_description's `base_link` is turned by pi,
//! the e-Series files place their frames differently), so the geometry is
//! read from the chain itself: each joint's axis line in the base frame at
//! zero, and the tip's pose there (the product-of-exponentials form
//! `T(q) = e^(xi1 q1) ... e^(xi6 q6) M`).
//!
//! The solution is the standard one (Hawkins, "Analytic inverse kinematics
//! for the Universal Robots UR-5/UR-10 arms", 2013), in geometric steps:
//! the point where the last two axes meet fixes q1 (two values, shoulder
//! left or right); the angle between the tool's last axis and the three
//! parallel axes fixes q5 (two values, wrist up or down); q6 turns the
//! parallel axes' direction into place; what remains is a planar two-link
//! arm, q3 from the law of cosines (elbow up or down), q2 and q4 from it.
//! Up to eight solutions; at a singularity (the wrist point on the first
//! axis, the last axis parallel to the shoulder's) the joint left free
//! takes the seed's value.

use std::f64::consts::{PI, TAU};

use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};

use crate::kinematics::Chain;

/// Largest deviation (rad for directions, m for distances) between the
/// URDF's axes and the exact UR geometry for the chain to count as one
/// (URDF files round pi/2 to 11 digits: ~1e-10). A solution of a slightly
/// inexact file is polished by the numerical solver to the tolerance.
const GEOMETRY_TOLERANCE: f64 = 1e-6;

/// Below this the value a joint is solved from is degenerate and the
/// joint is at a singularity. (Not larger: near the wrist singularity the
/// exact q6 is still well computed from the target, while the seed's q6
/// would leave an error along the nearly singular direction that the
/// polishing iteration cannot remove.)
const SINGULAR: f64 = 1e-10;

/// A cosine may leave [-1, 1] by this much through rounding (the pose is
/// on the edge of the workspace) and still count as reachable.
const COS_SLACK: f64 = 1e-9;

/// A joint axis in the base frame with every joint at zero.
#[derive(Clone, Debug, PartialEq)]
struct Axis {
    point: Vector3<f64>,
    dir: Unit<Vector3<f64>>,
}

impl Axis {
    /// `v` turned by `q` about this axis' direction (no translation).
    fn turn(&self, q: f64, v: &Vector3<f64>) -> Vector3<f64> {
        UnitQuaternion::from_axis_angle(&self.dir, q) * v
    }

    /// The motion `e^(xi q)`: a turn by `q` about this axis line.
    fn motion(&self, q: f64) -> Isometry3<f64> {
        let r = UnitQuaternion::from_axis_angle(&self.dir, q);
        Isometry3::from_parts(Translation3::from(self.point - r * self.point), r)
    }

    /// The signed angle about this axis' direction from `from` to `to`,
    /// both taken perpendicular to it; `None` when either's part
    /// perpendicular to the axis is shorter than `min`.
    fn angle(&self, from: &Vector3<f64>, to: &Vector3<f64>, min: f64) -> Option<f64> {
        let w = self.dir.into_inner();
        let a = from - w * w.dot(from);
        let b = to - w * w.dot(to);
        if a.norm() < min || b.norm() < min {
            return None;
        }
        Some(w.dot(&a.cross(&b)).atan2(a.dot(&b)))
    }

    /// Distance between this axis line and `other`'s, and the point of
    /// this line nearest the other.
    fn nearest(&self, other: &Axis) -> (f64, Vector3<f64>) {
        let (u, v) = (self.dir.into_inner(), other.dir.into_inner());
        let r = self.point - other.point;
        let n = u.cross(&v);
        if n.norm() < SINGULAR {
            // Parallel: the distance of `other`'s point from this line.
            let d = r - u * u.dot(&r);
            return (d.norm(), self.point);
        }
        // Solve self.point + s u = other.point + t v in least squares.
        let (b, d, e) = (u.dot(&v), u.dot(&r), v.dot(&r));
        let den = 1.0 - b * b;
        let s = (b * e - d) / den;
        let t = (e - b * d) / den;
        let p = self.point + u * s;
        let q = other.point + v * t;
        ((p - q).norm(), p)
    }
}

/// `a cos x + b sin x = c`: none, one (a double root, or a free `x` at
/// `a = b = 0`, given as `free`) or two solutions in (-pi, pi].
fn trig(a: f64, b: f64, c: f64, free: f64) -> Option<([f64; 2], usize)> {
    let r = a.hypot(b);
    if r < SINGULAR {
        return (c.abs() < GEOMETRY_TOLERANCE).then_some(([free, free], 1));
    }
    let cos = c / r;
    if cos.abs() > 1.0 + COS_SLACK {
        return None;
    }
    let phi = b.atan2(a);
    let d = cos.clamp(-1.0, 1.0).acos();
    Some(([wrap(phi + d), wrap(phi - d)], if d == 0.0 { 1 } else { 2 }))
}

/// `v` moved by whole turns into (-pi, pi].
fn wrap(v: f64) -> f64 {
    let w = v - TAU * (v / TAU).round();
    if w <= -PI {
        w + TAU
    } else {
        w
    }
}

/// The geometry of a chain recognised as a UR arm.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct UrGeometry {
    axes: [Axis; 6],
    /// The tip's pose with every joint at zero.
    home: Isometry3<f64>,
    /// Where the fifth and sixth axes meet (at zero; fixed by both).
    wrist: Vector3<f64>,
    /// A unit vector perpendicular to the fourth axis.
    across4: Vector3<f64>,
}

impl UrGeometry {
    /// The UR geometry of `chain`, or `None` when its joints' axes and
    /// offsets are not those of a UR arm (then the numerical solver is
    /// used).
    pub(crate) fn recognise(chain: &Chain) -> Option<UrGeometry> {
        if chain.dof != 6 || chain.steps.len() != 6 {
            return None;
        }
        let mut t = Isometry3::identity();
        let mut axes = Vec::with_capacity(6);
        for (i, s) in chain.steps.iter().enumerate() {
            if s.prismatic || s.var != i || s.multiplier != 1.0 || s.offset != 0.0 {
                return None;
            }
            t *= s.origin;
            axes.push(Axis {
                point: t.translation.vector,
                dir: Unit::new_normalize(t.rotation * s.axis.into_inner()),
            });
        }
        let home = t * chain.tail;
        let axes: [Axis; 6] = axes.try_into().ok()?;
        let w = |i: usize| axes[i].dir.into_inner();
        let tol = GEOMETRY_TOLERANCE;
        let perpendicular = |i: usize, j: usize| w(i).dot(&w(j)).abs() < tol;
        let parallel = |i: usize, j: usize| w(i).cross(&w(j)).norm() < tol;
        let (meet56, wrist) = axes[4].nearest(&axes[5]);
        let geometry = perpendicular(0, 1)
            && parallel(1, 2)
            && parallel(1, 3)
            && perpendicular(3, 4)
            && perpendicular(4, 5)
            && meet56 < tol
            // The upper arm and forearm have a length (a2, a3 non-zero).
            && axes[1].nearest(&axes[2]).0 > tol
            && axes[2].nearest(&axes[3]).0 > tol;
        if !geometry {
            return None;
        }
        let w4 = w(3);
        let pick = if w4.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let across4 = w4.cross(&pick).normalize();
        Some(UrGeometry {
            axes,
            home,
            wrist,
            across4,
        })
    }

    /// Every solution for the tip pose `target` (up to eight), each joint
    /// in (-pi, pi]; a joint left free by a singularity takes `seed`'s
    /// value. Empty when the pose is out of reach.
    pub(crate) fn solve(&self, target: &Isometry3<f64>, seed: &[f64], out: &mut Vec<[f64; 6]>) {
        out.clear();
        let a = &self.axes;
        let w = |i: usize| a[i].dir.into_inner();
        // g = e^(xi1 q1) ... e^(xi6 q6), known from the target.
        let g = target * self.home.inverse();
        // q1: turns about the parallel axes keep the wrist point's
        // component along them; only q1 turns that direction.
        let wrist = g * Point3::from(self.wrist);
        let r = wrist.coords - a[0].point;
        let (w1, w2) = (w(0), w(1));
        let w2perp = w2 - w1 * w1.dot(&w2);
        let Some((q1s, n1)) = trig(
            w2perp.dot(&r),
            w1.cross(&w2).dot(&r),
            w2.dot(&(self.wrist - a[0].point)) - w1.dot(&w2) * w1.dot(&r),
            wrap(seed[0]),
        ) else {
            return;
        };
        let w6 = g.rotation * w(5);
        let (w5, w6z) = (w(4), w(5));
        let k = w5.dot(&w6z) * w2.dot(&w5);
        for &q1 in &q1s[..n1] {
            // q5: the angle between the parallel axes' direction and the
            // last axis.
            let u = a[0].turn(q1, &w2);
            let Some((q5s, n5)) = trig(
                w2.dot(&w6z) - k,
                w2.dot(&w5.cross(&w6z)),
                u.dot(&w6) - k,
                wrap(seed[4]),
            ) else {
                continue;
            };
            for &q5 in &q5s[..n5] {
                // q6: turns the parallel direction, seen from the tip, into
                // where q5 leaves it; free at the wrist singularity.
                let v = g.rotation.inverse() * u;
                let x = a[4].turn(-q5, &w2);
                let q6 = a[5].angle(&v, &x, SINGULAR).unwrap_or(wrap(seed[5]));
                self.planar(&g, [q1, q5, q6], seed, out);
            }
        }
    }

    /// q2, q3, q4 for given q1, q5, q6: the planar arm of the three
    /// parallel joints, pushed into `out`.
    fn planar(
        &self,
        g: &Isometry3<f64>,
        [q1, q5, q6]: [f64; 3],
        seed: &[f64],
        out: &mut Vec<[f64; 6]>,
    ) {
        let a = &self.axes;
        // h = e^(xi2 q2) e^(xi3 q3) e^(xi4 q4)
        let h =
            a[0].motion(q1).inverse() * g * a[5].motion(q6).inverse() * a[4].motion(q5).inverse();
        // The fourth axis' point, placed by q2 and q3 only.
        let target = (h * Point3::from(a[3].point)).coords;
        let (p2, p3, p4) = (a[1].point, a[2].point, a[3].point);
        // q3: the distance from the second axis' point is the elbow's.
        let w3 = a[2].dir.into_inner();
        let u = p4 - p3;
        let v = p2 - p3;
        let (up, vp) = (u - w3 * w3.dot(&u), v - w3 * w3.dot(&v));
        let along = w3.dot(&(p4 - p2));
        let delta2 = (target - p2).norm_squared() - along * along;
        let (nu, nv) = (up.norm(), vp.norm());
        let cos = (nu * nu + nv * nv - delta2) / (2.0 * nu * nv);
        if cos.abs() > 1.0 + COS_SLACK {
            return;
        }
        let theta0 = w3.dot(&up.cross(&vp)).atan2(up.dot(&vp));
        let d = cos.clamp(-1.0, 1.0).acos();
        let q3s = [theta0 - d, theta0 + d];
        let n3 = if d == 0.0 { 1 } else { 2 };
        for &q3 in &q3s[..n3] {
            // q2 turns the elbow's image of the fourth axis' point onto it.
            let z = a[2].motion(q3) * Point3::from(p4);
            let q2 = a[1]
                .angle(&(z.coords - p2), &(target - p2), SINGULAR)
                .unwrap_or(wrap(seed[1]));
            // q4: the rotation left after q2 and q3.
            let rest = a[2].turn(-q3, &a[1].turn(-q2, &(h.rotation * self.across4)));
            let q4 = a[3]
                .angle(&self.across4, &rest, SINGULAR)
                .unwrap_or(wrap(seed[3]));
            out.push([q1, wrap(q2), wrap(q3), wrap(q4), q5, wrap(q6)]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trig_solves_both_roots() {
        let (x, n) = trig(0.3, 0.4, 0.25, 0.0).unwrap();
        assert_eq!(n, 2);
        for v in x {
            assert!((0.3 * v.cos() + 0.4 * v.sin() - 0.25).abs() < 1e-14);
        }
        assert!(trig(0.3, 0.4, 0.6, 0.0).is_none());
        assert_eq!(trig(0.0, 0.0, 0.0, 0.7).unwrap(), ([0.7, 0.7], 1));
    }

    #[test]
    fn wrap_lands_in_the_half_open_turn() {
        for v in [-7.0, -PI, 0.0, PI, 3.5, 20.0] {
            let w = wrap(v);
            assert!(w > -PI && w <= PI, "{v} -> {w}");
            assert!(((v - w) / TAU - ((v - w) / TAU).round()).abs() < 1e-12);
        }
    }
}
