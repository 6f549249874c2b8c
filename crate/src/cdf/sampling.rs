//! Surface sampling of the fields: area-weighted uniform random points on the split surface
//! (CDFGen samples its subdivided mesh the same way, `-n 50000 -s 0`) and farthest-point
//! subsets ([`super::fps`]), into one structure-of-arrays type that training and extraction
//! share. Deterministic for a seed: `StdRng::seed_from_u64(seed)` from rand 0.8.

use super::fields::OFFSET_NAMES;
use super::split::ChartSplit;
use super::CdfError;
use glam::DVec3;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// Field samples as parallel arrays (one entry per sample in each).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FieldSamples {
    /// Positions.
    pub position: Vec<[f32; 3]>,
    /// Unit normals of the split-surface triangle holding the sample.
    pub normal: Vec<[f32; 3]>,
    /// The mesh face holding the sample.
    pub face: Vec<u32>,
    /// Chart distance field.
    pub cdf: Vec<f32>,
    /// Dual chart distance field.
    pub dcdf: Vec<f32>,
    /// Unit surface gradient of `cdf`.
    pub gcdf: Vec<[f32; 3]>,
    /// Unit surface gradient of `dcdf`.
    pub gdcdf: Vec<[f32; 3]>,
    /// The seven offsets in [`OFFSET_NAMES`] order (`offsets[0]` = `offset`, to the dual-chart
    /// centre; `offsets[5]` = `offsetc`, to the chart centre).
    pub offsets: [Vec<[f32; 3]>; 7],
}

fn f3(v: DVec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

impl FieldSamples {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// An empty set with room for `n` samples.
    pub fn with_capacity(n: usize) -> Self {
        let v3 = || Vec::with_capacity(n);
        Self {
            position: v3(),
            normal: v3(),
            face: Vec::with_capacity(n),
            cdf: Vec::with_capacity(n),
            dcdf: Vec::with_capacity(n),
            gcdf: v3(),
            gdcdf: v3(),
            offsets: std::array::from_fn(|_| v3()),
        }
    }

    /// Appends the fields of point `p` on split triangle `t`.
    pub fn push_point(&mut self, split: &ChartSplit, t: u32, p: DVec3, densify_n: u32) {
        let tri = &split.triangles[t as usize];
        let f = split.evaluate(t, p, densify_n);
        self.position.push(f3(p));
        self.normal.push(f3(tri.normal));
        self.face.push(split.cells[tri.cell as usize].face.0);
        self.cdf.push(f.cdf as f32);
        self.dcdf.push(f.dcdf as f32);
        self.gcdf.push(f3(f.gcdf));
        self.gdcdf.push(f3(f.gdcdf));
        for (k, o) in f.offsets.iter().enumerate() {
            self.offsets[k].push(f3(*o));
        }
    }

    /// The samples at `indices`, in that order.
    pub fn select(&self, indices: &[u32]) -> Self {
        let pick3 = |v: &Vec<[f32; 3]>| indices.iter().map(|&i| v[i as usize]).collect();
        let pick1 = |v: &Vec<f32>| indices.iter().map(|&i| v[i as usize]).collect();
        Self {
            position: pick3(&self.position),
            normal: pick3(&self.normal),
            face: indices.iter().map(|&i| self.face[i as usize]).collect(),
            cdf: pick1(&self.cdf),
            dcdf: pick1(&self.dcdf),
            gcdf: pick3(&self.gcdf),
            gdcdf: pick3(&self.gdcdf),
            offsets: std::array::from_fn(|k| pick3(&self.offsets[k])),
        }
    }

    /// The 3-vector features by published name (`xyz`, `normal`, `gcdf`, `gdcdf`, offsets).
    pub fn vectors(&self) -> Vec<(&'static str, &[[f32; 3]])> {
        let mut out: Vec<(&'static str, &[[f32; 3]])> = vec![
            ("xyz", &self.position),
            ("normal", &self.normal),
            ("gcdf", &self.gcdf),
            ("gdcdf", &self.gdcdf),
        ];
        for (k, name) in OFFSET_NAMES.iter().enumerate() {
            out.push((name, &self.offsets[k]));
        }
        out
    }
}

impl ChartSplit {
    /// `n` area-weighted uniform random samples of the split surface with every field,
    /// deterministic for `seed`; `densify_n` as in [`ChartSplit::evaluate`].
    pub fn sample(&self, n: usize, seed: u64, densify_n: u32) -> Result<FieldSamples, CdfError> {
        if densify_n > super::densify::MAX_DENSIFY {
            return Err(CdfError::DensifyOutOfRange(densify_n));
        }
        let mut cumulative = Vec::with_capacity(self.triangles.len());
        let mut total = 0.0;
        for t in &self.triangles {
            total += t.area;
            cumulative.push(total);
        }
        if !(total > 0.0) || !total.is_finite() {
            return Err(CdfError::ZeroArea);
        }
        let mut rng = StdRng::seed_from_u64(seed);
        let mut out = FieldSamples::with_capacity(n);
        for _ in 0..n {
            let r: f64 = rng.gen::<f64>() * total;
            // First triangle whose cumulative area exceeds r (zero-area triangles are skipped).
            let t = cumulative.partition_point(|&c| c <= r).min(cumulative.len() - 1);
            let (r1, r2): (f64, f64) = (rng.gen(), rng.gen());
            let s = r1.sqrt();
            let [a, b, c] = self.triangle_corners(t as u32);
            let p = a * (1.0 - s) + b * (s * (1.0 - r2)) + c * (s * r2);
            out.push_point(self, t as u32, p, densify_n);
        }
        Ok(out)
    }
}
