//! `squadgen remesh --candidates K` (paper §8: four results per input, the best loop simplicity
//! kept) with the fixture-size networks of `shared/parity` (seeded random weights, so the
//! layouts are poor but real): every candidate is listed with its seed, S_l, N_c and N_I, the
//! kept one is the best by the rule, its figures are the written mesh's, and each candidate is
//! exactly what a one-candidate run with its seed gives.
#![cfg(feature = "nets")]

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

mod common;

fn sample(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../www-assets/samples").join(name)
}

/// `squadgen remesh` of the Spot sample with the fixture networks, a coarse remesh and a
/// 1000-face target, plus `extra`; the JSON report and the written mesh's face count.
fn remesh(dir: &Path, tag: &str, extra: &[&str]) -> (Value, usize) {
    let parity = common::shared_dir().join("parity");
    let out = dir.join(format!("{tag}.obj"));
    let p = |f: &str| parity.join(f).to_str().unwrap().to_owned();
    let mut args: Vec<String> = [
        "remesh",
        sample("spot.obj").to_str().unwrap(),
        "--vae",
        &p("sqvae_weights.safetensors"),
        "--sit",
        &p("sqdiffuse_weights.safetensors"),
        "--config",
        parity.to_str().unwrap(),
        "--latents",
        "64",
        "--sampler",
        "euler",
        "--steps",
        "2",
        "--samples",
        "4000",
        "--target-fraction",
        "0.05",
        "--faces",
        "1000",
        "-o",
        out.to_str().unwrap(),
        "--json",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    args.extend(extra.iter().map(|s| s.to_string()));
    let o = Command::new(env!("CARGO_BIN_EXE_squadgen")).args(&args).output().expect("run");
    assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    let report: Value = serde_json::from_slice(&o.stdout).expect("JSON report");
    let faces = squadgen::io::read_mesh_path(&out).expect("written mesh").num_faces();
    (report, faces)
}

#[test]
fn four_candidates_keep_the_best_loop_simplicity_and_list_all() {
    let dir = tempfile_dir();
    let (report, faces) = remesh(&dir, "best", &["--candidates", "4", "--seed", "10"]);
    let candidates = report["candidates"].as_array().expect("candidates");
    assert_eq!(candidates.len(), 4);
    let seeds: Vec<u64> = candidates.iter().map(|c| c["seed"].as_u64().unwrap()).collect();
    assert_eq!(seeds, [10, 11, 12, 13]);
    let key = |c: &Value| (c["s_l"].as_f64(), c["charts"].as_u64());
    for c in candidates {
        let (s_l, charts) = key(c);
        assert!(s_l.is_some() == charts.is_some() && s_l.is_some() != c["error"].is_string());
    }
    // The kept one: the highest S_l, ties to fewer charts, then to the earlier seed.
    let chosen = report["chosen"].as_u64().unwrap() as usize;
    let (best_s, best_n) = key(&candidates[chosen]);
    let (best_s, best_n) = (best_s.expect("a layout was kept"), best_n.unwrap());
    for (i, c) in candidates.iter().enumerate() {
        if let (Some(s), Some(n)) = key(c) {
            assert!(s < best_s || (s == best_s && n >= best_n), "candidate {i} beats {chosen}");
            if s == best_s && n == best_n {
                assert!(i >= chosen, "equal candidate {i} came before {chosen}");
            }
        }
    }
    // The report's extraction and the written mesh are the kept candidate's.
    let x = &report["extraction"]["output"];
    assert_eq!(x["s_l"].as_f64(), Some(best_s));
    assert_eq!(x["charts"].as_u64(), Some(best_n));
    assert_eq!(x["irregular_vertices"], candidates[chosen]["irregular_vertices"]);
    assert_eq!(x["faces"].as_u64(), Some(faces as u64));
    assert_eq!(candidates[chosen]["faces"].as_u64(), Some(faces as u64));
    // Each candidate is the one-candidate run of its seed (the kept one, and one other).
    let other = (chosen + 1) % 4;
    for i in [chosen, other] {
        let seed = (10 + i).to_string();
        let (single, _) = remesh(&dir, &format!("seed{seed}"), &["--seed", &seed]);
        assert_eq!(single["candidates"].as_array().unwrap().len(), 1);
        assert_eq!(single["chosen"], 0);
        assert_eq!(single["candidates"][0], candidates[i], "seed {seed}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn candidates_out_of_range_are_refused() {
    for bad in ["0", "17"] {
        let o = Command::new(env!("CARGO_BIN_EXE_squadgen"))
            .args(["remesh", "x.obj", "--candidates", bad, "-o", "y.obj"])
            .output()
            .expect("run");
        assert_eq!(o.status.code(), Some(2), "--candidates {bad}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("--candidates"), "{err}");
    }
}

/// A fresh directory under the system's temporary one.
fn tempfile_dir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("squadgen-cli-remesh-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
