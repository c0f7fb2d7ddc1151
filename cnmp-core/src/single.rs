//! The single-precision prediction-only copy of a model.

use crate::batch::Batch;
use crate::error::Result;
use crate::forward::{predict, Net};
use crate::net::Cnmp;
use crate::predict::{Prediction, Predictor};
use crate::workspace::Workspace;

/// A single-precision copy of a [`Cnmp`] ([`Cnmp::to_f32`]): the same
/// network with its weights rounded to `f32`, computed in `f32` (twice the
/// SIMD width, half the memory traffic of the `f64` model), inputs and
/// outputs in `f64` data units. Means differ from the `f64` model's by
/// about `1e-6` of the data's scale; for searches that predict many sets,
/// such as the planner's, and for training in single precision
/// ([`CnmpF32::train_step`], then [`CnmpF32::to_f64`]).
///
/// ```
/// use cnmp_core::{Batch, Cnmp, CnmpConfig, Predictor};
///
/// let model = Cnmp::new(CnmpConfig { d_tp: 1, d_y: 1, ..Default::default() }, 3)?;
/// let fast = model.to_f32();
/// let mut batch = Batch::new(1, 1);
/// batch.begin_set();
/// batch.observe(0.0, &[1.0], &[0.2])?;
/// batch.query(1.0, &[1.0])?;
/// let (a, b) = (model.predict(&batch)?, fast.predict(&batch)?);
/// assert!((a.mean(0)[0] - b.mean(0)[0]).abs() < 1e-5);
/// # Ok::<(), cnmp_core::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct CnmpF32 {
    model: Cnmp,
    params: Vec<f32>,
}

impl Cnmp {
    /// The single-precision prediction-only copy of this model.
    pub fn to_f32(&self) -> CnmpF32 {
        CnmpF32 {
            model: self.clone(),
            params: self.params.iter().map(|&p| p as f32).collect(),
        }
    }
}

impl CnmpF32 {
    /// The `f64` model this copy was made from (its names, skills and
    /// settings; its weights are those before any
    /// [`CnmpF32::train_step`]).
    pub fn model(&self) -> &Cnmp {
        &self.model
    }

    /// The `f32` weights, in the order of [`Cnmp::params`].
    pub fn params(&self) -> &[f32] {
        &self.params
    }

    /// The `f64` model with this copy's weights (exactly, widened).
    pub fn to_f64(&self) -> Cnmp {
        let mut model = self.model.clone();
        for (p, &q) in model.params.iter_mut().zip(&self.params) {
            *p = f64::from(q);
        }
        model
    }

    /// The settings and the `f32` weights, apart.
    pub(crate) fn parts_mut(&mut self) -> (&Cnmp, &mut [f32]) {
        (&self.model, &mut self.params)
    }

    /// Predicts with caller-owned buffers (see [`Cnmp::predict_with`]).
    pub fn predict_with(
        &self,
        batch: &Batch,
        ws: &mut Workspace<f32>,
        out: &mut Prediction,
    ) -> Result<()> {
        self.model.check_batch(batch)?;
        let m = &self.model;
        let net = Net {
            config: &m.config,
            layout: &m.layout,
            params: &self.params,
            norm: &m.norm,
        };
        predict(&net, batch, ws, out);
        Ok(())
    }
}

thread_local! {
    static WORKSPACE_F32: std::cell::RefCell<Workspace<f32>> =
        std::cell::RefCell::new(Workspace::default());
}

impl Predictor for CnmpF32 {
    fn d_tp(&self) -> usize {
        self.model.config.d_tp
    }

    fn d_y(&self) -> usize {
        self.model.config.d_y
    }

    fn predict_into(&self, batch: &Batch, out: &mut Prediction) -> Result<()> {
        WORKSPACE_F32.with(|ws| match ws.try_borrow_mut() {
            Ok(mut ws) => self.predict_with(batch, &mut ws, out),
            Err(_) => self.predict_with(batch, &mut Workspace::default(), out),
        })
    }
}
