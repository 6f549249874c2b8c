//! Host tensors to and from safetensors files with string metadata: the checkpoints a run writes
//! (under the official keys, so `crate::load` reads them as it reads the released files) and its
//! resumable state. A file is written to a temporary name and renamed, so a stopped run never
//! leaves a half-written checkpoint.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use safetensors::tensor::TensorView;
use safetensors::{Dtype, SafeTensors};

use crate::error::{NetsError, Result};
use crate::host::HostTensor;

/// Writes f32 tensors and metadata to `path` (atomically: temporary file, then rename).
pub fn write_safetensors(
    path: &Path,
    tensors: &BTreeMap<String, HostTensor>,
    metadata: &BTreeMap<String, String>,
) -> Result<()> {
    let bytes: Vec<(String, Vec<u8>, Vec<usize>)> = tensors
        .iter()
        .map(|(k, h)| {
            (k.clone(), h.data.iter().flat_map(|v| v.to_le_bytes()).collect(), h.shape.clone())
        })
        .collect();
    let views = bytes
        .iter()
        .map(|(k, b, shape)| {
            TensorView::new(Dtype::F32, shape.clone(), b)
                .map(|v| (k.clone(), v))
                .map_err(|e| NetsError::Format(format!("{k}: {e}")))
        })
        .collect::<Result<Vec<_>>>()?;
    let meta: HashMap<String, String> = metadata.clone().into_iter().collect();
    let data =
        safetensors::serialize(views, &Some(meta)).map_err(|e| NetsError::Format(e.to_string()))?;
    let tmp = path.with_extension("safetensors.part");
    let io = |source| NetsError::Io { path: path.display().to_string(), source };
    std::fs::write(&tmp, data).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(io)
}

/// Reads every tensor (as f32) and the metadata of a safetensors file.
pub fn read_safetensors(
    path: &Path,
) -> Result<(BTreeMap<String, HostTensor>, BTreeMap<String, String>)> {
    let bytes = std::fs::read(path)
        .map_err(|source| NetsError::Io { path: path.display().to_string(), source })?;
    let fmt =
        |e: safetensors::SafeTensorError| NetsError::Format(format!("{}: {e}", path.display()));
    let st = SafeTensors::deserialize(&bytes).map_err(fmt)?;
    let (_, meta) = SafeTensors::read_metadata(&bytes).map_err(fmt)?;
    let mut out = BTreeMap::new();
    for (k, v) in st.tensors() {
        if v.dtype() != Dtype::F32 {
            return Err(NetsError::Dtype { key: k, dtype: format!("{:?}", v.dtype()) });
        }
        let data = v
            .data()
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect();
        out.insert(k, HostTensor::new(v.shape().to_vec(), data)?);
    }
    let metadata = meta.metadata().clone().unwrap_or_default().into_iter().collect();
    Ok((out, metadata))
}
