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
        Some(&[a, b, c, d]) => {
            84 + 50 * u64::from(u32::from_le_bytes([a, b, c, d])) == bytes.len() as u64
        }
        _ => false,
    }
}

/// True when the text starts (after whitespace) with the `solid` keyword.
pub(crate) fn starts_with_solid(bytes: &[u8]) -> bool {
    let t = bytes.trim_ascii_start();
    t.len() >= 5
        && t[..5].eq_ignore_ascii_case(b"solid")
        && t.get(5).is_none_or(|b| b.is_ascii_whitespace())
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
                if !p[i].is_finite() {
                    let at = Location::Byte((start + 12 * k + 4 * i) as u64);
                    return Err(MeshIoError::non_finite(
                        file,
                        at,
                        format!("facet {t} vertex {k}"),
                        p[i].to_string(),
                    ));
                }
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
    let mut facets = 0usize;
    let mut face: Vec<u32> = Vec::new();
    // `solid` and `endsolid` are followed by an optional name on their own line.
    let mut skip_line_of: Option<usize> = None;
    while let Some((token, line)) = tokens.next_token() {
        if skip_line_of == Some(line) && !keyword(token, "facet") && !keyword(token, "endsolid") {
            continue;
        }
        skip_line_of = None;
        if keyword(token, "solid") || keyword(token, "endsolid") {
            skip_line_of = Some(line);
            continue;
        }
        if !keyword(token, "facet") {
            return Err(MeshIoError::syntax(
                file,
                Location::Line(line),
                format!("expected \"facet\" or \"endsolid\", found {:?}", show(token)),
            ));
        }
        let mut facet = AsciiFacet { file, tokens: &mut tokens, index: facets, line };
        facet.read(&mut w, &mut face)?;
        w.mesh.push_face(&face);
        facets += 1;
    }
    Ok(w.mesh)
}

/// Whether `token` is the STL keyword `word` (any case).
fn keyword(token: &[u8], word: &str) -> bool {
    token.eq_ignore_ascii_case(word.as_bytes())
}

/// One ascii facet after its `facet` keyword, read up to and including `endfacet`.
struct AsciiFacet<'f, 'a> {
    file: &'f str,
    tokens: &'f mut Tokens<'a>,
    /// 0-based facet number, for messages.
    index: usize,
    /// The line of its `facet` keyword.
    line: usize,
}

impl AsciiFacet<'_, '_> {
    /// Reads `normal`, the `outer loop` of vertices (welded into `w`, their indices into `face`)
    /// and `endfacet`.
    fn read(&mut self, w: &mut Welder, face: &mut Vec<u32>) -> Result<(), MeshIoError> {
        self.expect("normal")?;
        // Normals are recomputed from the corners; degenerate facets often carry NaN ones.
        self.numbers(None)?;
        self.expect("outer")?;
        self.expect("loop")?;
        face.clear();
        loop {
            match self.tokens.next_token() {
                Some((t, _)) if keyword(t, "vertex") => {
                    let p = self.numbers(Some(face.len()))?;
                    if exceeds_element_limit(w.mesh.positions.len(), 1)
                        || exceeds_element_limit(w.mesh.num_corners(), face.len() + 1)
                    {
                        return Err(MeshIoError::too_large(
                            self.file,
                            Location::Line(self.line),
                            "more than 2^32-1 vertices",
                        ));
                    }
                    face.push(w.vertex(p));
                }
                Some((t, line)) if keyword(t, "endloop") => {
                    if face.len() < 3 {
                        return Err(MeshIoError::short_face(
                            self.file,
                            Location::Line(line),
                            self.index,
                            face.len(),
                        ));
                    }
                    break;
                }
                Some((t, line)) => {
                    return Err(MeshIoError::syntax(
                        self.file,
                        Location::Line(line),
                        format!(
                            "facet {}: expected \"vertex\" or \"endloop\", found {:?}",
                            self.index,
                            show(t)
                        ),
                    ));
                }
                None => return Err(self.ended()),
            }
        }
        self.expect("endfacet")?;
        Ok(())
    }

    fn ended(&self) -> MeshIoError {
        MeshIoError::truncated(
            self.file,
            Location::Line(self.tokens.line()),
            format!("ascii STL: facet {}", self.index),
        )
    }

    /// Consumes the keyword `word`.
    fn expect(&mut self, word: &str) -> Result<(), MeshIoError> {
        match self.tokens.next_token() {
            Some((t, _)) if keyword(t, word) => Ok(()),
            Some((t, line)) => Err(MeshIoError::syntax(
                self.file,
                Location::Line(line),
                format!("facet {}: expected {word:?}, found {:?}", self.index, show(t)),
            )),
            None => Err(self.ended()),
        }
    }

    /// Three numbers; those of a vertex (`corner` given) must be finite.
    fn numbers(&mut self, corner: Option<usize>) -> Result<[f64; 3], MeshIoError> {
        let mut p = [0.0; 3];
        for c in &mut p {
            let Some((t, line)) = self.tokens.next_token() else { return Err(self.ended()) };
            let at = Location::Line(line);
            *c = parse_f64(t).ok_or_else(|| {
                MeshIoError::syntax(
                    self.file,
                    at,
                    format!("facet {}: bad number {:?}", self.index, show(t)),
                )
            })?;
            if let (Some(k), false) = (corner, c.is_finite()) {
                return Err(MeshIoError::non_finite(
                    self.file,
                    at,
                    format!("facet {} vertex {k}", self.index),
                    show(t),
                ));
            }
        }
        Ok(p)
    }
}

/// Writes a binary STL (faces fan-triangulated, coordinates as f32, normals from the corners).
pub fn write_stl(name: &str, mesh: &PolyMesh) -> Result<Vec<u8>, MeshIoError> {
    check_faces_for_write(name, mesh)?;
    let (tri, _) = mesh.triangulated();
    let n = u32::try_from(tri.num_triangles()).map_err(|_| {
        MeshIoError::invalid_mesh(name, "more than 2^32-1 triangles for binary STL")
    })?;
    let mut out = Vec::with_capacity(84 + 50 * tri.num_triangles());
    let mut header = [b' '; 80];
    header[..19].copy_from_slice(b"binary STL squadgen");
    out.extend_from_slice(&header);
    out.extend_from_slice(&n.to_le_bytes());
    for t in 0..tri.num_triangles() {
        let [a, b, c] = tri.triangle_positions(t);
        // Binary STL stores f32: a coordinate beyond its range would be written as infinity,
        // which no reader accepts back.
        if let Some(p) = [a, b, c].into_iter().find(|p| !p.as_vec3().is_finite()) {
            return Err(MeshIoError::invalid_mesh(
                name,
                format!("triangle {t} has a corner at {p}, not finite as f32"),
            ));
        }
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
    fn writer_refuses_coordinates_beyond_f32() {
        // Read fine from ascii (finite as f64), but binary STL would store infinity.
        let m = read_stl("t.stl", TETRA.replacen("vertex 0 1 0", "vertex 0 1e300 0", 1).as_bytes())
            .unwrap();
        let e = write_stl("o.stl", &m).unwrap_err();
        assert!(
            matches!(&e, MeshIoError::InvalidMesh { message, .. } if message.starts_with("triangle 0 has a corner at")),
            "{e}"
        );
    }

    #[test]
    fn truncated_binary_names_the_offset() {
        let m = read_stl("t.stl", TETRA.as_bytes()).unwrap();
        let bin = write_stl("t.stl", &m).unwrap();
        let e = read_stl("p.stl", &bin[..84 + 50 + 20]).unwrap_err();
        assert!(matches!(e, MeshIoError::Truncated { at: Location::Byte(134), .. }), "{e}");
        assert!(
            e.to_string().starts_with(
                "p.stl: byte 134: truncated binary STL: expected 50 bytes per triangle"
            ),
            "{e}"
        );
        let e = read_stl("p.stl", &bin[..84]).unwrap_err();
        assert!(matches!(e, MeshIoError::Truncated { at: Location::Byte(84), .. }), "{e}");
        let e = read_stl("p.stl", b"short").unwrap_err();
        assert!(matches!(e, MeshIoError::Truncated { .. }), "{e}");
    }

    #[test]
    fn non_finite_vertices_name_facet_corner_and_place() {
        // The third vertex of the second facet (line 13 of TETRA).
        for token in ["nan", "inf", "-inf", "1e400"] {
            let bad = TETRA.replacen("VERTEX 0 0 1", &format!("VERTEX 0 {token} 1"), 1);
            let e = read_stl("t.stl", bad.as_bytes()).unwrap_err();
            assert!(
                matches!(&e, MeshIoError::NonFiniteCoordinate { at: Location::Line(13), element, value, .. }
                    if element == "facet 1 vertex 2" && value == token),
                "{token}: {e}"
            );
        }
        // Degenerate facets often come with a NaN normal, which is recomputed anyway.
        let nan_normal = TETRA.replacen("facet normal 0 0 -1", "facet normal nan nan nan", 1);
        assert_eq!(read_stl("t.stl", nan_normal.as_bytes()).unwrap().num_faces(), 4);
        let m = read_stl("t.stl", TETRA.as_bytes()).unwrap();
        let bin = write_stl("t.stl", &m).unwrap();
        for value in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            let mut bad = bin.clone();
            let at = 84 + 50 + 12 + 12 * 2 + 4;
            bad[at..at + 4].copy_from_slice(&value.to_le_bytes());
            let e = read_stl("b.stl", &bad).unwrap_err();
            assert!(
                matches!(&e, MeshIoError::NonFiniteCoordinate { at: Location::Byte(b), element, value: v, .. }
                    if *b == at as u64 && element == "facet 1 vertex 2" && *v == f64::from(value).to_string()),
                "{value}: {e}"
            );
        }
    }

    #[test]
    fn ascii_errors_name_facet_and_line() {
        let bad = TETRA.replacen("vertex 1 0 0\n    endloop", "vertex 1 x 0\n    endloop", 1);
        let e = read_stl("t.stl", bad.as_bytes()).unwrap_err();
        assert!(matches!(e, MeshIoError::Syntax { at: Location::Line(6), .. }), "{e}");
        assert!(e.to_string().contains("facet 0: bad number"), "{e}");
        let e = read_stl("t.stl", b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n")
            .unwrap_err();
        assert!(matches!(e, MeshIoError::Truncated { .. }), "{e}");
        let e = read_stl(
            "t.stl",
            b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nendloop\nendfacet\n",
        )
        .unwrap_err();
        assert!(
            matches!(e, MeshIoError::ShortFace { at: Location::Line(5), face: 0, corners: 1, .. }),
            "{e}"
        );
        let e = read_stl("t.stl", b"solid x\nfacet normal 0 0 1\ninner loop\n").unwrap_err();
        assert!(matches!(e, MeshIoError::Syntax { at: Location::Line(3), .. }), "{e}");
        let e = read_stl("t.stl", b"solid x\nbanana\n").unwrap_err();
        assert!(matches!(e, MeshIoError::Syntax { at: Location::Line(2), .. }), "{e}");
    }
}
