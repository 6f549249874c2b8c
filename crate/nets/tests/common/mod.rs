//! Shared helpers of the integration tests: locating ../shared.

use std::path::PathBuf;

/// The shared directory: `$SQUADGEN_SHARED`, else `../../../shared` from this crate.
pub fn shared_dir() -> PathBuf {
    match std::env::var_os("SQUADGEN_SHARED") {
        Some(p) => PathBuf::from(p),
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared"),
    }
}

/// The parity fixture directory; panics with a clear message when it is absent (a silent pass
/// would hide a broken checkout).
pub fn parity_dir() -> PathBuf {
    let d = shared_dir().join("parity");
    assert!(
        d.join("reduced_config.json").exists(),
        "parity fixtures not found at {} (set SQUADGEN_SHARED)",
        d.display()
    );
    d
}
