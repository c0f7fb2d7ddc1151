//! The layers of the passes: a linear layer (few rows through
//! [`crate::small`], more through faer's product), biases, the hidden
//! layers' activation ([`crate::activation`]), softplus and the Gaussian
//! NLL's constant.

use faer::linalg::matmul::matmul;
use faer::{Accum, Par};

use crate::activation::{self, Activation};
use crate::layout::LinearShape;
use crate::scalar::{at_least, view, view_mut, Scalar};
use crate::small::{mul, transpose, Cols, SMALL_ROWS};

pub(crate) const HALF_LN_2PI: f64 = 0.918_938_533_204_672_8;

/// The activation after a layer, if any, and where its derivative goes.
pub(crate) struct Post<'a, T> {
    /// The hidden layers' activation; `None` after the output layer.
    pub(crate) act: Option<Activation>,
    /// Where a training pass keeps the derivative (a smooth activation's).
    pub(crate) deriv: Option<&'a mut Vec<T>>,
}

impl<'a, T: Scalar> Post<'a, T> {
    /// `act` after a hidden layer (the derivative kept in `deriv` when
    /// `grad`), nothing after the output layer.
    #[inline(always)]
    pub(crate) fn new(hidden: bool, act: Activation, grad: bool, deriv: &'a mut Vec<T>) -> Self {
        Post {
            act: hidden.then_some(act),
            deriv: (hidden && grad).then_some(deriv),
        }
    }

    /// Whether the ReLU is taken inside the product (fused).
    #[inline(always)]
    pub(crate) fn fused_relu(&self) -> bool {
        self.act == Some(Activation::Relu)
    }

    /// Applies a smooth activation to `o` (the ReLU was fused), keeping its
    /// derivative if asked.
    #[inline(always)]
    pub(crate) fn finish(self, o: &mut [T]) {
        let Some(act) = self.act.filter(|a| a.is_smooth()) else {
            return;
        };
        match self.deriv {
            Some(d) => activation::apply_with_derivative(act, o, at_least(d, o.len())),
            None => activation::apply(act, o),
        }
    }
}

/// `out = x w + b` for the column-major `x` of `n` rows, then `post`'s
/// activation; few rows go through the kernels of [`crate::small`]
/// (with `xt` as scratch), more through faer's product.
#[inline(always)]
pub(crate) fn linear_fwd<T: Scalar>(
    params: &[T],
    l: &LinearShape,
    x: &[T],
    n: usize,
    out: &mut Vec<T>,
    post: Post<'_, T>,
    xt: &mut Vec<T>,
) {
    let relu = post.fused_relu();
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
        post.finish(&mut out[..n * l.fan_out]);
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
    post.finish(&mut out[..n * l.fan_out]);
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
