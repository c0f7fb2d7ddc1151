//! Matrix products on a few rows, without a general product's dispatch.
//!
//! A training step of the thesis multiplies 1-5 rows by 128 x 128 weights.
//! There the cost of faer's general product is mostly in choosing and
//! setting up its kernel, so products of at most [`SMALL_ROWS`] rows run
//! here instead: the forward product as dot products of rows and weight
//! columns, a few of each at a time ([`crate::dots`], explicit AVX2 where
//! the CPU has it), the backward ones as `axpy`s in plain loops the
//! compiler vectorises for whatever vector width [`simd`] enables. Every
//! accumulation is a fused multiply-add, so a result is the same on every
//! CPU.
//!
//! Layouts: activations and their gradients are column-major `rows x cols`
//! (as everywhere in the passes); `xt` buffers are row-major copies (one
//! contiguous row per observation or query); a weight column `j` of a layer
//! is `w[off + j * ld ..][..k]`.

use crate::scalar::{at_least, Scalar};

/// Rows at or below which the passes use these kernels instead of faer's
/// general product (chosen by instruction counts and by time on AVX2 and
/// AVX-512 cores; the measurements are in docs/RESULTS.md).
pub(crate) const SMALL_ROWS: usize = 8;

/// A piece of work [`simd`] runs; `run` must be `#[inline(always)]`, as
/// must everything it calls that should use the wider instructions.
pub(crate) trait Job {
    type Out;
    fn run(self) -> Self::Out;
}

/// Runs `job` compiled for AVX2 and FMA where the CPU has both (every
/// x86-64 core of the last decade), else as it is. What `job` inlines is
/// compiled for those features too; a kernel that is not inlined would call
/// the library's `fma` routine instead, hence `#[inline(always)]` on every
/// kernel here.
#[inline(always)]
pub(crate) fn simd<J: Job>(job: J) -> J::Out {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU has the features `with_fma` is compiled for.
            #[allow(unsafe_code)]
            return unsafe { with_fma(job) };
        }
    }
    job.run()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[allow(unsafe_code)]
unsafe fn with_fma<J: Job>(job: J) -> J::Out {
    job.run()
}

/// Writes the row-major copy of column-major `x` (`n x k`) into `out`.
#[inline(always)]
pub(crate) fn transpose<T: Scalar>(x: &[T], n: usize, k: usize, out: &mut Vec<T>) {
    // Every entry is written below: no clearing.
    let out = at_least(out, n * k);
    for (i, col) in x[..n * k].chunks_exact(n.max(1)).enumerate() {
        for (r, &v) in col.iter().enumerate() {
            out[r * k + i] = v;
        }
    }
}

/// Writes the column-major copy of row-major `xt` (`n x k`) into `out`.
#[inline(always)]
pub(crate) fn untranspose<T: Scalar>(xt: &[T], n: usize, k: usize, out: &mut [T]) {
    for (r, row) in xt[..n * k].chunks_exact(k.max(1)).enumerate() {
        for (i, &v) in row.iter().enumerate() {
            out[i * n + r] = v;
        }
    }
}

/// A weight matrix's columns: column `j` is `w[off + j * ld ..][..k]`.
#[derive(Clone, Copy)]
pub(crate) struct Cols<'a, T> {
    pub(crate) w: &'a [T],
    pub(crate) off: usize,
    pub(crate) ld: usize,
    pub(crate) k: usize,
}

impl<'a, T> Cols<'a, T> {
    #[inline(always)]
    fn col(&self, j: usize) -> &'a [T] {
        &self.w[self.off + j * self.ld..][..self.k]
    }
}

/// Rows taken together by [`mul`]: each weight column is loaded once for
/// them (the weights of a 128-wide layer do not fit the first-level cache).
const ROW_BLOCK: usize = 4;

/// `out = xt w` (+ `b`, then the ReLU if `relu`): `xt` row-major `n x k`,
/// `out` column-major `n x f`.
///
/// Rows go [`ROW_BLOCK`] at a time a weight column at a time, then two
/// rows two columns at a time, then a last row four columns at a time;
/// every entry is the same sum ([`crate::dots`]) whichever way it goes.
#[inline(always)]
pub(crate) fn mul<T: Scalar>(
    xt: &[T],
    n: usize,
    w: Cols<'_, T>,
    f: usize,
    b: Option<&[T]>,
    relu: bool,
    out: &mut [T],
) {
    let k = w.k;
    let out = &mut out[..n * f];
    let bias = |j: usize| b.map_or(T::ZERO, |b| b[j]);
    let fin = |v: T| if relu { v.relu() } else { v };
    let row = |r: usize| &xt[r * k..(r + 1) * k];
    let mut put = |r: usize, j: usize, s: T| out[j * n + r] = fin(s + bias(j));
    let mut r = 0;
    while r + ROW_BLOCK <= n {
        let x = [row(r), row(r + 1), row(r + 2), row(r + 3)];
        for j in 0..f {
            for (i, [s]) in T::dots(x, [w.col(j)]).into_iter().enumerate() {
                put(r + i, j, s);
            }
        }
        r += ROW_BLOCK;
    }
    if r + 2 <= n {
        let x = [row(r), row(r + 1)];
        let mut j = 0;
        while j + 2 <= f {
            let s = T::dots(x, [w.col(j), w.col(j + 1)]);
            for (i, [s0, s1]) in s.into_iter().enumerate() {
                put(r + i, j, s0);
                put(r + i, j + 1, s1);
            }
            j += 2;
        }
        if j < f {
            let [[s0], [s1]] = T::dots(x, [w.col(j)]);
            put(r, j, s0);
            put(r + 1, j, s1);
        }
        r += 2;
    }
    if r < n {
        let x = [row(r)];
        let mut j = 0;
        while j + 4 <= f {
            let [s] = T::dots(x, [w.col(j), w.col(j + 1), w.col(j + 2), w.col(j + 3)]);
            for (c, s) in s.into_iter().enumerate() {
                put(r, j + c, s);
            }
            j += 4;
        }
        for j in j..f {
            let [[s]] = T::dots(x, [w.col(j)]);
            put(r, j, s);
        }
    }
}

/// `dxt = dz w^T`: `dz` column-major `n x f`, `dxt` row-major `n x k`
/// (overwritten).
#[inline(always)]
pub(crate) fn mul_t<T: Scalar>(dz: &[T], n: usize, w: Cols<'_, T>, f: usize, dxt: &mut [T]) {
    let k = w.k;
    let whole = f - f % 4;
    for r in 0..n {
        let row = &mut dxt[r * k..(r + 1) * k];
        row.fill(T::ZERO);
        let mut j = 0;
        while j < whole {
            let d = [
                dz[j * n + r],
                dz[(j + 1) * n + r],
                dz[(j + 2) * n + r],
                dz[(j + 3) * n + r],
            ];
            let c = [w.col(j), w.col(j + 1), w.col(j + 2), w.col(j + 3)];
            for (i, o) in row.iter_mut().enumerate() {
                let s = d[0].mul_add(c[0][i], *o);
                let s = d[1].mul_add(c[1][i], s);
                let s = d[2].mul_add(c[2][i], s);
                *o = d[3].mul_add(c[3][i], s);
            }
            j += 4;
        }
        for j in whole..f {
            let (d, c) = (dz[j * n + r], w.col(j));
            for (o, &wi) in row.iter_mut().zip(c) {
                *o = d.mul_add(wi, *o);
            }
        }
    }
}

/// `g = sum over rows r of d[r] * xt_r`, where `xt` is row-major `n x k`
/// and `d` holds one value per row: one column of a weight gradient
/// (`g` overwritten).
#[inline(always)]
pub(crate) fn col_grad<T: Scalar>(d: impl Fn(usize) -> T, xt: &[T], n: usize, g: &mut [T]) {
    let k = g.len();
    if n == 0 {
        g.fill(T::ZERO);
        return;
    }
    let d0 = d(0);
    for (o, &x) in g.iter_mut().zip(&xt[..k]) {
        *o = d0 * x;
    }
    for r in 1..n {
        let dr = d(r);
        for (o, &x) in g.iter_mut().zip(&xt[r * k..(r + 1) * k]) {
            *o = dr.mul_add(x, *o);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::linalg::matmul::matmul;
    use faer::{Accum, Mat, Par};

    fn rand_mat(rows: usize, cols: usize, seed: u64) -> Mat<f64> {
        let mut s = seed;
        Mat::from_fn(rows, cols, |_, _| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        })
    }

    fn col_major(m: &Mat<f64>) -> Vec<f64> {
        (0..m.ncols())
            .flat_map(|j| (0..m.nrows()).map(move |i| m[(i, j)]))
            .collect()
    }

    /// Every kernel against faer's product, over row counts, odd widths
    /// and a weight block inside a larger matrix.
    #[test]
    fn kernels_agree_with_faer() {
        for n in 1..=SMALL_ROWS {
            for (k, f) in [(1, 1), (3, 5), (8, 4), (13, 9), (128, 128), (130, 7)] {
                let x = rand_mat(n, k, 1 + n as u64);
                // The block is rows 2..2+k of a (k+3) x f matrix.
                let big = rand_mat(k + 3, f, 7 + k as u64);
                let w = big.as_ref().subrows(2, k);
                let wbuf = col_major(&big);
                let cols = Cols {
                    w: &wbuf,
                    off: 2,
                    ld: k + 3,
                    k,
                };
                let mut xt = Vec::new();
                transpose(&col_major(&x), n, k, &mut xt);
                let mut out = vec![0.0; n * f];
                mul(&xt, n, cols, f, None, false, &mut out);
                let mut want = Mat::<f64>::zeros(n, f);
                matmul(want.as_mut(), Accum::Replace, x.as_ref(), w, 1.0, Par::Seq);
                for j in 0..f {
                    for r in 0..n {
                        assert!((out[j * n + r] - want[(r, j)]).abs() < 1e-12);
                    }
                }
                // dx = dz w^T
                let dz = rand_mat(n, f, 3);
                let mut dxt = vec![9.0; n * k];
                mul_t(&col_major(&dz), n, cols, f, &mut dxt);
                let mut dx = vec![0.0; n * k];
                untranspose(&dxt, n, k, &mut dx);
                let mut want = Mat::<f64>::zeros(n, k);
                matmul(
                    want.as_mut(),
                    Accum::Replace,
                    dz.as_ref(),
                    w.transpose(),
                    1.0,
                    Par::Seq,
                );
                for i in 0..k {
                    for r in 0..n {
                        assert!((dx[i * n + r] - want[(r, i)]).abs() < 1e-12);
                    }
                }
                // gw = x^T dz, column by column
                let dzc = col_major(&dz);
                let mut want = Mat::<f64>::zeros(k, f);
                matmul(
                    want.as_mut(),
                    Accum::Replace,
                    x.transpose(),
                    dz.as_ref(),
                    1.0,
                    Par::Seq,
                );
                let mut g = vec![0.0; k];
                for j in 0..f {
                    col_grad(|r| dzc[j * n + r], &xt, n, &mut g);
                    for i in 0..k {
                        assert!((g[i] - want[(i, j)]).abs() < 1e-12);
                    }
                }
            }
        }
    }

    /// A row's product is the same to the bit whether the row goes alone
    /// or in a block of rows (every entry summed in the same order).
    #[test]
    fn blocks_of_rows_sum_as_one_row() {
        for (k, f) in [(3, 5), (13, 9), (128, 128), (130, 7)] {
            let big = rand_mat(k, f, 11 + k as u64);
            let wbuf = col_major(&big);
            let cols = Cols {
                w: &wbuf,
                off: 0,
                ld: k,
                k,
            };
            let n = SMALL_ROWS;
            let x = rand_mat(n, k, 5);
            let mut xt = Vec::new();
            transpose(&col_major(&x), n, k, &mut xt);
            for rows in 1..=n {
                let mut out = vec![0.0; rows * f];
                mul(&xt, rows, cols, f, None, false, &mut out);
                for r in 0..rows {
                    let mut one = vec![0.0; f];
                    mul(&xt[r * k..(r + 1) * k], 1, cols, f, None, false, &mut one);
                    for j in 0..f {
                        assert_eq!(
                            out[j * rows + r].to_bits(),
                            one[j].to_bits(),
                            "{rows} rows, row {r}, column {j}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn bias_and_relu() {
        let xt = vec![1.0, -2.0];
        let w = vec![1.0, 1.0, 2.0, 0.0];
        let cols = Cols {
            w: &w,
            off: 0,
            ld: 2,
            k: 2,
        };
        let mut out = vec![0.0; 2];
        mul(&xt, 1, cols, 2, Some(&[0.5, 0.5]), true, &mut out);
        assert_eq!(out, vec![0.0, 2.5]);
    }
}
