//! Orientation groups of a model: which four value dimensions form one
//! unit quaternion, and the chart in which the network learns them.
//!
//! # The representation
//!
//! A group's four numbers are one rotation with two signs; a network that
//! learns them as four free numbers can predict a "quaternion" of any
//! length and averages `q` with `-q` into a rotation that does not exist.
//! The network therefore sees each group as its **rotation vector in the
//! tangent space of the group's reference at the row's phase**:
//! `v = log(conj(ref(t)) * q)`, three numbers in radians whatever the sign
//! of `q`, zero at the reference and smooth everywhere within a half turn
//! of it. The reference follows the demos along the phase
//! ([`OrientationGroup::path`]: the Markley mean of the training demos'
//! orientations at evenly spaced phases, slerped in between), so a skill
//! that turns the tool a full turn or more (a heading that sweeps around,
//! a screw turned) stays within a small angle of its reference at every
//! phase; a group without a path (files of older builds) has one fixed
//! reference, the Markley mean of all training rows. Prediction maps back
//! with `q = ref(t) * exp(v)`, which is a unit quaternion by construction
//! (norm 1 within an ulp or two), and writes it in the hemisphere of the
//! reference (`w` of `conj(ref(t)) * q` at least 0).
//!
//! The network's means and standard deviations of the three tangent
//! coordinates are in radians. A group's **standard deviation** is one
//! angle, `sqrt(s_x^2 + s_y^2 + s_z^2)`: the root-mean-square geodesic
//! angle between the predicted mean orientation and an orientation drawn
//! from the predicted distribution (exact for small spreads, where the
//! angle is the length of the tangent difference), written in each of the
//! group's four columns.
//!
//! The network's columns are the value dimensions outside every group, in
//! data order, then three per group, in group order.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::rotation::Quat;

/// One orientation group of a model: the value dimensions of its `x`,
/// `y`, `z`, `w` (scalar last, as in ROS) and the reference rotation of
/// its chart (see the module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OrientationGroup {
    /// Indices of `x`, `y`, `z`, `w` among the value dimensions.
    pub columns: [usize; 4],
    /// The reference rotation `[x, y, z, w]` (unit norm): the Markley
    /// mean of the training rows.
    pub reference: [f64; 4],
    /// The reference along the phase: unit quaternions at the evenly
    /// spaced phases `k / (n - 1)`, each in the hemisphere of the one
    /// before, slerped in between (at least two; empty: the fixed
    /// [`OrientationGroup::reference`] at every phase).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub path: Vec<[f64; 4]>,
}

/// How the value dimensions of a model map to the network's columns and
/// back ([`Chart::new`] from the groups; no groups: the identity).
#[derive(Clone, Debug, PartialEq)]
pub struct Chart {
    d_data: usize,
    /// Data indices of the dimensions outside every group.
    plain: Vec<usize>,
    groups: Vec<([usize; 4], Quat)>,
    /// Per group, the reference along the phase (empty: the fixed one).
    paths: Vec<Vec<Quat>>,
}

impl Chart {
    /// The chart of `groups` over `d_data` value dimensions; the groups'
    /// columns must be distinct and below `d_data`, their references unit
    /// quaternions (within 1e-9).
    pub fn new(d_data: usize, groups: &[OrientationGroup]) -> Result<Chart> {
        let bad = |reason: String| {
            Err(Error::InvalidConfig {
                name: "orientation groups",
                reason,
            })
        };
        let mut used = vec![false; d_data];
        let mut out = Vec::with_capacity(groups.len());
        let mut paths = Vec::with_capacity(groups.len());
        for (g, group) in groups.iter().enumerate() {
            for &c in &group.columns {
                if c >= d_data {
                    return bad(format!(
                        "group {}: column {c} is beyond the {d_data} value dimensions",
                        g + 1
                    ));
                }
                if used[c] {
                    return bad(format!(
                        "group {}: column {c} belongs to another group or appears twice",
                        g + 1
                    ));
                }
                used[c] = true;
            }
            // A reference (or a point of its path) must be a unit
            // quaternion within 1e-9; `what` names it in the error.
            let unit = |q: [f64; 4], what: String| -> Result<Quat> {
                let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
                if (norm - 1.0).abs() > 1e-9 || norm.is_nan() {
                    return Err(Error::InvalidConfig {
                        name: "orientation groups",
                        reason: format!(
                            "group {}: {what} {q:?} is not a unit quaternion (norm {norm})",
                            g + 1
                        ),
                    });
                }
                Ok(Quat::new(q)?)
            };
            out.push((
                group.columns,
                unit(group.reference, "the reference".into())?,
            ));
            if group.path.len() == 1 {
                return bad(format!(
                    "group {}: a reference path needs at least two points",
                    g + 1
                ));
            }
            let path = group
                .path
                .iter()
                .enumerate()
                .map(|(k, &p)| unit(p, format!("point {} of the reference path", k + 1)))
                .collect::<Result<Vec<_>>>()?;
            paths.push(path);
        }
        Ok(Chart {
            d_data,
            plain: (0..d_data).filter(|&c| !used[c]).collect(),
            groups: out,
            paths,
        })
    }

    /// Number of value dimensions (four per group).
    pub fn d_data(&self) -> usize {
        self.d_data
    }

    /// Number of network columns (three per group).
    pub fn d_network(&self) -> usize {
        self.plain.len() + 3 * self.groups.len()
    }

    /// Whether the chart has no group (data and network columns agree).
    pub fn is_identity(&self) -> bool {
        self.groups.is_empty()
    }

    /// The data indices of the dimensions outside every group.
    pub fn plain(&self) -> &[usize] {
        &self.plain
    }

    /// Each group's columns and fixed reference (the Markley mean of the
    /// training rows; [`Chart::reference_at`] gives the one the network's
    /// rows are in).
    pub fn groups(&self) -> &[([usize; 4], Quat)] {
        &self.groups
    }

    /// The reference of group `g` at phase `t` (clamped to [0, 1]): its
    /// path slerped between the two nearest points, or the fixed
    /// reference without a path.
    pub fn reference_at(&self, g: usize, t: f64) -> Quat {
        let path = &self.paths[g];
        if path.len() < 2 {
            return self.groups[g].1;
        }
        let last = path.len() - 1;
        let x = t.clamp(0.0, 1.0) * last as f64;
        let k = (x.floor() as usize).min(last - 1);
        let frac = x - k as f64;
        if frac == 0.0 {
            path[k]
        } else {
            path[k].slerp(path[k + 1], frac)
        }
    }

    /// The quaternion of group `g` in a data row, normalised (a norm far
    /// from 1 is an error, [`Quat::new`]).
    pub fn quat(&self, g: usize, row: &[f64]) -> Result<Quat> {
        let [a, b, c, d] = self.groups[g].0;
        Ok(Quat::new([row[a], row[b], row[c], row[d]])?)
    }

    /// A data row (`d_data` values) at phase `t` in network columns,
    /// appended to `out`.
    pub fn encode(&self, t: f64, row: &[f64], out: &mut Vec<f64>) -> Result<()> {
        out.extend(self.plain.iter().map(|&c| row[c]));
        for g in 0..self.groups.len() {
            out.extend(self.quat(g, row)?.log_at(self.reference_at(g, t)));
        }
        Ok(())
    }

    /// A network row of means (`d_network` values) at phase `t` as a data
    /// row, written into `out` (`d_data` values): each group's tangent
    /// vector mapped to its unit quaternion in the reference's hemisphere.
    pub fn decode_mean(&self, t: f64, net: &[f64], out: &mut [f64]) {
        let p = self.plain.len();
        for (i, &c) in self.plain.iter().enumerate() {
            out[c] = net[i];
        }
        for (g, (cols, _)) in self.groups.iter().enumerate() {
            let v = [net[p + 3 * g], net[p + 3 * g + 1], net[p + 3 * g + 2]];
            let mut local = Quat::exp(v);
            if local.w() < 0.0 {
                local = -local;
            }
            let q = (self.reference_at(g, t) * local).xyzw();
            for (k, &c) in cols.iter().enumerate() {
                out[c] = q[k];
            }
        }
    }

    /// A network row of standard deviations as a data row: each group's
    /// one angle (see the module docs) in its four columns.
    pub fn decode_std(&self, net: &[f64], out: &mut [f64]) {
        let p = self.plain.len();
        for (i, &c) in self.plain.iter().enumerate() {
            out[c] = net[i];
        }
        for (g, (cols, _)) in self.groups.iter().enumerate() {
            let s = &net[p + 3 * g..p + 3 * g + 3];
            let angle = (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt();
            for &c in cols {
                out[c] = angle;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chart() -> Chart {
        let reference = Quat::from_axis_angle([0.0, 1.0, 0.0], 0.4).unwrap();
        Chart::new(
            6,
            &[OrientationGroup {
                columns: [1, 2, 4, 5],
                reference: reference.xyzw(),
                path: Vec::new(),
            }],
        )
        .unwrap()
    }

    #[test]
    fn encode_decode_round_trip_either_sign() {
        let c = chart();
        assert_eq!(c.d_network(), 5);
        assert_eq!(c.plain(), &[0, 3]);
        let q = Quat::from_axis_angle([1.0, 2.0, 0.5], 0.7).unwrap().xyzw();
        for sign in [1.0, -1.0] {
            let row = [7.0, sign * q[0], sign * q[1], 8.0, sign * q[2], sign * q[3]];
            let mut net = Vec::new();
            c.encode(0.3, &row, &mut net).unwrap();
            assert_eq!(&net[..2], &[7.0, 8.0]);
            let mut back = [0.0; 6];
            c.decode_mean(0.3, &net, &mut back);
            let got = Quat::new([back[1], back[2], back[4], back[5]]).unwrap();
            assert!(got.angle(Quat::new(q).unwrap()) < 1e-12);
            let n: f64 = [back[1], back[2], back[4], back[5]]
                .iter()
                .map(|v| v * v)
                .sum();
            assert!((n.sqrt() - 1.0).abs() < 1e-12);
            assert_eq!((back[0], back[3]), (7.0, 8.0));
        }
    }

    /// A full turn about z along the phase: with the reference following
    /// it, every row of the turn is at the origin of the chart, and a row
    /// half a turn from the fixed reference still round-trips.
    #[test]
    fn a_reference_path_follows_a_full_turn() {
        let turn = |a: f64| Quat::from_axis_angle([0.0, 0.0, 1.0], a).unwrap();
        let path: Vec<[f64; 4]> = (0..9)
            .map(|k| turn(std::f64::consts::TAU * k as f64 / 8.0).xyzw())
            .collect();
        let c = Chart::new(
            4,
            &[OrientationGroup {
                columns: [0, 1, 2, 3],
                reference: Quat::IDENTITY.xyzw(),
                path,
            }],
        )
        .unwrap();
        for i in 0..=40 {
            let t = i as f64 / 40.0;
            let q = turn(std::f64::consts::TAU * t);
            assert!(c.reference_at(0, t).angle(q) < 1e-12, "t {t}");
            let mut net = Vec::new();
            c.encode(t, &q.xyzw(), &mut net).unwrap();
            assert!(net.iter().all(|v| v.abs() < 1e-12), "t {t}: {net:?}");
            let v = [0.1, -0.2, 0.05];
            let mut back = [0.0; 4];
            c.decode_mean(t, &v, &mut back);
            let got = Quat::new(back).unwrap();
            assert!((got.angle(q) - (0.01f64 + 0.04 + 0.0025).sqrt()).abs() < 1e-12);
            let mut again = Vec::new();
            c.encode(t, &back, &mut again).unwrap();
            for (a, b) in again.iter().zip(v) {
                assert!((a - b).abs() < 1e-12);
            }
        }
        // Beyond [0, 1] the ends hold.
        assert_eq!(c.reference_at(0, 1.5), c.reference_at(0, 1.0));
        assert_eq!(c.reference_at(0, -0.5), c.reference_at(0, 0.0));
    }

    #[test]
    fn std_is_one_angle_in_every_column() {
        let c = chart();
        let mut out = [0.0; 6];
        c.decode_std(&[0.1, 0.2, 0.03, 0.0, 0.04], &mut out);
        assert_eq!(out, [0.1, 0.05, 0.05, 0.2, 0.05, 0.05]);
    }

    #[test]
    fn bad_groups_are_refused() {
        let r = Quat::IDENTITY.xyzw();
        let g = |columns| OrientationGroup {
            columns,
            reference: r,
            path: Vec::new(),
        };
        assert!(Chart::new(4, &[g([0, 1, 2, 4])]).is_err());
        assert!(Chart::new(8, &[g([0, 1, 2, 3]), g([3, 4, 5, 6])]).is_err());
        let scaled = OrientationGroup {
            columns: [0, 1, 2, 3],
            reference: [0.0, 0.0, 0.0, 2.0],
            path: Vec::new(),
        };
        assert!(Chart::new(4, &[scaled]).is_err());
        let one_point = OrientationGroup {
            path: vec![r],
            ..g([0, 1, 2, 3])
        };
        assert!(Chart::new(4, &[one_point]).is_err());
        let scaled_point = OrientationGroup {
            path: vec![r, [0.0, 0.0, 0.0, 2.0]],
            ..g([0, 1, 2, 3])
        };
        let e = Chart::new(4, &[scaled_point]).unwrap_err().to_string();
        assert!(e.contains("point 2 of the reference path"), "{e}");
        let bad_row = Chart::new(4, &[g([0, 1, 2, 3])]).unwrap().encode(
            0.0,
            &[0.0, 0.0, 0.0, 0.2],
            &mut Vec::new(),
        );
        assert!(bad_row.is_err());
    }
}
