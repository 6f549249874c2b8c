//! `squadgen weights pull` and `remesh --model released` against a fake Hugging Face hub on
//! 127.0.0.1 (started by each test: the hub's `resolve` URLs answer 302 to a second port, the
//! "CDN", with `X-Linked-Etag`, `X-Repo-Commit` and `X-Linked-Size`, as the hub does): a fresh
//! download into the hub cache layout, a resumed one, a corrupted one, a cache hit without a
//! request, the offline message; and the checks of checkpoints given by hand, which come before
//! the mesh is read. Every test has its own `HF_HOME` in the temporary folder.
#![cfg(feature = "cli")]

use std::collections::HashMap;
use std::io::{BufRead, BufReader, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::{Arc, Mutex};

mod common;

const VAE: &str = "ckpts/sqvae_geomae.safetensors";
const SIT: &str = "ckpts/sqdiffuse.safetensors";
const COMMIT: &str = "0123456789abcdef0123456789abcdef01234567";
const REPO: &str = "models--microsoft--SQuadGen";

/// One request the fake hub answered.
#[derive(Debug, Clone)]
struct Seen {
    method: String,
    path: String,
    headers: HashMap<String, String>,
    status: u16,
}

/// A file the fake hub serves: its bytes, the SHA-256 it announces, whether its first GET breaks
/// off half-way, or sends half and then holds the connection open without a byte (a stall).
struct Served {
    bytes: Vec<u8>,
    announced: String,
    cut_first: bool,
    stall_first: bool,
}

/// How long a stalled connection is held open: far beyond the stall timeout the tests set.
const STALL_HOLD: std::time::Duration = std::time::Duration::from_secs(20);

/// The fake hub: the endpoint port, the CDN port, and what was asked.
struct FakeHub {
    endpoint: String,
    seen: Arc<Mutex<Vec<Seen>>>,
}

impl FakeHub {
    fn start(files: Vec<(&'static str, Served)>) -> Self {
        let hub = TcpListener::bind("127.0.0.1:0").unwrap();
        let cdn = TcpListener::bind("127.0.0.1:0").unwrap();
        let cdn_origin = format!("http://127.0.0.1:{}", cdn.local_addr().unwrap().port());
        let endpoint = format!("http://127.0.0.1:{}", hub.local_addr().unwrap().port());
        let seen = Arc::new(Mutex::new(Vec::new()));
        let files: Arc<HashMap<&str, Served>> = Arc::new(files.into_iter().collect());
        for listener in [hub, cdn] {
            let (seen, files, cdn_origin) = (seen.clone(), files.clone(), cdn_origin.clone());
            std::thread::spawn(move || {
                for stream in listener.incoming().flatten() {
                    answer(stream, &files, &cdn_origin, &seen);
                }
            });
        }
        Self { endpoint, seen }
    }

    fn seen(&self) -> Vec<Seen> {
        self.seen.lock().unwrap().clone()
    }
}

/// Reads one request and answers it (then closes the connection).
fn answer(
    mut stream: TcpStream,
    files: &HashMap<&str, Served>,
    cdn: &str,
    seen: &Mutex<Vec<Seen>>,
) {
    let mut reader = BufReader::new(stream.try_clone().unwrap());
    let mut line = String::new();
    if reader.read_line(&mut line).unwrap_or(0) == 0 {
        return;
    }
    let mut parts = line.split_whitespace();
    let (method, path) =
        (parts.next().unwrap_or("").to_string(), parts.next().unwrap_or("").to_string());
    let mut headers = HashMap::new();
    loop {
        let mut h = String::new();
        if reader.read_line(&mut h).unwrap_or(0) == 0 || h.trim().is_empty() {
            break;
        }
        if let Some((k, v)) = h.split_once(':') {
            headers.insert(k.trim().to_ascii_lowercase(), v.trim().to_string());
        }
    }
    let record = |status| {
        let s =
            Seen { method: method.clone(), path: path.clone(), headers: headers.clone(), status };
        seen.lock().unwrap().push(s);
    };
    // The hub answers `resolve` with a relative redirect to its resolve cache, which redirects
    // to the CDN with the file's headers.
    if let Some(name) = path.strip_prefix("/microsoft/SQuadGen/resolve/main/") {
        record(307);
        let head = format!(
            "HTTP/1.1 307 Temporary Redirect\r\nLocation: /api/resolve-cache/models/microsoft/\
             SQuadGen/{COMMIT}/{name}\r\nContent-Length: 0\r\nConnection: close\r\n\r\n"
        );
        let _ = stream.write_all(head.as_bytes());
        return;
    }
    let resolve =
        path.strip_prefix(&format!("/api/resolve-cache/models/microsoft/SQuadGen/{COMMIT}/"));
    let blob = path.strip_prefix("/cdn/");
    if let Some(f) = resolve.and_then(|name| files.get(name).map(|f| (name, f))) {
        let (name, file) = f;
        record(302);
        let head = format!(
            "HTTP/1.1 302 Found\r\nLocation: {cdn}/cdn/{name}\r\nX-Repo-Commit: {COMMIT}\r\n\
             X-Linked-Etag: \"{}\"\r\nX-Linked-Size: {}\r\nETag: W/\"1234\"\r\n\
             Content-Length: 0\r\nConnection: close\r\n\r\n",
            file.announced,
            file.bytes.len()
        );
        let _ = stream.write_all(head.as_bytes());
        return;
    }
    let Some((name, file)) = blob.and_then(|name| files.get(name).map(|f| (name, f))) else {
        record(404);
        let _ = stream
            .write_all(b"HTTP/1.1 404 Not Found\r\nContent-Length: 0\r\nConnection: close\r\n\r\n");
        return;
    };
    let len = file.bytes.len();
    let from: usize = headers
        .get("range")
        .and_then(|r| r.strip_prefix("bytes=")?.strip_suffix('-')?.parse().ok())
        .unwrap_or(0);
    let first = !seen.lock().unwrap().iter().any(|s| s.path == path);
    let status = if from > 0 { 206 } else { 200 };
    record(status);
    let mut head = format!(
        "HTTP/1.1 {status} {}\r\nContent-Length: {}\r\nConnection: close\r\n",
        if status == 206 { "Partial Content" } else { "OK" },
        len - from
    );
    if status == 206 {
        head.push_str(&format!("Content-Range: bytes {from}-{}/{len}\r\n", len - 1));
    }
    head.push_str("\r\n");
    let _ = stream.write_all(head.as_bytes());
    let body = &file.bytes[from..];
    if file.cut_first && first && !name.is_empty() {
        // Half the body, then the connection ends: the client sees a short body.
        let _ = stream.write_all(&body[..body.len() / 2]);
        let _ = stream.flush();
        let _ = stream.shutdown(std::net::Shutdown::Write);
        return;
    }
    if file.stall_first && first && !name.is_empty() {
        // Half the body, then silence with the connection open; held on another thread so the
        // listener can answer the client's next request.
        let _ = stream.write_all(&body[..body.len() / 2]);
        let _ = stream.flush();
        std::thread::spawn(move || {
            std::thread::sleep(STALL_HOLD);
            drop(stream);
        });
        return;
    }
    let _ = stream.write_all(body);
}

/// A small valid safetensors file: one F32 tensor `w` of `n` seeded values.
fn fake_safetensors(n: usize, seed: u32) -> Vec<u8> {
    let header =
        format!("{{\"w\":{{\"dtype\":\"F32\",\"shape\":[{n}],\"data_offsets\":[0,{}]}}}}", 4 * n);
    let mut out = (header.len() as u64).to_le_bytes().to_vec();
    out.extend_from_slice(header.as_bytes());
    let mut x = seed.wrapping_mul(2_654_435_761).max(1);
    for _ in 0..n {
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        out.extend_from_slice(&(x as f32 / u32::MAX as f32).to_le_bytes());
    }
    out
}

fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect()
}

/// The two released file names served with their true SHA-256s.
fn served(cut_vae: bool) -> Vec<(&'static str, Served)> {
    [(VAE, 70_000, 1), (SIT, 50_000, 2)]
        .into_iter()
        .map(|(name, n, seed)| {
            let bytes = fake_safetensors(n, seed);
            let announced = sha256_hex(&bytes);
            (
                name,
                Served { bytes, announced, cut_first: cut_vae && name == VAE, stall_first: false },
            )
        })
        .collect()
}

/// A fresh temporary folder for one test.
fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("squadgen-weights-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `squadgen ARGS` with the hub environment cleared and `env` set.
fn squadgen(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_squadgen"));
    c.args(args);
    for k in [
        "HF_HOME",
        "HF_HUB_CACHE",
        "HUGGINGFACE_HUB_CACHE",
        "HF_ENDPOINT",
        "HF_TOKEN",
        "HUGGING_FACE_HUB_TOKEN",
        "HF_TOKEN_PATH",
        "HF_HUB_OFFLINE",
        "XDG_CACHE_HOME",
        "http_proxy",
        "https_proxy",
        "HTTP_PROXY",
        "HTTPS_PROXY",
        "ALL_PROXY",
        "all_proxy",
    ] {
        c.env_remove(k);
    }
    c.envs(env.iter().copied());
    c.output().expect("run squadgen")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// Asserts the repository cache under `hub_cache` holds `files` as the hub's tools lay them out.
fn assert_layout(hub_cache: &Path, files: &[(&str, Served)]) {
    let repo = hub_cache.join(REPO);
    assert_eq!(std::fs::read_to_string(repo.join("refs/main")).unwrap().trim(), COMMIT);
    for (name, f) in files {
        let link = repo.join("snapshots").join(COMMIT).join(name);
        let target =
            std::fs::read_link(&link).unwrap_or_else(|e| panic!("{}: {e}", link.display()));
        assert_eq!(target, Path::new("../../../blobs").join(&f.announced), "{name}");
        assert_eq!(std::fs::read(&link).unwrap(), f.bytes, "{name}: bytes");
        assert!(!repo.join("blobs").join(format!("{}.incomplete", f.announced)).exists());
    }
}

#[test]
fn pull_downloads_into_the_hub_cache_layout() {
    let files = served(false);
    let hub = FakeHub::start(served(false));
    let home = temp("fresh");
    let home_s = home.to_str().unwrap();
    let out = squadgen(
        &["weights", "pull", "--model", "released", "--json"],
        &[("HF_HOME", home_s), ("HF_ENDPOINT", &hub.endpoint), ("HF_TOKEN", "hf_test_token")],
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert_layout(&home.join("hub"), &files);
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["files"][0]["source"], "downloaded");
    assert_eq!(report["files"][1]["file"], SIT);
    let seen = hub.seen();
    let resolves: Vec<&Seen> = seen.iter().filter(|s| s.path.contains("/resolve")).collect();
    assert_eq!(resolves.len(), 4, "{seen:?}");
    for s in &resolves {
        assert_eq!(s.method, "HEAD");
        // HF_TOKEN reaches the hub as a Bearer token ...
        assert_eq!(
            s.headers.get("authorization").map(String::as_str),
            Some("Bearer hf_test_token")
        );
    }
    // ... and not the CDN, which is another origin.
    let gets: Vec<&Seen> = seen.iter().filter(|s| s.path.starts_with("/cdn/")).collect();
    assert_eq!(gets.len(), 2, "{seen:?}");
    assert!(gets.iter().all(|s| s.method == "GET" && !s.headers.contains_key("authorization")));
    let _ = std::fs::remove_dir_all(&home);
}

#[test]
fn a_broken_download_resumes_with_a_range_request() {
    let files = served(true);
    let hub = FakeHub::start(served(true));
    let home = temp("resume");
    let cache = home.join("hub");
    // A run that stopped earlier left part of the SiT file.
    let sit = &files[1].1;
    let blobs = cache.join(REPO).join("blobs");
    std::fs::create_dir_all(&blobs).unwrap();
    let kept = sit.bytes.len() / 3;
    std::fs::write(blobs.join(format!("{}.incomplete", sit.announced)), &sit.bytes[..kept])
        .unwrap();
    let out = squadgen(
        &["weights", "pull", "--progress"],
        &[("HF_HOME", home.to_str().unwrap()), ("HF_ENDPOINT", &hub.endpoint)],
    );
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert_layout(&cache, &files);
    let seen = hub.seen();
    let gets = |name: &str| -> Vec<Seen> {
        seen.iter().filter(|s| s.path == format!("/cdn/{name}")).cloned().collect()
    };
    // The VAE: the first GET broke off half-way, the second asked for the rest.
    let vae = gets(VAE);
    assert_eq!(vae.len(), 2, "{vae:?}");
    assert!(!vae[0].headers.contains_key("range"));
    let range = vae[1].headers.get("range").expect("the retry sends Range");
    let from: usize =
        range.strip_prefix("bytes=").unwrap().strip_suffix('-').unwrap().parse().unwrap();
    assert!(from > 0 && from < files[0].1.bytes.len(), "{range}");
    assert_eq!(vae[1].status, 206);
    // The SiT: resumed from the partial file at once.
    let sit_gets = gets(SIT);
    assert_eq!(sit_gets.len(), 1, "{sit_gets:?}");
    assert_eq!(sit_gets[0].headers.get("range"), Some(&format!("bytes={kept}-")));
    assert_eq!(sit_gets[0].status, 206);
    assert!(text(&out.stderr).contains("resuming at byte"), "{}", text(&out.stderr));
    let _ = std::fs::remove_dir_all(&home);
}

#[test]
fn a_stalled_download_resumes_after_the_stall_timeout() {
    let mut files = served(false);
    files[0].1.stall_first = true;
    let hub = FakeHub::start(files);
    let home = temp("stall");
    let t = std::time::Instant::now();
    let out = squadgen(
        &["weights", "pull", "--progress"],
        &[
            ("HF_HOME", home.to_str().unwrap()),
            ("HF_ENDPOINT", &hub.endpoint),
            ("SQUADGEN_DOWNLOAD_STALL_S", "1"),
        ],
    );
    let wall = t.elapsed();
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert_layout(&home.join("hub"), &served(false));
    // The stalled connection was given up after about a second, not when the server let go.
    assert!(wall < STALL_HOLD / 2, "took {wall:?}");
    let vae: Vec<Seen> =
        hub.seen().into_iter().filter(|s| s.path == format!("/cdn/{VAE}")).collect();
    assert_eq!(vae.len(), 2, "{vae:?}");
    let range = vae[1].headers.get("range").expect("the retry sends Range");
    assert_ne!(range, "bytes=0-", "{range}");
    assert_eq!(vae[1].status, 206);
    assert!(text(&out.stderr).contains("resuming at byte"), "{}", text(&out.stderr));
    let _ = std::fs::remove_dir_all(&home);
}

#[test]
fn a_corrupted_download_is_refused_and_deleted() {
    let mut files = served(false);
    let wrong = sha256_hex(b"something else");
    files[0].1.announced = wrong.clone();
    let hub = FakeHub::start(files);
    let home = temp("corrupt");
    // HF_HUB_CACHE wins over HF_HOME.
    let cache = home.join("elsewhere");
    let out = squadgen(
        &["weights", "pull"],
        &[
            ("HF_HOME", home.join("unused").to_str().unwrap()),
            ("HF_HUB_CACHE", cache.to_str().unwrap()),
            ("HF_ENDPOINT", &hub.endpoint),
        ],
    );
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    let err = text(&out.stderr);
    assert!(err.contains("SHA-256") && err.contains(&wrong) && err.contains("deleted"), "{err}");
    assert!(err.contains(&format!("/cdn/{VAE}")), "{err}");
    let blobs = cache.join(REPO).join("blobs");
    let left: Vec<_> =
        std::fs::read_dir(&blobs).unwrap().flatten().map(|e| e.file_name()).collect();
    assert!(left.is_empty(), "left in blobs: {left:?}");
    assert!(!cache.join(REPO).join("snapshots").exists());
    assert!(!home.join("unused").exists());
    let _ = std::fs::remove_dir_all(&home);
}

/// A cache as the hub's own tools leave it (blobs, relative links, refs/main), written by hand.
fn hub_tools_cache(hub_cache: &Path, files: &[(&str, Served)]) {
    let repo = hub_cache.join(REPO);
    for (name, f) in files {
        std::fs::create_dir_all(repo.join("blobs")).unwrap();
        std::fs::write(repo.join("blobs").join(&f.announced), &f.bytes).unwrap();
        let link = repo.join("snapshots").join(COMMIT).join(name);
        std::fs::create_dir_all(link.parent().unwrap()).unwrap();
        std::os::unix::fs::symlink(Path::new("../../../blobs").join(&f.announced), &link).unwrap();
    }
    std::fs::create_dir_all(repo.join("refs")).unwrap();
    std::fs::write(repo.join("refs/main"), COMMIT).unwrap();
}

#[test]
fn a_cache_hit_makes_no_request() {
    let files = served(false);
    let hub = FakeHub::start(served(false));
    let home = temp("hit");
    hub_tools_cache(&home.join("hub"), &files);
    let env = [("HF_HOME", home.to_str().unwrap()), ("HF_ENDPOINT", hub.endpoint.as_str())];
    let out = squadgen(&["weights", "pull", "--json"], &env);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["files"][0]["source"], "cache");
    assert_eq!(report["files"][1]["source"], "cache");
    assert_eq!(hub.seen().len(), 0, "{:?}", hub.seen());
    // `remesh --model released` takes the same files without a request, and checks them (these
    // are not the released networks) before it reads the mesh, which does not exist.
    #[cfg(feature = "nets")]
    {
        let mesh = home.join("no-such-mesh.obj");
        let out_obj = home.join("out.obj");
        let args = [
            "remesh",
            mesh.to_str().unwrap(),
            "--model",
            "released",
            "-o",
            out_obj.to_str().unwrap(),
        ];
        let out = squadgen(&args, &env);
        assert_eq!(out.status.code(), Some(2));
        let err = text(&out.stderr);
        let snapshot = home.join("hub").join(REPO).join("snapshots").join(COMMIT).join(VAE);
        assert!(
            err.contains(snapshot.to_str().unwrap()) && err.contains("config `released`"),
            "{err}"
        );
        assert!(!err.contains("no-such-mesh"), "{err}");
        assert_eq!(hub.seen().len(), 0, "{:?}", hub.seen());
    }
    let _ = std::fs::remove_dir_all(&home);
}

#[test]
fn offline_names_both_urls_the_cache_and_the_flags() {
    // A port nobody listens on.
    let port = TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    let endpoint = format!("http://127.0.0.1:{port}");
    let home = temp("offline");
    let env = [("HF_HOME", home.to_str().unwrap()), ("HF_ENDPOINT", endpoint.as_str())];
    let mut commands = vec![vec!["weights", "pull"]];
    if cfg!(feature = "nets") {
        commands.push(vec!["remesh", "no-such-mesh.obj", "--model", "released", "-o", "out.obj"]);
    }
    for args in commands {
        let out = squadgen(&args, &env);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = text(&out.stderr);
        for needle in [
            format!("{endpoint}/microsoft/SQuadGen/resolve/main/{VAE}"),
            format!("{endpoint}/microsoft/SQuadGen/resolve/main/{SIT}"),
            home.join("hub").join(REPO).display().to_string(),
            "--vae".into(),
            "--sit".into(),
        ] {
            assert!(err.contains(&needle), "{args:?}: no {needle} in\n{err}");
        }
    }
    let _ = std::fs::remove_dir_all(&home);
}

/// The fixture checkpoint `name` of shared/parity with its header changed by `edit`.
#[cfg(feature = "nets")]
fn edited_fixture(
    name: &str,
    out: &Path,
    edit: impl FnOnce(&mut serde_json::Map<String, serde_json::Value>),
) {
    let bytes = std::fs::read(common::shared_dir().join("parity").join(name)).unwrap();
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let mut header: serde_json::Map<String, serde_json::Value> =
        serde_json::from_slice(&bytes[8..8 + n]).unwrap();
    edit(&mut header);
    let json = serde_json::to_vec(&header).unwrap();
    let mut file = (json.len() as u64).to_le_bytes().to_vec();
    file.extend_from_slice(&json);
    file.extend_from_slice(&bytes[8 + n..]);
    std::fs::File::create(out).unwrap().write_all(&file).unwrap();
}

#[cfg(feature = "nets")]
#[test]
fn hand_given_checkpoints_are_checked_before_the_mesh() {
    let parity = common::shared_dir().join("parity");
    let (vae_ok, sit_ok) =
        (parity.join("sqvae_weights.safetensors"), parity.join("sqdiffuse_weights.safetensors"));
    let dir = temp("hand");
    let text_file = dir.join("notes.safetensors");
    std::fs::write(&text_file, "these are not weights\n").unwrap();
    let renamed = dir.join("renamed.safetensors");
    edited_fixture("sqvae_weights.safetensors", &renamed, |h| {
        let key = h.keys().find(|k| *k != "__metadata__").unwrap().clone();
        let v = h.remove(&key).unwrap();
        h.insert(format!("{key}_typo"), v);
    });
    let reshaped = dir.join("reshaped.safetensors");
    edited_fixture("sqdiffuse_weights.safetensors", &reshaped, |h| {
        let (_, v) = h
            .iter_mut()
            .find(|(_, v)| v["shape"].as_array().is_some_and(|s| s.len() == 2 && s[0] != s[1]))
            .unwrap();
        let s = v["shape"].as_array().unwrap().clone();
        v["shape"] = serde_json::json!([s[1], s[0]]);
    });
    let truncated = dir.join("truncated.safetensors");
    let bytes = std::fs::read(&vae_ok).unwrap();
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    let missing = dir.join("missing.safetensors");
    let mesh = dir.join("no-such-mesh.obj");
    let cases: [(&Path, &Path, &Path, &str); 6] = [
        (&missing, &sit_ok, &missing, "no such file"),
        (&vae_ok, &dir, &dir, "is a folder"),
        (&text_file, &sit_ok, &text_file, "not a safetensors checkpoint"),
        (&truncated, &sit_ok, &truncated, "truncated"),
        (&renamed, &sit_ok, &renamed, "missing key"),
        (&vae_ok, &reshaped, &reshaped, "mis-shaped"),
    ];
    for (vae, sit, named, problem) in cases {
        let args = [
            "remesh",
            mesh.to_str().unwrap(),
            "--vae",
            vae.to_str().unwrap(),
            "--sit",
            sit.to_str().unwrap(),
            "--config",
            parity.to_str().unwrap(),
            "-o",
            "out.obj",
        ];
        let out = squadgen(&args, &[]);
        assert_eq!(out.status.code(), Some(2), "{problem}");
        let err = text(&out.stderr);
        assert!(err.contains(named.to_str().unwrap()) && err.contains(problem), "{problem}: {err}");
        assert!(!err.contains("no-such-mesh"), "{problem}: the mesh was read first: {err}");
    }
    // The fixture pair passes the check: the error is the mesh's.
    let args = [
        "remesh",
        mesh.to_str().unwrap(),
        "--vae",
        vae_ok.to_str().unwrap(),
        "--sit",
        sit_ok.to_str().unwrap(),
        "--config",
        parity.to_str().unwrap(),
        "-o",
        "out.obj",
    ];
    let out = squadgen(&args, &[]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("no-such-mesh"), "{}", text(&out.stderr));
    // One of the two alone is a usage error.
    let out = squadgen(&["remesh", "m.obj", "--vae", vae_ok.to_str().unwrap(), "-o", "o.obj"], &[]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("--sit"), "{}", text(&out.stderr));
    let _ = std::fs::remove_dir_all(&dir);
}

#[cfg(feature = "nets")]
#[test]
fn the_compact_default_without_checkpoints_fails_at_once() {
    let out = squadgen(
        &["remesh", "no-such-mesh.obj", "-o", "out.obj"],
        &[("HF_ENDPOINT", "http://127.0.0.1:9")],
    );
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(
        err.contains("no compact model ships yet") && err.contains("--model released"),
        "{err}"
    );
    assert!(err.contains("--vae") && !err.contains("no-such-mesh"), "{err}");
}

#[test]
fn an_https_endpoint_goes_through_the_tls_stack() {
    // A server that hangs up on the TLS hello: the client must have a TLS provider (no panic,
    // exit 70) and report the endpoint as unreachable.
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let endpoint = format!("https://127.0.0.1:{}", listener.local_addr().unwrap().port());
    std::thread::spawn(move || {
        for stream in listener.incoming().flatten() {
            drop(stream);
        }
    });
    let home = temp("tls");
    let out = squadgen(
        &["weights", "pull"],
        &[("HF_HOME", home.to_str().unwrap()), ("HF_ENDPOINT", &endpoint)],
    );
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    assert!(
        text(&out.stderr).contains(&format!("cannot reach {endpoint}")),
        "{}",
        text(&out.stderr)
    );
    let _ = std::fs::remove_dir_all(&home);
}
