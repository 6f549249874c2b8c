//! STL reader (ascii and binary): no input may panic; a mesh that reads has finite coordinates
//! and faces of at least three vertices, and writes as binary STL (unless an ascii coordinate is
//! beyond f32, which the writer refuses) that reads back.
#![no_main]

use libfuzzer_sys::fuzz_target;
use squadgen::io::{read_stl, write_stl, MeshIoError};

fuzz_target!(|data: &[u8]| {
    if let Ok(mesh) = read_stl("fuzz.stl", data) {
        assert!(mesh.positions.iter().all(|p| p.is_finite()), "non-finite coordinate read");
        assert!(mesh.faces().all(|f| f.len() >= 3), "face of fewer than 3 vertices read");
        let beyond_f32 = mesh.positions.iter().any(|p| !p.as_vec3().is_finite());
        match write_stl("fuzz.stl", &mesh) {
            Ok(bytes) => {
                read_stl("fuzz.stl", &bytes).expect("written STL reads back");
            }
            Err(MeshIoError::InvalidMesh { .. }) if beyond_f32 => {}
            Err(e) => panic!("a mesh the reader produced is writable: {e}"),
        }
    }
});
