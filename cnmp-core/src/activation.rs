//! The nonlinearity between hidden layers ([`Activation`]) and its
//! derivative, element by element over a layer's output, in loops the
//! compiler vectorises (the exponential and the logarithm are the
//! branch-free ones of [`crate::scalar`], not calls into the C library).

use serde::{Deserialize, Serialize};

use crate::scalar::Scalar;

/// The activation of every hidden layer of the encoder and the decoder.
///
/// A network of ReLUs is piecewise linear in its inputs, so a predicted
/// trajectory is a chain of straight segments whose velocity jumps at every
/// kink; the smooth activations make the predicted means and standard
/// deviations infinitely differentiable functions of the phase. Each one
/// is the PyTorch module of the same name with its default arguments,
/// except [`Activation::GeluTanh`] (`nn.GELU(approximate="tanh")`), and
/// the network's weights keep the names of the PyTorch reference's
/// `nn.Sequential` (`encoder.0.weight`, `encoder.2.weight`, ...) whichever
/// is used.
///
/// `Default` is [`Activation::Relu`], the thesis's (and model files that
/// record none were written with it); training's defaults choose
/// a smooth one (`cnmp_train::TrainConfig::default`).
///
/// ```
/// use cnmp_core::Activation;
/// let a: Activation = "silu".parse()?;
/// assert_eq!(a, Activation::Silu);
/// assert!(a.is_smooth() && !Activation::Relu.is_smooth());
/// assert_eq!(a.torch(), "nn.SiLU()");
/// # Ok::<(), cnmp_core::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Activation {
    /// `max(x, 0)`: the thesis's, and PyTorch's reference network's.
    #[default]
    Relu,
    /// `x sigmoid(x)` (also called swish).
    Silu,
    /// `x (1 + tanh(sqrt(2 / pi) (x + 0.044715 x^3))) / 2`, the tanh form
    /// of the Gaussian error linear unit.
    GeluTanh,
    /// `ln(1 + e^x)` (PyTorch's `nn.Softplus` switches to `x` above 20,
    /// a step of 2e-9; this one stays exact).
    Softplus,
    /// `tanh(x)`.
    Tanh,
}

impl Activation {
    /// Every activation, in documentation order.
    pub const ALL: [Activation; 5] = [
        Activation::Relu,
        Activation::Silu,
        Activation::GeluTanh,
        Activation::Softplus,
        Activation::Tanh,
    ];

    /// The name used on the command line and in model files.
    pub fn name(self) -> &'static str {
        match self {
            Activation::Relu => "relu",
            Activation::Silu => "silu",
            Activation::GeluTanh => "gelu-tanh",
            Activation::Softplus => "softplus",
            Activation::Tanh => "tanh",
        }
    }

    /// The PyTorch module that computes the same function.
    pub fn torch(self) -> &'static str {
        match self {
            Activation::Relu => "nn.ReLU()",
            Activation::Silu => "nn.SiLU()",
            Activation::GeluTanh => "nn.GELU(approximate=\"tanh\")",
            Activation::Softplus => "nn.Softplus()",
            Activation::Tanh => "nn.Tanh()",
        }
    }

    /// Whether the activation is infinitely differentiable (every one but
    /// [`Activation::Relu`]), and so are the network's predictions.
    pub fn is_smooth(self) -> bool {
        self != Activation::Relu
    }

    /// The activation of `x` (in `f64`, with the same formulas as the
    /// passes; for tests and for readers).
    pub fn eval(self, x: f64) -> f64 {
        value(self, x)
    }

    /// The derivative of the activation at `x` (ReLU's is 0 at 0).
    pub fn derivative(self, x: f64) -> f64 {
        value_and_derivative(self, x).1
    }
}

display_and_parse_by_name!(
    Activation,
    "activation",
    "relu, silu, gelu-tanh, softplus or tanh"
);

/// `sqrt(2 / pi)`, GELU's scale.
const GELU_C: f64 = 0.797_884_560_802_865_4;
/// GELU's cubic coefficient.
const GELU_A: f64 = 0.044_715;

/// The logistic function from `e = exp(-|x|)`, without overflow.
#[inline(always)]
fn sigmoid_of<T: Scalar>(x: T, e: T) -> T {
    let one = T::of(1.0);
    let r = one / (one + e);
    if x >= T::ZERO {
        r
    } else {
        e * r
    }
}

/// `tanh(x)` from `e = exp(-2 |x|)`.
#[inline(always)]
fn tanh_of<T: Scalar>(x: T, e: T) -> T {
    let one = T::of(1.0);
    let t = (one - e) / (one + e);
    if x >= T::ZERO {
        t
    } else {
        T::ZERO - t
    }
}

/// The activation of one value.
#[inline(always)]
fn value<T: Scalar>(a: Activation, x: T) -> T {
    let one = T::of(1.0);
    match a {
        Activation::Relu => x.relu(),
        Activation::Silu => x * sigmoid_of(x, (T::ZERO - x.abs()).exp()),
        Activation::GeluTanh => {
            let x2 = x * x;
            let u = T::of(GELU_C) * x.mul_add(T::of(GELU_A) * x2, x);
            let t = tanh_of(u, (T::of(-2.0) * u.abs()).exp());
            T::of(0.5) * x * (one + t)
        }
        Activation::Softplus => x.relu() + (T::ZERO - x.abs()).exp().ln_1p_unit(),
        Activation::Tanh => tanh_of(x, (T::of(-2.0) * x.abs()).exp()),
    }
}

/// The activation of one value and its derivative, sharing the
/// exponential.
#[inline(always)]
fn value_and_derivative<T: Scalar>(a: Activation, x: T) -> (T, T) {
    let one = T::of(1.0);
    match a {
        Activation::Relu => {
            let y = x.relu();
            (y, if x > T::ZERO { one } else { T::ZERO })
        }
        Activation::Silu => {
            let s = sigmoid_of(x, (T::ZERO - x.abs()).exp());
            (x * s, s * x.mul_add(one - s, one))
        }
        Activation::GeluTanh => {
            let x2 = x * x;
            let u = T::of(GELU_C) * x.mul_add(T::of(GELU_A) * x2, x);
            let t = tanh_of(u, (T::of(-2.0) * u.abs()).exp());
            let half = T::of(0.5);
            let du = T::of(GELU_C) * x2.mul_add(T::of(3.0 * GELU_A), one);
            let d = half * (one + t) + half * x * (one - t * t) * du;
            (half * x * (one + t), d)
        }
        Activation::Softplus => {
            let e = (T::ZERO - x.abs()).exp();
            (x.relu() + e.ln_1p_unit(), sigmoid_of(x, e))
        }
        Activation::Tanh => {
            let t = tanh_of(x, (T::of(-2.0) * x.abs()).exp());
            (t, one - t * t)
        }
    }
}

/// Expands the loop macro `$each` once per activation, each with the
/// activation a constant, and runs the one of `$a`: the loop then
/// vectorises without a dispatch per element.
macro_rules! with_known {
    ($a:expr, $each:ident) => {
        match $a {
            Activation::Relu => $each!(Activation::Relu),
            Activation::Silu => $each!(Activation::Silu),
            Activation::GeluTanh => $each!(Activation::GeluTanh),
            Activation::Softplus => $each!(Activation::Softplus),
            Activation::Tanh => $each!(Activation::Tanh),
        }
    };
}

/// Replaces every value of `v` by its activation.
#[inline(always)]
pub(crate) fn apply<T: Scalar>(a: Activation, v: &mut [T]) {
    // `for` loops, not `Iterator::for_each`: a closure passed to
    // `for_each` was compiled out of line, without the FMA of the caller
    // ([`crate::small::simd`]), and every `mul_add` of the exponential
    // became a call into the library's `fma` (a SiLU network's 513-phase
    // prediction took ten times a ReLU one's; docs/RESULTS.md).
    macro_rules! each {
        ($act:expr) => {
            for x in v.iter_mut() {
                *x = value($act, *x);
            }
        };
    }
    with_known!(a, each)
}

/// Replaces every value of `v` by its activation and writes the
/// derivative there into `d` (the same length), for the backward pass.
#[inline(always)]
pub(crate) fn apply_with_derivative<T: Scalar>(a: Activation, v: &mut [T], d: &mut [T]) {
    // One loop per activation, each with the activation known, so that
    // each vectorises without a dispatch per element.
    macro_rules! each {
        ($act:expr) => {
            for (x, g) in v.iter_mut().zip(d.iter_mut()) {
                (*x, *g) = value_and_derivative($act, *x);
            }
        };
    }
    with_known!(a, each)
}

/// The gradient at a layer's input from the gradient `g` at its output:
/// multiplied by the derivative `d` the forward pass kept, or, for ReLU,
/// zeroed where the output `a` was zero (no derivative is kept for it).
#[inline(always)]
pub(crate) fn backward<T: Scalar>(act: Activation, g: &mut [T], a: &[T], d: &[T]) {
    if act == Activation::Relu {
        for (g, &a) in g.iter_mut().zip(a) {
            if a <= T::ZERO {
                *g = T::ZERO;
            }
        }
    } else {
        for (g, &d) in g.iter_mut().zip(d) {
            *g *= d;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn exact(a: Activation, x: f64) -> f64 {
        match a {
            Activation::Relu => x.max(0.0),
            Activation::Silu => x / (1.0 + (-x).exp()),
            Activation::GeluTanh => 0.5 * x * (1.0 + (GELU_C * (x + GELU_A * x * x * x)).tanh()),
            Activation::Softplus => x.max(0.0) + (-x.abs()).exp().ln_1p(),
            Activation::Tanh => x.tanh(),
        }
    }

    fn grid() -> Vec<f64> {
        let mut xs: Vec<f64> = (-4000..=4000).map(|i| i as f64 * 0.01).collect();
        xs.extend([
            -800.0, -100.0, -30.0, 1e-12, -1e-12, 0.0, 30.0, 100.0, 800.0,
        ]);
        xs
    }

    #[test]
    fn values_match_the_library_functions() {
        for a in Activation::ALL {
            for x in grid() {
                let (want, got) = (exact(a, x), a.eval(x));
                assert!(
                    (got - want).abs() <= 4e-16 * (1.0 + want.abs()),
                    "{a} at {x}: {got} vs {want}"
                );
                let mut v = [x as f32];
                apply(a, &mut v);
                assert!(
                    (f64::from(v[0]) - want).abs() <= 3e-7 * (1.0 + want.abs()),
                    "{a} f32 at {x}: {} vs {want}",
                    v[0]
                );
            }
        }
    }

    #[test]
    fn derivatives_match_finite_differences() {
        for a in Activation::ALL.into_iter().filter(|a| a.is_smooth()) {
            for x in grid().into_iter().filter(|x| x.abs() < 50.0) {
                let h = 1e-5;
                let fd = (exact(a, x + h) - exact(a, x - h)) / (2.0 * h);
                let d = a.derivative(x);
                assert!((d - fd).abs() < 1e-9, "{a} at {x}: {d} vs {fd}");
                let (mut v, mut g) = ([x as f32], [0.0f32]);
                apply_with_derivative(a, &mut v, &mut g);
                assert!((f64::from(g[0]) - d).abs() < 1e-6, "{a} f32 at {x}");
                assert_eq!(v[0], {
                    let mut w = [x as f32];
                    apply(a, &mut w);
                    w[0]
                });
            }
        }
        assert_eq!(Activation::Relu.derivative(0.0), 0.0);
        assert_eq!(Activation::Relu.derivative(0.5), 1.0);
    }

    #[test]
    fn names_round_trip() {
        for a in Activation::ALL {
            assert_eq!(a.name().parse::<Activation>().unwrap(), a);
            assert_eq!(
                serde_json::to_string(&a).unwrap(),
                format!("\"{}\"", a.name())
            );
        }
        let e = "swish".parse::<Activation>().unwrap_err().to_string();
        assert!(e.contains("swish") && e.contains("silu"), "{e}");
    }
}
