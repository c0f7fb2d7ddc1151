//! Checkpoints: the training state written atomically while training,
//! read back and checked like the flags before a resume.

use crate::adam::Adam;
use crate::config::TrainConfig;
use crate::dataset::Dataset;
use crate::error::{Error, Result};
use cnmp_core::{Cnmp, CnmpConfig, Container};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::path::Path;

#[derive(Clone, Debug, Serialize, Deserialize)]
pub(crate) struct TrainState {
    pub(crate) step: u64,
    pub(crate) adam_t: u64,
    pub(crate) seed: u64,
    pub(crate) word_pos: String,
    pub(crate) best_valid_mse: f64,
    pub(crate) best_step: u64,
    pub(crate) config: TrainConfig,
    /// Validations since the best one (for `patience`).
    #[serde(default)]
    pub(crate) stale: u32,
    /// [`Dataset::fingerprint`] of the data trained on.
    #[serde(default)]
    pub(crate) dataset: Option<String>,
}

/// A training checkpoint, read and checked: the model being trained, the
/// best model so far, the optimiser state and the training settings.
///
/// A checkpoint is a model file with more in it: [`Cnmp::load`] reads the
/// current model from it. Besides the model's tensors it holds `adam.m`,
/// `adam.v`, the best model's weights as `best.params` (one flat vector in
/// the model's parameter order) and the `train_state` metadata.
#[derive(Clone, Debug)]
pub struct Checkpoint {
    pub(crate) model: Cnmp,
    pub(crate) best: Cnmp,
    pub(crate) adam: Adam,
    pub(crate) rng: ChaCha8Rng,
    pub(crate) state: TrainState,
}

impl Checkpoint {
    /// Reads and checks a checkpoint file.
    pub fn read(path: &Path) -> Result<Self> {
        let bytes = cnmp_core::read_file(path)?;
        Self::from_bytes(&bytes, path)
    }

    /// Parses and checks a checkpoint; `path` only names it in errors. Every
    /// stored setting is checked as [`TrainConfig::validate`] checks flags.
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Self> {
        let fail = |reason: String| Error::Resume {
            path: path.to_path_buf(),
            reason,
        };
        let mut c = Container::from_bytes(bytes, path)?;
        let state: TrainState = serde_json::from_str(
            c.metadata
                .get("train_state")
                .ok_or_else(|| fail("not a training checkpoint (no train_state)".into()))?,
        )
        .map_err(|e| fail(format!("train_state is malformed: {e}")))?;
        let model = Cnmp::from_container(&mut c, path)?;
        let mut config = state.config.clone();
        config.net.d_tp = model.config().d_tp;
        config.net.d_y = model.config().d_y;
        config
            .validate()
            .map_err(|e| fail(format!("stored settings: {e}")))?;
        if config.net != *model.config() {
            return Err(fail(
                "the stored training settings do not match the stored network".into(),
            ));
        }
        if state.best_step > state.step {
            return Err(fail(format!(
                "best step {} is after the last step {}",
                state.best_step, state.step
            )));
        }
        if state.best_valid_mse.is_nan() || state.best_valid_mse < 0.0 {
            return Err(fail(format!(
                "best validation error {} is not a number >= 0",
                state.best_valid_mse
            )));
        }
        let n = model.n_params();
        let m = c.take("adam.m", n, path)?;
        let v = c.take("adam.v", n, path)?;
        if m.iter().any(|x| !x.is_finite()) || v.iter().any(|x| !(x.is_finite() && *x >= 0.0)) {
            return Err(fail(
                "optimiser moments are not finite (or negative)".into(),
            ));
        }
        let best_params = c.take("best.params", n, path)?;
        if best_params.iter().any(|x| !x.is_finite()) {
            return Err(fail("best model's weights are not finite".into()));
        }
        let mut best = model.clone();
        best.params_mut().copy_from_slice(&best_params);
        let adam = Adam {
            config: config.adam,
            m,
            v,
            t: state.adam_t,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(state.seed ^ 0x5eed_cafe);
        let pos: u128 = state
            .word_pos
            .parse()
            .map_err(|_| fail("bad RNG position".into()))?;
        rng.set_word_pos(pos);
        Ok(Checkpoint {
            model,
            best,
            adam,
            rng,
            state,
        })
    }

    /// The training settings stored (network included).
    pub fn config(&self) -> &TrainConfig {
        &self.state.config
    }

    /// The model as it was being trained.
    pub fn model(&self) -> &Cnmp {
        &self.model
    }

    /// The best model so far, its validation error and its step.
    pub fn best(&self) -> (&Cnmp, f64, u64) {
        (&self.best, self.state.best_valid_mse, self.state.best_step)
    }

    /// Steps done.
    pub fn step(&self) -> u64 {
        self.state.step
    }

    /// Whether `dataset` fits: its dimensions, and its fingerprint when the
    /// checkpoint recorded one.
    pub(crate) fn check_dataset(&self, dataset: &Dataset, path: &Path) -> Result<()> {
        let fail = |reason: String| Error::Resume {
            path: path.to_path_buf(),
            reason,
        };
        let (d_tp, d_y) = (self.model.config().d_tp, self.model.d_data());
        if d_tp != dataset.d_tp() || d_y != dataset.d_y() {
            return Err(fail(format!(
                "checkpoint has {d_tp} task parameters and {d_y} values, the dataset {} and {}",
                dataset.d_tp(),
                dataset.d_y()
            )));
        }
        if let Some(fp) = &self.state.dataset {
            let here = dataset.fingerprint();
            if *fp != here {
                return Err(fail(format!(
                    "the checkpoint was trained on another dataset ({fp}), this one is ({here})"
                )));
            }
        }
        Ok(())
    }
}

pub(crate) fn widths(c: &CnmpConfig) -> String {
    format!(
        "encoder {:?}, representation {}, decoder {:?}",
        c.encoder_hidden, c.representation, c.decoder_hidden
    )
}

pub(crate) fn write_checkpoint(
    path: &Path,
    model: &Cnmp,
    best: &Cnmp,
    adam: &Adam,
    state: &TrainState,
) -> Result<()> {
    let mut c = model.to_container();
    let n = adam.m.len();
    c.tensors.insert("adam.m".into(), (vec![n], adam.m.clone()));
    c.tensors.insert("adam.v".into(), (vec![n], adam.v.clone()));
    c.tensors
        .insert("best.params".into(), (vec![n], best.params().to_vec()));
    c.metadata.insert(
        "train_state".into(),
        serde_json::to_string(state).expect("serialises"),
    );
    c.write(path)?;
    Ok(())
}
