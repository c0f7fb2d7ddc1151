//! The Adam update of one block of parameters, per precision and per
//! instruction set (chosen at run time).
//!
//! Per parameter the update reads the gradient, reads and writes the value
//! and the two moments, and needs a square root and a division. In f64 the
//! square root and the division are the slow part on cores with AVX2 only
//! (each is one vector per several cycles, not pipelined), so:
//! - with AVX-512 the reciprocal square root and the reciprocal are taken
//!   from the 14-bit estimates (`vrsqrt14pd`, `vrcp14pd`), refined by
//!   Newton steps to within a few units in the last place of the plain
//!   update, all on the fused multiply-add ports;
//! - with AVX2 and FMA, the plain formula, vectorised (`vsqrtpd`,
//!   `vdivpd`);
//! - otherwise the plain formula in scalar code.
//!
//! Moments below [`AdamFloat::TINY_MOMENT`](super::AdamFloat) and
//! gradients below `TINY_GRAD` are flushed to 0 in every path, so that no
//! value becomes subnormal (a slow path on many cores).

use super::AdamFloat;

/// The per-step constants of the update.
#[derive(Clone, Copy, Debug)]
pub struct Coefficients<T> {
    pub(super) beta1: T,
    pub(super) beta2: T,
    pub(super) b1c: T,
    pub(super) b2c: T,
    pub(super) step: T,
    pub(super) inv_sqrt_bc2: T,
    pub(super) eps: T,
}

/// The update of one block, for one precision.
pub trait Kernel: Sized {
    /// Updates `p`, `m` and `v` (all as long as `p`) with the gradient `g`:
    /// with AVX-512 where the CPU has it, else with AVX2 and FMA, else in
    /// scalar code.
    fn update(p: &mut [Self], g: &[Self], m: &mut [Self], v: &mut [Self], k: Coefficients<Self>)
    where
        Self: AdamFloat,
    {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                // SAFETY: the CPU has the features `AVX512` is compiled for.
                #[allow(unsafe_code)]
                unsafe {
                    (Self::AVX512)(p, g, m, v, k)
                };
                return;
            }
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                // SAFETY: the CPU has the features `update_avx2` is compiled for.
                #[allow(unsafe_code)]
                unsafe {
                    update_avx2(p, g, m, v, k)
                };
                return;
            }
        }
        plain(p, g, m, v, k);
    }

    /// The AVX-512 update of this precision, for a CPU with AVX-512F.
    #[cfg(target_arch = "x86_64")]
    #[allow(unsafe_code)]
    const AVX512: Avx512Update<Self>;
}

/// An AVX-512 update (unsafe: only for a CPU with AVX-512F).
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
type Avx512Update<T> = unsafe fn(&mut [T], &[T], &mut [T], &mut [T], Coefficients<T>);

impl Kernel for f64 {
    #[cfg(target_arch = "x86_64")]
    const AVX512: Avx512Update<f64> = avx512_f64::update;
}

impl Kernel for f32 {
    #[cfg(target_arch = "x86_64")]
    const AVX512: Avx512Update<f32> = avx512_f32::update;
}

/// Zero where `|x|` is below `tiny`; a select, so the loop vectorises.
#[inline(always)]
fn flush<T: AdamFloat>(x: T, tiny: T) -> T {
    if x.abs() < tiny {
        T::default()
    } else {
        x
    }
}

/// The update as PyTorch writes it, over equal-length slices, written so
/// that it vectorises.
#[inline(always)]
pub(super) fn plain<T: AdamFloat>(
    p: &mut [T],
    g: &[T],
    m: &mut [T],
    v: &mut [T],
    k: Coefficients<T>,
) {
    let n = p.len();
    let (g, m, v) = (&g[..n], &mut m[..n], &mut v[..n]);
    for i in 0..n {
        let gi = flush(g[i], T::TINY_GRAD);
        let mi = flush(k.beta1 * m[i] + k.b1c * gi, T::TINY_MOMENT);
        let vi = flush(k.beta2 * v[i] + k.b2c * gi * gi, T::TINY_MOMENT);
        m[i] = mi;
        v[i] = vi;
        p[i] -= k.step * mi / (vi.sqrt() * k.inv_sqrt_bc2 + k.eps);
    }
}

/// [`plain`] compiled for AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[allow(unsafe_code)]
unsafe fn update_avx2<T: AdamFloat>(
    p: &mut [T],
    g: &[T],
    m: &mut [T],
    v: &mut [T],
    k: Coefficients<T>,
) {
    plain(p, g, m, v, k)
}

/// The AVX-512 update, written once for both widths. It expands in a
/// module that names the float `F`, its lanes per vector `LANES` and their
/// mask type `Mask`, the `_mm512_*` intrinsics of that width by short
/// names (`add` for `_mm512_add_pd` or `_mm512_add_ps`, ...), how many
/// Newton steps the 14-bit estimates need (`NEWTON_STEPS`) and whether the
/// square root takes a Heron correction (`HERON`).
#[cfg(target_arch = "x86_64")]
macro_rules! avx512_update {
    () => {
        /// The update, `LANES` parameters at a time (the last few under a
        /// mask), with the square root and the division replaced by
        /// refined estimates (see the kernel module's notes).
        #[target_feature(enable = "avx512f")]
        #[allow(unsafe_code)]
        pub(super) unsafe fn update(
            p: &mut [F],
            g: &[F],
            m: &mut [F],
            v: &mut [F],
            k: super::Coefficients<F>,
        ) {
            use super::AdamFloat;
            use std::arch::x86_64::_CMP_GE_OQ;
            let n = p.len();
            let (g, m, v) = (&g[..n], &mut m[..n], &mut v[..n]);
            let b1 = set1(k.beta1);
            let b2 = set1(k.beta2);
            let b1c = set1(k.b1c);
            let b2c = set1(k.b2c);
            let step = set1(k.step);
            let c = set1(k.inv_sqrt_bc2);
            let eps = set1(k.eps);
            let tiny_g = set1(F::TINY_GRAD);
            let tiny_m = set1(F::TINY_MOMENT);
            let half = set1(0.5);
            let three_halves = set1(1.5);
            let one = set1(1.0);
            let mut i = 0;
            while i < n {
                // The last chunk of fewer than LANES is loaded and stored
                // under a mask, so every parameter is computed alike
                // wherever a block starts.
                let lanes: Mask = if n - i >= LANES {
                    Mask::MAX
                } else {
                    (1 << (n - i)) - 1
                };
                // SAFETY: the mask covers only indices below n, in every slice.
                let (pp, gp, mp, vp) = (
                    p.as_mut_ptr().add(i),
                    g.as_ptr().add(i),
                    m.as_mut_ptr().add(i),
                    v.as_mut_ptr().add(i),
                );
                let gi = maskz_loadu(lanes, gp);
                let gi = maskz_mov(cmp_mask::<_CMP_GE_OQ>(abs(gi), tiny_g), gi);
                // The moments rounded as the plain update rounds them (no fusing).
                let mi = add(mul(b1, maskz_loadu(lanes, mp)), mul(b1c, gi));
                let mi = maskz_mov(cmp_mask::<_CMP_GE_OQ>(abs(mi), tiny_m), mi);
                let vi = add(mul(b2, maskz_loadu(lanes, vp)), mul(mul(b2c, gi), gi));
                let live = cmp_mask::<_CMP_GE_OQ>(vi, tiny_m);
                let vi = maskz_mov(live, vi);
                mask_storeu(mp, lanes, mi);
                mask_storeu(vp, lanes, vi);
                // 1/sqrt(v): 14 bits, then Newton steps (each doubles the bits).
                let h = mul(half, vi);
                let mut y = rsqrt14(vi);
                for _ in 0..NEWTON_STEPS {
                    let hy = mul(h, y);
                    y = mul(y, fnmadd(hy, y, three_halves));
                }
                // sqrt(v) = v / sqrt(v), with a Heron correction on its
                // residual where `HERON`; 0 where v is 0.
                let s = mul(vi, y);
                let s = if HERON {
                    fmadd(mul(half, y), fnmadd(s, s, vi), s)
                } else {
                    s
                };
                let s = maskz_mov(live, s);
                // 1/d for d = sqrt(v) c + eps: 14 bits, then Newton steps.
                let d = fmadd(s, c, eps);
                let mut r = rcp14(d);
                for _ in 0..NEWTON_STEPS {
                    r = fmadd(r, fnmadd(d, r, one), r);
                }
                let pi = maskz_loadu(lanes, pp);
                let pi = fnmadd(mul(step, mi), r, pi);
                mask_storeu(pp, lanes, pi);
                i += LANES;
            }
        }
    };
}

/// The f64 update, eight parameters at a time: two Newton steps on each
/// estimate (28, then 53+ bits) and a Heron correction of the square root.
#[cfg(target_arch = "x86_64")]
mod avx512_f64 {
    use std::arch::x86_64::{
        __mmask8 as Mask, _mm512_abs_pd as abs, _mm512_add_pd as add,
        _mm512_cmp_pd_mask as cmp_mask, _mm512_fmadd_pd as fmadd, _mm512_fnmadd_pd as fnmadd,
        _mm512_mask_storeu_pd as mask_storeu, _mm512_maskz_loadu_pd as maskz_loadu,
        _mm512_maskz_mov_pd as maskz_mov, _mm512_mul_pd as mul, _mm512_rcp14_pd as rcp14,
        _mm512_rsqrt14_pd as rsqrt14, _mm512_set1_pd as set1,
    };
    type F = f64;
    const LANES: usize = 8;
    const NEWTON_STEPS: usize = 2;
    const HERON: bool = true;
    avx512_update!();
}

/// The f32 update, sixteen parameters at a time: the 14-bit estimates need
/// one Newton step each for the 24 bits of `f32`, and no Heron correction.
#[cfg(target_arch = "x86_64")]
mod avx512_f32 {
    use std::arch::x86_64::{
        __mmask16 as Mask, _mm512_abs_ps as abs, _mm512_add_ps as add,
        _mm512_cmp_ps_mask as cmp_mask, _mm512_fmadd_ps as fmadd, _mm512_fnmadd_ps as fnmadd,
        _mm512_mask_storeu_ps as mask_storeu, _mm512_maskz_loadu_ps as maskz_loadu,
        _mm512_maskz_mov_ps as maskz_mov, _mm512_mul_ps as mul, _mm512_rcp14_ps as rcp14,
        _mm512_rsqrt14_ps as rsqrt14, _mm512_set1_ps as set1,
    };
    type F = f32;
    const LANES: usize = 16;
    const NEWTON_STEPS: usize = 1;
    const HERON: bool = false;
    avx512_update!();
}

#[cfg(test)]
mod tests {
    use super::*;

    fn coefficients(t: i32) -> Coefficients<f64> {
        let (beta1, beta2) = (0.9f64, 0.999f64);
        Coefficients {
            beta1,
            beta2,
            b1c: 1.0 - beta1,
            b2c: 1.0 - beta2,
            step: 1e-3 / (1.0 - beta1.powi(t)),
            inv_sqrt_bc2: 1.0 / (1.0 - beta2.powi(t)).sqrt(),
            eps: 1e-8,
        }
    }

    /// The dispatched update against the plain formula over moments and
    /// gradients of every scale (0 and tiny ones among them), in both
    /// precisions: the moments agree exactly, the parameters within 4 units
    /// in the last place (of the value or of its change).
    #[test]
    fn every_path_agrees_with_the_plain_update() {
        let n = 1003;
        let mut s = 12345u64;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut scaled = |i: usize| {
            let e = -30.0 * rnd();
            let x = (rnd() - 0.5) * 10f64.powf(e);
            if i.is_multiple_of(17) {
                0.0
            } else if i.is_multiple_of(29) {
                1e-170
            } else {
                x
            }
        };
        let g: Vec<f64> = (0..n).map(&mut scaled).collect();
        let m0: Vec<f64> = (0..n).map(&mut scaled).collect();
        let v0: Vec<f64> = (0..n).map(|i| scaled(i).abs()).collect();
        let p0: Vec<f64> = (0..n).map(|i| (i as f64 - 500.0) * 1e-3).collect();
        for t in [1, 2, 10, 10_000] {
            let k = coefficients(t);
            let (mut p, mut m, mut v) = (p0.clone(), m0.clone(), v0.clone());
            <f64 as Kernel>::update(&mut p, &g, &mut m, &mut v, k);
            let (mut q, mut mq, mut vq) = (p0.clone(), m0.clone(), v0.clone());
            plain(&mut q, &g, &mut mq, &mut vq, k);
            assert_eq!(m, mq);
            assert_eq!(v, vq);
            for (i, (a, b)) in p.iter().zip(&q).enumerate() {
                let scale = b.abs().max((b - p0[i]).abs());
                let ulp = (scale * f64::EPSILON).max(f64::MIN_POSITIVE);
                assert!((a - b).abs() <= 4.0 * ulp, "{i}: {a} vs {b} (t {t})");
            }
            // The same in single precision (moments above its flush level).
            let to = |x: &[f64]| -> Vec<f32> { x.iter().map(|&x| x as f32).collect() };
            let k32 = Coefficients {
                beta1: k.beta1 as f32,
                beta2: k.beta2 as f32,
                b1c: k.b1c as f32,
                b2c: k.b2c as f32,
                step: k.step as f32,
                inv_sqrt_bc2: k.inv_sqrt_bc2 as f32,
                eps: k.eps as f32,
            };
            let g32 = to(&g);
            let (mut p, mut m, mut v) = (to(&p0), to(&m0), to(&v0));
            <f32 as Kernel>::update(&mut p, &g32, &mut m, &mut v, k32);
            let (mut q, mut mq, mut vq) = (to(&p0), to(&m0), to(&v0));
            plain(&mut q, &g32, &mut mq, &mut vq, k32);
            assert_eq!(m, mq);
            assert_eq!(v, vq);
            for (i, (a, b)) in p.iter().zip(&q).enumerate() {
                // In units of the last place of the value or of its change,
                // whichever is larger (a change can cancel the value).
                let scale = b.abs().max((b - p0[i] as f32).abs());
                let ulp = (scale * f32::EPSILON).max(f32::MIN_POSITIVE);
                assert!((a - b).abs() <= 4.0 * ulp, "{i}: {a} vs {b} (t {t}, f32)");
            }
        }
    }
}
