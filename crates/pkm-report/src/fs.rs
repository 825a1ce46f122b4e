//! Writing output files so that an interrupted or concurrent run never leaves half a file: each
//! file is written to a temporary file in its directory and renamed over the target.

use pkm_core::error::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// A temporary path beside `target` (same directory, so the rename stays on one file system).
fn temporary_beside(target: &Path) -> PathBuf {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let name = target
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".into());
    target.with_file_name(format!(".{name}.{}-{n}.tmp", std::process::id()))
}

/// Write `bytes` to a temporary file beside `path` and flush it, returning the temporary path
/// (rename it with [`commit`]).
pub fn stage(path: &Path, bytes: &[u8]) -> Result<PathBuf> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir.display(), "create", e))?;
    }
    let tmp = temporary_beside(path);
    let written = std::fs::File::create(&tmp).and_then(|mut f| {
        f.write_all(bytes)?;
        f.sync_all()
    });
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::io(path.display(), "write", e));
    }
    Ok(tmp)
}

/// Rename staged files over their targets, in order.
pub fn commit(staged: &[(PathBuf, PathBuf)]) -> Result<()> {
    for (tmp, target) in staged {
        if let Err(e) = std::fs::rename(tmp, target) {
            for (t, _) in staged {
                let _ = std::fs::remove_file(t);
            }
            return Err(Error::io(target.display(), "write", e));
        }
    }
    Ok(())
}

/// Make sure `dir` can take the outputs before any work: create it (the user asked for it) and
/// write and remove a probe file, so a long search does not end on a failed write. `option`
/// names the option in the message.
pub fn ensure_output_dir(dir: &Path, option: &str) -> Result<()> {
    if dir.exists() && !dir.is_dir() {
        return Err(Error::input(format!(
            "{option}: '{}' is a file, not a directory",
            dir.display()
        )));
    }
    std::fs::create_dir_all(dir)
        .map_err(|e| Error::input(format!("{option}: cannot create '{}': {e}", dir.display())))?;
    let probe = dir.join(format!(".pkm-write-probe-{}", std::process::id()));
    std::fs::write(&probe, b"").map_err(|e| {
        Error::input(format!(
            "{option}: cannot write into '{}': {e}",
            dir.display()
        ))
    })?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// Write `bytes` to `path` atomically (temporary file and rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = stage(path, bytes)?;
    commit(&[(tmp, path.to_path_buf())])
}

/// Write several files together: all are staged first, then renamed, so a failure while
/// writing leaves every old file in place.
pub fn write_all_atomic(files: &[(PathBuf, Vec<u8>)]) -> Result<()> {
    let mut staged = Vec::with_capacity(files.len());
    for (path, bytes) in files {
        match stage(path, bytes) {
            Ok(tmp) => staged.push((tmp, path.clone())),
            Err(e) => {
                for (t, _) in &staged {
                    let _ = std::fs::remove_file(t);
                }
                return Err(e);
            }
        }
    }
    commit(&staged)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_writes_replace_whole_files() {
        let dir = std::env::temp_dir().join(format!("pkm-fs-{}", std::process::id()));
        let a = dir.join("a.txt");
        write_atomic(&a, b"first").unwrap();
        write_all_atomic(&[
            (a.clone(), b"second".to_vec()),
            (dir.join("b.txt"), b"b".to_vec()),
        ])
        .unwrap();
        assert_eq!(std::fs::read(&a).unwrap(), b"second");
        assert_eq!(std::fs::read(dir.join("b.txt")).unwrap(), b"b");
        let leftovers = std::fs::read_dir(&dir)
            .unwrap()
            .filter(|e| {
                e.as_ref()
                    .unwrap()
                    .file_name()
                    .to_string_lossy()
                    .ends_with(".tmp")
            })
            .count();
        assert_eq!(leftovers, 0);
        let e = write_atomic(Path::new("/proc/no/such/dir/x.txt"), b"x").unwrap_err();
        assert!(e.to_string().contains("/proc/no/such/dir"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
