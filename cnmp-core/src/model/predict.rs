//! Prediction: a [`Cnmp`] of any precision answers a [`Batch`] as a
//! [`Predictor`], and through its observations as the front ends predict.

use crate::batch::Batch;
use crate::error::Result;
use crate::forward::predict;
use crate::meta::ModelInfo;
use crate::model::Cnmp;
use crate::predict::{Prediction, Predictor};
use crate::scalar::Scalar;
use crate::settings::PassThroughSetting;
use crate::workspace::Workspace;

impl<T: Scalar> Cnmp<T> {
    pub(crate) fn check_batch(&self, batch: &Batch) -> Result<()> {
        batch.check_for(self.config.d_tp, self.config.d_y)
    }

    /// Predicts with caller-owned buffers: means and standard deviations in
    /// data units for every query of every set.
    pub fn predict_with(
        &self,
        batch: &Batch,
        ws: &mut Workspace<T>,
        out: &mut Prediction,
    ) -> Result<()> {
        self.check_batch(batch)?;
        predict(&self.net(), batch, ws, out);
        Ok(())
    }

    /// The prediction front ends make: `batch` predicted and, unless
    /// `setting` is [`PassThroughSetting::Off`], bent through every
    /// observation ([`PassThroughSetting::predict`]; by default with the
    /// model's own length, [`ModelInfo::pass_through_length`](crate::ModelInfo::pass_through_length)).
    ///
    /// ```
    /// use cnmp_core::{Batch, Cnmp, CnmpConfig, PassThroughSetting};
    ///
    /// let model = Cnmp::new(CnmpConfig { d_tp: 0, d_y: 1, ..Default::default() }, 3)?;
    /// let mut batch = Batch::new(0, 1);
    /// batch.push_trajectory([(0.0, &[2.0][..])], &[], &[0.0, 0.5, 1.0])?;
    /// let pred = model.predict_through(&batch, PassThroughSetting::default())?;
    /// assert!((pred.mean(0)[0] - 2.0).abs() < 1e-6);
    /// # Ok::<(), cnmp_core::Error>(())
    /// ```
    pub fn predict_through(
        &self,
        batch: &Batch,
        setting: PassThroughSetting,
    ) -> Result<Prediction> {
        setting.predict(self, batch)
    }
}

impl<T: Scalar> Predictor for Cnmp<T> {
    fn d_tp(&self) -> usize {
        self.config.d_tp
    }

    fn d_y(&self) -> usize {
        self.config.d_y
    }

    fn info(&self) -> Option<&ModelInfo> {
        Some(&self.info)
    }

    fn predict_into(&self, batch: &Batch, out: &mut Prediction) -> Result<()> {
        T::with_workspace(|ws| self.predict_with(batch, ws, out))
    }
}
