//! Wavefront OBJ reading and writing.
//!
//! OBJ is the pipeline's main exchange format for quad layouts: faces are kept with their sides
//! (triangles, quads, n-gons), so a quad mesh read here and written back is the same mesh. Only
//! geometry matters downstream: texture coordinates, normals, groups and materials are accepted
//! and dropped; several objects are merged into one mesh with the file's global vertex numbering.

use std::fmt::Write as _;

use super::error::{Location, MeshIoError};
use super::text::{self, fmt_f64, parse_f64, parse_i64, show};
use super::{check_faces_for_write, exceeds_element_limit, MAX_ELEMENTS};
use crate::mesh::PolyMesh;
use glam::DVec3;

/// Reads an OBJ file; `name` is used in error messages.
pub fn read_obj(name: &str, bytes: &[u8]) -> Result<PolyMesh, MeshIoError> {
    let mut reader =
        ObjReader { file: name, mesh: PolyMesh::new(), forward: Vec::new(), face: Vec::new() };
    let mut joined: Vec<u8> = Vec::new();
    let mut lines = text::lines(bytes);
    while let Some((line_no, first)) = lines.next() {
        let line = join_continuations(first, &mut lines, &mut joined);
        reader.statement(line_no, line)?;
    }
    reader.finish()
}

/// `first` with the lines that a trailing `\` continues appended (space-separated, into
/// `joined`); the continued lines are consumed from `lines`.
fn join_continuations<'a: 'j, 'j>(
    first: &'a [u8],
    lines: &mut impl Iterator<Item = (usize, &'a [u8])>,
    joined: &'j mut Vec<u8>,
) -> &'j [u8] {
    let Some(head) = first.strip_suffix(b"\\") else { return first };
    joined.clear();
    joined.extend_from_slice(head);
    for (_, next) in lines {
        joined.push(b' ');
        match next.strip_suffix(b"\\") {
            Some(more) => joined.extend_from_slice(more),
            None => {
                joined.extend_from_slice(next);
                break;
            }
        }
    }
    joined
}

/// The mesh an OBJ read builds, statement by statement.
struct ObjReader<'a> {
    file: &'a str,
    mesh: PolyMesh,
    /// Positive indices may point forward (vertices defined after the face); they are checked
    /// once the vertex count is known, keeping the line for the message.
    forward: Vec<(usize, i64)>,
    /// The face being read (reused between faces).
    face: Vec<u32>,
}

impl ObjReader<'_> {
    /// Takes one (continuation-joined) line.
    fn statement(&mut self, line_no: usize, line: &[u8]) -> Result<(), MeshIoError> {
        let at = Location::Line(line_no);
        // Inline comments: nothing after a `#` token is geometry.
        let mut words = text::words(line).take_while(|w| !w.starts_with(b"#"));
        let Some(keyword) = words.next() else { return Ok(()) };
        match keyword {
            b"v" => self.vertex(at, words),
            b"f" => self.face(line_no, words),
            // vt, vn, vp, l, p, o, g, s, usemtl, mtllib, curves and other statements carry
            // nothing the layout pipeline uses.
            _ if keyword.iter().all(|b| b.is_ascii_alphanumeric() || *b == b'_') => Ok(()),
            _ => Err(MeshIoError::syntax(
                self.file,
                at,
                format!("unrecognised statement {:?}", show(keyword)),
            )),
        }
    }

    /// A `v x y z [w | r g b]` statement: three finite coordinates, the rest ignored.
    fn vertex<'w>(
        &mut self,
        at: Location,
        mut words: impl Iterator<Item = &'w [u8]>,
    ) -> Result<(), MeshIoError> {
        let name = self.file;
        let mut xyz = [0.0f64; 3];
        for c in &mut xyz {
            let w = words
                .next()
                .ok_or_else(|| MeshIoError::syntax(name, at, "vertex needs three coordinates"))?;
            *c = parse_f64(w).ok_or_else(|| {
                MeshIoError::syntax(name, at, format!("bad vertex coordinate {:?}", show(w)))
            })?;
            if !c.is_finite() {
                return Err(MeshIoError::non_finite(
                    name,
                    at,
                    format!("vertex {}", self.mesh.positions.len()),
                    show(w),
                ));
            }
        }
        if exceeds_element_limit(self.mesh.positions.len(), 1) {
            return Err(MeshIoError::too_large(name, at, "more than 2^32-1 vertices"));
        }
        self.mesh.positions.push(DVec3::from_array(xyz));
        Ok(())
    }

    /// An `f i j k ...` statement (`i/t/n` forms, negative indices relative to the end).
    fn face<'w>(
        &mut self,
        line_no: usize,
        words: impl Iterator<Item = &'w [u8]>,
    ) -> Result<(), MeshIoError> {
        let name = self.file;
        let at = Location::Line(line_no);
        self.face.clear();
        let nv = self.mesh.positions.len();
        for w in words {
            let index_text = w.split(|&b| b == b'/').next().unwrap_or(w);
            let index = parse_i64(index_text).ok_or_else(|| {
                MeshIoError::syntax(name, at, format!("bad face index {:?}", show(w)))
            })?;
            let resolved = match index {
                0 => return Err(MeshIoError::index(name, at, 0, nv)),
                i if i > 0 => {
                    let i = i - 1;
                    if i >= nv as i64 {
                        if i >= MAX_ELEMENTS as i64 {
                            return Err(MeshIoError::index(name, at, index, nv));
                        }
                        self.forward.push((line_no, index));
                    }
                    i
                }
                i => {
                    let r = nv as i64 + i;
                    if r < 0 {
                        return Err(MeshIoError::index(name, at, index, nv));
                    }
                    r
                }
            };
            self.face.push(resolved as u32);
        }
        if self.face.len() < 3 {
            return Err(MeshIoError::short_face(name, at, self.mesh.num_faces(), self.face.len()));
        }
        if exceeds_element_limit(self.mesh.num_corners(), self.face.len()) {
            return Err(MeshIoError::too_large(name, at, "more than 2^32-1 face corners"));
        }
        self.mesh.push_face(&self.face);
        Ok(())
    }

    /// The mesh, once every forward index is known to exist.
    fn finish(self) -> Result<PolyMesh, MeshIoError> {
        let nv = self.mesh.positions.len();
        if let Some(&(line, index)) = self.forward.iter().find(|&&(_, index)| index > nv as i64) {
            return Err(MeshIoError::index(self.file, Location::Line(line), index, nv));
        }
        Ok(self.mesh)
    }
}

/// Writes an OBJ file with faces kept as polygons and coordinates in shortest exact decimal.
pub fn write_obj(name: &str, mesh: &PolyMesh) -> Result<Vec<u8>, MeshIoError> {
    check_faces_for_write(name, mesh)?;
    let mut out = String::with_capacity(mesh.num_vertices() * 40 + mesh.num_corners() * 8);
    let _ =
        writeln!(out, "# squadgen: {} vertices, {} faces", mesh.num_vertices(), mesh.num_faces());
    for p in &mesh.positions {
        let _ = writeln!(out, "v {} {} {}", fmt_f64(p.x), fmt_f64(p.y), fmt_f64(p.z));
    }
    for f in mesh.faces() {
        out.push('f');
        for &v in f {
            let _ = write!(out, " {}", u64::from(v) + 1);
        }
        out.push('\n');
    }
    Ok(out.into_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(s: &str) -> Result<PolyMesh, MeshIoError> {
        read_obj("t.obj", s.as_bytes())
    }

    #[test]
    fn reads_polygons_and_index_forms() {
        let m = read(
            "# cube-ish\r\nmtllib a.mtl\r\no first\r\nv 0 0 0\r\nv 1 0 0 1.0\r\nv 1 1 0 0.5 0.5 0.5\r\nv 0 1 0\r\n\
             vt 0 0\r\nvn 0 0 1\r\ng grp\r\ns off\r\nusemtl m\r\nf 1/1/1 2/1/1 3/1/1 4/1/1\r\nf 1//1 2//1 3//1\r\n\
             o second\r\nv 2 0 0 # trailing comment\r\nf -3/1 -2/1 -1/1\r\nl 1 2\r\np 1\r\nf 1 2 3 4 5\r\n",
        )
        .unwrap();
        assert_eq!(m.num_vertices(), 5);
        assert_eq!(
            m.faces().collect::<Vec<_>>(),
            vec![&[0, 1, 2, 3][..], &[0, 1, 2], &[2, 3, 4], &[0, 1, 2, 3, 4]]
        );
        assert_eq!(m.positions[4], DVec3::new(2.0, 0.0, 0.0));
    }

    #[test]
    fn line_continuations_and_forward_references() {
        let m = read("f 1 2 \\\n 3\nv 0 0 0\nv 1 \\\n0 0\nv 0 1 0\n").unwrap();
        assert_eq!(m.face(0), &[0, 1, 2]);
        assert_eq!(m.positions[1], DVec3::X);
    }

    #[test]
    fn a_byte_order_mark_is_not_a_statement() {
        let text = "\u{FEFF}v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
        assert_eq!(read(text).unwrap().num_faces(), 1);
        assert_eq!(
            crate::io::MeshFormat::detect("noext", text.as_bytes()),
            Some(crate::io::MeshFormat::Obj)
        );
        let e = read("\u{FEFF}v 0 0 0\nv 1 0\n").unwrap_err();
        assert!(matches!(e, MeshIoError::Syntax { at: Location::Line(2), .. }), "{e}");
    }

    #[test]
    fn bad_indices_are_typed_errors_with_lines() {
        let e = read("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n").unwrap_err();
        assert!(
            matches!(e, MeshIoError::IndexOutOfRange { index: 0, at: Location::Line(4), .. }),
            "{e}"
        );
        assert_eq!(e.to_string(), "t.obj:4: face index 0 out of range (mesh has 3 vertices)");
        let e = read("v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 12\n").unwrap_err();
        assert_eq!(e.to_string(), "t.obj:5: face index 12 out of range (mesh has 3 vertices)");
        let e = read("v 0 0 0\nf -1 -2 -3\n").unwrap_err();
        assert!(
            matches!(e, MeshIoError::IndexOutOfRange { index: -2, at: Location::Line(2), .. }),
            "{e}"
        );
        let e = read("v 0 0 0\nf 1 99999999999 1\n").unwrap_err();
        assert!(matches!(e, MeshIoError::IndexOutOfRange { .. }), "{e}");
    }

    #[test]
    fn syntax_errors_name_the_line() {
        let e = read("v 0 0 0\nv 1 0\n").unwrap_err();
        assert!(matches!(e, MeshIoError::Syntax { at: Location::Line(2), .. }), "{e}");
        assert!(e.to_string().starts_with("t.obj:2: "), "{e}");
        let e = read("v 0 x 0\n").unwrap_err();
        assert!(matches!(e, MeshIoError::Syntax { at: Location::Line(1), .. }), "{e}");
        let e = read("v 0 0 0\nf 1 a 1\n").unwrap_err();
        assert!(matches!(e, MeshIoError::Syntax { at: Location::Line(2), .. }), "{e}");
        let e = read("v 0 0 0\n\u{1}\u{2}garbage\n").unwrap_err();
        assert!(matches!(e, MeshIoError::Syntax { at: Location::Line(2), .. }), "{e}");
    }

    #[test]
    fn non_finite_coordinates_name_the_vertex_and_line() {
        // 1e400 parses, to infinity: it is as unusable as a literal inf.
        for token in ["nan", "NaN", "inf", "-inf", "1e400", "-1e400"] {
            let e = read(&format!("v 0 0 0\n# a comment\nv 1 {token} 0\n")).unwrap_err();
            assert!(
                matches!(&e, MeshIoError::NonFiniteCoordinate { at: Location::Line(3), element, value, .. }
                    if element == "vertex 1" && value == token),
                "{token}: {e}"
            );
        }
        let e = read("v 1e400 0 0\n").unwrap_err();
        assert_eq!(e.to_string(), "t.obj:1: vertex 0: coordinate 1e400 is not a finite number");
        // Large but finite coordinates are fine.
        assert_eq!(read("v 1e300 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\n").unwrap().positions[0].x, 1e300);
    }

    #[test]
    fn faces_with_fewer_than_three_vertices_are_refused() {
        for (face, corners) in [("f", 0), ("f 1", 1), ("f 1 2", 2), ("f 1/1 -1/1", 2)] {
            let e = read(&format!("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n{face}\n")).unwrap_err();
            assert!(
                matches!(e, MeshIoError::ShortFace { at: Location::Line(5), face: 1, corners: c, .. } if c == corners),
                "{face}: {e}"
            );
        }
        let e = read("v 0 0 0\nv 1 0 0\nf 1 2\n").unwrap_err();
        assert_eq!(e.to_string(), "t.obj:3: face 0 has 2 vertices; a face needs at least 3");
    }

    #[test]
    fn write_read_round_trip_is_exact() {
        let p = vec![
            DVec3::new(0.1, -0.0, 1e-7),
            DVec3::new(1e300, 0.3f32 as f64, -2.5),
            DVec3::new(1.0, 2.0, 3.0),
            DVec3::new(std::f64::consts::PI, -1e-300, 7.0),
            DVec3::new(4.0, 5.0, 6.0),
        ];
        let m = PolyMesh::from_faces(p, [vec![0u32, 1, 2, 3], vec![1, 2, 4], vec![0, 1, 2, 3, 4]]);
        let bytes = write_obj("o.obj", &m).unwrap();
        let back = read_obj("o.obj", &bytes).unwrap();
        assert_eq!(back, m);
        for (a, b) in back.positions.iter().zip(&m.positions) {
            assert_eq!(a.to_array().map(f64::to_bits), b.to_array().map(f64::to_bits));
        }
    }

    #[test]
    fn writer_rejects_out_of_range_faces() {
        let m = PolyMesh::from_faces(vec![DVec3::ZERO], [[0u32, 1, 2]]);
        assert!(matches!(write_obj("o.obj", &m), Err(MeshIoError::InvalidMesh { .. })));
    }
}
