//! A serial chain compiled for speed: per moving joint the fixed transform
//! from the previous joint's frame (fixed joints folded in), its axis and
//! which arm joint drives it; forward kinematics and the geometric
//! Jacobian on `nalgebra` isometries.

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};

/// One moving joint of a chain.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Step {
    /// From the previous moving joint's frame (or the base) to this
    /// joint's frame at zero.
    pub(crate) origin: Isometry3<f64>,
    /// The unit axis, in this joint's frame.
    pub(crate) axis: Unit<Vector3<f64>>,
    /// Slides along the axis (m) instead of turning about it (rad).
    pub(crate) prismatic: bool,
    /// The arm joint whose value drives this one.
    pub(crate) var: usize,
    /// `value = multiplier * q[var] + offset` (1 and 0 but for a mimic joint).
    pub(crate) multiplier: f64,
    /// See `multiplier`.
    pub(crate) offset: f64,
}

impl Step {
    fn motion(&self, v: f64) -> Isometry3<f64> {
        if self.prismatic {
            Isometry3::from_parts(
                Translation3::from(self.axis.into_inner() * v),
                UnitQuaternion::identity(),
            )
        } else {
            Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&self.axis, v),
            )
        }
    }
}

/// A serial chain from a base link to a tip link.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Chain {
    pub(crate) steps: Vec<Step>,
    /// From the last moving joint's frame to the tip link.
    pub(crate) tail: Isometry3<f64>,
    /// Number of arm joints (the mimic joints not counted).
    pub(crate) dof: usize,
}

impl Chain {
    /// The tip in the base frame at joint values `q` (`dof` of them).
    pub(crate) fn fk(&self, q: &[f64]) -> Isometry3<f64> {
        let mut t = Isometry3::identity();
        for s in &self.steps {
            t *= s.origin;
            t *= s.motion(s.multiplier * q[s.var] + s.offset);
        }
        t * self.tail
    }

    /// The tip pose and the 6 x dof geometric Jacobian in the base frame
    /// (rows vx vy vz wx wy wz, row-major) at `q`.
    pub(crate) fn jacobian(&self, q: &[f64], j: &mut Vec<f64>) -> Isometry3<f64> {
        let n = self.dof;
        j.clear();
        j.resize(6 * n, 0.0);
        let mut frames = Vec::with_capacity(self.steps.len());
        let mut t = Isometry3::identity();
        for s in &self.steps {
            t *= s.origin;
            frames.push((t.rotation * s.axis.into_inner(), t.translation.vector));
            t *= s.motion(s.multiplier * q[s.var] + s.offset);
        }
        let end = t * self.tail;
        let p = end.translation.vector;
        for (s, (w, o)) in self.steps.iter().zip(&frames) {
            let c = s.var;
            let (lin, ang) = if s.prismatic {
                (*w, Vector3::zeros())
            } else {
                (w.cross(&(p - o)), *w)
            };
            for k in 0..3 {
                j[k * n + c] += s.multiplier * lin[k];
                j[(k + 3) * n + c] += s.multiplier * ang[k];
            }
        }
        end
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chain() -> Chain {
        let step = |x: f64, axis: Vector3<f64>, prismatic: bool, var: usize, m: f64| Step {
            origin: Isometry3::new(Vector3::new(x, 0.1, 0.2), Vector3::new(0.3, -0.2, 0.1)),
            axis: Unit::new_normalize(axis),
            prismatic,
            var,
            multiplier: m,
            offset: 0.05,
        };
        Chain {
            steps: vec![
                step(0.1, Vector3::z(), false, 0, 1.0),
                step(0.3, Vector3::new(1.0, 1.0, 0.0), false, 1, 1.0),
                step(0.2, Vector3::y(), true, 2, 1.0),
                step(0.2, Vector3::x(), false, 1, -0.5),
            ],
            tail: Isometry3::translation(0.0, 0.0, 0.1),
            dof: 3,
        }
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let c = chain();
        let q = [0.4, -0.7, 0.2];
        let mut j = Vec::new();
        let end = c.jacobian(&q, &mut j);
        assert!((end.translation.vector - c.fk(&q).translation.vector).norm() < 1e-15);
        let h = 1e-6;
        for i in 0..3 {
            let (mut qp, mut qm) = (q, q);
            qp[i] += h;
            qm[i] -= h;
            let (tp, tm) = (c.fk(&qp), c.fk(&qm));
            let v = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
            let w = (tp.rotation * tm.rotation.inverse()).scaled_axis() / (2.0 * h);
            for k in 0..3 {
                assert!((v[k] - j[k * 3 + i]).abs() < 1e-7, "v {i} {k}");
                assert!((w[k] - j[(k + 3) * 3 + i]).abs() < 1e-7, "w {i} {k}");
            }
        }
    }
}
