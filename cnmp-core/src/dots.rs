//! The dot products of the few-row kernels ([`crate::small`]): rows of
//! activations times weight columns, each in [`LANES`] partial sums.
//!
//! Every sum is taken the same way on every CPU: lane `l` accumulates
//! `x[i] * w[i] + acc` (one rounding) over `i = l, l + 8, ...`, the lanes
//! are added `((a0 + a4) + (a2 + a6)) + ((a1 + a5) + (a3 + a7))`, and the
//! remainder of a length that is not a multiple of eight is added one
//! fused product at a time. Where the CPU has AVX2 and FMA that is done
//! with explicit vector instructions (two 4-lane vectors per sum of `f64`,
//! one 8-lane vector per sum of `f32`), elsewhere in plain loops: the
//! results are the same to the bit. The explicit form is there because
//! the compiler, left to vectorise the plain loops of several rows or
//! columns at once, packed one lane of several sums into each vector and
//! spent more instructions shuffling than multiplying.

/// Partial sums per dot product (one AVX2 accumulator of `f32`, two of
/// `f64`).
pub(crate) const LANES: usize = 8;

/// The precisions whose dot products the kernels take (sealed with
/// [`crate::Scalar`]).
#[allow(unreachable_pub)]
pub trait Dots: Copy + Sized + 'static {
    /// `[[x_r . w_c]]` for the `R` rows `x` and the `C` columns `w`, all at
    /// least as long as `w[0]`, each summed as the module says.
    #[doc(hidden)]
    fn dots<const R: usize, const C: usize>(x: [&[Self]; R], w: [&[Self]; C]) -> [[Self; C]; R];
}

/// The plain loops' form, for any precision with a fused multiply-add.
#[inline(always)]
fn portable<T: Copy, const R: usize, const C: usize>(
    x: [&[T]; R],
    w: [&[T]; C],
    zero: T,
    fma: impl Fn(T, T, T) -> T,
    add: impl Fn(T, T) -> T,
) -> [[T; C]; R] {
    let k = w.first().map_or(0, |c| c.len());
    let whole = k - k % LANES;
    let mut acc = [[[zero; LANES]; C]; R];
    let mut i = 0;
    while i < whole {
        for (ar, xr) in acc.iter_mut().zip(&x) {
            let xs = &xr[i..i + LANES];
            for (a, wc) in ar.iter_mut().zip(&w) {
                let ws = &wc[i..i + LANES];
                for l in 0..LANES {
                    a[l] = fma(xs[l], ws[l], a[l]);
                }
            }
        }
        i += LANES;
    }
    let mut out = [[zero; C]; R];
    for ((or, ar), xr) in out.iter_mut().zip(&acc).zip(&x) {
        for ((o, a), wc) in or.iter_mut().zip(ar).zip(&w) {
            let h = [
                add(a[0], a[4]),
                add(a[1], a[5]),
                add(a[2], a[6]),
                add(a[3], a[7]),
            ];
            let mut s = add(add(h[0], h[2]), add(h[1], h[3]));
            for i in whole..k {
                s = fma(xr[i], wc[i], s);
            }
            *o = s;
        }
    }
    out
}

/// Whether the explicit vector form may run here.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn has_avx2_fma() -> bool {
    std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
}

/// Panics unless every row and column is at least as long as `w[0]` (what
/// the vector loads below rely on).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn check_lengths<T, const R: usize, const C: usize>(x: &[&[T]; R], w: &[&[T]; C]) -> usize {
    let k = w.first().map_or(0, |c| c.len());
    assert!(
        x.iter().all(|r| r.len() >= k) && w.iter().all(|c| c.len() >= k),
        "dot products of unequal lengths"
    );
    k
}

/// [`Dots`] for the precision `$t`: its explicit vector form
/// `x86::$vector` where the CPU has AVX2 and FMA, else the plain loops.
macro_rules! impl_dots {
    ($t:ty, $vector:ident) => {
        impl Dots for $t {
            #[inline(always)]
            fn dots<const R: usize, const C: usize>(x: [&[$t]; R], w: [&[$t]; C]) -> [[$t; C]; R] {
                #[cfg(target_arch = "x86_64")]
                if has_avx2_fma() {
                    let k = check_lengths(&x, &w);
                    // SAFETY: the CPU has AVX2 and FMA, and every slice
                    // holds `k` entries.
                    #[allow(unsafe_code)]
                    return unsafe { x86::$vector(x, w, k) };
                }
                portable(x, w, 0.0, <$t>::mul_add, |a, b| a + b)
            }
        }
    };
}

impl_dots!(f64, dots_f64);
impl_dots!(f32, dots_f32);

#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
mod x86 {
    use std::arch::x86_64::*;

    /// [`super::Dots::dots`] for `f64`: lanes 0-3 and 4-7 of each sum in
    /// two vectors.
    ///
    /// Inlined into the kernels that [`crate::small::simd`] compiles for
    /// AVX2 and FMA, where the intrinsics inline too.
    ///
    /// # Safety
    /// The CPU has AVX2 and FMA; every slice holds at least `k` entries.
    #[inline(always)]
    pub(super) unsafe fn dots_f64<const R: usize, const C: usize>(
        x: [&[f64]; R],
        w: [&[f64]; C],
        k: usize,
    ) -> [[f64; C]; R] {
        let whole = k - k % 8;
        let mut lo = [[_mm256_setzero_pd(); C]; R];
        let mut hi = [[_mm256_setzero_pd(); C]; R];
        let mut i = 0;
        while i < whole {
            let mut wl = [_mm256_setzero_pd(); C];
            let mut wh = [_mm256_setzero_pd(); C];
            for c in 0..C {
                // SAFETY: i + 8 <= k <= w[c].len().
                unsafe {
                    wl[c] = _mm256_loadu_pd(w[c].as_ptr().add(i));
                    wh[c] = _mm256_loadu_pd(w[c].as_ptr().add(i + 4));
                }
            }
            for r in 0..R {
                // SAFETY: i + 8 <= k <= x[r].len().
                let (xl, xh) = unsafe {
                    (
                        _mm256_loadu_pd(x[r].as_ptr().add(i)),
                        _mm256_loadu_pd(x[r].as_ptr().add(i + 4)),
                    )
                };
                for c in 0..C {
                    lo[r][c] = _mm256_fmadd_pd(xl, wl[c], lo[r][c]);
                    hi[r][c] = _mm256_fmadd_pd(xh, wh[c], hi[r][c]);
                }
            }
            i += 8;
        }
        let mut out = [[0.0; C]; R];
        for r in 0..R {
            for c in 0..C {
                // h = [a0 + a4, a1 + a5, a2 + a6, a3 + a7], then
                // [h0 + h2, h1 + h3], then their sum.
                let h = _mm256_add_pd(lo[r][c], hi[r][c]);
                let h2 = _mm_add_pd(_mm256_castpd256_pd128(h), _mm256_extractf128_pd::<1>(h));
                let mut s = _mm_cvtsd_f64(_mm_add_sd(h2, _mm_unpackhi_pd(h2, h2)));
                for j in whole..k {
                    s = x[r][j].mul_add(w[c][j], s);
                }
                out[r][c] = s;
            }
        }
        out
    }

    /// [`super::Dots::dots`] for `f32`: the eight lanes of each sum in one
    /// vector.
    ///
    /// # Safety
    /// As [`dots_f64`].
    #[inline(always)]
    pub(super) unsafe fn dots_f32<const R: usize, const C: usize>(
        x: [&[f32]; R],
        w: [&[f32]; C],
        k: usize,
    ) -> [[f32; C]; R] {
        let whole = k - k % 8;
        let mut acc = [[_mm256_setzero_ps(); C]; R];
        let mut i = 0;
        while i < whole {
            let mut wv = [_mm256_setzero_ps(); C];
            for c in 0..C {
                // SAFETY: i + 8 <= k <= w[c].len().
                wv[c] = unsafe { _mm256_loadu_ps(w[c].as_ptr().add(i)) };
            }
            for r in 0..R {
                // SAFETY: i + 8 <= k <= x[r].len().
                let xv = unsafe { _mm256_loadu_ps(x[r].as_ptr().add(i)) };
                for c in 0..C {
                    acc[r][c] = _mm256_fmadd_ps(xv, wv[c], acc[r][c]);
                }
            }
            i += 8;
        }
        let mut out = [[0.0; C]; R];
        for r in 0..R {
            for c in 0..C {
                // h = [a0 + a4, a1 + a5, a2 + a6, a3 + a7], then
                // [h0 + h2, h1 + h3], then their sum.
                let a = acc[r][c];
                let h = _mm_add_ps(_mm256_castps256_ps128(a), _mm256_extractf128_ps::<1>(a));
                let h2 = _mm_add_ps(h, _mm_movehl_ps(h, h));
                let mut s = _mm_cvtss_f32(_mm_add_ss(h2, _mm_shuffle_ps::<0b01>(h2, h2)));
                for j in whole..k {
                    s = x[r][j].mul_add(w[c][j], s);
                }
                out[r][c] = s;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn numbers(n: usize, seed: u64) -> Vec<f64> {
        let mut s = seed;
        (0..n)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
            })
            .collect()
    }

    /// The vector form (where this CPU has it) gives the plain loops' sums
    /// to the bit, for both precisions, over lengths with and without a
    /// remainder.
    #[test]
    fn vector_and_plain_sums_are_the_same() {
        for k in [0, 1, 7, 8, 13, 128, 130] {
            let xs: Vec<Vec<f64>> = (0..4).map(|r| numbers(k, 1 + r)).collect();
            let ws: Vec<Vec<f64>> = (0..4).map(|c| numbers(k, 11 + c)).collect();
            let x = [&xs[0][..], &xs[1], &xs[2], &xs[3]];
            let w = [&ws[0][..], &ws[1], &ws[2], &ws[3]];
            let got = f64::dots(x, w);
            let want = portable(x, w, 0.0, f64::mul_add, |a, b| a + b);
            assert_eq!(
                got.map(|r| r.map(f64::to_bits)),
                want.map(|r| r.map(f64::to_bits))
            );
            let exact: f64 = xs[2].iter().zip(&ws[1]).map(|(a, b)| a * b).sum();
            assert!((got[2][1] - exact).abs() < 1e-12);

            let x32: Vec<Vec<f32>> = xs
                .iter()
                .map(|r| r.iter().map(|&v| v as f32).collect())
                .collect();
            let w32: Vec<Vec<f32>> = ws
                .iter()
                .map(|r| r.iter().map(|&v| v as f32).collect())
                .collect();
            let x = [&x32[0][..], &x32[1], &x32[2], &x32[3]];
            let w = [&w32[0][..], &w32[1], &w32[2], &w32[3]];
            let got = f32::dots(x, w);
            let want = portable(x, w, 0.0, f32::mul_add, |a, b| a + b);
            assert_eq!(
                got.map(|r| r.map(f32::to_bits)),
                want.map(|r| r.map(f32::to_bits))
            );
        }
    }
}
