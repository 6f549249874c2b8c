//! STL reading (ascii and binary) and binary writing.
//!
//! STL stores a triangle soup: every facet repeats its corner coordinates. The reader welds
//! corners whose coordinates are exactly equal so the mesh has connectivity for the layout
//! stages; welding within a tolerance is the mesh module's job. Binary files are recognised by
//! their size (84 + 50 n bytes) even when their 80-byte header starts with `solid`.

use std::collections::HashMap;

use super::error::{Location, MeshIoError};
use super::text::{parse_f64, show, Tokens};
use super::{check_faces_for_write, exceeds_element_limit, MAX_ELEMENTS};
use crate::mesh::PolyMesh;
use glam::DVec3;

/// True when `bytes` have exactly the size a binary STL with the triangle count in its header has.
pub(crate) fn is_binary_stl_size(bytes: &[u8]) -> bool {
    match bytes.get(80..84) {
        Some(&[a, b, c, d]) => 84 + 50 * u64::from(u32::from_le_bytes([a, b, c, d])) == bytes.len() as u64,
        _ => false,
    }
}

/// True when the text starts (after whitespace) with the `solid` keyword.
pub(crate) fn starts_with_solid(bytes: &[u8]) -> bool {
    let t = bytes.trim_ascii_start();
    t.len() >= 5 && t[..5].eq_ignore_ascii_case(b"solid") && t.get(5).map_or(true, |b| b.is_ascii_whitespace())
}

/// Reads an ascii or binary STL, welding exactly coincident corners; `name` is used in errors.
pub fn read_stl(name: &str, bytes: &[u8]) -> Result<PolyMesh, MeshIoError> {
    if !is_binary_stl_size(bytes) && starts_with_solid(bytes) {
        read_ascii(name, bytes)
    } else {
        read_binary(name, bytes)
    }
}

/// Maps exact coordinates to vertex indices.
struct Welder {
    mesh: PolyMesh,
    index: HashMap<[u64; 3], u32>,
}

impl Welder {
    fn new(capacity: usize) -> Self {
        Self { mesh: PolyMesh::new(), index: HashMap::with_capacity(capacity) }
    }

    fn vertex(&mut self, p: [f64; 3]) -> u32 {
        // +0.0 turns -0.0 into 0.0, which are the same position with different bits.
        let key = p.map(|c| (c + 0.0).to_bits());
        let positions = &mut self.mesh.positions;
        *self.index.entry(key).or_insert_with(|| {
            positions.push(DVec3::from_array(p));
            (positions.len() - 1) as u32
        })
    }
}

fn read_binary(file: &str, bytes: &[u8]) -> Result<PolyMesh, MeshIoError> {
    let Some(&[a, b, c, d]) = bytes.get(80..84) else {
        return Err(MeshIoError::truncated(
            file,
            Location::Byte(bytes.len() as u64),
            format!("binary STL: the header takes 84 bytes, the file has {}", bytes.len()),
        ));
    };
    let n = u32::from_le_bytes([a, b, c, d]) as u64;
    let available = (bytes.len() as u64 - 84) / 50;
    if available < n {
        return Err(MeshIoError::truncated(
            file,
            Location::Byte(84 + 50 * available),
            format!(
                "binary STL: expected 50 bytes per triangle ({n} triangles declared, {} bytes in file)",
                bytes.len()
            ),
        ));
    }
    if 3 * n > MAX_ELEMENTS as u64 {
        return Err(MeshIoError::too_large(file, Location::Byte(80), format!("{n} triangles")));
    }
    let mut w = Welder::new(n as usize / 2);
    let mut face = [0u32; 3];
    for t in 0..n as usize {
        // Skip the 12-byte normal; 2 attribute bytes follow the corners.
        let start = 84 + 50 * t + 12;
        let record = bytes.get(start..start + 36).unwrap_or(&[0; 36]);
        for (k, corner) in record.chunks_exact(12).enumerate() {
            let mut p = [0.0f64; 3];
            for (i, c) in corner.chunks_exact(4).enumerate() {
                p[i] = f64::from(f32::from_le_bytes([c[0], c[1], c[2], c[3]]));
            }
            face[k] = w.vertex(p);
        }
        w.mesh.push_face(&face);
    }
    Ok(w.mesh)
}

fn read_ascii(file: &str, bytes: &[u8]) -> Result<PolyMesh, MeshIoError> {
    let mut tokens = Tokens::new(bytes, 1, None);
    let mut w = Welder::new(bytes.len() / 200);
    let mut facet = 0usize;
    let mut face: Vec<u32> = Vec::new();
    let kw = |t: &[u8], k: &str| t.eq_ignore_ascii_case(k.as_bytes());
    // `solid` and `endsolid` are followed by an optional name on their own line.
    let mut skip_line_of: Option<usize> = None;
    while let Some((token, line)) = tokens.next_token() {
        if skip_line_of == Some(line) && !kw(token, "facet") && !kw(token, "endsolid") {
            continue;
        }
        skip_line_of = None;
        let at = Location::Line(line);
        if kw(token, "solid") || kw(token, "endsolid") {
            skip_line_of = Some(line);
            continue;
        }
        if !kw(token, "facet") {
            return Err(MeshIoError::syntax(file, at, format!("expected \"facet\" or \"endsolid\", found {:?}", show(token))));
        }
        facet += 1;
        let expect = |word: &str, tokens: &mut Tokens<'_>| -> Result<usize, MeshIoError> {
            match tokens.next_token() {
                Some((t, line)) if kw(t, word) => Ok(line),
                Some((t, line)) => Err(MeshIoError::syntax(
                    file,
                    Location::Line(line),
                    format!("facet {facet}: expected {word:?}, found {:?}", show(t)),
                )),
                None => Err(MeshIoError::truncated(file, Location::Line(tokens.line()), format!("ascii STL: facet {facet}"))),
            }
        };
        let numbers = |tokens: &mut Tokens<'_>| -> Result<[f64; 3], MeshIoError> {
            let mut p = [0.0; 3];
            for c in &mut p {
                let Some((t, line)) = tokens.next_token() else {
                    return Err(MeshIoError::truncated(file, Location::Line(tokens.line()), format!("ascii STL: facet {facet}")));
                };
                *c = parse_f64(t).ok_or_else(|| {
                    MeshIoError::syntax(file, Location::Line(line), format!("facet {facet}: bad number {:?}", show(t)))
                })?;
            }
            Ok(p)
        };
        expect("normal", &mut tokens)?;
        numbers(&mut tokens)?;
        expect("outer", &mut tokens)?;
        expect("loop", &mut tokens)?;
        face.clear();
        loop {
            match tokens.next_token() {
                Some((t, _)) if kw(t, "vertex") => {
                    let p = numbers(&mut tokens)?;
                    if exceeds_element_limit(w.mesh.positions.len(), 1) || exceeds_element_limit(w.mesh.num_corners(), face.len() + 1) {
                        return Err(MeshIoError::too_large(file, at, "more than 2^32-1 vertices"));
                    }
                    face.push(w.vertex(p));
                }
                Some((t, line)) if kw(t, "endloop") => {
                    if face.len() < 3 {
                        return Err(MeshIoError::syntax(
                            file,
                            Location::Line(line),
                            format!("facet {facet}: {} vertices, a facet needs 3", face.len()),
                        ));
                    }
                    break;
                }
                Some((t, line)) => {
                    return Err(MeshIoError::syntax(
                        file,
                        Location::Line(line),
                        format!("facet {facet}: expected \"vertex\" or \"endloop\", found {:?}", show(t)),
                    ));
                }
                None => {
                    return Err(MeshIoError::truncated(file, Location::Line(tokens.line()), format!("ascii STL: facet {facet}")));
                }
            }
        }
        expect("endfacet", &mut tokens)?;
        w.mesh.push_face(&face);
    }
    Ok(w.mesh)
}

/// Writes a binary STL (faces fan-triangulated, coordinates as f32, normals from the corners).
pub fn write_stl(name: &str, mesh: &PolyMesh) -> Result<Vec<u8>, MeshIoError> {
    check_faces_for_write(name, mesh)?;
    let (tri, _) = mesh.triangulated();
    let n = u32::try_from(tri.num_triangles())
        .map_err(|_| MeshIoError::invalid_mesh(name, "more than 2^32-1 triangles for binary STL"))?;
    let mut out = Vec::with_capacity(84 + 50 * tri.num_triangles());
    let mut header = [b' '; 80];
    header[..19].copy_from_slice(b"binary STL squadgen");
    out.extend_from_slice(&header);
    out.extend_from_slice(&n.to_le_bytes());
    for t in 0..tri.num_triangles() {
        let [a, b, c] = tri.triangle_positions(t);
        let normal = (b - a).cross(c - a).normalize_or_zero();
        for p in [normal, a, b, c] {
            for x in p.to_array() {
                out.extend_from_slice(&(x as f32).to_le_bytes());
            }
        }
        out.extend_from_slice(&[0, 0]);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TETRA: &str = "solid tetra with a name\n  facet normal 0 0 -1\n    outer loop\n      vertex 0 0 0\n      vertex 0 1 0\n\
        vertex 1 0 0\n    endloop\n  endfacet\n  FACET NORMAL 0 -1 0\r\n OUTER LOOP\r\n VERTEX 0 0 0\r\n VERTEX 1 0 0\r\n\
        VERTEX 0 0 1\r\n ENDLOOP\r\n ENDFACET\r\nfacet normal 0 0 0 outer loop vertex 0 0 -0 vertex 0 0 1 vertex 0 1 0 endloop endfacet\n\
        facet normal 1 1 1\nouter loop\nvertex 1 0 0\nvertex 0 1 0\nvertex 0 0 1\nendloop\nendfacet\nendsolid tetra\n";

    #[test]
    fn ascii_welds_exact_duplicates() {
        let m = read_stl("t.stl", TETRA.as_bytes()).unwrap();
        assert_eq!(m.num_vertices(), 4);
        assert_eq!(m.num_faces(), 4);
        assert_eq!(m.face(2), &[0, 3, 1]);
    }

    #[test]
    fn binary_round_trip_and_solid_header() {
        let m = read_stl("t.stl", TETRA.as_bytes()).unwrap();
        let mut bin = write_stl("t.stl", &m).unwrap();
        assert_eq!(bin.len(), 84 + 50 * 4);
        assert_eq!(read_stl("t.stl", &bin).unwrap(), m);
        // A binary file whose header says "solid" is still binary by its size.
        bin[..6].copy_from_slice(b"solid ");
        assert_eq!(read_stl("t.stl", &bin).unwrap(), m);
    }

    #[test]
    fn truncated_binary_names_the_offset() {
        let m = read_stl("t.stl", TETRA.as_bytes()).unwrap();
        let bin = write_stl("t.stl", &m).unwrap();
        let e = read_stl("p.stl", &bin[..84 + 50 + 20]).unwrap_err();
        assert!(matches!(e, MeshIoError::Truncated { at: Location::Byte(134), .. }), "{e}");
        assert!(e.to_string().starts_with("p.stl: byte 134: truncated binary STL: expected 50 bytes per triangle"), "{e}");
        let e = read_stl("p.stl", &bin[..84]).unwrap_err();
        assert!(matches!(e, MeshIoError::Truncated { at: Location::Byte(84), .. }), "{e}");
        let e = read_stl("p.stl", b"short").unwrap_err();
        assert!(matches!(e, MeshIoError::Truncated { .. }), "{e}");
    }

    #[test]
    fn ascii_errors_name_facet_and_line() {
        let bad = TETRA.replacen("vertex 1 0 0\n    endloop", "vertex 1 x 0\n    endloop", 1);
        let e = read_stl("t.stl", bad.as_bytes()).unwrap_err();
        assert!(matches!(e, MeshIoError::Syntax { at: Location::Line(6), .. }), "{e}");
        assert!(e.to_string().contains("facet 1"), "{e}");
        let e = read_stl("t.stl", b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n").unwrap_err();
        assert!(matches!(e, MeshIoError::Truncated { .. }), "{e}");
        let e = read_stl("t.stl", b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nendloop\nendfacet\n").unwrap_err();
        assert!(matches!(e, MeshIoError::Syntax { at: Location::Line(5), .. }), "{e}");
        let e = read_stl("t.stl", b"solid x\nfacet normal 0 0 1\ninner loop\n").unwrap_err();
        assert!(matches!(e, MeshIoError::Syntax { at: Location::Line(3), .. }), "{e}");
        let e = read_stl("t.stl", b"solid x\nbanana\n").unwrap_err();
        assert!(matches!(e, MeshIoError::Syntax { at: Location::Line(2), .. }), "{e}");
    }
}
