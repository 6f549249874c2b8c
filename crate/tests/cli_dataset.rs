//! `squadgen dataset` end to end: `synth` writes the same bytes for the same seed, `build` over
//! a sharded input list writes disjoint shards and per-worker manifests, records a broken input
//! and exits 1.

use std::path::Path;
use std::process::Command;

fn squadgen(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_squadgen")).args(args).output().expect("run squadgen")
}

fn temp(name: &str) -> std::path::PathBuf {
    let d =
        std::env::temp_dir().join(format!("squadgen-cli-dataset-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn synth_is_deterministic_and_writes_meshes_shards_and_manifest() {
    let root = temp("synth");
    let run = |name: &str, seed: &str| {
        let dir = root.join(name);
        let out = squadgen(&[
            "dataset",
            "synth",
            "--count",
            "7",
            "--seed",
            seed,
            "--points",
            "64",
            "--per-shard",
            "4",
            "-o",
            dir.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        dir
    };
    let (a, b, c) = (run("a", "9"), run("b", "9"), run("c", "10"));
    assert_eq!(
        files(&a),
        ["manifest.tsv", "meshes", "shard-00000.safetensors", "shard-00001.safetensors"]
    );
    assert_eq!(files(&a.join("meshes")).len(), 7);
    for f in ["manifest.tsv", "shard-00000.safetensors", "shard-00001.safetensors"] {
        assert_eq!(std::fs::read(a.join(f)).unwrap(), std::fs::read(b.join(f)).unwrap(), "{f}");
    }
    let shard = "shard-00000.safetensors";
    assert_ne!(std::fs::read(a.join(shard)).unwrap(), std::fs::read(c.join(shard)).unwrap());
    let tsv = std::fs::read_to_string(a.join("manifest.tsv")).unwrap();
    let rows: Vec<Vec<&str>> = tsv.lines().skip(1).map(|l| l.split('\t').collect()).collect();
    assert_eq!(rows.len(), 7);
    for r in &rows {
        assert_eq!((r[2], r[3], r[6]), ("true", "ok", "1.000000"), "{r:?}");
    }
    // Seven families in order, four samples per shard.
    let fam: Vec<&str> = rows.iter().map(|r| r[1]).collect();
    assert_eq!(fam, ["polycube", "deformed", "revolved", "tube", "torus", "genus", "sheet"]);
    assert_eq!(rows.iter().map(|r| r[7]).collect::<Vec<_>>(), ["0", "0", "0", "0", "1", "1", "1"]);
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn sharded_build_records_a_broken_input_and_exits_1() {
    let root = temp("build");
    let obj = |n: u32| {
        let mut s = String::new();
        // A unit square grid of n × n quads.
        for j in 0..=n {
            for i in 0..=n {
                s += &format!("v {} {} 0\n", i as f64 / n as f64, j as f64 / n as f64);
            }
        }
        for j in 0..n {
            for i in 0..n {
                let v = j * (n + 1) + i + 1;
                s += &format!("f {} {} {} {}\n", v, v + 1, v + n + 2, v + n + 1);
            }
        }
        s
    };
    for (name, n) in [("a.obj", 3), ("b.obj", 4), ("c.obj", 5)] {
        std::fs::write(root.join(name), obj(n)).unwrap();
    }
    std::fs::write(root.join("bad.obj"), "v 0 0 0\nf 1 2 3\n").unwrap();
    let list = root.join("list.txt");
    let names = ["a.obj", "b.obj", "bad.obj", "c.obj"];
    let text: String = names.iter().map(|n| format!("{}\n", root.join(n).display())).collect();
    std::fs::write(&list, format!("# inputs\n{text}")).unwrap();
    let out_dir = root.join("out");
    let mut codes = Vec::new();
    for i in 0..2 {
        let out = squadgen(&[
            "dataset",
            "build",
            "--manifest",
            list.to_str().unwrap(),
            "--points",
            "32",
            "--shard",
            &format!("{i}/2"),
            "-o",
            out_dir.to_str().unwrap(),
        ]);
        codes.push(out.status.code());
    }
    // Sorted: a, b, bad, c; worker 0 takes a and bad (exit 1), worker 1 b and c.
    assert_eq!(codes, [Some(1), Some(0)]);
    assert_eq!(
        files(&out_dir),
        [
            "manifest-00000-of-00002.tsv",
            "manifest-00001-of-00002.tsv",
            "shard-00000.safetensors",
            "shard-00001.safetensors"
        ]
    );
    let m0 = std::fs::read_to_string(out_dir.join("manifest-00000-of-00002.tsv")).unwrap();
    let bad = m0.lines().find(|l| l.contains("bad.obj")).unwrap();
    assert!(bad.contains("\tfalse\tread: "), "{bad}");
    assert!(m0.lines().any(|l| l.contains("a.obj\tfile\ttrue\tok\t9\t1\t1.000000\t0")), "{m0}");
    std::fs::remove_dir_all(&root).unwrap();
}
