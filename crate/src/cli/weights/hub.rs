//! The hub's side of a fetch, over HTTP(S) with ureq (rustls on ring): what a file is (a HEAD on
//! its `resolve` URL, redirects not followed, read as the hub's own client reads it:
//! `X-Repo-Commit`, the LFS SHA-256 in `X-Linked-Etag`, `X-Linked-Size`, and the CDN `Location`),
//! then its bytes (a GET of that location, resumed with `Range: bytes=N-` from a partial file
//! and retried when the connection breaks). Honours `HF_ENDPOINT` (default
//! https://huggingface.co) and `HF_TOKEN` (else the token file the hub's login writes), sent as a
//! Bearer header to the endpoint's own origin only.

use std::fs::File;
use std::io::{BufWriter, Read, Write};
use std::path::Path;
use std::time::Duration;

use indicatif::ProgressBar;
use ureq::Agent;

use super::cache::{hf_home, REPO, REVISION};
use super::error::{ByHand, FetchError};
use super::progress::Progress;

/// Requests per file before a broken download is given up (what arrived stays for a rerun).
const TRIES: usize = 5;
/// Relative redirects (a renamed repository) followed while asking what a file is.
const MAX_RELATIVE_REDIRECTS: usize = 5;
/// Seconds a download may go without a byte before it is resumed on a new connection
/// (`SQUADGEN_DOWNLOAD_STALL_S` sets it).
const STALL_SECONDS: u64 = 60;

/// The stall timeout: `SQUADGEN_DOWNLOAD_STALL_S` (seconds, more than 0), else 60 s.
fn stall_timeout() -> Duration {
    let secs = std::env::var("SQUADGEN_DOWNLOAD_STALL_S").ok().and_then(|s| s.trim().parse().ok());
    Duration::from_secs(secs.filter(|&s: &u64| s > 0).unwrap_or(STALL_SECONDS))
}

/// What the hub says about one file.
#[derive(Debug, Clone)]
pub struct Remote {
    /// The commit `main` resolves to.
    pub commit: String,
    /// The file's SHA-256 (lower-case hex).
    pub sha256: String,
    /// Its length, when the hub says.
    pub size: Option<u64>,
    /// Where its bytes are (the CDN, or the resolve URL itself).
    pub location: String,
}

/// One connection to the hub: endpoint, token, and the two HTTP agents.
pub struct Hub {
    endpoint: String,
    token: Option<String>,
    /// For HEAD: redirects are answers to read, not to follow.
    head: Agent,
    /// For GET: follows the CDN's redirects (dropping the token).
    get: Agent,
    by_hand: Vec<String>,
    cache: String,
}

/// One try of a GET: retry it, or give up.
enum Attempt {
    Retry(String),
    Fatal(FetchError),
}

impl Hub {
    /// The hub of `HF_ENDPOINT` with the token of `HF_TOKEN`; `files` and `cache` are named by
    /// the error when it cannot be reached.
    pub fn from_env(files: &[&str], cache: &Path) -> Self {
        // The process-wide TLS provider ureq's rustls uses; a second call finds it installed.
        // rustls 0.23.48 deprecates ring's provider for its lack of post-quantum key exchange;
        // it is kept because aws-lc-rs, the other provider, compiles a large C library on every
        // cold build, and the download is checked against the hub's SHA-256 besides.
        #[allow(deprecated)]
        let _ = rustls::crypto::ring::default_provider().install_default();
        let endpoint = std::env::var("HF_ENDPOINT")
            .ok()
            .filter(|e| !e.trim().is_empty())
            .unwrap_or_else(|| "https://huggingface.co".into())
            .trim()
            .trim_end_matches('/')
            .to_string();
        // A read that waits longer than the stall timeout fails, and the download resumes.
        let stall = stall_timeout();
        let agent = |redirects: u32| -> Agent {
            Agent::config_builder()
                .http_status_as_error(false)
                .max_redirects(redirects)
                .timeout_connect(Some(Duration::from_secs(20)))
                .timeout_recv_response(Some(Duration::from_secs(60)))
                .timeout_per_read(Some(stall))
                .user_agent(concat!("squadgen/", env!("CARGO_PKG_VERSION")))
                .build()
                .into()
        };
        let mut hub = Self {
            endpoint,
            token: token(),
            head: agent(0),
            get: agent(10),
            by_hand: Vec::new(),
            cache: cache.display().to_string(),
        };
        hub.by_hand = files.iter().map(|f| hub.resolve_url(f)).collect();
        hub
    }

    /// `{endpoint}/microsoft/SQuadGen/resolve/main/{file}`.
    pub fn resolve_url(&self, file: &str) -> String {
        format!("{}/{REPO}/resolve/{REVISION}/{file}", self.endpoint)
    }

    /// The error for a hub that cannot be reached, with the way round it.
    pub fn unreachable(&self, cause: String) -> FetchError {
        FetchError::Unreachable {
            endpoint: self.endpoint.clone(),
            cause,
            by_hand: ByHand { urls: self.by_hand.clone(), cache: self.cache.clone() },
        }
    }

    /// The Authorization header for `url`: only to the endpoint's own origin.
    fn auth_for(&self, url: &str) -> Option<String> {
        let token = self.token.as_ref()?;
        (origin(url) == origin(&self.endpoint)).then(|| format!("Bearer {token}"))
    }

    /// Asks the hub what `file` is (a HEAD on its resolve URL).
    pub fn metadata(&self, file: &str) -> Result<Remote, FetchError> {
        let mut url = self.resolve_url(file);
        for _ in 0..=MAX_RELATIVE_REDIRECTS {
            let mut req = self.head.head(&url).header("Accept-Encoding", "identity");
            if let Some(auth) = self.auth_for(&url) {
                req = req.header("Authorization", auth);
            }
            let resp = req.call().map_err(|e| self.unreachable(e.to_string()))?;
            let status = resp.status().as_u16();
            let header = |k: &str| {
                resp.headers().get(k).and_then(|v| v.to_str().ok()).map(|v| v.trim().to_string())
            };
            let location = (300..400).contains(&status).then(|| header("location")).flatten();
            if (300..400).contains(&status) {
                match &location {
                    Some(l) if l.starts_with('/') => {
                        url = format!("{}{l}", origin(&url));
                        continue;
                    }
                    Some(_) => {}
                    None => return Err(status_error(&url, status)),
                }
            } else if !(200..300).contains(&status) {
                return Err(status_error(&url, status));
            }
            let commit = header("x-repo-commit")
                .ok_or(FetchError::NotAHub { url: url.clone(), header: "X-Repo-Commit" })?;
            let etag = header("x-linked-etag")
                .or_else(|| header("etag"))
                .ok_or(FetchError::NotAHub { url: url.clone(), header: "ETag" })?;
            let sha256 = sha256_of_etag(&etag)
                .ok_or_else(|| FetchError::NoSha256 { url: url.clone(), etag: etag.clone() })?;
            let length = if location.is_some() { None } else { header("content-length") };
            let size = header("x-linked-size").or(length).and_then(|s| s.parse().ok());
            return Ok(Remote { commit, sha256, size, location: location.unwrap_or(url) });
        }
        Err(FetchError::Status { url, status: 310, hint: " (too many redirects)" })
    }

    /// Downloads `remote` into `partial`, resuming from what it holds and retrying a broken
    /// connection; the bytes are checked by the caller.
    pub fn download(
        &self,
        remote: &Remote,
        partial: &Path,
        progress: &Progress,
    ) -> Result<(), FetchError> {
        let mut cause = String::new();
        for attempt in 1..=TRIES {
            let have = std::fs::metadata(partial).map(|m| m.len()).unwrap_or(0);
            if have > 0 {
                progress.line(format_args!("resuming at byte {have}"));
            }
            match self.get_from(remote, partial, have, progress) {
                Ok(()) => return Ok(()),
                Err(Attempt::Fatal(e)) => return Err(e),
                Err(Attempt::Retry(e)) => cause = e,
            }
            if attempt < TRIES {
                std::thread::sleep(Duration::from_millis(250 * attempt as u64));
            }
        }
        Err(FetchError::Interrupted {
            url: remote.location.clone(),
            bytes: std::fs::metadata(partial).map(|m| m.len()).unwrap_or(0),
            tries: TRIES,
            cause,
            partial: partial.display().to_string(),
        })
    }

    /// One GET from byte `have` on, appended to `partial` (or written afresh when the server
    /// sends the whole file).
    fn get_from(
        &self,
        remote: &Remote,
        partial: &Path,
        have: u64,
        progress: &Progress,
    ) -> Result<(), Attempt> {
        let url = &remote.location;
        let mut req = self.get.get(url).header("Accept-Encoding", "identity");
        if have > 0 {
            req = req.header("Range", format!("bytes={have}-"));
        }
        if let Some(auth) = self.auth_for(url) {
            req = req.header("Authorization", auth);
        }
        let resp = req.call().map_err(|e| Attempt::Retry(e.to_string()))?;
        let status = resp.status().as_u16();
        let start = match status {
            206 if content_range_start(resp.headers()) == Some(have) => have,
            200 => 0,
            206 => return Err(Attempt::Fatal(status_error(url, status))),
            // Nothing past `have`: the file is whole already (or too long: the hash says).
            416 if have > 0 => return Ok(()),
            500..=599 => return Err(Attempt::Retry(format!("HTTP {status}"))),
            _ => return Err(Attempt::Fatal(status_error(url, status))),
        };
        let file = if start > 0 {
            File::options().append(true).open(partial)
        } else {
            File::create(partial)
        }
        .map_err(|e| Attempt::Fatal(FetchError::io(partial)(e)))?;
        let bar = progress.bar(start, remote.size);
        let copied = copy_body(resp.into_body().into_reader(), file, &bar, partial);
        bar.finish_and_clear();
        copied?;
        let len = std::fs::metadata(partial).map(|m| m.len()).unwrap_or(0);
        match remote.size {
            Some(size) if len < size => {
                Err(Attempt::Retry(format!("the body ended at byte {len} of {size}")))
            }
            _ => Ok(()),
        }
    }
}

/// Copies the body into `file` as it arrives; a read error keeps what came before it.
fn copy_body(
    mut body: impl Read,
    file: File,
    bar: &ProgressBar,
    partial: &Path,
) -> Result<(), Attempt> {
    let mut out = BufWriter::with_capacity(1 << 20, file);
    let mut buf = vec![0u8; 1 << 16];
    let fatal = |e| Attempt::Fatal(FetchError::io(partial)(e));
    loop {
        let n = match body.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => {
                out.flush().map_err(fatal)?;
                return Err(Attempt::Retry(e.to_string()));
            }
        };
        out.write_all(&buf[..n]).map_err(fatal)?;
        bar.inc(n as u64);
    }
    out.flush().map_err(fatal)?;
    out.get_ref().sync_all().map_err(fatal)
}

/// The first byte of a `Content-Range: bytes A-B/T` header.
fn content_range_start(headers: &ureq::http::HeaderMap) -> Option<u64> {
    let v = headers.get("content-range")?.to_str().ok()?;
    v.trim().strip_prefix("bytes ")?.split('-').next()?.trim().parse().ok()
}

/// A status error with a hint for the common ones.
fn status_error(url: &str, status: u16) -> FetchError {
    let hint = match status {
        401 | 403 => " (set HF_TOKEN to a token that may read microsoft/SQuadGen)",
        404 => " (no such file at this endpoint; check HF_ENDPOINT)",
        206 => " (a partial answer that does not start at the byte asked for)",
        429 => " (rate limited; try again later)",
        300..=399 => " (a redirect without a Location)",
        _ => "",
    };
    FetchError::Status { url: url.to_string(), status, hint }
}

/// The SHA-256 in an ETag (`"<64 hex>"`, maybe weak `W/"..."`), lower-cased; `None` for other
/// ETags (a git blob's SHA-1: a file not in LFS).
fn sha256_of_etag(etag: &str) -> Option<String> {
    let e = etag.trim().trim_start_matches("W/").trim_matches('"').to_ascii_lowercase();
    (e.len() == 64 && e.bytes().all(|b| b.is_ascii_hexdigit())).then_some(e)
}

/// `scheme://host[:port]` of a URL.
fn origin(url: &str) -> &str {
    let rest = url.find("://").map_or(0, |i| i + 3);
    url[rest..].find('/').map_or(url, |i| &url[..rest + i])
}

/// `HF_TOKEN` (or the older `HUGGING_FACE_HUB_TOKEN`), else the file `hf auth login` writes
/// (`$HF_TOKEN_PATH`, default `$HF_HOME/token`).
fn token() -> Option<String> {
    let var =
        |k: &str| std::env::var(k).ok().map(|v| v.trim().to_string()).filter(|v| !v.is_empty());
    if let Some(t) = var("HF_TOKEN").or_else(|| var("HUGGING_FACE_HUB_TOKEN")) {
        return Some(t);
    }
    let path = var("HF_TOKEN_PATH").map(Into::into).unwrap_or_else(|| hf_home().join("token"));
    let t = std::fs::read_to_string(path).ok()?.trim().to_string();
    (!t.is_empty()).then_some(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn etags_and_origins() {
        let sha = "a".repeat(64);
        assert_eq!(sha256_of_etag(&format!("\"{sha}\"")), Some(sha.clone()));
        assert_eq!(sha256_of_etag(&format!("W/\"{}\"", sha.to_uppercase())), Some(sha));
        assert_eq!(sha256_of_etag("\"0123456789abcdef0123456789abcdef01234567\""), None);
        assert_eq!(origin("https://huggingface.co/microsoft/x"), "https://huggingface.co");
        assert_eq!(origin("http://127.0.0.1:8080"), "http://127.0.0.1:8080");
    }
}
