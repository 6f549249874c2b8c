//! Plain host-side tensors (shape + f32 data) used at the crate's boundary: fixture inputs and
//! outputs, geometry stages (FPS, Taubin smoothing) that run on the CPU, and conversion to and from
//! burn tensors on any device.

use burn::tensor::{DType, Device, Tensor, TensorData};

use crate::error::{NetsError, Result};
use crate::load::Precision;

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

/// Device plus the float types a model run's parameters and activations use.
#[derive(Debug, Clone)]
pub struct Ctx {
    /// The burn device (its backend is chosen at run time).
    pub device: Device,
    /// Float types of parameters and activations.
    pub precision: Precision,
}

impl Ctx {
    /// An f32 context on `device`.
    pub fn new(device: Device) -> Self {
        Self { device, precision: Precision::F32 }
    }

    /// A context with `precision`; load weights with the same precision.
    pub fn with_precision(device: Device, precision: Precision) -> Self {
        Self { device, precision }
    }

    /// A context with `precision`, or an error when the device cannot store f16 (burn's
    /// ndarray backend, or a wgpu adapter without shader-f16).
    pub fn checked(device: Device, precision: Precision) -> Result<Self> {
        if precision != Precision::F32 && !device.supports_dtype(DType::F16) {
            return Err(NetsError::Backend(format!(
                "precision {precision} needs f16 on the device, which this one lacks (the ndarray \
                 backend never has it; wgpu needs an adapter with shader-f16): use f32"
            )));
        }
        Ok(Self::with_precision(device, precision))
    }

    /// The same precision on another device (the autodiff device's inner one).
    pub fn on(&self, device: Device) -> Self {
        Self { device, precision: self.precision }
    }

    /// The dtype activations are created in.
    pub fn dtype(&self) -> DType {
        self.precision.dtype()
    }

    /// A parameter of PyTorch shape `shape` as a flat tensor, in the dtype the precision stores
    /// such a parameter in.
    pub fn parameter(&self, data: Vec<f32>, shape: &[usize]) -> Tensor<1> {
        let n = data.len();
        let dtype = self.precision.stored_dtype(shape.len());
        Tensor::from_data(TensorData::new(data, vec![n]), (&self.device, dtype))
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
        Tensor::from_data(TensorData::new(data, shape), (&self.device, self.dtype()))
    }
}

#[cfg(all(test, feature = "ndarray"))]
mod tests {
    use super::*;

    #[test]
    fn f16_precisions_are_refused_where_the_device_has_no_f16() {
        let dev = crate::device(crate::BackendKind::Ndarray).unwrap();
        for p in [Precision::F16Weights, Precision::F16] {
            let err = Ctx::checked(dev.clone(), p).unwrap_err().to_string();
            assert!(err.contains(&p.to_string()) && err.contains("use f32"), "{err}");
        }
        assert_eq!(Ctx::checked(dev, Precision::F32).unwrap().precision, Precision::F32);
    }

    #[test]
    fn f16_weights_store_matrices_only_in_f16() {
        let p = Precision::F16Weights;
        assert_eq!(
            (p.stored_dtype(1), p.stored_dtype(2), p.stored_dtype(3)),
            (DType::F32, DType::F16, DType::F16)
        );
        assert_eq!((p.dtype(), Precision::F16.dtype()), (DType::F32, DType::F16));
        for s in ["f32", "f16-weights", "f16"] {
            assert_eq!(s.parse::<Precision>().unwrap().to_string(), s);
        }
        assert!("bf16".parse::<Precision>().is_err());
    }
}
