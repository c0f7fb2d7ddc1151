//! The Adam optimiser over a flat parameter vector.

use serde::{Deserialize, Serialize};

use cnmp_core::{BlockUpdate, Scalar};

use crate::error::{Error, Result};

/// Adam settings (PyTorch defaults except the learning rate, thesis 1e-4).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AdamConfig {
    /// Learning rate.
    pub lr: f64,
    /// First-moment decay.
    pub beta1: f64,
    /// Second-moment decay.
    pub beta2: f64,
    /// Added to the denominator.
    pub eps: f64,
}

impl AdamConfig {
    /// Checks every setting: a positive, finite rate, decays in [0, 1) and a
    /// positive, finite eps.
    pub fn validate(&self) -> Result<()> {
        let bad = |name, reason: &str| {
            Err(Error::InvalidSetting {
                name,
                reason: reason.into(),
            })
        };
        if !(self.lr > 0.0 && self.lr.is_finite()) {
            return bad("lr", "must be positive and finite");
        }
        if !((0.0..1.0).contains(&self.beta1) && (0.0..1.0).contains(&self.beta2)) {
            return bad("adam", "beta1 and beta2 must be in [0, 1)");
        }
        if !(self.eps > 0.0 && self.eps.is_finite()) {
            return bad("adam", "eps must be positive and finite");
        }
        Ok(())
    }
}

impl Default for AdamConfig {
    fn default() -> Self {
        AdamConfig {
            lr: 1e-4,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
        }
    }
}

/// The precisions [`Adam`] runs in: the network's ([`Scalar`]: `f64`,
/// `f32`), with what the update needs besides.
pub trait AdamFloat:
    Scalar + std::ops::Div<Output = Self> + std::ops::SubAssign + Default + kernel::Kernel
{
    /// Gradients smaller than this (in magnitude) count as 0: their square
    /// would be subnormal.
    const TINY_GRAD: Self;
    /// Moments smaller than this count as 0, so that a moment decaying
    /// where the gradient stays 0 (a dead ReLU unit) never becomes
    /// subnormal: subnormal arithmetic takes a slow path on many cores,
    /// and a moment this small
    /// moves its parameter by less than the parameter's rounding.
    const TINY_MOMENT: Self;
    /// The square root.
    fn sqrt(self) -> Self;
}

mod kernel;
use kernel::Coefficients;

impl AdamFloat for f64 {
    const TINY_GRAD: f64 = 1e-150;
    const TINY_MOMENT: f64 = 1e-200;
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
}

impl AdamFloat for f32 {
    const TINY_GRAD: f32 = 1e-17;
    const TINY_MOMENT: f32 = 1e-30;
    fn sqrt(self) -> f32 {
        f32::sqrt(self)
    }
}

/// Adam state: moment estimates and step count, in precision `T`.
#[derive(Clone, Debug, PartialEq)]
pub struct Adam<T = f64> {
    /// Settings.
    pub config: AdamConfig,
    /// First moments.
    pub m: Vec<T>,
    /// Second moments.
    pub v: Vec<T>,
    /// Steps taken.
    pub t: u64,
}

impl<T: AdamFloat> Adam<T> {
    /// Fresh state for `n` parameters.
    pub fn new(config: AdamConfig, n: usize) -> Self {
        Adam {
            config,
            m: vec![T::default(); n],
            v: vec![T::default(); n],
            t: 0,
        }
    }

    /// The same state in precision `U` (moments rounded to it).
    pub fn convert<U: AdamFloat>(&self) -> Adam<U> {
        let to = |x: &[T]| x.iter().map(|&x| U::of(x.get())).collect();
        Adam {
            config: self.config,
            m: to(&self.m),
            v: to(&self.v),
            t: self.t,
        }
    }

    /// One update of `params` with `grad`, at learning rate `lr`.
    pub fn step(&mut self, params: &mut [T], grad: &[T], lr: f64) {
        assert_eq!(params.len(), grad.len(), "one gradient entry per parameter");
        assert_eq!(
            params.len(),
            self.m.len(),
            "optimiser state sized for the parameters"
        );
        self.begin_step(lr).update(0, params, grad);
    }

    /// Starts a step at learning rate `lr`: the step count goes up and the
    /// returned update takes the gradient block by block
    /// ([`cnmp_core::Cnmp::train_step`]). Every parameter must be updated
    /// once before the next step.
    pub fn begin_step(&mut self, lr: f64) -> AdamStep<'_, T> {
        self.t += 1;
        let AdamConfig {
            beta1, beta2, eps, ..
        } = self.config;
        let t = self.t as i32;
        AdamStep {
            m: &mut self.m,
            v: &mut self.v,
            k: Coefficients {
                beta1: T::of(beta1),
                beta2: T::of(beta2),
                b1c: T::of(1.0 - beta1),
                b2c: T::of(1.0 - beta2),
                step: T::of(lr / (1.0 - beta1.powi(t))),
                inv_sqrt_bc2: T::of(1.0 / (1.0 - beta2.powi(t)).sqrt()),
                eps: T::of(eps),
            },
        }
    }
}

/// One step of [`Adam`] in progress, updating blocks of parameters as the
/// backward pass hands them over.
#[derive(Debug)]
pub struct AdamStep<'a, T> {
    m: &'a mut [T],
    v: &'a mut [T],
    k: Coefficients<T>,
}

impl<T: AdamFloat> cnmp_core::BlockUpdate<T> for AdamStep<'_, T> {
    #[inline]
    fn update(&mut self, offset: usize, params: &mut [T], grad: &[T]) {
        let n = params.len();
        let (m, v) = (
            &mut self.m[offset..offset + n],
            &mut self.v[offset..offset + n],
        );
        T::update(params, grad, m, v, self.k);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_step_moves_each_parameter_by_lr() {
        // With bias correction, Adam's first step is lr * sign(g), lr being
        // the step's (`AdamConfig::lr` is the schedule's base rate).
        let mut a = Adam::new(AdamConfig::default(), 3);
        let mut p = vec![1.0, 2.0, 3.0];
        a.step(&mut p, &[0.5, -2.0, 1e-3], 0.1);
        for (x, e) in p.iter().zip([0.9, 2.1, 2.9]) {
            assert!((x - e).abs() < 1e-4, "{x} vs {e}");
        }
    }

    #[test]
    fn minimises_a_quadratic() {
        let mut a = Adam::new(AdamConfig::default(), 2);
        let mut p = vec![3.0, -4.0];
        for _ in 0..2000 {
            let g = [2.0 * (p[0] - 1.0), 2.0 * (p[1] + 0.5)];
            a.step(&mut p, &g, 0.05);
        }
        assert!(
            (p[0] - 1.0).abs() < 1e-3 && (p[1] + 0.5).abs() < 1e-3,
            "{p:?}"
        );
    }

    #[test]
    fn moments_never_become_subnormal() {
        // A gradient that stops: the moments decay to exactly 0 without
        // passing through the subnormal range, in both precisions.
        let mut a = Adam::<f64>::new(AdamConfig::default(), 2);
        let mut p = vec![1.0, 1.0];
        a.step(&mut p, &[1e-3, 1e-160], 1e-4);
        for _ in 0..20_000 {
            a.step(&mut p, &[0.0, 0.0], 1e-4);
            assert!(a.m.iter().chain(&a.v).all(|x| x.is_normal() || *x == 0.0));
        }
        assert_eq!(a.m, vec![0.0, 0.0]);
        let mut a = Adam::<f32>::new(AdamConfig::default(), 1);
        let mut p = vec![1.0f32];
        a.step(&mut p, &[1e-3], 1e-4);
        for _ in 0..20_000 {
            a.step(&mut p, &[0.0], 1e-4);
            assert!(a.m.iter().chain(&a.v).all(|x| x.is_normal() || *x == 0.0));
        }
    }

    #[test]
    fn block_updates_equal_one_update() {
        let n = 37;
        let g: Vec<f64> = (0..n).map(|i| (i as f64 - 18.0) * 0.01).collect();
        let mut whole = Adam::new(AdamConfig::default(), n);
        let mut blocks = whole.clone();
        let (mut p, mut q) = (vec![0.5; n], vec![0.5; n]);
        for _ in 0..3 {
            whole.step(&mut p, &g, 1e-3);
            let mut step = blocks.begin_step(1e-3);
            // Out of order, uneven blocks.
            for r in [20..37, 0..5, 5..20] {
                step.update(r.start, &mut q[r.clone()], &g[r]);
            }
        }
        assert_eq!(p, q);
        assert_eq!(whole, blocks);
    }
}
