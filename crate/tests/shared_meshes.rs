//! Loads every mesh of the shared test set (`shared/meshes/MANIFEST.tsv`) and checks the
//! vertex and face counts against the manifest's notes (`V=..; tri=..; quad=..; ngon=..`).
//!
//! glTF assets are counted as stored: no welding (the notes' V is the sum of the POSITION
//! accessor counts), and each mesh once even when several nodes instance it. The second point
//! matters for one asset only, D_cad/2CylinderEngine.glb: 82 nodes instance its 29 meshes, so
//! the scene as rendered (the reader's default, [`GltfInstancing::PerNode`]) has 84657 vertices
//! and 121496 triangles against the manifest's 55843 and 75730. The test reads glTF with
//! [`GltfInstancing::Once`] to compare with the manifest and checks that the default reading
//! has at least as many vertices and faces.

use squadgen::io::{
    read_mesh_path, read_mesh_path_with_options, GltfInstancing, GltfOptions, MeshFormat,
};

mod common;
use common::shared_dir;

/// The `key=value` pairs of a manifest notes field.
fn note(notes: &str, key: &str) -> Option<usize> {
    let stats = notes.rsplit(" | ").next()?;
    stats.split(';').find_map(|kv| {
        let (k, v) = kv.trim().split_once('=')?;
        (k == key).then(|| v.trim().parse().ok())?
    })
}

#[test]
fn every_shared_mesh_loads_with_manifest_counts() {
    let meshes = shared_dir().join("meshes");
    let manifest = std::fs::read_to_string(meshes.join("MANIFEST.tsv")).expect("read MANIFEST.tsv");
    let mut lines = manifest.lines();
    let header: Vec<&str> = lines.next().expect("manifest header").split('\t').collect();
    let col = |name: &str| {
        header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no {name} column"))
    };
    let (file_col, faces_col, notes_col) = (col("file"), col("faces"), col("notes"));
    let mut checked = 0;
    let mut failures = Vec::new();
    for line in lines.filter(|l| !l.trim().is_empty()) {
        let fields: Vec<&str> = line.split('\t').collect();
        let file = fields[file_col];
        let notes = fields[notes_col];
        let expect = |k: &str| note(notes, k).unwrap_or_else(|| panic!("{file}: notes lack {k}="));
        let (v, tri, quad, ngon) = (expect("V"), expect("tri"), expect("quad"), expect("ngon"));
        let faces: usize = fields[faces_col].parse().expect("faces column");
        assert_eq!(
            faces,
            tri + quad + ngon,
            "{file}: manifest faces column disagrees with its notes"
        );
        let path = meshes.join(file);
        let is_gltf =
            matches!(MeshFormat::from_extension(file), Some(MeshFormat::Gltf | MeshFormat::Glb));
        let once = GltfOptions { instancing: GltfInstancing::Once };
        let read = if is_gltf {
            read_mesh_path_with_options(&path, once).map(|(m, _)| m)
        } else {
            read_mesh_path(&path)
        };
        if is_gltf {
            match read_mesh_path(&path) {
                Ok(m) if m.num_vertices() >= v && m.num_faces() >= faces => {}
                Ok(m) => failures.push(format!(
                    "{file}: per-node instancing gives fewer elements ({} V)",
                    m.num_vertices()
                )),
                Err(e) => failures.push(format!("{file}: {e}")),
            }
        }
        match read {
            Ok(mesh) => {
                let c = mesh.face_kind_counts();
                let got = (mesh.num_vertices(), mesh.num_faces(), c.triangles, c.quads, c.polygons);
                let want = (v, faces, tri, quad, ngon);
                if got != want {
                    failures.push(format!(
                        "{file}: (V, F, tri, quad, ngon) = {got:?}, manifest says {want:?}"
                    ));
                }
            }
            Err(e) => failures.push(format!("{file}: {e}")),
        }
        checked += 1;
    }
    assert!(
        failures.is_empty(),
        "{} of {checked} meshes disagree:\n{}",
        failures.len(),
        failures.join("\n")
    );
    assert!(checked >= 30, "only {checked} meshes in the manifest");
}
