//! Model files: a safetensors container (8-byte little-endian header length,
//! a JSON header, then the raw little-endian f64 data) with the model's
//! settings, names, skills and normalisation in the header's
//! `__metadata__`. Python reads it with `safetensors.numpy.load_file`, and
//! the weight names and shapes match PyTorch's `nn.Sequential` of the
//! reference implementation.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

use crate::config::CnmpConfig;
use crate::error::{Error, Result};
use crate::meta::{ModelInfo, Normaliser};
use crate::net::Cnmp;

/// The model-file format version this build writes and reads.
pub const FORMAT_VERSION: u32 = 1;
const MAX_HEADER: u64 = 100 << 20;

/// A set of named f64 tensors with string metadata: the file container
/// shared by models and training checkpoints.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Container {
    /// Free-form metadata (`__metadata__` of the safetensors header).
    pub metadata: BTreeMap<String, String>,
    /// Named tensors: shape and row-major data.
    pub tensors: BTreeMap<String, (Vec<usize>, Vec<f64>)>,
}

impl Container {
    /// Serialises to the safetensors layout.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut header = Map::new();
        let mut data: Vec<u8> = Vec::new();
        for (name, (shape, values)) in &self.tensors {
            let start = data.len();
            for v in values {
                data.extend_from_slice(&v.to_le_bytes());
            }
            header.insert(
                name.clone(),
                serde_json::json!({"dtype": "F64", "shape": shape, "data_offsets": [start, data.len()]}),
            );
        }
        let mut meta = self.metadata.clone();
        meta.insert("crc32".into(), format!("{:08x}", crc32fast::hash(&data)));
        header.insert(
            "__metadata__".into(),
            serde_json::to_value(meta).expect("strings serialise"),
        );
        let mut h = serde_json::to_vec(&Value::Object(header)).expect("json serialises");
        while h.len() % 8 != 0 {
            h.push(b' ');
        }
        let mut out = Vec::with_capacity(8 + h.len() + data.len());
        out.extend_from_slice(&(h.len() as u64).to_le_bytes());
        out.extend_from_slice(&h);
        out.extend_from_slice(&data);
        out
    }

    /// Parses the safetensors layout; `path` only names the source in errors.
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Self> {
        let bad = |reason: String| Error::Format {
            path: path.to_path_buf(),
            reason,
        };
        if bytes.len() < 8 {
            return Err(bad(format!(
                "file is {} bytes, shorter than the 8-byte header length",
                bytes.len()
            )));
        }
        let n = u64::from_le_bytes(bytes[..8].try_into().expect("8 bytes"));
        if n > MAX_HEADER || 8 + n > bytes.len() as u64 {
            return Err(bad(format!(
                "header length {n} does not fit in the file's {} bytes (truncated?)",
                bytes.len()
            )));
        }
        let n = n as usize;
        let header: Value = serde_json::from_slice(&bytes[8..8 + n])
            .map_err(|e| bad(format!("header is not JSON: {e}")))?;
        let Value::Object(header) = header else {
            return Err(bad("header is not a JSON object".into()));
        };
        let data = &bytes[8 + n..];
        let mut out = Container::default();
        let mut end = 0usize;
        for (name, v) in header {
            if name == "__metadata__" {
                out.metadata = serde_json::from_value(v)
                    .map_err(|e| bad(format!("__metadata__ is not a map of strings: {e}")))?;
                continue;
            }
            let t: TensorHeader = serde_json::from_value(v)
                .map_err(|e| bad(format!("tensor `{name}` has a malformed entry: {e}")))?;
            if t.dtype != "F64" {
                return Err(bad(format!(
                    "tensor `{name}` has dtype {}, expected F64",
                    t.dtype
                )));
            }
            let [a, b] = t.data_offsets;
            let count: usize = t.shape.iter().product();
            if a > b || b > data.len() || b - a != 8 * count {
                return Err(bad(format!(
                    "tensor `{name}` spans bytes {a}..{b} of a {}-byte data section for shape {:?} (truncated?)",
                    data.len(),
                    t.shape
                )));
            }
            end = end.max(b);
            let values = data[a..b]
                .chunks_exact(8)
                .map(|c| f64::from_le_bytes(c.try_into().expect("8")))
                .collect();
            out.tensors.insert(name, (t.shape, values));
        }
        if end != data.len() {
            return Err(bad(format!(
                "data section is {} bytes but tensors cover {end}",
                data.len()
            )));
        }
        if let Some(crc) = out.metadata.remove("crc32") {
            let found = format!("{:08x}", crc32fast::hash(data));
            if found != crc {
                return Err(bad(format!(
                    "checksum mismatch (stored {crc}, computed {found}): the file is corrupt"
                )));
            }
        }
        Ok(out)
    }

    /// Reads a container file.
    pub fn read(path: &Path) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_bytes(&bytes, path)
    }

    /// Writes a container file atomically (see [`write_atomic`]).
    pub fn write(&self, path: &Path) -> Result<()> {
        write_atomic(path, &self.to_bytes())
    }

    /// Removes and returns a tensor, checking its element count.
    pub fn take(&mut self, name: &str, len: usize, path: &Path) -> Result<Vec<f64>> {
        let (_, v) = self.tensors.remove(name).ok_or_else(|| Error::Format {
            path: path.to_path_buf(),
            reason: format!("tensor `{name}` is missing"),
        })?;
        if v.len() != len {
            return Err(Error::Format {
                path: path.to_path_buf(),
                reason: format!("tensor `{name}` has {} values, expected {len}", v.len()),
            });
        }
        Ok(v)
    }
}

#[derive(Deserialize)]
struct TensorHeader {
    dtype: String,
    shape: Vec<usize>,
    data_offsets: [usize; 2],
}

/// Writes `bytes` to a temporary file beside `path`, syncs it and renames it
/// over `path`, so that a crash or kill never leaves a half-written file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(io)
}

#[derive(Serialize, Deserialize)]
struct ModelHeader {
    config: CnmpConfig,
    info: ModelInfo,
}

impl Cnmp {
    /// The model as a container: weights as PyTorch-named tensors, the
    /// normalisation as `normaliser.shift` / `normaliser.scale`, and the
    /// settings and names in the metadata.
    pub fn to_container(&self) -> Container {
        let mut c = Container::default();
        for (name, shape, range) in self.tensors() {
            c.tensors.insert(name, (shape, self.params[range].to_vec()));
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
        let probe = Cnmp::from_parts(
            header.config.clone(),
            vec![0.0; crate::net::Layout::total_for(&header.config)],
            ModelInfo::unnamed(header.config.d_tp, header.config.d_y),
            Normaliser::identity(header.config.d_y),
        )?;
        let mut params = vec![0.0; probe.params.len()];
        for (name, _, range) in probe.tensors() {
            let v = c.take(&name, range.len(), path)?;
            params[range].copy_from_slice(&v);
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

    /// Saves the model atomically.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        self.to_container().write(path.as_ref())
    }

    /// Loads a model saved by [`Cnmp::save`] (or a training checkpoint).
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let mut c = Container::read(path)?;
        Self::from_container(&mut c, path)
    }

    /// The bytes of the model file [`Cnmp::save`] writes, in memory (for
    /// sending a model to another process).
    pub fn to_bytes(&self) -> Vec<u8> {
        self.to_container().to_bytes()
    }

    /// A model from the bytes of a model file, checked as [`Cnmp::load`]
    /// checks a file (errors name the input `model bytes`).
    pub fn from_bytes(bytes: &[u8]) -> Result<Self> {
        let path = Path::new("model bytes");
        let mut c = Container::from_bytes(bytes, path)?;
        Self::from_container(&mut c, path)
    }
}
