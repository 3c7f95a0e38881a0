//! Atomic file output: write under a temporary name in the same directory, then rename, so an
//! interrupted run never leaves a truncated file under the final name.

use std::path::{Path, PathBuf};

use anyhow::Context;

/// The temporary sibling of `path`: hidden, same extension (plotting backends pick the format
/// from it).
pub fn temporary_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy())
        .unwrap_or_default();
    path.with_file_name(format!(".tmp-{}-{name}", std::process::id()))
}

/// Runs `write` on a temporary path and renames the result to `path` if it succeeded.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&Path) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let tmp = temporary_path(path);
    match write(&tmp) {
        Ok(()) => std::fs::rename(&tmp, path)
            .with_context(|| format!("cannot rename {} to {}", tmp.display(), path.display())),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e.context(format!("cannot write {}", path.display())))
        }
    }
}

/// Checks that files can be created in `dir` by creating and removing a temporary one.
pub fn probe_writable(dir: &Path) -> std::io::Result<()> {
    let probe = temporary_path(&dir.join("probe"));
    std::fs::write(&probe, b"")?;
    std::fs::remove_file(&probe)
}
