//! Where an output goes (`atomic::destination`): links followed, folders checked, and the
//! same file recognised under different spellings; and the temporary file it is written
//! through, which is always a new one.

mod common;

use aeromanip_cli::atomic::{destination, WriteMode};
use aeromanip_cli::plot::write_svg;
use common::scratch_dir;
use std::path::Path;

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

/// The temporary name the writers try `attempt`-th beside `dir/name` (this process writes).
fn temp_name(name: &str, attempt: u32) -> String {
    match attempt {
        0 => format!(".{name}.tmp-{}", std::process::id()),
        n => format!(".{name}.tmp-{}-{n}", std::process::id()),
    }
}

fn plot(path: &Path) -> Result<(), aeromanip_cli::plot::PlotError> {
    write_svg(path, "t", &[("coupled", &common::synthetic_log(50, 0.0))])
}

/// The temporary file used to be opened with `File::create`: a link planted at its name
/// was followed and the file it named truncated and overwritten, and a stale file of a
/// killed run was reused.
#[cfg(unix)]
#[test]
fn a_file_or_link_at_the_temporary_name_is_left_alone() {
    let dir = scratch_dir("atomic-taken-name");
    std::fs::write(dir.join("victim"), "precious").unwrap();
    std::os::unix::fs::symlink("victim", dir.join(temp_name("x.svg", 0))).unwrap();
    std::fs::write(dir.join(temp_name("x.svg", 1)), "stale").unwrap();
    plot(&dir.join("x.svg")).unwrap();
    let victim = std::fs::read_to_string(dir.join("victim")).unwrap();
    assert!(
        victim == "precious",
        "the planted link was followed: its file was overwritten"
    );
    let link = std::fs::read_link(dir.join(temp_name("x.svg", 0))).unwrap();
    assert_eq!(link, Path::new("victim"));
    let stale = std::fs::read_to_string(dir.join(temp_name("x.svg", 1))).unwrap();
    assert_eq!(stale, "stale");
    assert!(std::fs::read_to_string(dir.join("x.svg"))
        .unwrap()
        .contains("<svg"));
    assert_eq!(
        common::files_in(&dir).len(),
        4,
        "{:?}",
        common::files_in(&dir)
    );
}

#[test]
fn every_temporary_name_taken_is_an_error_naming_them() {
    let dir = scratch_dir("atomic-all-taken");
    std::fs::write(dir.join("x.svg"), "old").unwrap();
    let taken: Vec<String> = (0..16).map(|n| temp_name("x.svg", n)).collect();
    for name in &taken {
        std::fs::write(dir.join(name), "stale").unwrap();
    }
    let err = plot(&dir.join("x.svg")).unwrap_err().to_string();
    assert!(err.starts_with("cannot write plot '"), "{err}");
    assert!(err.contains(&format!("{}'", taken[0])), "{err}");
    assert!(err.contains(&format!("{}'", taken[15])), "{err}");
    assert_eq!(std::fs::read_to_string(dir.join("x.svg")).unwrap(), "old");
    assert_eq!(
        common::files_in(&dir).len(),
        17,
        "nothing created or removed"
    );
    for name in &taken {
        assert_eq!(std::fs::read_to_string(dir.join(name)).unwrap(), "stale");
    }
}
