//! glTF/GLB reader: no input may panic (GLB containers, JSON documents, accessors, sparse
//! data, hierarchies); a mesh that reads goes through the GLB writer without panicking.
#![no_main]

use libfuzzer_sys::fuzz_target;
use squadgen::io::{read_gltf_with_resources, write_glb, MeshAttributes};

fuzz_target!(|data: &[u8]| {
    // External buffers resolve to a fixed small blob so that path is exercised too.
    let resolve = |uri: &str, _: u64| (uri.len() % 2 == 0).then(|| vec![0u8; 64]);
    if let Ok(mesh) = read_gltf_with_resources("fuzz.glb", data, &resolve) {
        assert!(mesh.positions.iter().all(|p| p.is_finite()), "non-finite coordinate read");
        assert!(mesh.faces().all(|f| f.len() >= 3), "face of fewer than 3 vertices read");
        let _ = write_glb("fuzz.glb", &mesh, &MeshAttributes::default());
    }
});
