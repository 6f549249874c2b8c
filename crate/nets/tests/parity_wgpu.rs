//! Parity of ../shared/parity on the wgpu backend. Runs only when `SQUADGEN_WGPU=1` (CI sets it
//! and installs lavapipe); then a missing adapter is a failure, not a skip.

#[cfg(feature = "wgpu")]
mod common;

#[cfg(feature = "wgpu")]
#[test]
fn shared_parity_fixtures_pass_on_wgpu() {
    use squadgen_nets::{device, run_parity, BackendKind, Ctx, Fixtures};
    if std::env::var("SQUADGEN_WGPU").ok().as_deref() != Some("1") {
        eprintln!("SKIPPED: wgpu parity runs only with SQUADGEN_WGPU=1 (CI sets it)");
        return;
    }
    let dev = device(BackendKind::Wgpu).expect("SQUADGEN_WGPU=1 but no wgpu adapter was found");
    let fx = Fixtures::from_dir(&common::parity_dir()).expect("fixtures");
    let report = run_parity(&fx, &Ctx::new(dev), "wgpu").unwrap();
    for e in &report.entries {
        println!(
            "{:<10} {:<40} rel {:.3e} (tol {:.0e}) {}",
            e.group,
            e.name,
            e.max_rel,
            e.tol,
            if e.pass { "ok" } else { "FAIL" }
        );
    }
    let failed: Vec<_> = report
        .entries
        .iter()
        .filter(|e| !e.pass)
        .map(|e| format!("{}/{}", e.group, e.name))
        .collect();
    assert!(failed.is_empty(), "failed: {failed:?}");
}

#[cfg(not(feature = "wgpu"))]
#[test]
fn shared_parity_fixtures_pass_on_wgpu() {
    assert!(
        std::env::var("SQUADGEN_WGPU").ok().as_deref() != Some("1"),
        "SQUADGEN_WGPU=1 but squadgen-nets was built without its `wgpu` feature (use --features wgpu)"
    );
    eprintln!("SKIPPED: built without the `wgpu` feature");
}
