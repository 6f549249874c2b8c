//! `squadgen train` end to end at a small size: the three nets in their order (each conditioned
//! on the previous run's checkpoint), the files a run writes, `--resume` continuing the step
//! count and the loss CSV, and the errors for a missing conditioning or data folder.
#![cfg(feature = "train")]

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn squadgen(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_squadgen"))
        .args(args)
        .env("SQUADGEN_SHARED", common::shared_dir())
        .output()
        .expect("run squadgen")
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("squadgen-cli-train-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn ok(out: &Output) -> serde_json::Value {
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("train --json prints JSON")
}

/// `train NET` on `data` into `out`: the reduced parity config, 16 latents, 64 queries.
fn train(net: &str, data: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "train",
        net,
        "--data",
        data.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--config",
        "reduced",
        "--latents",
        "16",
        "--queries",
        "64",
        "--batch",
        "2",
        "--json",
    ];
    args.extend_from_slice(extra);
    squadgen(&args)
}

fn csv_rows(dir: &Path) -> usize {
    std::fs::read_to_string(dir.join("loss.csv")).unwrap().lines().count() - 1
}

#[test]
fn three_nets_train_in_order_and_a_run_resumes() {
    let root = temp("order");
    let data = root.join("data");
    let synth = squadgen(&[
        "dataset",
        "synth",
        "--count",
        "3",
        "--points",
        "256",
        "--seed",
        "5",
        "-o",
        data.to_str().unwrap(),
    ]);
    assert!(synth.status.success(), "{}", String::from_utf8_lossy(&synth.stderr));

    let geom = root.join("geom");
    let j = ok(&train("geom-ae", &data, &geom, &["--steps", "6", "--max-steps-now", "4"]));
    assert_eq!(j["steps_done"], 4);
    assert_eq!(j["steps_total"], 6);
    assert_eq!(j["samples"], 3);
    assert_eq!(j["parameters"], 470_017, "the reduced config's Geom-AE");
    assert!(j["last_loss"].as_f64().unwrap().is_finite());
    assert_eq!(csv_rows(&geom), 4);
    for f in ["geom_ae.safetensors", "config.json", "train_state.safetensors"] {
        assert!(geom.join(f).is_file(), "{f}");
    }
    assert!(std::fs::read(geom.join("loss.png")).unwrap().starts_with(b"\x89PNG"));

    // Resumed: steps 4 and 5, the CSV one row per step.
    let j = ok(&train("geom-ae", &data, &geom, &["--resume"]));
    assert_eq!((j["first_step"].as_u64(), j["steps_done"].as_u64()), (Some(4), Some(6)));
    assert_eq!(csv_rows(&geom), 6);

    let vae = root.join("vae");
    let cond = geom.join("geom_ae.safetensors");
    ok(&train("sq-vae", &data, &vae, &["--steps", "2", "--conditioning", cond.to_str().unwrap()]));
    assert!(vae.join("sqvae_geomae.safetensors").is_file());

    let sit = root.join("sit");
    let cond = vae.join("sqvae_geomae.safetensors");
    ok(&train("sit", &data, &sit, &["--steps", "2", "--conditioning", cond.to_str().unwrap()]));
    assert!(sit.join("sqdiffuse.safetensors").is_file());
    // The SiT measured its latent statistics on the data: not the neutral 0 / 1.
    let config: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(sit.join("config.json")).unwrap()).unwrap();
    let std: Vec<f64> = config["sqdiffuse"]["target_std"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert!(!std.is_empty() && std.iter().any(|s| (s - 1.0).abs() > 1e-3), "{std:?}");
}

#[test]
fn missing_conditioning_or_data_is_a_usage_error() {
    let root = temp("errors");
    let data = root.join("data");
    let synth = squadgen(&[
        "dataset",
        "synth",
        "--count",
        "1",
        "--points",
        "256",
        "-o",
        data.to_str().unwrap(),
    ]);
    assert!(synth.status.success());
    let out = train("sq-vae", &data, &root.join("vae"), &[]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("geom_ae.safetensors"));
    let missing = root.join("no-such-folder");
    let out = train("geom-ae", &missing, &root.join("geom"), &[]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no-such-folder"));
}
