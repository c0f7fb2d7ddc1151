//! Prediction: a [`Cnmp`] of any precision answers a [`Batch`] as a
//! [`Predictor`] (and through its observations as the front ends predict,
//! by [`PassThroughSetting::predict`](crate::PassThroughSetting::predict)).

use crate::batch::Batch;
use crate::error::Result;
use crate::forward::predict;
use crate::meta::ModelInfo;
use crate::model::Cnmp;
use crate::predict::{Prediction, Predictor};
use crate::scalar::Scalar;
use crate::workspace::Workspace;

impl<T: Scalar> Cnmp<T> {
    /// Checks that `batch` holds data rows of this model
    /// ([`Cnmp::d_data`] values per observation).
    pub(crate) fn check_batch(&self, batch: &Batch) -> Result<()> {
        batch.check_for(self.config.d_tp, self.d_data())
    }

    /// Predicts with caller-owned buffers: means and standard deviations in
    /// data units for every query of every set. With orientation groups
    /// the observations are taken to the network's chart and each
    /// predicted group back to a unit quaternion, its std one angle in
    /// radians ([`Chart`](crate::Chart)).
    pub fn predict_with(
        &self,
        batch: &Batch,
        ws: &mut Workspace<T>,
        out: &mut Prediction,
    ) -> Result<()> {
        self.check_batch(batch)?;
        if self.chart.is_identity() {
            predict(&self.net(), batch, ws, out);
            return Ok(());
        }
        let net_batch = self.to_network(batch)?;
        let mut net_out = Prediction::default();
        predict(&self.net(), &net_batch, ws, &mut net_out);
        out.reset(self.d_data(), batch);
        let d = self.d_data();
        for q in 0..net_out.len() {
            self.chart.decode_mean(
                batch.query_t(q),
                net_out.mean(q),
                &mut out.mean[q * d..(q + 1) * d],
            );
            self.chart
                .decode_std(net_out.std(q), &mut out.std[q * d..(q + 1) * d]);
        }
        Ok(())
    }

    /// `batch` (data rows, [`Cnmp::d_data`] values) in the network's
    /// columns ([`Chart::encode`](crate::Chart::encode)): what
    /// [`Cnmp::train_step`] and [`Cnmp::loss`] take. A quaternion of a norm
    /// far from 1 is an error naming the observation or target.
    pub fn to_network(&self, batch: &Batch) -> Result<Batch> {
        self.check_batch(batch)?;
        let mut out = Batch::new(self.config.d_tp, self.config.d_y);
        let mut row = Vec::with_capacity(self.config.d_y);
        let encode = |t: f64, y: &[f64], row: &mut Vec<f64>, what: &str, i: usize| {
            row.clear();
            self.chart
                .encode(t, y, row)
                .map_err(|e| crate::Error::Parse(format!("{what} {}: {e}", i + 1)))
        };
        for s in 0..batch.n_sets() {
            out.begin_set();
            for o in batch.observation_range(s) {
                let t = batch.observation_t(o);
                encode(t, batch.observation_y(o), &mut row, "observation", o)?;
                out.observe(batch.observation_t(o), batch.observation_tp(o), &row)?;
            }
            for q in batch.query_range(s) {
                let (t, tp) = (batch.query_t(q), batch.query_tp(q));
                let y = batch.target_values(q);
                if y.iter().all(|v| !v.is_nan()) {
                    encode(t, y, &mut row, "target", q)?;
                    out.target(t, tp, &row)?;
                } else {
                    out.query(t, tp)?;
                }
            }
        }
        Ok(out)
    }
}

impl<T: Scalar> Predictor for Cnmp<T> {
    fn d_tp(&self) -> usize {
        self.config.d_tp
    }

    fn d_y(&self) -> usize {
        self.d_data()
    }

    fn info(&self) -> Option<&ModelInfo> {
        Some(&self.info)
    }

    fn predict_into(&self, batch: &Batch, out: &mut Prediction) -> Result<()> {
        T::with_workspace(|ws| self.predict_with(batch, ws, out))
    }
}
