//! The `.fmu` archive: unpack with escape and size checks, or read one entry.

use crate::ImportError;
use std::io::Read;
use std::path::Path;

/// Largest total unpacked size accepted \[bytes\].
pub const MAX_UNPACKED_BYTES: u64 = 2 << 30;

/// Open the archive at `path`.
fn open(path: &Path) -> Result<zip::ZipArchive<std::fs::File>, ImportError> {
    let file = std::fs::File::open(path).map_err(|source| ImportError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    zip::ZipArchive::new(file).map_err(|e| ImportError::BadZip {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })
}

/// Unpack `path` into `dir`, refusing entries that escape it or are too large.
pub fn unpack(path: &Path, dir: &Path) -> Result<(), ImportError> {
    unpack_with_limit(path, dir, MAX_UNPACKED_BYTES)
}

/// [`unpack`] with a limit on the total unpacked size \[bytes\].
pub fn unpack_with_limit(path: &Path, dir: &Path, limit: u64) -> Result<(), ImportError> {
    let bad = |reason: String| ImportError::BadZip {
        path: path.to_path_buf(),
        reason,
    };
    let mut zip = open(path)?;
    let mut total: u64 = 0;
    for i in 0..zip.len() {
        let mut entry = zip.by_index(i).map_err(|e| bad(e.to_string()))?;
        let name = entry.name().map_err(|e| bad(e.to_string()))?.to_string();
        let unsafe_entry = |reason: &str| ImportError::UnsafeEntry {
            path: path.to_path_buf(),
            entry: name.clone(),
            reason: reason.to_string(),
        };
        let escapes = name.starts_with('/')
            || name.contains('\\')
            || name.split('/').any(|c| c == "..")
            || name.contains('\0');
        let rel = match entry.enclosed_name() {
            Some(rel) if !escapes => rel,
            _ => return Err(unsafe_entry("its path leaves the unpack folder")),
        };
        total = total.saturating_add(entry.size());
        if total > limit {
            return Err(unsafe_entry(&format!(
                "unpacked size exceeds {limit} bytes"
            )));
        }
        let out = dir.join(rel);
        if entry.is_dir() {
            std::fs::create_dir_all(&out).map_err(|source| ImportError::Io {
                path: out.clone(),
                source,
            })?;
            continue;
        }
        if let Some(parent) = out.parent() {
            std::fs::create_dir_all(parent).map_err(|source| ImportError::Io {
                path: parent.to_path_buf(),
                source,
            })?;
        }
        let mut f = std::fs::File::create(&out).map_err(|source| ImportError::Io {
            path: out.clone(),
            source,
        })?;
        // Read at most the declared size + 1, so a lying header cannot fill the disk.
        let declared = entry.size();
        let copied = std::io::copy(&mut (&mut entry).take(declared + 1), &mut f)
            .map_err(|e| bad(format!("entry `{name}`: {e}")))?;
        if copied > declared {
            return Err(unsafe_entry("is larger than its header says"));
        }
    }
    Ok(())
}

/// Read the text of one archive entry (e.g. `modelDescription.xml`) without unpacking the rest;
/// `Ok(None)` if the archive has no such entry. At most `limit` bytes are read.
pub fn read_entry(path: &Path, entry: &str, limit: u64) -> Result<Option<String>, ImportError> {
    let bad = |reason: String| ImportError::BadZip {
        path: path.to_path_buf(),
        reason,
    };
    let mut zip = open(path)?;
    let mut e = match zip.by_name(entry) {
        Ok(e) => e,
        Err(zip::result::ZipError::FileNotFound) => return Ok(None),
        Err(e) => return Err(bad(e.to_string())),
    };
    if e.size() > limit {
        return Err(ImportError::UnsafeEntry {
            path: path.to_path_buf(),
            entry: entry.to_string(),
            reason: format!("unpacked size exceeds {limit} bytes"),
        });
    }
    let mut text = String::new();
    (&mut e)
        .take(limit + 1)
        .read_to_string(&mut text)
        .map_err(|err| bad(format!("entry `{entry}`: {err}")))?;
    Ok(Some(text))
}
