//! Native file access at the pipeline's two ends: inputs are read only from regular files, and
//! outputs appear whole or not at all.
//!
//! A FIFO or a device given as input would hang a command or fill memory (`/dev/zero`), so it is
//! refused before a byte is read. An output is written to a temporary file beside its
//! destination and renamed over it when complete: a write that fails (disk full, read-only
//! folder) or a command that stops half-way never leaves a partial file that looks like a
//! result, and an earlier file of that name stays as it was.

use super::MeshIoError;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The bytes of the regular file at `path`; a folder, FIFO, device or socket is a
/// [`MeshIoError::NotRegularFile`] and is never opened.
pub fn read_regular_file(path: &Path) -> Result<Vec<u8>, MeshIoError> {
    let file = path.display().to_string();
    let meta =
        std::fs::metadata(path).map_err(|source| MeshIoError::Io { file: file.clone(), source })?;
    if !meta.is_file() {
        return Err(MeshIoError::NotRegularFile { file, kind: special_kind(&meta) });
    }
    std::fs::read(path).map_err(|source| MeshIoError::Io { file, source })
}

/// What a path that is not a regular file is (`folder`, `FIFO`, `device`, `socket` or `special
/// file`), for error messages.
pub fn special_kind(meta: &std::fs::Metadata) -> &'static str {
    if meta.is_dir() {
        return "folder";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        let t = meta.file_type();
        if t.is_fifo() {
            return "FIFO";
        }
        if t.is_block_device() || t.is_char_device() {
            return "device";
        }
        if t.is_socket() {
            return "socket";
        }
    }
    "special file"
}

/// Writes `bytes` to `path` all at once: into a temporary file in the same folder, then renamed
/// over `path`. On failure the temporary file is removed and `path` is untouched.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = temporary_sibling(path);
    let written = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.flush()?;
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}

/// `DIR/.NAME.PID.tmp` for `DIR/NAME`: hidden, in the destination's folder so that the rename
/// stays on one file system, and distinct per process so that two commands writing one name do
/// not share it.
fn temporary_sibling(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("squadgen-io-file-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn entries(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn an_atomic_write_replaces_the_file_and_leaves_nothing_else() {
        let dir = scratch("replace");
        let out = dir.join("mesh.obj");
        std::fs::write(&out, b"old").unwrap();
        write_atomically(&out, b"new contents").unwrap();
        assert_eq!(std::fs::read(&out).unwrap(), b"new contents");
        assert_eq!(entries(&dir), vec!["mesh.obj".to_string()]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_failed_write_leaves_no_file_behind() {
        let dir = scratch("fail");
        // The destination is a folder: the rename fails after the bytes were written.
        let out = dir.join("taken");
        std::fs::create_dir(&out).unwrap();
        std::fs::write(out.join("inside"), b"x").unwrap();
        assert!(write_atomically(&out, b"data").is_err());
        assert_eq!(entries(&dir), vec!["taken".to_string()]);
        // A missing folder: nothing is created at all.
        assert!(write_atomically(&dir.join("no/such/dir/x.obj"), b"data").is_err());
        assert_eq!(entries(&dir), vec!["taken".to_string()]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn only_regular_files_are_read() {
        let dir = scratch("read");
        let file = dir.join("a.obj");
        std::fs::write(&file, b"v 0 0 0\n").unwrap();
        assert_eq!(read_regular_file(&file).unwrap(), b"v 0 0 0\n");
        match read_regular_file(&dir) {
            Err(MeshIoError::NotRegularFile { kind: "folder", .. }) => {}
            other => panic!("expected NotRegularFile, got {other:?}"),
        }
        #[cfg(unix)]
        match read_regular_file(Path::new("/dev/zero")) {
            Err(e @ MeshIoError::NotRegularFile { kind: "device", .. }) => {
                assert_eq!(
                    e.to_string(),
                    "/dev/zero: not a regular file (device); only regular files are read"
                );
            }
            other => panic!("expected NotRegularFile, got {other:?}"),
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
