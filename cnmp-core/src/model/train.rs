//! Training a [`Cnmp`] of any precision: the loss, its gradient, and
//! optimiser updates made inside the backward pass.

use crate::backward::{loss_grad, nll, normalised_target, sets_with_targets, Shape, Sink};
use crate::batch::Batch;
use crate::error::{same_len, Error, Result};
use crate::forward::forward;
use crate::model::Cnmp;
use crate::scalar::{view, Scalar};
use crate::workspace::Workspace;

/// An optimiser that updates the parameters block by block while the
/// backward pass runs ([`Cnmp::train_step`]): each block's gradient is
/// handed over as soon as it is known and the block's values are no longer
/// needed, so the whole gradient is never written out and read back.
///
/// Blocks are a weight column, a whole weight matrix or a bias, in no
/// fixed order; every parameter belongs to exactly one block per step.
/// `T` is the precision of the parameters.
///
/// ```
/// use cnmp_core::{Batch, BlockUpdate, Cnmp, CnmpConfig, Workspace};
///
/// /// Plain gradient descent.
/// struct Sgd(f64);
/// impl BlockUpdate for Sgd {
///     fn update(&mut self, _offset: usize, params: &mut [f64], grad: &[f64]) {
///         for (p, g) in params.iter_mut().zip(grad) {
///             *p -= self.0 * g;
///         }
///     }
/// }
///
/// let mut model = Cnmp::new(CnmpConfig::default(), 1)?;
/// let mut batch = Batch::new(1, 1);
/// batch.begin_set();
/// batch.observe(0.0, &[1.0], &[0.5])?;
/// batch.target(1.0, &[1.0], &[-0.5])?;
/// let mut ws = Workspace::default();
/// let first = model.train_step(&batch, &mut ws, &mut Sgd(1e-2))?;
/// for _ in 0..20 {
///     model.train_step(&batch, &mut ws, &mut Sgd(1e-2))?;
/// }
/// assert!(model.loss(&batch, &mut ws)? < first);
/// # Ok::<(), cnmp_core::Error>(())
/// ```
pub trait BlockUpdate<T = f64> {
    /// Updates `params`, the block that starts at `offset` of the flat
    /// parameter vector, with its gradient `grad` (the same length).
    fn update(&mut self, offset: usize, params: &mut [T], grad: &[T]);
}

/// Copies every block into a full gradient.
struct Collect<'a, T> {
    params: &'a [T],
    grad: &'a mut [T],
}

impl<T: Copy> Sink<T> for Collect<'_, T> {
    fn params(&self) -> &[T] {
        self.params
    }
    #[inline(always)]
    fn take(&mut self, offset: usize, grad: &[T]) {
        self.grad[offset..offset + grad.len()].copy_from_slice(grad);
    }
}

/// Hands every block to an optimiser, with the parameters it updates.
struct Apply<'a, T, U> {
    params: &'a mut [T],
    opt: &'a mut U,
}

impl<T, U: BlockUpdate<T>> Sink<T> for Apply<'_, T, U> {
    fn params(&self) -> &[T] {
        self.params
    }
    #[inline(always)]
    fn take(&mut self, offset: usize, grad: &[T]) {
        let block = &mut self.params[offset..offset + grad.len()];
        self.opt.update(offset, block, grad);
    }
}

impl<T: Scalar> Cnmp<T> {
    fn shape(&self) -> Shape<'_> {
        Shape {
            config: &self.config,
            layout: &self.layout,
            norm: &self.norm,
        }
    }

    /// Checks that `batch` fits the network's columns and has every
    /// target value.
    fn check_training_batch(&self, batch: &Batch) -> Result<()> {
        batch.check_for(self.config.d_tp, self.config.d_y)?;
        match batch.first_missing_target() {
            Some(index) => Err(Error::MissingTargets { index }),
            None => Ok(()),
        }
    }

    /// Gaussian negative log-likelihood of the batch's targets (in
    /// normalised units; the batch holds the network's columns,
    /// [`Cnmp::to_network`], which are the data rows for a model without
    /// orientation groups), averaged over each set's targets and then over the
    /// sets, and its gradient with respect to [`Cnmp::params`], written
    /// into `grad` (overwritten).
    pub fn loss_grad(&self, batch: &Batch, ws: &mut Workspace<T>, grad: &mut [T]) -> Result<f64> {
        self.check_training_batch(batch)?;
        same_len("gradient buffer", self.params.len(), grad.len())?;
        if sets_with_targets(batch) == 0 {
            grad.fill(T::ZERO);
            return Ok(0.0);
        }
        let mut sink = Collect {
            params: &self.params,
            grad,
        };
        Ok(loss_grad(&self.shape(), batch, ws, &mut sink))
    }

    /// One optimisation step: the loss of `batch` (as [`Cnmp::loss_grad`]
    /// computes it) and, in the same backward pass, `opt`'s update of every
    /// parameter block with its gradient, in this model's precision (the
    /// loss is summed in `f64`). Returns the loss before the update. A
    /// batch without targets changes nothing.
    pub fn train_step(
        &mut self,
        batch: &Batch,
        ws: &mut Workspace<T>,
        opt: &mut impl BlockUpdate<T>,
    ) -> Result<f64> {
        self.check_training_batch(batch)?;
        let (shape, params) = (
            Shape {
                config: &self.config,
                layout: &self.layout,
                norm: &self.norm,
            },
            &mut self.params,
        );
        let mut sink = Apply { params, opt };
        Ok(loss_grad(&shape, batch, ws, &mut sink))
    }

    /// The loss alone (no gradient), for validation and gradient checks.
    pub fn loss(&self, batch: &Batch, ws: &mut Workspace<T>) -> Result<f64> {
        self.check_training_batch(batch)?;
        let with_targets = sets_with_targets(batch);
        if with_targets == 0 {
            return Ok(0.0);
        }
        forward(&self.net(), batch, ws);
        let c = &self.config;
        let (m, d_y) = (batch.n_queries(), c.d_y);
        let o = view(ws.dec.last().expect("decoder has a layer"), m, 2 * d_y);
        let mut loss = 0.0;
        for i in 0..m {
            let si = ws.set_of_query[i];
            let w = 1.0 / (with_targets * batch.query_range(si).len()) as f64;
            for k in 0..d_y {
                let y = normalised_target(&self.norm, batch, i, k);
                let (mu, raw) = (o[(i, k)].get(), o[(i, d_y + k)].get());
                loss += nll(w, y, mu, raw, c.std_floor).loss;
            }
        }
        Ok(loss)
    }
}
