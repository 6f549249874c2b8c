//! Full parity check of ../shared/parity on the ndarray backend: every tensor the fixture README
//! lists, within 1e-4 (single forwards) or 1e-3 (dopri5), as `squadgen nets check` runs it; once
//! with the kernels `attention::choose` picks (plain at fixture sizes) and once with every
//! attention forced onto the blockwise kernel, with blocks that leave ragged last blocks.

mod common;

use squadgen_nets::attention::{with_kernel, Blocks, Kernel};
use squadgen_nets::{device, run_parity, BackendKind, Ctx, Fixtures};

#[test]
fn shared_parity_fixtures_pass_on_ndarray() {
    check_parity(None);
}

#[test]
fn shared_parity_fixtures_pass_blockwise_on_ndarray() {
    // 64 latents, 256 context points, SiT at 64 tokens: 24 × 40 blocks are ragged everywhere.
    check_parity(Some(Kernel::Blockwise(Blocks { queries: 24, keys: 40 })));
}

fn check_parity(kernel: Option<Kernel>) {
    let fx = Fixtures::from_dir(&common::parity_dir()).expect("fixtures");
    let ctx = Ctx::new(device(BackendKind::Ndarray).unwrap());
    let report = match kernel {
        Some(k) => with_kernel(k, || run_parity(&fx, &ctx, "ndarray")),
        None => run_parity(&fx, &ctx, "ndarray"),
    }
    .unwrap();
    println!("kernel: {kernel:?}");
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
