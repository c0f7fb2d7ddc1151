//! The small numeric pieces of the passes: the scalar types, matrix views,
//! a linear layer, biases, ReLU, softplus and the Gaussian NLL's constant.

use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};

use crate::layout::LinearShape;
use crate::small::{mul, transpose, Cols, SMALL_ROWS};

pub(crate) const HALF_LN_2PI: f64 = 0.918_938_533_204_672_8;

/// The floating-point types the forward pass runs in.
pub(crate) trait Scalar:
    faer::traits::ComplexField
    + Copy
    + PartialOrd
    + std::ops::AddAssign
    + std::ops::Add<Output = Self>
    + std::ops::Sub<Output = Self>
    + std::ops::Mul<Output = Self>
    + Send
    + Sync
    + 'static
{
    const ZERO: Self;
    fn of(x: f64) -> Self;
    /// `max(self, 0)`, NaN to 0.
    fn relu(self) -> Self;
    fn get(self) -> f64;
    /// `self * a + b`, rounded once.
    fn mul_add(self, a: Self, b: Self) -> Self;
}

impl Scalar for f64 {
    const ZERO: f64 = 0.0;
    fn of(x: f64) -> f64 {
        x
    }
    fn relu(self) -> f64 {
        self.max(0.0)
    }
    fn get(self) -> f64 {
        self
    }
    fn mul_add(self, a: f64, b: f64) -> f64 {
        f64::mul_add(self, a, b)
    }
}

impl Scalar for f32 {
    const ZERO: f32 = 0.0;
    fn of(x: f64) -> f32 {
        x as f32
    }
    fn relu(self) -> f32 {
        self.max(0.0)
    }
    fn get(self) -> f64 {
        f64::from(self)
    }
    fn mul_add(self, a: f32, b: f32) -> f32 {
        f32::mul_add(self, a, b)
    }
}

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

/// `out = x w + b` for the column-major `x` of `n` rows, and the ReLU of
/// it if `relu`; few rows go through the kernels of [`crate::small`]
/// (with `xt` as scratch), more through faer's product.
#[inline(always)]
pub(crate) fn linear_fwd<T: Scalar>(
    params: &[T],
    l: &LinearShape,
    x: &[T],
    n: usize,
    out: &mut Vec<T>,
    relu: bool,
    xt: &mut Vec<T>,
) {
    let b = &params[l.b..l.b + l.fan_out];
    if n <= SMALL_ROWS {
        transpose(x, n, l.fan_in, xt);
        let w = Cols {
            w: params,
            off: l.w,
            ld: l.fan_in,
            k: l.fan_in,
        };
        mul(
            xt,
            n,
            w,
            l.fan_out,
            Some(b),
            relu,
            at_least(out, n * l.fan_out),
        );
        return;
    }
    let w = view(&params[l.w..], l.fan_in, l.fan_out);
    let mut o = view_mut(out, n, l.fan_out);
    matmul(
        o.as_mut(),
        Accum::Replace,
        view(x, n, l.fan_in),
        w,
        T::of(1.0),
        Par::Seq,
    );
    add_bias(&mut out[..n * l.fan_out], n, b, relu);
}

/// Adds `b[j]` to column `j` of the column-major `rows x b.len()` matrix in
/// `o`, and takes the ReLU in the same pass if `relu`.
#[inline(always)]
pub(crate) fn add_bias<T: Scalar>(o: &mut [T], rows: usize, b: &[T], relu: bool) {
    for (col, &bj) in o.chunks_mut(rows.max(1)).zip(b) {
        if relu {
            for v in col {
                *v = (*v + bj).relu();
            }
        } else {
            for v in col {
                *v += bj;
            }
        }
    }
}

/// Zeroes the gradient where the ReLU output was zero.
#[inline(always)]
pub(crate) fn relu_mask<T: Scalar>(d: &mut [T], a: &[T]) {
    for (g, &a) in d.iter_mut().zip(a) {
        if a <= T::ZERO {
            *g = T::ZERO;
        }
    }
}

/// Writes the column sums of the column-major `rows x out.len()` matrix
/// `d` (the bias gradient) into `out`, each in eight partial sums so that
/// the additions vectorise instead of waiting on one another.
#[inline(always)]
pub(crate) fn col_sums<T: Scalar>(d: &[T], rows: usize, out: &mut [T]) {
    for (j, o) in out.iter_mut().enumerate() {
        let col = &d[j * rows..(j + 1) * rows];
        let chunks = col.chunks_exact(8);
        let tail = chunks.remainder();
        let mut acc = [T::ZERO; 8];
        for c in chunks {
            for l in 0..8 {
                acc[l] += c[l];
            }
        }
        let mut s =
            ((acc[0] + acc[4]) + (acc[2] + acc[6])) + ((acc[1] + acc[5]) + (acc[3] + acc[7]));
        for &v in tail {
            s += v;
        }
        *o = s;
    }
}

pub(crate) fn softplus(x: f64) -> f64 {
    x.max(0.0) + (-x.abs()).exp().ln_1p()
}

pub(crate) fn sigmoid(x: f64) -> f64 {
    if x >= 0.0 {
        1.0 / (1.0 + (-x).exp())
    } else {
        let e = x.exp();
        e / (1.0 + e)
    }
}
