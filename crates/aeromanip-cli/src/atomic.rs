//! Files that appear whole or not at all: written beside the target, then renamed.

use std::path::{Path, PathBuf};

/// The temporary `.NAME.tmp-PID` beside `target`, or `None` if `target` names no file.
pub(crate) fn temp_path_beside(target: &Path) -> Option<PathBuf> {
    let name = target.file_name()?;
    let dir = match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_owned(),
        _ => PathBuf::from("."),
    };
    Some(dir.join(format!(
        ".{}.tmp-{}",
        name.to_string_lossy(),
        std::process::id()
    )))
}
