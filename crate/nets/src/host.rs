//! Plain host-side tensors (shape + f32 data) used at the crate's boundary: fixture inputs and
//! outputs, geometry stages (FPS, Taubin smoothing) that run on the CPU, and conversion to and from
//! burn tensors on any device.

use burn::tensor::{DType, Device, Tensor, TensorData};

use crate::error::{NetsError, Result};

/// A dense row-major f32 array with its shape.
#[derive(Debug, Clone, PartialEq)]
pub struct HostTensor {
    /// Dimensions, outermost first.
    pub shape: Vec<usize>,
    /// Row-major values.
    pub data: Vec<f32>,
}

impl HostTensor {
    /// Builds a tensor, checking that the data length matches the shape.
    pub fn new(shape: Vec<usize>, data: Vec<f32>) -> Result<Self> {
        let n: usize = shape.iter().product();
        if n != data.len() {
            return Err(NetsError::Shape {
                name: "host tensor".into(),
                got: vec![data.len()],
                expected: format!("{n} values for shape {shape:?}"),
            });
        }
        Ok(Self { shape, data })
    }

    /// Number of values.
    pub fn len(&self) -> usize {
        self.data.len()
    }

    /// True when the tensor holds no values.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Reads a burn tensor back to the host as f32.
    pub fn from_tensor<const D: usize>(t: Tensor<D>) -> Result<Self> {
        let shape = t.dims().to_vec();
        let data = t
            .into_data()
            .convert::<f32>()
            .try_into_vec::<f32>()
            .map_err(|e| NetsError::Backend(format!("reading tensor back: {e:?}")))?;
        Ok(Self { shape, data })
    }
}

/// Device plus the float dtype every tensor of a model run is created with.
#[derive(Debug, Clone)]
pub struct Ctx {
    /// The burn device (its backend is chosen at run time).
    pub device: Device,
    /// Float dtype of weights and activations (F32, or F16 for GPUs).
    pub dtype: DType,
}

impl Ctx {
    /// An f32 context on `device`.
    pub fn new(device: Device) -> Self {
        Self { device, dtype: DType::F32 }
    }

    /// A context whose tensors use the dtype of `precision`; load weights with the same precision
    /// (f16 halves GPU memory and bandwidth; CPU backends may not support it).
    pub fn with_precision(device: Device, precision: crate::load::Precision) -> Self {
        Self { device, dtype: precision.dtype() }
    }

    /// Uploads host data as a rank-`D` tensor, checking the rank.
    pub fn upload<const D: usize>(&self, name: &str, h: &HostTensor) -> Result<Tensor<D>> {
        if h.shape.len() != D {
            return Err(NetsError::Shape {
                name: name.into(),
                got: h.shape.clone(),
                expected: format!("rank {D}"),
            });
        }
        Ok(self.tensor(h.data.clone(), h.shape.clone()))
    }

    /// Creates a tensor from f32 values in this context's dtype.
    pub fn tensor<const D: usize>(&self, data: Vec<f32>, shape: Vec<usize>) -> Tensor<D> {
        Tensor::from_data(TensorData::new(data, shape), (&self.device, self.dtype))
    }
}
