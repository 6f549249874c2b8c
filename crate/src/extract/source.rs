//! Field sources for extraction (paper section 6.4, "Discretization": fields queried at triangle
//! centres): the oracle, which evaluates the exact fields of a known quad layout
//! ([`crate::cdf::ChartSplit`]) at the closest point of that quad mesh, and [`FileFields`], the
//! published pipeline's `extract_mesh.npz` (keys `cdf`, `dcdf`, `offset` to the dual-chart
//! centre, `offsetc` to the chart centre, `invT`; rows per face, or faces then vertices) or the
//! same keys in safetensors.

use super::{ExtractError, FieldSource, FieldValue};
use crate::cdf::ChartSplit;
use crate::cdf::{OFFSET_CENTRE, OFFSET_DUAL};
use crate::io::npz::{Array, NpzArchive};
use crate::mesh::bvh::Bvh;
use crate::mesh::{FaceId, PolyMesh};
use glam::DVec3;

/// Exact fields of a pure-quad layout, transferred to query points by closest point.
pub struct OracleSource {
    split: ChartSplit,
    bvh: Bvh<[DVec3; 3]>,
    /// Quad face of each triangle in `bvh`.
    origin: Vec<u32>,
    /// Densification factor of appendix A.2 (0: the plain fields).
    densify: u32,
    /// Connected component of each quad face.
    face_component: Vec<u32>,
    /// Number of components.
    components: usize,
    /// Per component, a densification factor replacing `densify` (empty: `densify` everywhere).
    component_densify: Vec<u32>,
}

impl OracleSource {
    /// The oracle of a pure-quad manifold mesh, charts cut at edges sharper than
    /// `sharp_angle_deg` (CDFGen: 130).
    pub fn new(quad: &PolyMesh, sharp_angle_deg: f64) -> Result<Self, ExtractError> {
        let split = ChartSplit::from_quad_mesh(quad, sharp_angle_deg)?;
        let (tris, origin) = quad.triangulated();
        let bvh = Bvh::new((0..tris.num_triangles()).map(|t| tris.triangle_positions(t)).collect());
        let (face_component, components) = crate::mesh::face_components(
            quad.num_vertices(),
            (0..quad.num_faces()).map(|f| quad.face(f)),
        );
        Ok(Self {
            split,
            bvh,
            origin,
            densify: 0,
            face_component,
            components,
            component_densify: Vec::new(),
        })
    }

    /// Number of connected components of the quad mesh.
    pub fn num_components(&self) -> usize {
        self.components
    }

    /// Per connected component, true when one of its charts shares all its corners with itself
    /// or another chart ([`crate::cdf::charts_sharing_corners`]): the plain fields cannot
    /// describe it, only the densified ones can.
    pub fn components_needing_densify(&self) -> Vec<bool> {
        let mut needs = vec![false; self.components];
        let charts = &self.split.charts;
        for (chart, shares) in charts.iter().zip(crate::cdf::charts_sharing_corners(charts)) {
            if let (true, Some(f)) = (shares, chart.faces.first()) {
                needs[self.face_component[f.idx()] as usize] = true;
            }
        }
        needs
    }

    /// The quad-mesh component whose surface is closest to `p`.
    pub fn component_at(&self, p: DVec3) -> Option<u32> {
        let hit = self.bvh.closest(p)?;
        Some(self.face_component[self.origin[hit.index as usize] as usize])
    }

    /// The same oracle with one densification factor per quad-mesh component (indexed as
    /// [`Self::component_at`]; missing entries are plain). Appendix A.2's fix is needed by the
    /// components whose charts share all corners (a wheel that is one torus chart) and costs the
    /// others accuracy: more, smaller charts.
    pub fn with_component_densify(mut self, factors: Vec<u32>) -> Self {
        self.set_component_densify(factors);
        self
    }

    /// Sets the per-component factors in place ([`Self::with_component_densify`]; empty: the one
    /// factor everywhere), so that trying several costs no rebuild of the chart split and tree.
    pub fn set_component_densify(&mut self, factors: Vec<u32>) {
        self.component_densify =
            factors.into_iter().map(|n| n.min(crate::cdf::densify::MAX_DENSIFY)).collect();
    }

    /// The same oracle giving the densified fields of appendix A.2 (each chart split into
    /// (2n)² charts; 0: plain), the paper's fix for layouts whose charts share all corners.
    pub fn with_densify(mut self, n: u32) -> Self {
        self.set_densify(n);
        self
    }

    /// Sets the densification factor in place ([`Self::with_densify`]).
    pub fn set_densify(&mut self, n: u32) {
        self.densify = n.min(crate::cdf::densify::MAX_DENSIFY);
    }

    /// The densification factor in use.
    pub fn densify(&self) -> u32 {
        self.densify
    }

    /// The chart split the fields come from.
    pub fn split(&self) -> &ChartSplit {
        &self.split
    }

    /// Fields at one point.
    pub fn field_at(&self, p: DVec3) -> Option<FieldValue> {
        let hit = self.bvh.closest(p)?;
        let face = self.origin[hit.index as usize];
        let t = self.split.locate(FaceId(face), hit.point)?;
        let densify = if self.component_densify.is_empty() {
            self.densify
        } else {
            self.component_densify
                .get(self.face_component[face as usize] as usize)
                .copied()
                .unwrap_or(0)
        };
        let f = self.split.evaluate(t, hit.point, densify);
        // Offsets are relative to the evaluated point; re-anchor them at the query.
        let shift = hit.point - p;
        Some(FieldValue {
            cdf: f.cdf,
            dcdf: f.dcdf,
            to_centre: f.offsets[OFFSET_CENTRE] + shift,
            to_dual_centre: f.offsets[OFFSET_DUAL] + shift,
        })
    }
}

impl FieldSource for OracleSource {
    fn fields(&self, points: &[DVec3]) -> Result<Vec<FieldValue>, ExtractError> {
        use rayon::prelude::*;
        // Closest-point queries are independent; half a million of them are worth the threads.
        points
            .par_iter()
            .map(|&p| {
                self.field_at(p)
                    .ok_or_else(|| ExtractError::Mesh("oracle mesh has no faces".into()))
            })
            .collect()
    }
}

/// Fields read from a file, one row per face of the mesh they were computed for (vertex rows,
/// when present, are dropped: extraction reads face values).
#[derive(Clone, Debug, PartialEq)]
pub struct FileFields {
    /// Per-face values, in face order.
    pub values: Vec<FieldValue>,
    /// The published `invT` (3 × 4: inverse rotation and centre) when the file has it.
    pub inv_t: Option<[[f64; 4]; 3]>,
}

/// An error naming the first row of `key` (`width` values per row) that holds a NaN or an
/// infinity: clamping would turn ±∞ into a plausible 0 or 1, and a NaN offset would silently
/// predict no chart centre.
fn finite_rows(key: &str, data: &[f64], width: usize) -> Result<(), ExtractError> {
    match data.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(ExtractError::File(format!(
            "`{key}` row {} is not finite ({})",
            i / width,
            data[i]
        ))),
    }
}

impl FileFields {
    /// Builds per-face fields from named arrays for a mesh of `faces` faces and `vertices`
    /// vertices.
    pub fn from_arrays<'a>(
        get: impl Fn(&str) -> Option<&'a Array>,
        faces: usize,
        vertices: usize,
    ) -> Result<Self, ExtractError> {
        // The face rows of `name` (`width` values each), checked against the mesh: faces, or
        // faces then vertices, every face value finite.
        let face_rows = |name: &'static str, width: usize| -> Result<&'a [f64], ExtractError> {
            let a = get(name).ok_or(ExtractError::MissingKey(name))?;
            let rows = a.shape.first().copied().unwrap_or(0);
            if rows != faces && rows != faces + vertices {
                return Err(ExtractError::RowCount { key: name, found: rows, faces, vertices });
            }
            if a.data.len() != width * rows {
                let expected = if width == 1 {
                    "have one value per row".to_owned()
                } else {
                    format!("be [N, {width}]")
                };
                return Err(ExtractError::File(format!(
                    "`{name}` must {expected}, shape {:?}",
                    a.shape
                )));
            }
            let data = &a.data[..width * faces];
            finite_rows(name, data, width)?;
            Ok(data)
        };
        // QuadExtraction clamps both fields to [0, 1].
        let scalar = |name| {
            face_rows(name, 1).map(|d| d.iter().map(|v| v.clamp(0.0, 1.0)).collect::<Vec<f64>>())
        };
        let vector = |name| {
            face_rows(name, 3)
                .map(|d| d.chunks_exact(3).map(DVec3::from_slice).collect::<Vec<DVec3>>())
        };
        let (cdf, dcdf) = (scalar("cdf")?, scalar("dcdf")?);
        let (dual, centre) = (vector("offset")?, vector("offsetc")?);
        let inv_t = match get("invT") {
            None => None,
            Some(a) if a.data.len() == 12 => {
                Some(std::array::from_fn(|r| std::array::from_fn(|c| a.data[4 * r + c])))
            }
            Some(a) => {
                return Err(ExtractError::File(format!(
                    "`invT` must be 3 × 4, shape {:?}",
                    a.shape
                )))
            }
        };
        let values = (0..faces)
            .map(|i| FieldValue {
                cdf: cdf[i],
                dcdf: dcdf[i],
                to_centre: centre[i],
                to_dual_centre: dual[i],
            })
            .collect();
        Ok(Self { values, inv_t })
    }

    /// [`Self::from_arrays`] over arrays a reader has parsed, by key.
    fn from_named(
        arrays: &[(&str, Array)],
        faces: usize,
        vertices: usize,
    ) -> Result<Self, ExtractError> {
        Self::from_arrays(
            |name| arrays.iter().find(|(k, _)| *k == name).map(|(_, a)| a),
            faces,
            vertices,
        )
    }

    /// Reads a field file named `name`, its extension (`.npz` or `.safetensors`) picking the
    /// reader, for a mesh of the given size.
    pub fn from_named_bytes(
        name: &str,
        bytes: &[u8],
        faces: usize,
        vertices: usize,
    ) -> Result<Self, ExtractError> {
        let ext = name.rsplit_once('.').map(|(_, e)| e.to_ascii_lowercase());
        match ext.as_deref() {
            Some("npz") => Self::from_npz(bytes, faces, vertices),
            Some("safetensors") => Self::from_safetensors(bytes, faces, vertices),
            _ => Err(ExtractError::File("fields must be .npz or .safetensors".into())),
        }
    }

    /// Reads a numpy `.npz` (stored or deflated entries, [`crate::io::npz`]) for a mesh of the
    /// given size.
    pub fn from_npz(bytes: &[u8], faces: usize, vertices: usize) -> Result<Self, ExtractError> {
        let archive = NpzArchive::open(bytes)?;
        // Only the arrays the extractor reads are inflated and parsed; a broken one is reported
        // as such (naming its entry) rather than as a missing key.
        let mut arrays = Vec::new();
        for key in FIELD_KEYS {
            if let Some(array) = archive.array(key)? {
                arrays.push((key, array));
            }
        }
        Self::from_named(&arrays, faces, vertices)
    }

    /// Reads a safetensors file with the same keys for a mesh of the given size.
    pub fn from_safetensors(
        bytes: &[u8],
        faces: usize,
        vertices: usize,
    ) -> Result<Self, ExtractError> {
        let st = safetensors::SafeTensors::deserialize(bytes)
            .map_err(|e| ExtractError::File(format!("safetensors: {e}")))?;
        let mut arrays = Vec::new();
        for key in FIELD_KEYS {
            if let Ok(t) = st.tensor(key) {
                let data = decode(t.dtype(), t.data()).ok_or_else(|| {
                    ExtractError::File(format!(
                        "safetensors: `{key}` has dtype {:?}; F32 or F64 expected",
                        t.dtype()
                    ))
                })?;
                arrays.push((key, Array { shape: t.shape().to_vec(), data }));
            }
        }
        Self::from_named(&arrays, faces, vertices)
    }
}

impl FieldSource for FileFields {
    /// Query points must be the face centres of the mesh the file was written for, in order.
    fn fields(&self, points: &[DVec3]) -> Result<Vec<FieldValue>, ExtractError> {
        if points.len() != self.values.len() {
            return Err(ExtractError::FieldCount {
                values: self.values.len(),
                faces: points.len(),
            });
        }
        Ok(self.values.clone())
    }
}

/// The values of a safetensors tensor (little endian) of float32 or float64; `None` for other
/// types.
fn decode(dtype: safetensors::Dtype, bytes: &[u8]) -> Option<Vec<f64>> {
    use safetensors::Dtype;
    Some(match dtype {
        Dtype::F32 => bytes
            .chunks_exact(4)
            .map(|c| f64::from(f32::from_le_bytes([c[0], c[1], c[2], c[3]])))
            .collect(),
        Dtype::F64 => bytes
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(std::array::from_fn(|i| c[i])))
            .collect(),
        _ => return None,
    })
}

/// The keys of a field file the extractor reads (`invT` is optional).
const FIELD_KEYS: [&str; 5] = ["cdf", "dcdf", "offset", "offsetc", "invT"];
