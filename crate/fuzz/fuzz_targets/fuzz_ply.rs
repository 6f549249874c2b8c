//! PLY reader (all encodings, with attributes): no input may panic; a mesh that reads writes
//! as binary PLY and reads back with the same faces.
#![no_main]

use libfuzzer_sys::fuzz_target;
use squadgen::io::{read_ply, read_ply_with_attributes, write_ply, MeshAttributes};

fuzz_target!(|data: &[u8]| {
    let plain = read_ply("fuzz.ply", data);
    if let Ok((mesh, attrs)) = read_ply_with_attributes("fuzz.ply", data) {
        assert_eq!(plain.as_ref().ok(), Some(&mesh));
        // Attribute names from the file may be unwritable (reserved, duplicate); positions and
        // faces always are.
        let bytes = write_ply("fuzz.ply", &mesh, &attrs)
            .or_else(|_| write_ply("fuzz.ply", &mesh, &MeshAttributes::default()))
            .expect("a mesh the reader produced is writable");
        let back = read_ply("fuzz.ply", &bytes).expect("written PLY reads back");
        assert_eq!(back.faces().collect::<Vec<_>>(), mesh.faces().collect::<Vec<_>>());
        assert_eq!(back.num_vertices(), mesh.num_vertices());
    }
});
