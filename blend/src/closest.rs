//! Closest points between two trajectories.

use cnmp_core::PoseDistance;

use crate::error::{finite, same_len, Error, Result};

/// The closest pair of points found: row `i` of the first trajectory, row
/// `j` of the second, and their (weighted) Euclidean distance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClosestPair {
    /// Row in the first trajectory.
    pub i: usize,
    /// Row in the second trajectory.
    pub j: usize,
    /// `sqrt(sum_d w_d (a_id - b_jd)^2)`.
    pub distance: f64,
}

/// Which pairs of points a closest-point search compares.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Search {
    /// Every point of one trajectory against every point of the other,
    /// O(T²), as the thesis describes: the pair may lie at different times.
    #[default]
    AllPairs,
    /// Points at the same time only (row `i` against row `i`), O(T): the
    /// two trajectories must share their time grid.
    SameTime,
}

impl Search {
    /// Runs this search over `a` and `b`, row-major with `dim` values per
    /// row, with optional non-negative per-dimension weights.
    pub fn find(
        self,
        a: &[f64],
        b: &[f64],
        dim: usize,
        weights: Option<&[f64]>,
    ) -> Result<ClosestPair> {
        match self {
            Search::AllPairs => closest_all_pairs(a, b, dim, weights),
            Search::SameTime => closest_same_time(a, b, dim, weights),
        }
    }
}

fn check(a: &[f64], b: &[f64], dim: usize, weights: Option<&[f64]>) -> Result<(usize, usize)> {
    if dim == 0 {
        return Err(Error::InvalidSetting {
            name: "dim",
            reason: "points need at least one dimension".into(),
        });
    }
    for (what, v) in [("first trajectory", a), ("second trajectory", b)] {
        if v.is_empty() {
            return Err(Error::Empty { what });
        }
        if v.len() % dim != 0 {
            return Err(Error::DimensionMismatch {
                what: format!("{what} (length {} is not a multiple of it)", v.len()),
                expected: dim,
                found: v.len() % dim,
            });
        }
        finite(|| what.to_string(), v)?;
    }
    check_weights(weights, dim)?;
    Ok((a.len() / dim, b.len() / dim))
}

/// Checks per-dimension weights: `dim` of them, finite, non-negative, at
/// least one positive.
pub(crate) fn check_weights(weights: Option<&[f64]>, dim: usize) -> Result<()> {
    let Some(w) = weights else { return Ok(()) };
    same_len("distance weights", dim, w.len())?;
    if let Some(i) = w.iter().position(|x| !(x.is_finite() && *x >= 0.0)) {
        return Err(Error::InvalidSetting {
            name: "weights",
            reason: format!("weight {i} is {}: weights must be finite and >= 0", w[i]),
        });
    }
    if w.iter().all(|x| *x == 0.0) {
        return Err(Error::InvalidSetting {
            name: "weights",
            reason: "at least one weight must be positive".into(),
        });
    }
    Ok(())
}

/// The closest pair over all pairs of points, O(|a| |b| dim).
///
/// `a` and `b` are row-major trajectories with `dim` values per row (they
/// may differ in length).
///
/// The second trajectory is first transposed into one contiguous column
/// per dimension (scaled by the square root of its weight), so the inner
/// loop runs over contiguous memory and vectorises: two 200-point,
/// 7-dimensional trajectories take tens of microseconds.
///
/// Pairs as close as the closest within rounding (relative 1e-9) are
/// ties; a tie goes to the pair nearest in rows (`|i - j|`), then to the
/// smallest `i`, then `j`.
///
/// ```
/// // Two lines in 2-D crossing at (0.5, 0.5) at different rows.
/// let a: Vec<f64> = (0..11).flat_map(|i| [i as f64 / 10.0, i as f64 / 10.0]).collect();
/// let b: Vec<f64> = (0..21).flat_map(|j| [1.0 - j as f64 / 20.0, j as f64 / 20.0]).collect();
/// let p = blend::closest_all_pairs(&a, &b, 2, None)?;
/// assert_eq!((p.i, p.j), (5, 10));
/// assert!(p.distance < 1e-12);
/// # Ok::<(), blend::Error>(())
/// ```
pub fn closest_all_pairs(
    a: &[f64],
    b: &[f64],
    dim: usize,
    weights: Option<&[f64]>,
) -> Result<ClosestPair> {
    let (na, nb) = check(a, b, dim, weights)?;
    let scale: Vec<f64> = match weights {
        Some(w) => w.iter().map(|x| x.sqrt()).collect(),
        None => vec![1.0; dim],
    };
    // Column-major, weighted copy of b, each column padded to whole blocks
    // of LANES with a far-away value (its squared distance is infinite):
    // bt[d * nbp + j] = sqrt(w_d) b[j][d].
    const LANES: usize = 8;
    let nbp = nb.div_ceil(LANES) * LANES;
    let mut bt = vec![1e300; nbp * dim];
    for (j, row) in b.chunks_exact(dim).enumerate() {
        for (d, (&v, &s)) in row.iter().zip(&scale).enumerate() {
            bt[d * nbp + j] = v * s;
        }
    }
    let mut ai = vec![0.0; dim];
    let mut best: (usize, usize, f64) = (0, 0, f64::INFINITY);
    for (i, row) in a.chunks_exact(dim).enumerate() {
        for ((o, &v), &s) in ai.iter_mut().zip(row).zip(&scale) {
            *o = v * s;
        }
        for blk in 0..nbp / LANES {
            // LANES distances kept in registers over all dimensions.
            let mut acc = [0.0f64; LANES];
            for (d, &x) in ai.iter().enumerate() {
                let col = &bt[d * nbp + blk * LANES..][..LANES];
                for k in 0..LANES {
                    let e = col[k] - x;
                    acc[k] += e * e;
                }
            }
            // Most blocks hold nothing as close as the best so far.
            if best.2 != f64::INFINITY && block_min(&acc) > best.2 + tolerance(best.2) {
                continue;
            }
            for (k, &d2) in acc.iter().enumerate() {
                let j = blk * LANES + k;
                if j < nb && better(d2, i.abs_diff(j), best.2, best.0.abs_diff(best.1)) {
                    best = (i, j, d2);
                }
            }
        }
    }
    debug_assert!(best.2.is_finite() || na == 0);
    Ok(ClosestPair {
        i: best.0,
        j: best.1,
        distance: best.2.sqrt(),
    })
}

/// How much larger than `best_d2` a squared distance may be and still tie.
#[inline]
fn tolerance(best_d2: f64) -> f64 {
    1e-12 + 1e-9 * best_d2
}

/// The smallest of a block of distances.
#[inline]
fn block_min(v: &[f64; 8]) -> f64 {
    let m = |a: f64, b: f64| if a < b { a } else { b };
    m(
        m(m(v[0], v[1]), m(v[2], v[3])),
        m(m(v[4], v[5]), m(v[6], v[7])),
    )
}

/// Whether a pair at squared distance `d2`, `gap` rows apart, beats the
/// best so far: clearly closer, or as close within rounding and nearer in
/// rows (so that where many pairs tie, as on two crossing lines in one
/// dimension, the pair closest in time wins).
#[inline]
fn better(d2: f64, gap: usize, best_d2: f64, best_gap: usize) -> bool {
    if best_d2 == f64::INFINITY {
        return d2 < best_d2;
    }
    let tol = tolerance(best_d2);
    d2 < best_d2 - tol || (d2 <= best_d2 + tol && gap < best_gap)
}

/// The closest pair among points at the same row (same time), O(T dim).
/// Both trajectories must have the same number of rows. Ties go to the
/// smallest row.
///
/// ```
/// let a = [0.0, 1.0, 2.0];
/// let b = [2.0, 1.5, 0.0];
/// let p = blend::closest_same_time(&a, &b, 1, None)?;
/// assert_eq!((p.i, p.j, p.distance), (1, 1, 0.5));
/// # Ok::<(), blend::Error>(())
/// ```
pub fn closest_same_time(
    a: &[f64],
    b: &[f64],
    dim: usize,
    weights: Option<&[f64]>,
) -> Result<ClosestPair> {
    let (na, nb) = check(a, b, dim, weights)?;
    same_len("rows of the second trajectory (same-time search)", na, nb)?;
    let mut best = (0, f64::INFINITY);
    for (i, (ra, rb)) in a.chunks_exact(dim).zip(b.chunks_exact(dim)).enumerate() {
        let d2 = match weights {
            Some(w) => ra
                .iter()
                .zip(rb)
                .zip(w)
                .map(|((x, y), w)| w * (x - y) * (x - y))
                .sum::<f64>(),
            None => ra.iter().zip(rb).map(|(x, y)| (x - y) * (x - y)).sum(),
        };
        if d2 < best.1 {
            best = (i, d2);
        }
    }
    Ok(ClosestPair {
        i: best.0,
        j: best.0,
        distance: best.1.sqrt(),
    })
}

/// The closest pair in the pose distance `metric` (positions plus `rho`
/// times the geodesic angle of each orientation group, so that `q` and
/// `-q` are one orientation), over the pairs `search` compares. With
/// `time = Some((grid, w))`, rows lie at the phases of `grid` and pairs
/// also pay for their phase difference: `sqrt(d² + w dt²)`. `weights`
/// (per value dimension) scale the squared differences of the
/// dimensions outside the groups. Ties as in [`closest_all_pairs`].
pub fn closest_pose(
    a: &[f64],
    b: &[f64],
    metric: &PoseDistance,
    search: Search,
    weights: Option<&[f64]>,
    time: Option<(&[f64], f64)>,
) -> Result<ClosestPair> {
    let dim = metric.dims();
    let (na, nb) = check(a, b, dim, weights)?;
    if search == Search::SameTime {
        same_len("rows of the second trajectory (same-time search)", na, nb)?;
    }
    if let Some((grid, _)) = time {
        same_len("phases of the search grid", na.max(nb), grid.len())?;
    }
    let scale: Vec<f64> = (0..dim)
        .map(|d| weights.map_or(1.0, |w| w[d].sqrt()))
        .collect();
    let scaled = |v: &[f64]| -> Vec<f64> {
        v.chunks_exact(dim)
            .flat_map(|r| {
                r.iter().zip(&scale).enumerate().map(|(d, (x, s))| {
                    if metric.is_orientation(d) {
                        *x
                    } else {
                        x * s
                    }
                })
            })
            .collect()
    };
    let (sa, sb) = (scaled(a), scaled(b));
    let mut best: (usize, usize, f64) = (0, 0, f64::INFINITY);
    for (i, ra) in sa.chunks_exact(dim).enumerate() {
        let js: Box<dyn Iterator<Item = usize>> = match search {
            Search::AllPairs => Box::new(0..nb),
            Search::SameTime => Box::new(std::iter::once(i)),
        };
        for j in js {
            let rb = &sb[j * dim..(j + 1) * dim];
            let d = metric.distance(ra, rb);
            let d2 = match time {
                Some((grid, w)) => d * d + w * (grid[i] - grid[j]).powi(2),
                None => d * d,
            };
            if better(d2, i.abs_diff(j), best.2, best.0.abs_diff(best.1)) {
                best = (i, j, d2);
            }
        }
    }
    Ok(ClosestPair {
        i: best.0,
        j: best.1,
        distance: best.2.sqrt(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn brute(a: &[f64], b: &[f64], dim: usize, w: Option<&[f64]>) -> f64 {
        let mut best = f64::INFINITY;
        for ra in a.chunks(dim) {
            for rb in b.chunks(dim) {
                let d2: f64 = (0..dim)
                    .map(|d| w.map_or(1.0, |w| w[d]) * (ra[d] - rb[d]).powi(2))
                    .sum();
                best = best.min(d2);
            }
        }
        best.sqrt()
    }

    fn pair_distance(a: &[f64], b: &[f64], dim: usize, w: Option<&[f64]>, p: ClosestPair) -> f64 {
        let (ra, rb) = (&a[p.i * dim..][..dim], &b[p.j * dim..][..dim]);
        (0..dim)
            .map(|d| w.map_or(1.0, |w| w[d]) * (ra[d] - rb[d]).powi(2))
            .sum::<f64>()
            .sqrt()
    }

    fn traj(dim: usize) -> impl Strategy<Value = Vec<f64>> {
        (1usize..40).prop_flat_map(move |n| prop::collection::vec(-5.0f64..5.0, n * dim))
    }

    proptest! {
        #[test]
        fn all_pairs_matches_brute_force(
            (dim, a, b, w) in (1usize..8).prop_flat_map(|dim| (
                Just(dim),
                traj(dim),
                traj(dim),
                prop::option::of(prop::collection::vec(0.1f64..3.0, dim)),
            ))
        ) {
            let w = w.as_deref();
            let p = closest_all_pairs(&a, &b, dim, w).unwrap();
            let expected = brute(&a, &b, dim, w);
            prop_assert!((p.distance - expected).abs() <= 1e-9 * (1.0 + expected));
            // The indices returned really are that close.
            prop_assert!((pair_distance(&a, &b, dim, w, p) - expected).abs() <= 1e-9 * (1.0 + expected));
        }

        #[test]
        fn same_time_matches_brute_force(
            (dim, a, b) in (1usize..8, 1usize..40).prop_flat_map(|(dim, n)| (
                Just(dim),
                prop::collection::vec(-5.0f64..5.0, n * dim),
                prop::collection::vec(-5.0f64..5.0, n * dim),
            ))
        ) {
            let p = closest_same_time(&a, &b, dim, None).unwrap();
            let expected = a.chunks(dim).zip(b.chunks(dim))
                .map(|(x, y)| x.iter().zip(y).map(|(u, v)| (u - v).powi(2)).sum::<f64>().sqrt())
                .fold(f64::INFINITY, f64::min);
            prop_assert_eq!(p.i, p.j);
            prop_assert!((p.distance - expected).abs() <= 1e-12 * (1.0 + expected));
            // All pairs can only be closer.
            prop_assert!(closest_all_pairs(&a, &b, dim, None).unwrap().distance <= p.distance + 1e-12);
        }
    }

    #[test]
    fn weights_change_the_answer() {
        // Dimension 1 differs at row 0, dimension 0 at row 1.
        let a = [0.0, 0.0, 0.0, 0.0];
        let b = [0.0, 1.0, 2.0, 0.0];
        let p = closest_same_time(&a, &b, 2, None).unwrap();
        assert_eq!(p.i, 0);
        let p = closest_same_time(&a, &b, 2, Some(&[0.0, 10.0])).unwrap();
        assert_eq!((p.i, p.distance), (1, 0.0));
        let p = closest_all_pairs(&a, &b, 2, Some(&[0.0, 10.0])).unwrap();
        assert_eq!(p.distance, 0.0);
    }

    #[test]
    fn the_pose_search_takes_q_and_minus_q_as_one_orientation() {
        // One position and one quaternion about z: a turns from 0 to 1 rad,
        // b stands at 0.5 rad with the opposite sign at x = 0.1.
        let row = |x: f64, angle: f64, s: f64| {
            let h = 0.5 * angle;
            [x, 0.0, 0.0, s * h.sin(), s * h.cos()]
        };
        let a: Vec<f64> = (0..11)
            .flat_map(|k| row(0.0, k as f64 / 10.0, 1.0))
            .collect();
        let b: Vec<f64> = (0..11).flat_map(|_| row(0.1, 0.5, -1.0)).collect();
        let m = PoseDistance::new(5, vec![[1, 2, 3, 4]], 1.0).unwrap();
        let p = closest_pose(&a, &b, &m, Search::AllPairs, None, None).unwrap();
        assert_eq!(p.i, 5);
        assert!((p.distance - 0.1).abs() < 1e-12, "{p:?}");
        // The four-number distance would call them far apart.
        assert!(closest_all_pairs(&a, &b, 5, None).unwrap().distance > 1.0);
        let p = closest_pose(&a, &b, &m, Search::SameTime, None, None).unwrap();
        assert_eq!((p.i, p.j), (5, 5));
    }

    #[test]
    fn bad_input_is_an_error() {
        let a = [0.0, 1.0, 2.0, 3.0];
        assert!(matches!(
            closest_all_pairs(&a, &a[..3], 2, None),
            Err(Error::DimensionMismatch { .. })
        ));
        assert!(matches!(
            closest_all_pairs(&a, &[], 2, None),
            Err(Error::Empty { .. })
        ));
        assert!(closest_all_pairs(&a, &a, 0, None).is_err());
        assert!(closest_all_pairs(&a, &a, 2, Some(&[1.0])).is_err());
        assert!(closest_all_pairs(&a, &a, 2, Some(&[-1.0, 1.0])).is_err());
        assert!(closest_all_pairs(&a, &a, 2, Some(&[0.0, 0.0])).is_err());
        assert!(matches!(
            closest_all_pairs(&a, &[0.0, f64::NAN], 2, None),
            Err(Error::NonFinite { .. })
        ));
        assert!(closest_same_time(&a, &a[..2], 2, None).is_err());
    }
}
