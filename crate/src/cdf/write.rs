//! Output writers of `squadgen cdf`: the quad mesh as PLY with per-vertex `cdf`/`dcdf` and the
//! red-to-blue colour map, samples as CSV (the issue's exact header), and samples as
//! safetensors under the published feature names (`xyz`, `normal`, `cdf`, `dcdf`, `gcdf`,
//! `gdcdf`, `offset`, `offset1..3`, `offsetb/c/d`, plus `face`), float32 as CDFGen's npz.

use super::colormap::red_blue;
use super::fields::{OFFSET_CENTRE, OFFSET_DUAL};
use super::sampling::FieldSamples;
use super::split::ChartSplit;
use super::CdfError;
use crate::io::MeshAttributes;
use safetensors::tensor::TensorView;
use safetensors::Dtype;
use std::collections::HashMap;
use std::fmt::Write as _;

/// The CSV header (offc = offset to the chart centre, offdc = to the dual-chart centre).
pub const CSV_HEADER: &str =
    "x,y,z,nx,ny,nz,cdf,dcdf,gcdf_x,gcdf_y,gcdf_z,gdcdf_x,gdcdf_y,gdcdf_z,offc_x,offc_y,offc_z,offdc_x,offdc_y,offdc_z,face";

/// Which field colours the PLY vertices.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColorField {
    /// Colour by CDF.
    Cdf,
    /// Colour by DCDF.
    Dcdf,
}

/// Per-vertex `cdf`, `dcdf` properties and colours for writing the quad mesh.
pub fn vertex_attributes(split: &ChartSplit, densify_n: u32, color: ColorField) -> MeshAttributes {
    let (c, d) = split.vertex_fields(densify_n);
    let colors = match color {
        ColorField::Cdf => c.iter().map(|&v| red_blue(v)).collect(),
        ColorField::Dcdf => d.iter().map(|&v| red_blue(v)).collect(),
    };
    MeshAttributes {
        vertex_scalars: vec![
            ("cdf".into(), c.iter().map(|&v| v as f32).collect()),
            ("dcdf".into(), d.iter().map(|&v| v as f32).collect()),
        ],
        vertex_colors: Some(colors),
        ..Default::default()
    }
}

/// The samples as CSV text, one row per sample.
pub fn to_csv(s: &FieldSamples) -> String {
    let mut out = String::with_capacity(64 + s.len() * 200);
    out.push_str(CSV_HEADER);
    out.push('\n');
    let v = |out: &mut String, a: [f32; 3]| {
        let _ = write!(out, ",{},{},{}", a[0], a[1], a[2]);
    };
    for i in 0..s.len() {
        let p = s.position[i];
        let _ = write!(out, "{},{},{}", p[0], p[1], p[2]);
        v(&mut out, s.normal[i]);
        let _ = write!(out, ",{},{}", s.cdf[i], s.dcdf[i]);
        v(&mut out, s.gcdf[i]);
        v(&mut out, s.gdcdf[i]);
        v(&mut out, s.offsets[OFFSET_CENTRE][i]);
        v(&mut out, s.offsets[OFFSET_DUAL][i]);
        let _ = writeln!(out, ",{}", s.face[i]);
    }
    out
}

fn bytes3(v: &[[f32; 3]]) -> Vec<u8> {
    v.iter().flat_map(|a| a.iter().flat_map(|x| x.to_le_bytes())).collect()
}

fn bytes1(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// The samples as a safetensors file. Scalars are `[N, 1]` and vectors `[N, 3]` float32 (the
/// published npz shapes), `face` is `[N]` int64. `fps` is a farthest-point ordering (index 0
/// first); for every k in `fps_sizes` its first k entries — which are exactly the k-point FPS,
/// FPS being greedy — are added under `{name}_fps_{k}` (the published loader's keys, e.g.
/// `xyz_fps_1024` and `xyz_fps_4096`) with the indices as `fps_index_{k}`.
pub fn to_safetensors(
    s: &FieldSamples,
    fps: &[u32],
    fps_sizes: &[usize],
    metadata: HashMap<String, String>,
) -> Result<Vec<u8>, CdfError> {
    let mut owned: Vec<(String, Dtype, Vec<usize>, Vec<u8>)> = Vec::new();
    let add_all =
        |suffix: &str, s: &FieldSamples, owned: &mut Vec<(String, Dtype, Vec<usize>, Vec<u8>)>| {
            let n = s.len();
            owned.push((format!("cdf{suffix}"), Dtype::F32, vec![n, 1], bytes1(&s.cdf)));
            owned.push((format!("dcdf{suffix}"), Dtype::F32, vec![n, 1], bytes1(&s.dcdf)));
            for (name, v) in s.vectors() {
                owned.push((format!("{name}{suffix}"), Dtype::F32, vec![n, 3], bytes3(v)));
            }
            let face: Vec<u8> = s.face.iter().flat_map(|&f| (f as i64).to_le_bytes()).collect();
            owned.push((format!("face{suffix}"), Dtype::I64, vec![n], face));
        };
    add_all("", s, &mut owned);
    let mut sizes = fps_sizes.to_vec();
    sizes.sort_unstable();
    sizes.dedup();
    for k in sizes {
        if k > fps.len() {
            return Err(CdfError::TooFewSamples { requested: k, available: fps.len() });
        }
        let idx = &fps[..k];
        add_all(&format!("_fps_{k}"), &s.select(idx), &mut owned);
        let ib: Vec<u8> = idx.iter().flat_map(|&i| (i as i64).to_le_bytes()).collect();
        owned.push((format!("fps_index_{k}"), Dtype::I64, vec![k], ib));
    }
    let mut views = Vec::with_capacity(owned.len());
    for (name, dtype, shape, data) in &owned {
        let view = TensorView::new(*dtype, shape.clone(), data)
            .map_err(|e| CdfError::Write(format!("safetensors: {e:?}")))?;
        views.push((name.clone(), view));
    }
    let meta = if metadata.is_empty() { None } else { Some(metadata) };
    safetensors::serialize(views, &meta).map_err(|e| CdfError::Write(format!("safetensors: {e:?}")))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cdf::{farthest_point_sampling, ChartSplit, DEFAULT_SHARP_ANGLE_DEG, OFFSET_NAMES};
    use crate::mesh::shapes;
    use safetensors::SafeTensors;

    fn samples() -> (ChartSplit, FieldSamples) {
        let split = ChartSplit::from_quad_mesh(&shapes::cube(2), DEFAULT_SHARP_ANGLE_DEG).unwrap();
        let s = split.sample(100, 0, 0).unwrap();
        (split, s)
    }

    #[test]
    fn csv_has_the_issue_header_and_one_row_per_sample() {
        let (_, s) = samples();
        let text = to_csv(&s);
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some(CSV_HEADER));
        let rows: Vec<&str> = lines.collect();
        assert_eq!(rows.len(), 100);
        for (i, r) in rows.iter().enumerate() {
            let cols: Vec<&str> = r.split(',').collect();
            assert_eq!(cols.len(), 21);
            assert_eq!(cols[6].parse::<f32>().unwrap(), s.cdf[i]);
            assert_eq!(cols[14].parse::<f32>().unwrap(), s.offsets[OFFSET_CENTRE][i][0]);
            assert_eq!(cols[17].parse::<f32>().unwrap(), s.offsets[OFFSET_DUAL][i][0]);
            assert_eq!(cols[20].parse::<u32>().unwrap(), s.face[i]);
        }
    }

    #[test]
    fn safetensors_carry_the_published_feature_names() {
        let (_, s) = samples();
        let idx = farthest_point_sampling(&s.position, 16).unwrap();
        let bytes = to_safetensors(
            &s,
            &idx,
            &[16, 4],
            HashMap::from([("seed".to_owned(), "0".to_owned())]),
        )
        .unwrap();
        let st = SafeTensors::deserialize(&bytes).unwrap();
        let mut names = vec!["xyz", "normal", "cdf", "dcdf", "gcdf", "gdcdf", "face"];
        names.extend(OFFSET_NAMES);
        for n in &names {
            let t = st.tensor(n).unwrap();
            let want: Vec<usize> = match *n {
                "cdf" | "dcdf" => vec![100, 1],
                "face" => vec![100],
                _ => vec![100, 3],
            };
            assert_eq!(t.shape(), want.as_slice(), "{n}");
            let fps = st.tensor(&format!("{n}_fps_16")).unwrap();
            assert_eq!(fps.shape()[0], 16);
        }
        let cdf = st.tensor("cdf").unwrap();
        let first = f32::from_le_bytes(cdf.data()[..4].try_into().unwrap());
        assert_eq!(first, s.cdf[0]);
        let offc = st.tensor("offsetc").unwrap();
        let x = f32::from_le_bytes(offc.data()[12..16].try_into().unwrap());
        assert_eq!(x, s.offsets[OFFSET_CENTRE][1][0]);
        assert_eq!(st.tensor("fps_index_16").unwrap().shape(), &[16]);
        // The 4-point set is the prefix of the 16-point ordering, i.e. the 4-point FPS.
        let four = st.tensor("fps_index_4").unwrap();
        let got: Vec<i64> =
            four.data().chunks(8).map(|b| i64::from_le_bytes(b.try_into().unwrap())).collect();
        let want = farthest_point_sampling(&s.position, 4).unwrap();
        assert_eq!(got, want.iter().map(|&i| i as i64).collect::<Vec<_>>());
        assert!(to_safetensors(&s, &idx, &[17], HashMap::new()).is_err());
    }

    #[test]
    fn ply_attributes_match_the_mesh() {
        let (split, _) = samples();
        let a = vertex_attributes(&split, 0, ColorField::Dcdf);
        let mesh = shapes::cube(2);
        a.validate("cube.ply", &mesh).unwrap();
        let bytes = crate::io::write_ply("cube.ply", &mesh, &a).unwrap();
        let (_, back) = crate::io::read_ply_with_attributes("cube.ply", &bytes).unwrap();
        let dcdf = &back.vertex_scalars.iter().find(|(n, _)| n == "dcdf").unwrap().1;
        // Cube corners have DCDF 1 (dark red), face centres 0 (dark blue).
        assert_eq!(dcdf.iter().filter(|&&d| d == 1.0).count(), 8);
        assert_eq!(back.vertex_colors.unwrap().iter().filter(|&&c| c == [128, 0, 0]).count(), 8);
    }
}
