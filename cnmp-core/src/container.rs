//! The file container of models and checkpoints: safetensors (8-byte
//! little-endian header length, a JSON header, then the raw little-endian
//! f64 data) with string metadata in the header's `__metadata__` and a
//! CRC over the whole file. Python reads it with
//! `safetensors.numpy.load_file`.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;
use serde_json::{Map, Value};

use crate::atomic::write_atomic;
use crate::error::{Error, Result};

/// The model-file format version this build writes and reads.
///
/// Version 2: the `crc32` metadata entry covers the whole file (see
/// [`Container::to_bytes`]); version 1 covered the data section only.
pub const FORMAT_VERSION: u32 = 2;
const MAX_HEADER: u64 = 100 << 20;
/// What the checksum's 8 hex digits read as while it is computed.
const CRC_BLANK: &str = "00000000";
const CRC_KEY: &[u8] = b"\"crc32\":\"";

/// The offset in `header` of the 8 hex digits of the one `"crc32":"..."`
/// entry. Inside a JSON string a quote is always escaped, so the pattern
/// can only be the metadata key itself.
fn crc_field(header: &[u8]) -> std::result::Result<usize, &'static str> {
    let mut found = None;
    for i in 0..header.len().saturating_sub(CRC_KEY.len() - 1) {
        if header[i..].starts_with(CRC_KEY) {
            if found.is_some() {
                return Err("header holds more than one crc32 entry");
            }
            found = Some(i + CRC_KEY.len());
        }
    }
    match found {
        Some(at) if at + 9 <= header.len() && header[at + 8] == b'"' => Ok(at),
        Some(_) => Err("the crc32 metadata entry is malformed"),
        None => Err(
            "no crc32 checksum in the metadata: the file is damaged or not written by this toolkit",
        ),
    }
}

/// A set of named f64 tensors with string metadata: the file container
/// shared by models and training checkpoints.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Container {
    /// Free-form metadata (`__metadata__` of the safetensors header).
    pub metadata: BTreeMap<String, String>,
    /// Named tensors: shape and row-major data.
    pub tensors: BTreeMap<String, (Vec<usize>, Vec<f64>)>,
}

/// The bytes of the model or checkpoint file at `path`, read as hostile
/// input ([`crate::read_capped`] with [`crate::MAX_MODEL_BYTES`]: a device
/// or FIFO is refused, the size is capped), an I/O error naming it.
pub fn read_file(path: &Path) -> Result<Vec<u8>> {
    crate::read_capped(path, crate::MAX_MODEL_BYTES, "model file")
}

impl Container {
    /// Serialises to the safetensors layout: an 8-byte little-endian header
    /// length, the JSON header (padded with spaces to a multiple of 8) and
    /// the little-endian f64 data. The metadata entry `crc32` holds 8
    /// lowercase hex digits: the CRC-32 (IEEE) of the whole file as written
    /// with those 8 digits read as ASCII `0`s. To check a file by hand, find
    /// the one `"crc32":"` in the header, replace the 8 digits after it with
    /// `00000000` and hash all the bytes.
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
        meta.insert("crc32".into(), CRC_BLANK.into());
        header.insert(
            "__metadata__".into(),
            serde_json::to_value(meta).expect("strings serialise"),
        );
        let mut h = serde_json::to_vec(&Value::Object(header)).expect("json serialises");
        while !h.len().is_multiple_of(8) {
            h.push(b' ');
        }
        let mut out = Vec::with_capacity(8 + h.len() + data.len());
        out.extend_from_slice(&(h.len() as u64).to_le_bytes());
        out.extend_from_slice(&h);
        out.extend_from_slice(&data);
        let at = crc_field(&out[8..8 + h.len()]).expect("one crc32 field") + 8;
        let crc = format!("{:08x}", crc32fast::hash(&out));
        out[at..at + 8].copy_from_slice(crc.as_bytes());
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
        let raw = &bytes[8..8 + n];
        // The checksum first: nothing in the header is believed before it.
        let at = crc_field(raw).map_err(|reason| bad(reason.into()))? + 8;
        let stored = std::str::from_utf8(&bytes[at..at + 8]).unwrap_or("");
        let mut hasher = crc32fast::Hasher::new();
        hasher.update(&bytes[..at]);
        hasher.update(CRC_BLANK.as_bytes());
        hasher.update(&bytes[at + 8..]);
        let found = format!("{:08x}", hasher.finalize());
        if found != stored {
            if stored == format!("{:08x}", crc32fast::hash(&bytes[8 + n..])) {
                return Err(bad(format!(
                    "written in format version 1 (checksum over the data only); this build reads version {FORMAT_VERSION}: train or save the model again"
                )));
            }
            return Err(bad(format!(
                "checksum mismatch (stored `{}`, computed {found}): the file is corrupt",
                stored.escape_default()
            )));
        }
        let header: Value =
            serde_json::from_slice(raw).map_err(|e| bad(format!("header is not JSON: {e}")))?;
        let Value::Object(header) = header else {
            return Err(bad("header is not a JSON object".into()));
        };
        let data = &bytes[8 + n..];
        let mut out = Container::default();
        let mut spans: Vec<(usize, usize, String, Vec<usize>)> = Vec::new();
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
            let bytes_needed = t
                .shape
                .iter()
                .try_fold(8usize, |acc, &d| acc.checked_mul(d));
            if a > b || b > data.len() || bytes_needed != Some(b - a) {
                return Err(bad(format!(
                    "tensor `{name}` spans bytes {a}..{b} of a {}-byte data section for shape {:?} (truncated?)",
                    data.len(),
                    t.shape
                )));
            }
            spans.push((a, b, name, t.shape));
        }
        // The tensors tile the data section exactly, in order, without overlap.
        spans.sort_by_key(|s| (s.0, s.1));
        let mut end = 0usize;
        for (a, b, name, shape) in spans {
            if a != end {
                return Err(bad(format!(
                    "tensor `{name}` starts at byte {a} of the data section, expected {end} (overlapping or gapped tensors)"
                )));
            }
            end = b;
            let values = data[a..b]
                .chunks_exact(8)
                .map(|c| f64::from_le_bytes(c.try_into().expect("8")))
                .collect();
            out.tensors.insert(name, (shape, values));
        }
        if end != data.len() {
            return Err(bad(format!(
                "data section is {} bytes but tensors cover {end}",
                data.len()
            )));
        }
        if out.metadata.remove("crc32").as_deref() != Some(stored) {
            return Err(bad("the crc32 metadata entry is malformed".into()));
        }
        Ok(out)
    }

    /// Reads a container file.
    pub fn read(path: &Path) -> Result<Self> {
        let bytes = read_file(path)?;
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
