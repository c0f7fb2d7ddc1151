//! The precisions a network computes in ([`Scalar`]: `f64` and `f32`), and
//! matrix views over the flat buffers of the passes.

use std::cell::RefCell;
use std::thread::LocalKey;

use faer::{MatMut, MatRef};

use crate::dots::Dots;
use crate::math;
use crate::precision::Precision;
use crate::workspace::Workspace;

mod sealed {
    /// Only the precisions of this crate are [`Scalar`](super::Scalar)s.
    #[allow(unreachable_pub)]
    pub trait Sealed {}
    impl Sealed for f64 {}
    impl Sealed for f32 {}
}

/// The floating-point precisions a [`Cnmp`](crate::Cnmp) computes in:
/// `f64` (the default, as trained) and `f32` (twice the SIMD width, half
/// the memory traffic). Model files hold `f64` weights either way; a model
/// in another precision is [`Cnmp::cast`](crate::Cnmp::cast) of one.
///
/// Sealed: the passes' kernels are written for these two types.
pub trait Scalar:
    sealed::Sealed
    + Dots
    + faer::traits::ComplexField
    + Copy
    + PartialOrd
    + std::ops::AddAssign
    + std::ops::Add<Output = Self>
    + std::ops::Sub<Output = Self>
    + std::ops::Mul<Output = Self>
    + std::ops::Div<Output = Self>
    + Send
    + Sync
    + 'static
{
    /// The runtime name of this precision.
    const PRECISION: Precision;
    /// Zero.
    const ZERO: Self;
    /// `x` rounded to this precision.
    fn of(x: f64) -> Self;
    /// The value in `f64` (exact).
    fn get(self) -> f64;
    /// `max(self, 0)`, NaN to 0.
    fn relu(self) -> Self;
    /// `self * a + b`, rounded once.
    fn mul_add(self, a: Self, b: Self) -> Self;
    /// `|self|`.
    fn abs(self) -> Self;
    /// `e^self`, within two units in the last place, without branches or
    /// library calls so that a loop of them vectorises (the crate's `math` module);
    /// arguments below about -708 (f64) or -87 (f32) give the smallest
    /// normal number's order instead of a subnormal or zero.
    fn exp(self) -> Self;
    /// `ln(1 + self)` for `self` in `[0, 1]`, vectorisable as [`Scalar::exp`].
    fn ln_1p_unit(self) -> Self;
    /// Runs `f` with this thread's workspace of this precision (a fresh one
    /// when `f` is already running on this thread, as a predictor nested
    /// in another does).
    #[doc(hidden)]
    fn with_workspace<R>(f: impl FnOnce(&mut Workspace<Self>) -> R) -> R;
}

thread_local! {
    static WORKSPACE_F64: RefCell<Workspace<f64>> = RefCell::new(Workspace::default());
    static WORKSPACE_F32: RefCell<Workspace<f32>> = RefCell::new(Workspace::default());
}

/// `f` with the workspace in `key`, or with a fresh one while that one is
/// borrowed.
fn with_local<T: 'static, R>(
    key: &'static LocalKey<RefCell<Workspace<T>>>,
    f: impl FnOnce(&mut Workspace<T>) -> R,
) -> R {
    key.with(|ws| match ws.try_borrow_mut() {
        Ok(mut ws) => f(&mut ws),
        Err(_) => f(&mut Workspace::default()),
    })
}

/// Implements [`Scalar`] for the float `$t`, its runtime name
/// `Precision::$precision`, its thread's workspace `$workspace` and its
/// `math` functions.
macro_rules! impl_scalar {
    ($t:ident, $precision:ident, $workspace:ident, $exp:ident, $ln_1p_unit:ident) => {
        impl Scalar for $t {
            const PRECISION: Precision = Precision::$precision;
            const ZERO: $t = 0.0;
            fn of(x: f64) -> $t {
                x as $t
            }
            fn get(self) -> f64 {
                f64::from(self)
            }
            fn relu(self) -> $t {
                self.max(0.0)
            }
            fn mul_add(self, a: $t, b: $t) -> $t {
                $t::mul_add(self, a, b)
            }
            #[inline(always)]
            fn abs(self) -> $t {
                $t::abs(self)
            }
            #[inline(always)]
            fn exp(self) -> $t {
                math::$exp(self)
            }
            #[inline(always)]
            fn ln_1p_unit(self) -> $t {
                math::$ln_1p_unit(self)
            }
            fn with_workspace<R>(f: impl FnOnce(&mut Workspace<$t>) -> R) -> R {
                with_local(&$workspace, f)
            }
        }
    };
}

impl_scalar!(f64, F64, WORKSPACE_F64, exp_f64, ln_1p_unit_f64);
impl_scalar!(f32, F32, WORKSPACE_F32, exp_f32, ln_1p_unit_f32);

#[inline(always)]
pub(crate) fn view<T>(buf: &[T], rows: usize, cols: usize) -> MatRef<'_, T> {
    MatRef::from_column_major_slice(&buf[..rows * cols], rows, cols)
}

#[inline(always)]
pub(crate) fn view_mut<T: Scalar>(buf: &mut Vec<T>, rows: usize, cols: usize) -> MatMut<'_, T> {
    MatMut::from_column_major_slice_mut(at_least(buf, rows * cols), rows, cols)
}

/// The first `len` entries of `buf`, grown with zeros if shorter.
#[inline(always)]
pub(crate) fn at_least<T: Scalar>(buf: &mut Vec<T>, len: usize) -> &mut [T] {
    if buf.len() < len {
        buf.resize(len, T::ZERO);
    }
    &mut buf[..len]
}
