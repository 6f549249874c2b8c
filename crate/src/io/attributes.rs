//! Per-vertex and per-face properties that travel with a mesh through files.
//!
//! Later pipeline stages write their fields (cross-field data, chart ids, chart colours) as
//! PLY properties and read them back; the GLB writer turns colours into `COLOR_0` for viewers.

use super::error::MeshIoError;
use crate::mesh::PolyMesh;

/// Named per-element properties written with (or read back from) a mesh.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshAttributes {
    /// Per-vertex float properties, one value per vertex each.
    pub vertex_scalars: Vec<(String, Vec<f32>)>,
    /// Per-face float properties, one value per face each.
    pub face_scalars: Vec<(String, Vec<f32>)>,
    /// Per-vertex colours (PLY `red`/`green`/`blue` as uchar).
    pub vertex_colors: Option<Vec<[u8; 3]>>,
    /// Per-face colours (PLY `red`/`green`/`blue` as uchar).
    pub face_colors: Option<Vec<[u8; 3]>>,
    /// Per-face integer properties (chart ids, labels), one value per face each.
    pub face_ints: Vec<(String, Vec<i32>)>,
}

/// Property names a writer emits itself, so attributes must not reuse them.
const RESERVED_VERTEX: [&str; 6] = ["x", "y", "z", "red", "green", "blue"];
const RESERVED_FACE: [&str; 5] = ["vertex_indices", "vertex_index", "red", "green", "blue"];

impl MeshAttributes {
    /// True when no attribute is present.
    pub fn is_empty(&self) -> bool {
        self.vertex_scalars.is_empty()
            && self.face_scalars.is_empty()
            && self.vertex_colors.is_none()
            && self.face_colors.is_none()
            && self.face_ints.is_empty()
    }

    /// Checks every array against the mesh's vertex and face counts and every name for use as a
    /// PLY property name (non-empty, printable ASCII without spaces, unique, not reserved).
    pub fn validate(&self, file: &str, mesh: &PolyMesh) -> Result<(), MeshIoError> {
        let nv = mesh.num_vertices();
        let nf = mesh.num_faces();
        let err = |element: &'static str, name: &str, message: String| MeshIoError::Attribute {
            file: file.to_owned(),
            element,
            name: name.to_owned(),
            message,
        };
        let check_len = |element: &'static str, name: &str, len: usize, expected: usize| {
            if len == expected {
                Ok(())
            } else {
                Err(err(element, name, format!("has {len} values, mesh has {expected} {element}s")))
            }
        };
        if let Some(c) = &self.vertex_colors {
            check_len("vertex", "colors", c.len(), nv)?;
        }
        if let Some(c) = &self.face_colors {
            check_len("face", "colors", c.len(), nf)?;
        }
        let mut vertex_names: Vec<&str> = Vec::new();
        for (name, values) in &self.vertex_scalars {
            check_name("vertex", name, &RESERVED_VERTEX, &vertex_names)
                .map_err(|m| err("vertex", name, m))?;
            check_len("vertex", name, values.len(), nv)?;
            vertex_names.push(name);
        }
        let mut face_names: Vec<&str> = Vec::new();
        for (name, values) in &self.face_scalars {
            check_name("face", name, &RESERVED_FACE, &face_names)
                .map_err(|m| err("face", name, m))?;
            check_len("face", name, values.len(), nf)?;
            face_names.push(name);
        }
        for (name, values) in &self.face_ints {
            check_name("face", name, &RESERVED_FACE, &face_names)
                .map_err(|m| err("face", name, m))?;
            check_len("face", name, values.len(), nf)?;
            face_names.push(name);
        }
        Ok(())
    }

    /// The per-vertex scalar called `name`, if present.
    pub fn vertex_scalar(&self, name: &str) -> Option<&[f32]> {
        self.vertex_scalars.iter().find(|(n, _)| n == name).map(|(_, v)| v.as_slice())
    }

    /// The per-face scalar called `name`, if present.
    pub fn face_scalar(&self, name: &str) -> Option<&[f32]> {
        self.face_scalars.iter().find(|(n, _)| n == name).map(|(_, v)| v.as_slice())
    }

    /// The per-face integer property called `name`, if present.
    pub fn face_int(&self, name: &str) -> Option<&[i32]> {
        self.face_ints.iter().find(|(n, _)| n == name).map(|(_, v)| v.as_slice())
    }
}

fn check_name(element: &str, name: &str, reserved: &[&str], seen: &[&str]) -> Result<(), String> {
    if name.is_empty() {
        return Err("empty property name".into());
    }
    if !name.bytes().all(|b| b.is_ascii_graphic()) {
        return Err("property names must be printable ASCII without spaces".into());
    }
    if reserved.contains(&name) {
        return Err(format!("name is reserved for the {element} element"));
    }
    if seen.contains(&name) {
        return Err("duplicate property name".into());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn validate_lengths_and_names() {
        let mesh = PolyMesh::from_faces(vec![DVec3::ZERO, DVec3::X, DVec3::Y], [[0u32, 1, 2]]);
        let mut a = MeshAttributes::default();
        assert!(a.is_empty());
        a.vertex_scalars.push(("cdf".into(), vec![0.0; 3]));
        a.face_ints.push(("chart".into(), vec![1]));
        a.validate("out.ply", &mesh).unwrap();
        a.face_scalars.push(("w".into(), vec![0.0; 2]));
        let e = a.validate("out.ply", &mesh).unwrap_err();
        assert!(matches!(e, MeshIoError::Attribute { element: "face", .. }), "{e}");
        assert!(e.to_string().starts_with("out.ply: attribute \"w\" on face"), "{e}");
        a.face_scalars.clear();
        a.vertex_scalars.push(("bad name".into(), vec![0.0; 3]));
        assert!(matches!(a.validate("o", &mesh), Err(MeshIoError::Attribute { .. })));
        a.vertex_scalars.pop();
        a.vertex_scalars.push(("x".into(), vec![0.0; 3]));
        assert!(matches!(a.validate("o", &mesh), Err(MeshIoError::Attribute { .. })));
        a.vertex_scalars.pop();
        a.vertex_colors = Some(vec![[0, 0, 0]; 4]);
        assert!(matches!(a.validate("o", &mesh), Err(MeshIoError::Attribute { .. })));
    }
}
