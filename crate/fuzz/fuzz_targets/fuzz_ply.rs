//! PLY reader (all encodings, with attributes): no input may panic; a mesh that reads writes
//! as binary PLY and reads back with the same faces.
#![no_main]

use libfuzzer_sys::fuzz_target;
use squadgen::io::{read_ply, read_ply_with_attributes, write_ply, MeshAttributes};
use squadgen::mesh::PolyMesh;

/// Equal faces and bitwise-equal positions (`==` would call two NaN coordinates different).
fn same(a: &PolyMesh, b: &PolyMesh) -> bool {
    a.faces().eq(b.faces())
        && a.positions.len() == b.positions.len()
        && a.positions
            .iter()
            .zip(&b.positions)
            .all(|(p, q)| p.to_array().map(f64::to_bits) == q.to_array().map(f64::to_bits))
}

fuzz_target!(|data: &[u8]| {
    let plain = read_ply("fuzz.ply", data);
    if let Ok((mesh, attrs)) = read_ply_with_attributes("fuzz.ply", data) {
        assert!(mesh.positions.iter().all(|p| p.is_finite()), "non-finite coordinate read");
        assert!(mesh.faces().all(|f| f.len() >= 3), "face of fewer than 3 vertices read");
        assert!(
            plain.as_ref().is_ok_and(|p| same(p, &mesh)),
            "read_ply and read_ply_with_attributes differ"
        );
        // Attribute names from the file may be unwritable (reserved, duplicate); positions and
        // faces always are.
        let bytes = write_ply("fuzz.ply", &mesh, &attrs)
            .or_else(|_| write_ply("fuzz.ply", &mesh, &MeshAttributes::default()))
            .expect("a mesh the reader produced is writable");
        let back = read_ply("fuzz.ply", &bytes).expect("written PLY reads back");
        // Positions go out as float when exact in f32, else as double: bitwise round trip.
        assert!(same(&back, &mesh), "binary PLY round trip differs");
    }
});
