//! Full parity check of ../shared/parity on the ndarray backend: every tensor the fixture README
//! lists, within 1e-4 (single forwards) or 1e-3 (dopri5), as `squadgen nets check` runs it.

mod common;

use squadgen_nets::{device, run_parity, BackendKind, Ctx, Fixtures};

#[test]
fn shared_parity_fixtures_pass_on_ndarray() {
    let fx = Fixtures::from_dir(&common::parity_dir()).expect("fixtures");
    let ctx = Ctx::new(device(BackendKind::Ndarray).unwrap());
    let report = run_parity(&fx, &ctx, "ndarray").unwrap();
    for e in &report.entries {
        println!(
            "{:<10} {:<40} rel {:.3e} (tol {:.0e}) {} {}",
            e.group,
            e.name,
            e.max_rel,
            e.tol,
            if e.pass { "ok" } else { "FAIL" },
            e.note
        );
    }
    let failed: Vec<_> = report
        .entries
        .iter()
        .filter(|e| !e.pass)
        .map(|e| format!("{}/{}", e.group, e.name))
        .collect();
    assert!(failed.is_empty(), "failed: {failed:?}");
    // every group of the README is present
    for g in ["point_embed", "geom_ae", "sqvae", "sqdiffuse", "taubin", "fps"] {
        assert!(report.entries.iter().any(|e| e.group == g), "group {g} missing");
    }
    assert!(report.get("sqdiffuse", "dopri5_latent_denorm").is_some());
    assert!(report.entries.len() > 60, "only {} tensors compared", report.entries.len());
}
