//! Polygon and triangle meshes as plain indexed data.
//!
//! Every stage of the pipeline (I/O, layout analysis, CDF, extraction) exchanges meshes in this
//! form: positions plus faces as vertex-index lists. Connectivity (half-edges) is derived on
//! demand by [`super::HalfEdgeMesh`], so a mesh that is not yet valid can still be held, reported
//! on and repaired.

use super::find_root;
use glam::DVec3;

/// A polygon mesh: triangles, quads and n-gons kept as they are.
#[derive(Clone, Debug, PartialEq)]
pub struct PolyMesh {
    /// Vertex positions.
    pub positions: Vec<DVec3>,
    /// `face_starts[f]..face_starts[f + 1]` is the range of face `f` in `face_indices`.
    face_starts: Vec<u32>,
    face_indices: Vec<u32>,
}

/// Face counts by number of sides.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct FaceKindCounts {
    /// Faces with three sides.
    pub triangles: usize,
    /// Faces with four sides.
    pub quads: usize,
    /// Faces with more than four sides.
    pub polygons: usize,
    /// Faces with fewer than three sides (only in unvalidated input).
    pub degenerate: usize,
}

impl Default for PolyMesh {
    fn default() -> Self {
        Self::new()
    }
}

impl PolyMesh {
    /// An empty mesh.
    pub fn new() -> Self {
        Self { positions: Vec::new(), face_starts: vec![0], face_indices: Vec::new() }
    }

    /// A mesh from positions and faces given as index lists.
    pub fn from_faces<F: AsRef<[u32]>>(
        positions: Vec<DVec3>,
        faces: impl IntoIterator<Item = F>,
    ) -> Self {
        let mut mesh = Self { positions, ..Self::new() };
        let mut faces = faces.into_iter().peekable();
        // Room for as many faces as the iterator says, of the first face's size: exact for the
        // large all-quad and all-triangle meshes, where doubling would leave up to half unused.
        let (at_least, _) = faces.size_hint();
        let sides = faces.peek().map_or(0, |f| f.as_ref().len());
        mesh.reserve(at_least, at_least * sides);
        for face in faces {
            mesh.push_face(face.as_ref());
        }
        mesh
    }

    /// Reserves room for `faces` more faces of `corners` corners in all.
    pub fn reserve(&mut self, faces: usize, corners: usize) {
        self.face_starts.reserve(faces);
        self.face_indices.reserve(corners);
    }

    /// Appends a face (vertex indices in order) and returns its index.
    pub fn push_face(&mut self, face: &[u32]) -> usize {
        self.face_indices.extend_from_slice(face);
        self.face_starts.push(self.face_indices.len() as u32);
        self.face_starts.len() - 2
    }

    /// Number of vertices.
    pub fn num_vertices(&self) -> usize {
        self.positions.len()
    }

    /// Number of faces.
    pub fn num_faces(&self) -> usize {
        self.face_starts.len() - 1
    }

    /// Total number of face corners (sum of face sizes).
    pub fn num_corners(&self) -> usize {
        self.face_indices.len()
    }

    /// The vertex indices of face `f`.
    pub fn face(&self, f: usize) -> &[u32] {
        &self.face_indices[self.face_starts[f] as usize..self.face_starts[f + 1] as usize]
    }

    /// Iterates over the faces as index slices.
    pub fn faces(&self) -> impl ExactSizeIterator<Item = &[u32]> + '_ {
        self.face_starts.windows(2).map(move |w| &self.face_indices[w[0] as usize..w[1] as usize])
    }

    /// Mutable access to the vertex indices of face `f` (same length).
    pub fn face_mut(&mut self, f: usize) -> &mut [u32] {
        &mut self.face_indices[self.face_starts[f] as usize..self.face_starts[f + 1] as usize]
    }

    /// Counts faces by number of sides.
    pub fn face_kind_counts(&self) -> FaceKindCounts {
        let mut c = FaceKindCounts::default();
        for face in self.faces() {
            match face.len() {
                0..=2 => c.degenerate += 1,
                3 => c.triangles += 1,
                4 => c.quads += 1,
                _ => c.polygons += 1,
            }
        }
        c
    }

    /// True when every face is a quad.
    pub fn is_all_quad(&self) -> bool {
        self.faces().all(|f| f.len() == 4)
    }

    /// True when every face is a triangle.
    pub fn is_all_triangle(&self) -> bool {
        self.faces().all(|f| f.len() == 3)
    }

    /// Axis-aligned bounding box `(min, max)`, or `None` for a mesh without vertices.
    pub fn bounding_box(&self) -> Option<(DVec3, DVec3)> {
        bounding_box(&self.positions)
    }

    /// Keeps only the faces for which `keep(face_index, indices)` is true.
    pub fn retain_faces(&mut self, mut keep: impl FnMut(usize, &[u32]) -> bool) {
        let positions = std::mem::take(&mut self.positions);
        let old = std::mem::replace(self, Self { positions, ..Self::new() });
        for (f, face) in old.faces().enumerate() {
            if keep(f, face) {
                self.push_face(face);
            }
        }
    }

    /// Fan-triangulates every face (n-gons from their first vertex); returns the triangle mesh
    /// and, per triangle, the polygon it came from.
    pub fn triangulated(&self) -> (TriMesh, Vec<u32>) {
        let mut triangles =
            Vec::with_capacity(self.num_corners().saturating_sub(2 * self.num_faces()));
        let mut origin = Vec::with_capacity(triangles.capacity());
        for (f, face) in self.faces().enumerate() {
            for i in 1..face.len().saturating_sub(1) {
                triangles.push([face[0], face[i], face[i + 1]]);
                origin.push(f as u32);
            }
        }
        (TriMesh { positions: self.positions.clone(), triangles }, origin)
    }
}

/// A triangle mesh.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriMesh {
    /// Vertex positions.
    pub positions: Vec<DVec3>,
    /// Triangles as vertex-index triples, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    /// Number of vertices.
    pub fn num_vertices(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn num_triangles(&self) -> usize {
        self.triangles.len()
    }

    /// The three corner positions of triangle `t`.
    pub fn triangle_positions(&self, t: usize) -> [DVec3; 3] {
        self.triangles[t].map(|v| self.positions[v as usize])
    }

    /// Axis-aligned bounding box `(min, max)`, or `None` for a mesh without vertices.
    pub fn bounding_box(&self) -> Option<(DVec3, DVec3)> {
        bounding_box(&self.positions)
    }

    /// The same triangles as a polygon mesh.
    pub fn to_poly(&self) -> PolyMesh {
        PolyMesh::from_faces(self.positions.clone(), self.triangles.iter())
    }
}

impl From<TriMesh> for PolyMesh {
    fn from(t: TriMesh) -> Self {
        PolyMesh::from_faces(t.positions, t.triangles.iter())
    }
}

/// Axis-aligned bounding box of a point set.
pub fn bounding_box(points: &[DVec3]) -> Option<(DVec3, DVec3)> {
    let first = *points.first()?;
    Some(points.iter().fold((first, first), |(lo, hi), p| (lo.min(*p), hi.max(*p))))
}

/// Vector area of a polygon (half the sum of cross products); its length is the area of a planar
/// polygon and its direction the normal.
pub fn polygon_vector_area(positions: &[DVec3], face: &[u32]) -> DVec3 {
    let n = face.len();
    let mut area = DVec3::ZERO;
    if n < 3 {
        return area;
    }
    let o = positions[face[0] as usize];
    for i in 1..n - 1 {
        let a = positions[face[i] as usize] - o;
        let b = positions[face[i + 1] as usize] - o;
        area += a.cross(b);
    }
    area * 0.5
}

/// Vertex-connected component of each face, numbered in order of first face, and their count.
/// Indices must be below `num_vertices` (a validated mesh).
pub fn face_components<F: AsRef<[u32]>>(
    num_vertices: usize,
    faces: impl Iterator<Item = F> + Clone,
) -> (Vec<u32>, usize) {
    let mut parent: Vec<u32> = (0..num_vertices as u32).collect();
    for face in faces.clone() {
        for w in face.as_ref().windows(2) {
            let (a, b) = (find_root(&mut parent, w[0]), find_root(&mut parent, w[1]));
            parent[a.max(b) as usize] = a.min(b);
        }
    }
    let mut number = vec![u32::MAX; num_vertices];
    let mut count = 0u32;
    let per_face = faces
        .map(|face| match face.as_ref().first() {
            Some(&v) => {
                let root = find_root(&mut parent, v) as usize;
                if number[root] == u32::MAX {
                    number[root] = count;
                    count += 1;
                }
                number[root]
            }
            None => u32::MAX,
        })
        .collect();
    (per_face, count as usize)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_the_empty_mesh() {
        let m = PolyMesh::default();
        assert_eq!((m.num_faces(), m.num_vertices()), (0, 0));
        assert_eq!(m, PolyMesh::new());
    }

    #[test]
    fn face_storage_and_counts() {
        let p = vec![
            DVec3::ZERO,
            DVec3::X,
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::Y,
            DVec3::new(2.0, 0.5, 0.0),
        ];
        let m = PolyMesh::from_faces(p, [vec![0, 1, 2, 3], vec![1, 4, 2]]);
        assert_eq!(m.num_faces(), 2);
        assert_eq!(m.face(1), &[1, 4, 2]);
        let c = m.face_kind_counts();
        assert_eq!((c.triangles, c.quads, c.polygons), (1, 1, 0));
        let (t, origin) = m.triangulated();
        assert_eq!(t.num_triangles(), 3);
        assert_eq!(origin, vec![0, 0, 1]);
        assert!((polygon_vector_area(&m.positions, m.face(0)) - DVec3::Z).length() < 1e-12);
    }
}
