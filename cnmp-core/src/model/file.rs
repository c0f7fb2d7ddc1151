//! The model file: a [`Cnmp`] as a [`Container`] of PyTorch-named `f64`
//! tensors with its settings and names in the metadata, and back.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::config::CnmpConfig;
use crate::container::{Container, FORMAT_VERSION};
use crate::error::{Error, Result};
use crate::layout::Layout;
use crate::meta::{ModelInfo, Normaliser};
use crate::model::Cnmp;
use crate::scalar::Scalar;

#[derive(Serialize, Deserialize)]
struct ModelHeader {
    config: CnmpConfig,
    info: ModelInfo,
}

impl<T: Scalar> Cnmp<T> {
    /// The model as a container: weights as PyTorch-named `f64` tensors
    /// (the weights of an `f32` model widened exactly), the normalisation
    /// as `normaliser.shift` / `normaliser.scale`, and the settings and
    /// names in the metadata. The weight names and shapes match PyTorch's
    /// `nn.Sequential` of the reference implementation.
    pub fn to_container(&self) -> Container {
        let mut c = Container::default();
        for (name, shape, range) in self.tensors() {
            let values = self.params[range].iter().map(|p| p.get()).collect();
            c.tensors.insert(name, (shape, values));
        }
        let d_y = self.config.d_y;
        c.tensors.insert(
            "normaliser.shift".into(),
            (vec![d_y], self.norm.shift.clone()),
        );
        c.tensors.insert(
            "normaliser.scale".into(),
            (vec![d_y], self.norm.scale.clone()),
        );
        let header = ModelHeader {
            config: self.config.clone(),
            info: self.info.clone(),
        };
        c.metadata.insert("format".into(), "cnmp".into());
        c.metadata
            .insert("format_version".into(), FORMAT_VERSION.to_string());
        c.metadata.insert(
            "cnmp".into(),
            serde_json::to_string(&header).expect("serialises"),
        );
        c
    }

    /// Saves the model atomically (in any precision, `f64` weights).
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        self.to_container().write(path.as_ref())
    }

    /// The bytes of the model file [`Cnmp::save`] writes, in memory (for
    /// sending a model to another process).
    pub fn to_bytes(&self) -> Vec<u8> {
        self.to_container().to_bytes()
    }
}

impl Cnmp {
    /// Rebuilds a model from a container; tensors it does not use (such as
    /// a checkpoint's optimiser state) stay in `c`.
    pub fn from_container(c: &mut Container, path: &Path) -> Result<Self> {
        let bad = |reason: String| Error::Format {
            path: path.to_path_buf(),
            reason,
        };
        if c.metadata.get("format").map(String::as_str) != Some("cnmp") {
            return Err(bad("metadata does not say format=cnmp".into()));
        }
        let version = c
            .metadata
            .get("format_version")
            .ok_or_else(|| bad("no format_version".into()))?;
        let found: u32 = version
            .parse()
            .map_err(|_| bad(format!("format_version `{version}` is not a number")))?;
        if found != FORMAT_VERSION {
            return Err(Error::Version {
                path: path.to_path_buf(),
                found,
                supported: FORMAT_VERSION,
            });
        }
        let header: ModelHeader = serde_json::from_str(
            c.metadata
                .get("cnmp")
                .ok_or_else(|| bad("no `cnmp` metadata".into()))?,
        )
        .map_err(|e| bad(format!("`cnmp` metadata is malformed: {e}")))?;
        header.config.validate().map_err(|e| bad(e.to_string()))?;
        // Sizes first: a header asking for more weights than the file holds
        // is refused before anything of that size is allocated.
        let needed = Layout::total_for(&header.config);
        let held: usize = c.tensors.values().map(|(_, v)| v.len()).sum();
        // (A smaller shortfall is a missing or short tensor, named below.)
        if needed > held.saturating_mul(2).max(4096) {
            return Err(bad(format!(
                "the settings need {needed} weights but the file holds {held} values"
            )));
        }
        let probe = Cnmp::from_parts(
            header.config.clone(),
            vec![0.0; needed],
            ModelInfo::unnamed(header.config.d_tp, header.config.d_y),
            Normaliser::identity(header.config.d_y),
        )?;
        let mut params = vec![0.0; probe.params.len()];
        for (name, shape, range) in probe.tensors() {
            let found = c.tensors.get(&name).map(|t| t.0.clone());
            if found.as_ref().is_some_and(|s| *s != shape) {
                return Err(bad(format!(
                    "tensor `{name}` has shape {:?}, the settings give {shape:?}",
                    found.unwrap_or_default()
                )));
            }
            let v = c.take(&name, range.len(), path)?;
            params[range].copy_from_slice(&v);
        }
        if let Some(i) = params.iter().position(|w| !w.is_finite()) {
            return Err(bad(format!("weight {i} is not finite")));
        }
        let d_y = header.config.d_y;
        let shift = c.take("normaliser.shift", d_y, path)?;
        let scale = c.take("normaliser.scale", d_y, path)?;
        Cnmp::from_parts(
            header.config,
            params,
            header.info,
            Normaliser { shift, scale },
        )
        .map_err(|e| bad(e.to_string()))
    }

    /// Loads a model saved by [`Cnmp::save`] (or a training checkpoint), in
    /// `f64`; [`Cnmp::cast`] gives it in another precision.
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let mut c = Container::read(path)?;
        Self::from_container(&mut c, path)
    }

    /// A model from the bytes of a model file, checked as [`Cnmp::load`]
    /// checks a file (errors name the input `model bytes`).
    pub fn from_bytes(bytes: &[u8]) -> Result<Self> {
        let path = Path::new("model bytes");
        let mut c = Container::from_bytes(bytes, path)?;
        Self::from_container(&mut c, path)
    }
}
