//! Small rigid-body maths: 3x3 rotations, rigid transforms, quaternions and
//! a dense symmetric positive-definite solve. Enough for serial-chain FK and
//! IK without a linear-algebra dependency.

use std::ops::Mul;

/// A 3x3 matrix, row-major.
pub(crate) type Mat3 = [[f64; 3]; 3];

/// A point or vector in 3D.
pub(crate) type Vec3 = [f64; 3];

pub(crate) const IDENTITY3: Mat3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

pub(crate) fn mat_mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut c = [[0.0; 3]; 3];
    for (i, row) in c.iter_mut().enumerate() {
        for (j, cell) in row.iter_mut().enumerate() {
            *cell = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    c
}

pub(crate) fn mat_vec(a: &Mat3, v: &Vec3) -> Vec3 {
    [
        a[0][0] * v[0] + a[0][1] * v[1] + a[0][2] * v[2],
        a[1][0] * v[0] + a[1][1] * v[1] + a[1][2] * v[2],
        a[2][0] * v[0] + a[2][1] * v[1] + a[2][2] * v[2],
    ]
}

pub(crate) fn transpose(a: &Mat3) -> Mat3 {
    let mut t = [[0.0; 3]; 3];
    for (i, row) in a.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            t[j][i] = *v;
        }
    }
    t
}

pub(crate) fn cross(a: &Vec3, b: &Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

pub(crate) fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

pub(crate) fn rot_x(a: f64) -> Mat3 {
    let (s, c) = a.sin_cos();
    [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]
}

pub(crate) fn rot_y(a: f64) -> Mat3 {
    let (s, c) = a.sin_cos();
    [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
}

pub(crate) fn rot_z(a: f64) -> Mat3 {
    let (s, c) = a.sin_cos();
    [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
}

/// URDF convention: fixed-axis roll about x, then pitch about y, then yaw
/// about z, i.e. `Rz(yaw) * Ry(pitch) * Rx(roll)`.
pub(crate) fn rpy(roll: f64, pitch: f64, yaw: f64) -> Mat3 {
    mat_mul(&rot_z(yaw), &mat_mul(&rot_y(pitch), &rot_x(roll)))
}

/// Rotation vector (axis times angle) of a rotation matrix, angle in [0, pi].
pub(crate) fn log_so3(r: &Mat3) -> Vec3 {
    let tr = r[0][0] + r[1][1] + r[2][2];
    let cos = ((tr - 1.0) / 2.0).clamp(-1.0, 1.0);
    let angle = cos.acos();
    let w = [r[2][1] - r[1][2], r[0][2] - r[2][0], r[1][0] - r[0][1]];
    if angle < 1e-9 {
        // First order: R ~ I + [w]x.
        return [w[0] / 2.0, w[1] / 2.0, w[2] / 2.0];
    }
    if angle > std::f64::consts::PI - 1e-6 {
        // Near pi: axis from the diagonal of (R + I) / 2 = a a^T.
        let mut axis = [
            ((r[0][0] + 1.0) / 2.0).max(0.0).sqrt(),
            ((r[1][1] + 1.0) / 2.0).max(0.0).sqrt(),
            ((r[2][2] + 1.0) / 2.0).max(0.0).sqrt(),
        ];
        // Fix signs relative to the largest component.
        let k = (0..3)
            .max_by(|&i, &j| axis[i].total_cmp(&axis[j]))
            .unwrap_or(0);
        for i in 0..3 {
            if i != k && (r[i][k] + r[k][i]) < 0.0 {
                axis[i] = -axis[i];
            }
        }
        let n = norm(&axis).max(1e-12);
        return [
            axis[0] / n * angle,
            axis[1] / n * angle,
            axis[2] / n * angle,
        ];
    }
    let k = angle / (2.0 * angle.sin());
    [w[0] * k, w[1] * k, w[2] * k]
}

/// A rigid transform: rotation then translation (`p' = R p + t`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Iso {
    pub(crate) rot: Mat3,
    pub(crate) trans: Vec3,
}

impl Iso {
    pub(crate) fn new(trans: Vec3, rot: Mat3) -> Iso {
        Iso { rot, trans }
    }

    pub(crate) fn translation(trans: Vec3) -> Iso {
        Iso {
            rot: IDENTITY3,
            trans,
        }
    }

    pub(crate) fn rotation(rot: Mat3) -> Iso {
        Iso {
            rot,
            trans: [0.0; 3],
        }
    }

    /// A URDF joint or link origin: `xyz` then `rpy`.
    pub(crate) fn urdf(xyz: Vec3, rpy_: Vec3) -> Iso {
        Iso::new(xyz, rpy(rpy_[0], rpy_[1], rpy_[2]))
    }

    /// Standard Denavit-Hartenberg link transform without its joint
    /// rotation: `Tz(d) * Tx(a) * Rx(alpha)`.
    pub(crate) fn dh(d: f64, a: f64, alpha: f64) -> Iso {
        Iso::new([a, 0.0, d], rot_x(alpha))
    }
}

impl Mul for Iso {
    type Output = Iso;
    fn mul(self, o: Iso) -> Iso {
        let r = mat_vec(&self.rot, &o.trans);
        Iso {
            rot: mat_mul(&self.rot, &o.rot),
            trans: [
                r[0] + self.trans[0],
                r[1] + self.trans[1],
                r[2] + self.trans[2],
            ],
        }
    }
}

/// Unit quaternion `[x, y, z, w]` of a rotation matrix, with `w >= 0`.
pub(crate) fn quat_from_mat(r: &Mat3) -> [f64; 4] {
    let tr = r[0][0] + r[1][1] + r[2][2];
    let q = if tr > 0.0 {
        let s = (tr + 1.0).sqrt() * 2.0;
        [
            (r[2][1] - r[1][2]) / s,
            (r[0][2] - r[2][0]) / s,
            (r[1][0] - r[0][1]) / s,
            0.25 * s,
        ]
    } else if r[0][0] > r[1][1] && r[0][0] > r[2][2] {
        let s = (1.0 + r[0][0] - r[1][1] - r[2][2]).sqrt() * 2.0;
        [
            0.25 * s,
            (r[0][1] + r[1][0]) / s,
            (r[0][2] + r[2][0]) / s,
            (r[2][1] - r[1][2]) / s,
        ]
    } else if r[1][1] > r[2][2] {
        let s = (1.0 + r[1][1] - r[0][0] - r[2][2]).sqrt() * 2.0;
        [
            (r[0][1] + r[1][0]) / s,
            0.25 * s,
            (r[1][2] + r[2][1]) / s,
            (r[0][2] - r[2][0]) / s,
        ]
    } else {
        let s = (1.0 + r[2][2] - r[0][0] - r[1][1]).sqrt() * 2.0;
        [
            (r[0][2] + r[2][0]) / s,
            (r[1][2] + r[2][1]) / s,
            0.25 * s,
            (r[1][0] - r[0][1]) / s,
        ]
    };
    let n = norm(&q);
    let sign = if q[3] < 0.0 { -1.0 } else { 1.0 };
    [
        sign * q[0] / n,
        sign * q[1] / n,
        sign * q[2] / n,
        sign * q[3] / n,
    ]
}

/// Rotation matrix of a quaternion `[x, y, z, w]` (normalised first).
pub(crate) fn mat_from_quat(q: &[f64; 4]) -> Mat3 {
    let n = norm(q);
    let (x, y, z, w) = (q[0] / n, q[1] / n, q[2] / n, q[3] / n);
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - z * w),
            2.0 * (x * z + y * w),
        ],
        [
            2.0 * (x * y + z * w),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - x * w),
        ],
        [
            2.0 * (x * z - y * w),
            2.0 * (y * z + x * w),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

/// Solves `A x = b` for a symmetric positive-definite `n x n` matrix `A`
/// (row-major) by Cholesky. Returns `None` when `A` is not positive definite.
pub(crate) fn solve_spd(a: &[f64], b: &[f64], n: usize) -> Option<Vec<f64>> {
    let mut l = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..=i {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= l[i * n + k] * l[j * n + k];
            }
            if i == j {
                if s <= 0.0 || !s.is_finite() {
                    return None;
                }
                l[i * n + i] = s.sqrt();
            } else {
                l[i * n + j] = s / l[j * n + j];
            }
        }
    }
    let mut y = vec![0.0; n];
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i * n + k] * y[k];
        }
        y[i] = s / l[i * n + i];
    }
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        let mut s = y[i];
        for k in i + 1..n {
            s -= l[k * n + i] * x[k];
        }
        x[i] = s / l[i * n + i];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &Mat3, b: &Mat3, tol: f64) -> bool {
        (0..3).all(|i| (0..3).all(|j| (a[i][j] - b[i][j]).abs() < tol))
    }

    #[test]
    fn quaternion_round_trip() {
        for &(r, p, y) in &[
            (0.1, 0.2, 0.3),
            (3.0, -1.0, 2.0),
            (std::f64::consts::PI, 0.0, 0.0),
        ] {
            let m = rpy(r, p, y);
            let q = quat_from_mat(&m);
            assert!(close(&m, &mat_from_quat(&q), 1e-12));
        }
    }

    #[test]
    fn log_of_small_and_large_rotations() {
        let v = log_so3(&rot_z(0.3));
        assert!((v[2] - 0.3).abs() < 1e-12 && v[0].abs() < 1e-12);
        let v = log_so3(&rot_x(std::f64::consts::PI));
        assert!((norm(&v) - std::f64::consts::PI).abs() < 1e-6);
        let v = log_so3(&rot_y(1e-10));
        assert!((v[1] - 1e-10).abs() < 1e-15);
    }

    #[test]
    fn cholesky_solves() {
        let a = [4.0, 1.0, 1.0, 3.0];
        let x = solve_spd(&a, &[1.0, 2.0], 2).unwrap();
        assert!((4.0 * x[0] + x[1] - 1.0).abs() < 1e-12);
        assert!((x[0] + 3.0 * x[1] - 2.0).abs() < 1e-12);
        assert!(solve_spd(&[-1.0], &[1.0], 1).is_none());
    }
}
