//! Parity of ../shared/parity on the wgpu backend. Runs only when `SQUADGEN_WGPU=1` (CI sets it
//! and installs lavapipe); then a missing adapter is a failure, not a skip. Runs twice: with the
//! kernels `attention::choose` picks (plain at fixture sizes) and with every attention forced
//! onto the blockwise kernel, with blocks that leave ragged last blocks; then with the weight
//! matrices stored in f16 (`Precision::F16Weights`), held to `precision_tolerance`.

#[cfg(feature = "wgpu")]
mod common;

#[cfg(feature = "wgpu")]
#[test]
fn shared_parity_fixtures_pass_on_wgpu() {
    use squadgen_nets::attention::{with_kernel, Blocks, Kernel};
    use squadgen_nets::{device, run_parity, BackendKind, Ctx, Fixtures, Precision};
    if std::env::var("SQUADGEN_WGPU").ok().as_deref() != Some("1") {
        eprintln!("SKIPPED: wgpu parity runs only with SQUADGEN_WGPU=1 (CI sets it)");
        return;
    }
    let dev = device(BackendKind::Wgpu).expect("SQUADGEN_WGPU=1 but no wgpu adapter was found");
    let fx = Fixtures::from_dir(&common::parity_dir()).expect("fixtures");
    let ctx = Ctx::new(dev);
    let blockwise = Kernel::Blockwise(Blocks { queries: 24, keys: 40 });
    let mut failed = Vec::new();
    for kernel in [None, Some(blockwise)] {
        let report = match kernel {
            Some(k) => with_kernel(k, || run_parity(&fx, &ctx, "wgpu")),
            None => run_parity(&fx, &ctx, "wgpu"),
        }
        .unwrap();
        println!("kernel: {kernel:?}");
        failed.extend(report_failures(&report, &format!("{kernel:?}")));
    }
    let f16 = Ctx::checked(ctx.device.clone(), Precision::F16Weights)
        .expect("SQUADGEN_WGPU=1 but the adapter cannot store f16 weights");
    let report = run_parity(&fx, &f16, "wgpu").unwrap();
    println!("precision: f16-weights");
    failed.extend(report_failures(&report, "f16-weights"));
    assert!(failed.is_empty(), "failed: {failed:?}");
}

#[cfg(feature = "wgpu")]
fn report_failures(report: &squadgen_nets::ParityReport, kernel: &str) -> Vec<String> {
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
    report
        .entries
        .iter()
        .filter(|e| !e.pass)
        .map(|e| format!("{kernel}: {}/{}", e.group, e.name))
        .collect()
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
