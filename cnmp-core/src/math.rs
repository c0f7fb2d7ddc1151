//! The exponential and `ln(1 + x)` of the smooth activations, written
//! without branches or library calls so that a loop over a layer's output
//! vectorises (the C library's `exp` is one call per value, as long as the
//! few-row product it follows; see docs/RESULTS.md, issue 29).
//!
//! `exp`: Cody and Waite's reduction `x = k ln 2 + r`, `|r| <= ln 2 / 2`,
//! with `k` rounded by adding 1.5 * 2^52 (2^23 for `f32`), a Taylor
//! polynomial of `e^r` in Horner's form, and `2^k` made from its exponent
//! bits. The argument is clamped so that `2^k` stays a normal number.
//!
//! Every step is a fused multiply-add where one fits, as in the few-row
//! products ([`crate::small`]), so a result is the same on every CPU.
//!
//! `ln(1 + u)` for `u` in `[0, 1]`: `1 + u` (or `(1 + u) / 2` above
//! `sqrt 2`) is `(1 + w) / (1 - w)` with `|w| <= 0.1716`, and
//! `ln((1 + w) / (1 - w)) = 2 (w + w^3 / 3 + w^5 / 5 + ...)`.

/// Defines `e^x` for one float type: `x` clamped to `clamp`, `k = round(x
/// / ln 2)` in the low bits of `kf` (the sum with `shift`), `r = x - k ln
/// 2` with `ln 2` split in two (`ln2`), the Taylor polynomial of `e^r` in
/// Horner's form from its highest coefficient `top` down (`coefficients`,
/// one fused multiply-add each), times `2^k` made from the exponent bits
/// (`bias`, shifted by the mantissa's `bits`).
macro_rules! exp_of {
    (
        $(#[$doc:meta])*
        fn $name:ident($t:ty);
        clamp: $min:literal..=$max:literal,
        log2_e: $log2e:expr,
        ln2: ($hi:expr, $lo:expr),
        shift: $shift:expr,
        exponent: $bias:literal << $bits:literal,
        top: $top:expr,
        coefficients: [$($c:expr),* $(,)?] $(,)?
    ) => {
        $(#[$doc])*
        #[inline(always)]
        pub(crate) fn $name(x: $t) -> $t {
            let x = x.clamp($min, $max);
            let kf = x * $log2e + $shift;
            let k = kf - $shift;
            let r = (x - k * $hi) - k * $lo;
            let mut p: $t = $top;
            for c in [$($c),*] {
                p = p.mul_add(r, c);
            }
            let bits = kf
                .to_bits()
                .wrapping_sub($shift.to_bits())
                .wrapping_add($bias)
                << $bits;
            p * <$t>::from_bits(bits)
        }
    };
}

/// Defines `ln(1 + u)` for `u` in `[0, 1]` for one float type: `1 + u =
/// (1 + w) / (1 - w)` below `sqrt 2` (`u <= sqrt2_m1`), `2 (1 + w) / (1 -
/// w)` above, and `ln 2 + 2 w sum w^2k / (2k + 1)` (or without the `ln 2`)
/// in Horner's form in `w^2` from its highest coefficient `top` down.
macro_rules! ln_1p_unit_of {
    (
        $(#[$doc:meta])*
        fn $name:ident($t:ty);
        sqrt2_m1: $sqrt2_m1:expr,
        ln_2: $ln_2:expr,
        top: $top:expr,
        coefficients: [$($c:expr),* $(,)?] $(,)?
    ) => {
        $(#[$doc])*
        #[inline(always)]
        pub(crate) fn $name(u: $t) -> $t {
            let big = u > $sqrt2_m1;
            let (num, den, base) = if big {
                (u - 1.0, u + 3.0, $ln_2)
            } else {
                (u, u + 2.0, 0.0)
            };
            let w = num / den;
            let w2 = w * w;
            let mut p: $t = $top;
            for c in [$($c),*] {
                p = p.mul_add(w2, c);
            }
            base + 2.0 * w * p
        }
    };
}

exp_of! {
    /// `e^x` in `f64` (relative error below 2.5e-16 where the result is
    /// normal).
    fn exp_f64(f64);
    clamp: -708.0..=709.0,
    log2_e: std::f64::consts::LOG2_E,
    ln2: (6.931_471_803_691_238e-1, 1.908_214_929_270_587_7e-10),
    shift: 6_755_399_441_055_744.0f64, // 1.5 * 2^52
    exponent: 1023 << 52,
    // Taylor to r^13 / 13!: the next term is below 1.1e-17 for |r| <= 0.347.
    top: 1.0 / 6_227_020_800.0,
    coefficients: [
        1.0 / 479_001_600.0,
        1.0 / 39_916_800.0,
        1.0 / 3_628_800.0,
        1.0 / 362_880.0,
        1.0 / 40_320.0,
        1.0 / 5_040.0,
        1.0 / 720.0,
        1.0 / 120.0,
        1.0 / 24.0,
        1.0 / 6.0,
        0.5,
        1.0,
        1.0,
    ],
}

exp_of! {
    /// `e^x` in `f32` (relative error below 2 ulp where the result is normal).
    fn exp_f32(f32);
    clamp: -87.0..=88.0,
    log2_e: std::f32::consts::LOG2_E,
    ln2: (0.693_145_75, 1.428_606_8e-6),
    shift: 12_582_912.0f32, // 1.5 * 2^23
    exponent: 127 << 23,
    // Taylor to r^7 / 7!: the next term is below 5e-9 for |r| <= 0.347.
    top: 1.0 / 5_040.0,
    coefficients: [1.0 / 720.0, 1.0 / 120.0, 1.0 / 24.0, 1.0 / 6.0, 0.5, 1.0, 1.0],
}

const SQRT2_M1: f64 = std::f64::consts::SQRT_2 - 1.0;

ln_1p_unit_of! {
    /// `ln(1 + u)` in `f64` for `u` in `[0, 1]` (within 3e-17 plus 4 units
    /// in the last place).
    fn ln_1p_unit_f64(f64);
    sqrt2_m1: SQRT2_M1,
    ln_2: std::f64::consts::LN_2,
    // k = 0..=10; the next term is below 1e-18.
    top: 1.0 / 21.0,
    coefficients: [
        1.0 / 19.0,
        1.0 / 17.0,
        1.0 / 15.0,
        1.0 / 13.0,
        1.0 / 11.0,
        1.0 / 9.0,
        1.0 / 7.0,
        1.0 / 5.0,
        1.0 / 3.0,
        1.0,
    ],
}

ln_1p_unit_of! {
    /// `ln(1 + u)` in `f32` for `u` in `[0, 1]` (absolute error below 1.5e-7).
    fn ln_1p_unit_f32(f32);
    sqrt2_m1: SQRT2_M1 as f32,
    ln_2: std::f32::consts::LN_2,
    top: 1.0 / 9.0,
    coefficients: [1.0 / 7.0, 1.0 / 5.0, 1.0 / 3.0, 1.0],
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_is_within_two_ulp() {
        let mut worst = (0.0f64, 0.0f64);
        for i in -70_800..=70_899 {
            let x = i as f64 * 0.01 + 0.003_7;
            let (got, want) = (exp_f64(x), x.exp());
            let err = ((got - want) / want).abs();
            if err > worst.0 {
                worst = (err, x);
            }
            if x.abs() < 87.0 {
                let (g, w) = (exp_f32(x as f32), (x as f32).exp());
                assert!(((g - w) / w).abs() < 2.5e-7, "f32 at {x}: {g} vs {w}");
            }
        }
        assert!(worst.0 < 2.5e-16, "worst relative error {worst:?}");
        assert_eq!(exp_f64(0.0), 1.0);
        assert_eq!(exp_f32(0.0), 1.0);
        // Clamped ends: large, finite, positive, no infinities or NaN.
        assert!(exp_f64(-1e6) > 0.0 && exp_f64(-1e6) < 1e-300);
        assert!(exp_f64(1e6).is_finite() && exp_f64(1e6) > 1e307);
        assert!(exp_f32(-1e6) > 0.0 && exp_f32(1e6).is_finite());
        assert!(exp_f64(f64::NAN).is_nan());
    }

    #[test]
    fn ln_1p_is_exact_to_rounding() {
        for i in 0..=100_000 {
            let u = i as f64 * 1e-5;
            let (got, want) = (ln_1p_unit_f64(u), u.ln_1p());
            assert!(
                (got - want).abs() < 3e-17 + 4.5e-16 * want,
                "{u}: {got} vs {want}"
            );
            let (g, w) = (ln_1p_unit_f32(u as f32), (u as f32).ln_1p());
            assert!((g - w).abs() < 1.5e-7, "f32 {u}: {g} vs {w}");
        }
        assert_eq!(ln_1p_unit_f64(0.0), 0.0);
        assert!((ln_1p_unit_f64(1e-300) - 1e-300).abs() < 1e-315);
    }
}
