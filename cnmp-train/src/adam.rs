//! The Adam optimiser over a flat parameter vector.

use serde::{Deserialize, Serialize};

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

/// Adam state: moment estimates and step count.
#[derive(Clone, Debug, PartialEq)]
pub struct Adam {
    /// Settings.
    pub config: AdamConfig,
    /// First moments.
    pub m: Vec<f64>,
    /// Second moments.
    pub v: Vec<f64>,
    /// Steps taken.
    pub t: u64,
}

impl Adam {
    /// Fresh state for `n` parameters.
    pub fn new(config: AdamConfig, n: usize) -> Self {
        Adam {
            config,
            m: vec![0.0; n],
            v: vec![0.0; n],
            t: 0,
        }
    }

    /// One update of `params` with `grad`, at learning rate `lr`.
    pub fn step(&mut self, params: &mut [f64], grad: &[f64], lr: f64) {
        assert_eq!(params.len(), grad.len(), "one gradient entry per parameter");
        assert_eq!(
            params.len(),
            self.m.len(),
            "optimiser state sized for the parameters"
        );
        self.t += 1;
        let AdamConfig {
            beta1, beta2, eps, ..
        } = self.config;
        let t = self.t as i32;
        let k = Coefficients {
            beta1,
            beta2,
            step: lr / (1.0 - beta1.powi(t)),
            inv_sqrt_bc2: 1.0 / (1.0 - beta2.powi(t)).sqrt(),
            eps,
        };
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                // SAFETY: the CPU has the features `update_avx2` is compiled for.
                #[allow(unsafe_code)]
                unsafe {
                    update_avx2(params, grad, &mut self.m, &mut self.v, k)
                };
                return;
            }
        }
        update(params, grad, &mut self.m, &mut self.v, k);
    }
}

#[derive(Clone, Copy)]
struct Coefficients {
    beta1: f64,
    beta2: f64,
    step: f64,
    inv_sqrt_bc2: f64,
    eps: f64,
}

/// The update over equal-length slices, written so that it vectorises.
#[inline(always)]
fn update(p: &mut [f64], g: &[f64], m: &mut [f64], v: &mut [f64], k: Coefficients) {
    let n = p.len();
    let (g, m, v) = (&g[..n], &mut m[..n], &mut v[..n]);
    let (b1c, b2c) = (1.0 - k.beta1, 1.0 - k.beta2);
    for i in 0..n {
        let gi = g[i];
        let mi = k.beta1 * m[i] + b1c * gi;
        let vi = k.beta2 * v[i] + b2c * gi * gi;
        m[i] = mi;
        v[i] = vi;
        p[i] -= k.step * mi / (vi.sqrt() * k.inv_sqrt_bc2 + k.eps);
    }
}

/// [`update`] compiled for AVX2 and FMA (chosen at run time).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[allow(unsafe_code)]
unsafe fn update_avx2(p: &mut [f64], g: &[f64], m: &mut [f64], v: &mut [f64], k: Coefficients) {
    update(p, g, m, v, k)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_step_moves_each_parameter_by_lr() {
        // With bias correction, Adam's first step is lr * sign(g).
        let mut a = Adam::new(
            AdamConfig {
                lr: 0.1,
                ..Default::default()
            },
            3,
        );
        let mut p = vec![1.0, 2.0, 3.0];
        a.step(&mut p, &[0.5, -2.0, 1e-3], 0.1);
        for (x, e) in p.iter().zip([0.9, 2.1, 2.9]) {
            assert!((x - e).abs() < 1e-4, "{x} vs {e}");
        }
    }

    #[test]
    fn minimises_a_quadratic() {
        let mut a = Adam::new(
            AdamConfig {
                lr: 0.05,
                ..Default::default()
            },
            2,
        );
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
}
