//! glTF/GLB reader: no input may panic (GLB containers, JSON documents, accessors, sparse
//! data, hierarchies); a mesh that reads goes through the GLB writer without panicking.
#![no_main]

use libfuzzer_sys::fuzz_target;
use squadgen::io::{read_gltf_with_resources, write_glb, MeshAttributes};

fuzz_target!(|data: &[u8]| {
    // External buffers resolve to a fixed small blob so that path is exercised too.
    let resolve = |uri: &str, _: u64| (uri.len() % 2 == 0).then(|| vec![0u8; 64]);
    if let Ok(mesh) = read_gltf_with_resources("fuzz.glb", data, &resolve) {
        let _ = write_glb("fuzz.glb", &mesh, &MeshAttributes::default());
    }
});
