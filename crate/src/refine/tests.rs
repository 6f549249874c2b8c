use super::*;
use crate::mesh::primitives;

#[test]
fn cube_smoke() {
    let layout = primitives::cube(1);
    let (surface, _) = primitives::cube(8).triangulated();
    let feats = crate::remesh::feature_edges(&surface, 30.0);
    let lf: Vec<[u32; 2]> = Vec::new();
    let fixed = vec![true; 8];
    let input = LayoutInput { mesh: &layout, feature_edges: &lf, fixed: &fixed, side_paths: None };
    let target = Target { surface: &surface, surface_features: &feats, triangle_face: None };
    let r = refine(&input, &target, &RefineOptions::default()).unwrap();
    assert_eq!(r.mesh.num_faces(), 6 * 64);
}
