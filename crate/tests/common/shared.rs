//! Where the tests find the project's shared data (`../shared`: meshes, parity fixtures), the one
//! home of that lookup: the integration tests include it as `common::shared`, the library's own
//! tests through `#[path]`. A missing folder fails the test that needs it, never skips it.

use std::path::PathBuf;

/// `$SQUADGEN_SHARED`, else `shared/` beside the repository; panics, naming both, when the folder
/// lacks `meshes/MANIFEST.tsv`.
pub fn shared_dir() -> PathBuf {
    let dir = std::env::var_os("SQUADGEN_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared"));
    assert!(
        dir.join("meshes/MANIFEST.tsv").is_file(),
        "shared test data not found at {} (no meshes/MANIFEST.tsv): set SQUADGEN_SHARED to the shared/ folder",
        dir.display()
    );
    dir
}
