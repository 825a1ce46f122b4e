//! Which files a process may read: anywhere (the command line reads what its user names), or only
//! inside one root folder (`pkm serve`, which reads paths that a web page or a script put in a
//! request).
//!
//! Under a root ([`confine_to`]) a path is resolved — relative to the root, links followed — and
//! must stay inside it; only regular files are read (a FIFO, a device or `/proc` entry is
//! refused before it is opened, and the file is opened without blocking), at most
//! [`MAX_CONFINED_BYTES`], checked before a byte is read. A refusal names the path as given and
//! the reason, never anything of the file.

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The largest file read under a root (bytes): 64 MiB, a lab recording of several hours.
pub const MAX_CONFINED_BYTES: u64 = 64 * 1024 * 1024;

static ROOT: OnceLock<PathBuf> = OnceLock::new();

/// Confine every later file read of this process to `root` (resolved now). Once set it stays:
/// a second call with another folder is refused.
pub fn confine_to(root: &Path) -> Result<()> {
    let resolved = root
        .canonicalize()
        .map_err(|e| Error::io(root.display(), "resolve", e))?;
    if !resolved.is_dir() {
        return Err(Error::input(format!(
            "{}: the root must be a folder",
            root.display()
        )));
    }
    let set = ROOT.get_or_init(|| resolved.clone());
    if *set != resolved {
        return Err(Error::input(format!(
            "file reads are confined to {} already",
            set.display()
        )));
    }
    Ok(())
}

/// The root reads are confined to, if any.
pub fn root() -> Option<&'static Path> {
    ROOT.get().map(PathBuf::as_path)
}

fn refused(path: &Path, why: &str) -> Error {
    Error::Request(crate::error::RequestError::new(
        crate::error::REFUSED_PATH_FIELD,
        path.display(),
        format!("refused: {why}"),
    ))
}

/// Where `path` is looked for: under a root, a relative path is taken from it.
pub fn locate(path: &Path) -> PathBuf {
    match root() {
        Some(r) if path.is_relative() => r.join(path),
        _ => path.to_path_buf(),
    }
}

/// Whether `path` names a file to read. Under a root, anything there but a folder counts (a
/// device or a link out of the root then gets its refusal when read, not "no such file").
pub fn is_file(path: &Path) -> bool {
    let at = locate(path);
    match root() {
        None => at.is_file(),
        Some(_) => std::fs::symlink_metadata(&at).is_ok() && !at.is_dir(),
    }
}

/// Whether `path` names a folder.
pub fn is_dir(path: &Path) -> bool {
    locate(path).is_dir()
}

/// Whether `path` names anything.
pub fn exists(path: &Path) -> bool {
    std::fs::symlink_metadata(locate(path)).is_ok()
}

/// The path to open for `path`: itself without a root; under one, resolved inside it (a
/// folder when `folder`, else a regular file), or refused.
pub fn resolve(path: &Path, folder: bool) -> Result<PathBuf> {
    let Some(root) = root() else {
        return Ok(path.to_path_buf());
    };
    let joined = if path.is_absolute() {
        path.to_path_buf()
    } else {
        root.join(path)
    };
    let resolved = joined.canonicalize().map_err(|_| {
        refused(
            path,
            &format!(
                "no such file inside the server's root folder {}",
                root.display()
            ),
        )
    })?;
    if !resolved.starts_with(root) {
        return Err(refused(
            path,
            &format!("outside the server's root folder {}", root.display()),
        ));
    }
    let meta = std::fs::metadata(&resolved).map_err(|_| refused(path, "cannot be examined"))?;
    let kind_ok = if folder {
        meta.is_dir()
    } else {
        meta.is_file()
    };
    if !kind_ok {
        return Err(refused(
            path,
            if folder {
                "not a folder"
            } else {
                "not a regular file (a device, a pipe or a folder is not read)"
            },
        ));
    }
    if !folder && meta.len() > MAX_CONFINED_BYTES {
        return Err(refused(
            path,
            &format!(
                "larger than the {} MiB a file read by the server may be",
                MAX_CONFINED_BYTES / (1024 * 1024)
            ),
        ));
    }
    Ok(resolved)
}

/// Open `path` for reading, with the size cap that applies (under a root: opened without
/// blocking, and its kind and size checked again on the open file).
pub fn open(path: &Path) -> Result<(std::fs::File, u64)> {
    let target = resolve(path, false)?;
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    if root().is_some() {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK);
    }
    let file = options
        .open(&target)
        .map_err(|e| Error::io(path.display(), "read", e))?;
    if root().is_none() {
        return Ok((file, crate::error::MAX_INPUT_BYTES));
    }
    // The file opened may not be the one examined (replaced in between).
    let meta = file
        .metadata()
        .map_err(|_| refused(path, "cannot be examined"))?;
    if !meta.is_file() {
        return Err(refused(path, "not a regular file"));
    }
    if meta.len() > MAX_CONFINED_BYTES {
        return Err(refused(path, "too large"));
    }
    Ok((file, MAX_CONFINED_BYTES))
}

/// The entries of folder `path` (confined like files).
pub fn read_dir(path: &Path) -> Result<std::fs::ReadDir> {
    let target = resolve(path, true)?;
    std::fs::read_dir(target).map_err(|e| Error::io(path.display(), "read", e))
}

/// Read a whole text file (at most [`crate::error::MAX_INPUT_BYTES`]), as an [`Error::Io`] naming it on
/// failure; a file that is not UTF-8 text is an input error naming the byte offset.
///
/// Under a root ([`confine_to`], `pkm serve`) only regular files inside it are
/// read, at most [`MAX_CONFINED_BYTES`].
pub fn read_text(path: &std::path::Path) -> Result<String> {
    use std::io::Read;
    let (file, cap) = open(path)?;
    let mut bytes = Vec::new();
    file.take(cap + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io(path.display(), "read", e))?;
    if bytes.len() as u64 > cap {
        return Err(Error::input(format!(
            "{}: larger than the limit of {} MiB",
            path.display(),
            cap / (1024 * 1024)
        )));
    }
    String::from_utf8(bytes).map_err(|e| {
        Error::input(format!(
            "{}: not UTF-8 text (invalid byte at offset {})",
            path.display(),
            e.utf8_error().valid_up_to()
        ))
    })
}
