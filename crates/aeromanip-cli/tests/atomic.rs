//! Where an output goes (`atomic::destination`): links followed, folders checked, and the
//! same file recognised under different spellings.

mod common;

use aeromanip_cli::atomic::{destination, WriteMode};
use common::scratch_dir;

#[test]
fn spellings_of_one_file_have_one_destination() {
    let dir = scratch_dir("atomic-spellings");
    std::fs::create_dir(dir.join("sub")).unwrap();
    let plain = destination(&dir.join("x.mcap")).unwrap();
    assert_eq!(plain.mode, WriteMode::Replace);
    assert_eq!(
        plain.path,
        std::fs::canonicalize(&dir).unwrap().join("x.mcap")
    );
    for other in ["./x.mcap", "sub/../x.mcap", "sub/./../x.mcap"] {
        assert_eq!(destination(&dir.join(other)).unwrap(), plain, "{other}");
    }
}

#[cfg(unix)]
#[test]
fn links_are_followed_even_when_dangling() {
    use std::os::unix::fs::symlink;
    let dir = scratch_dir("atomic-links");
    std::fs::create_dir(dir.join("logs")).unwrap();
    // a → logs/b (relative to a's folder) → c (relative to b's folder), which is missing.
    symlink("logs/b", dir.join("a")).unwrap();
    symlink("c", dir.join("logs/b")).unwrap();
    let d = destination(&dir.join("a")).unwrap();
    assert_eq!(d.path, std::fs::canonicalize(&dir).unwrap().join("logs/c"));
    assert_eq!(d.mode, WriteMode::Replace);
    // An absolute link.
    symlink(dir.join("logs/c"), dir.join("abs")).unwrap();
    assert_eq!(destination(&dir.join("abs")).unwrap(), d);
}

#[cfg(unix)]
#[test]
fn link_loops_and_links_into_missing_folders_are_errors() {
    use std::os::unix::fs::symlink;
    let dir = scratch_dir("atomic-loops");
    symlink("b", dir.join("a")).unwrap();
    symlink("a", dir.join("b")).unwrap();
    let err = destination(&dir.join("a")).unwrap_err().to_string();
    assert!(
        err.contains("symbolic links") && err.contains("a'"),
        "{err}"
    );

    symlink("nowhere/x.mcap", dir.join("lost")).unwrap();
    let err = destination(&dir.join("lost")).unwrap_err().to_string();
    assert!(
        err.contains("nowhere' does not exist") && err.contains("the link resolves to"),
        "{err}"
    );
}

#[test]
fn missing_or_non_folder_parents_and_folders_are_errors() {
    let dir = scratch_dir("atomic-parents");
    let err = destination(&dir.join("no/x.svg")).unwrap_err().to_string();
    assert!(
        err.contains("folder") && err.contains("no' does not exist"),
        "{err}"
    );
    std::fs::write(dir.join("file"), "").unwrap();
    let err = destination(&dir.join("file/x.svg"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("file' is not a folder"), "{err}");
    let err = destination(&dir).unwrap_err().to_string();
    assert!(err.contains("is a folder"), "{err}");
    assert_eq!(common::files_in(&dir), ["file"], "nothing created");
}

#[cfg(unix)]
#[test]
fn fifos_are_streamed() {
    let dir = scratch_dir("atomic-fifo");
    let fifo = dir.join("f");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    assert!(made.unwrap().success());
    assert_eq!(destination(&fifo).unwrap().mode, WriteMode::Stream);
}
