//! Checks of an output directory before a run computes anything, so that
//! nothing fails at the end: the commit's replace will work (not a mount
//! point, writable), the file system has room for the projected output, and
//! a directory written in place (a campaign's, the xApp's) takes files.

use crate::error::{dest_err, RecordError};
use std::fs;
use std::path::Path;

/// `(st_dev, st_ino)` of `p`.
fn dev_ino(p: &Path) -> Result<(u64, u64), RecordError> {
    use std::os::unix::fs::MetadataExt;
    let m = fs::metadata(p).map_err(|e| dest_err(p, format!("cannot inspect ({e})")))?;
    Ok((m.dev(), m.ino()))
}

/// Whether a directory is a mount point, from its `(st_dev, st_ino)` and its
/// parent's: on another device than its parent, or its own parent (`/`).
/// A mount point cannot be removed or renamed onto, so a run cannot be
/// committed there.
pub fn is_mount_point(dir: (u64, u64), parent: (u64, u64)) -> bool {
    dir.0 != parent.0 || dir == parent
}

/// `access(2)` of `p` for writing and searching (honours read-only mounts
/// also for root).
pub(crate) fn can_modify(p: &Path) -> std::io::Result<()> {
    use std::os::unix::ffi::OsStrExt;
    let c = std::ffi::CString::new(p.as_os_str().as_bytes())
        .map_err(|_| std::io::Error::new(std::io::ErrorKind::InvalidInput, "NUL in path"))?;
    // SAFETY: `c` is a NUL-terminated path that outlives the call.
    if unsafe { libc::access(c.as_ptr(), libc::W_OK | libc::X_OK) } == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

/// Most entries [`check_replaceable`] looks at (a run directory has a few dozen).
const MAX_PROBED_ENTRIES: usize = 10_000;

/// Check, before a run, that the existing directory `dest` can be replaced
/// by the commit's remove-and-rename: not a mount point, and every
/// directory in it (and its parent) writable.
pub(crate) fn check_replaceable(dest: &Path) -> Result<(), RecordError> {
    let parent = dest.join("..");
    if is_mount_point(dev_ino(dest)?, dev_ino(&parent)?) {
        return Err(RecordError::MountPoint {
            dir: dest.display().to_string(),
        });
    }
    let mut dirs = vec![parent, dest.to_path_buf()];
    let mut seen = 0;
    while let Some(d) = dirs.pop() {
        can_modify(&d).map_err(|e| {
            dest_err(
                &d,
                format!("is not writable ({e}), so the finished run could not replace it"),
            )
        })?;
        if d.ends_with("..") {
            continue;
        }
        let entries = fs::read_dir(&d).map_err(|e| dest_err(&d, format!("cannot read ({e})")))?;
        for entry in entries.flatten() {
            seen += 1;
            if seen > MAX_PROBED_ENTRIES {
                return Ok(());
            }
            if entry.file_type().is_ok_and(|t| t.is_dir()) {
                dirs.push(entry.path());
            }
        }
    }
    Ok(())
}

/// Free bytes for an unprivileged writer on the file system holding `dir`.
pub fn free_bytes(dir: &Path) -> Result<u64, RecordError> {
    use std::os::unix::ffi::OsStrExt;
    let c = std::ffi::CString::new(dir.as_os_str().as_bytes())
        .map_err(|_| dest_err(dir, "the path holds a NUL byte"))?;
    // SAFETY: statvfs writes only into `st`, which lives across the call;
    // `c` is NUL-terminated.
    let mut st: libc::statvfs = unsafe { std::mem::zeroed() };
    if unsafe { libc::statvfs(c.as_ptr(), &mut st) } != 0 {
        let e = std::io::Error::last_os_error();
        return Err(dest_err(dir, format!("cannot read its free space ({e})")));
    }
    Ok((st.f_bavail as u64).saturating_mul(st.f_frsize as u64))
}

/// Refuse `dir` when its file system has less than `needed_bytes` free,
/// naming both figures.
pub fn check_free_space(dir: &Path, needed_bytes: u64) -> Result<(), RecordError> {
    let free = free_bytes(dir)?;
    if free < needed_bytes {
        return Err(RecordError::NoSpace {
            dir: dir.display().to_string(),
            free_mb: free / 1_000_000,
            needed_mb: needed_bytes.div_ceil(1_000_000),
        });
    }
    Ok(())
}

/// Create `dir` (and its parents) for files written in place, and prove it
/// takes a file: one is created and removed again. The error names the
/// directory and why (not a directory, read-only, no such device).
pub fn prepare_out_dir(dir: &Path) -> Result<(), RecordError> {
    if dir.exists() && !dir.is_dir() {
        return Err(RecordError::NotADirectory {
            dir: dir.display().to_string(),
        });
    }
    fs::create_dir_all(dir).map_err(|e| dest_err(dir, format!("cannot create ({e})")))?;
    let probe = dir.join(format!(".isac-probe-{}", std::process::id()));
    fs::File::create(&probe)
        .map_err(|e| dest_err(dir, format!("cannot write a file into it ({e})")))?;
    fs::remove_file(&probe).map_err(|e| dest_err(&probe, format!("cannot remove ({e})")))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_mount_point_is_told_by_its_device_and_the_root_by_its_inode() {
        // Same device, other inode: an ordinary directory.
        assert!(!is_mount_point((8, 1234), (8, 2)));
        // Another device than the parent: something is mounted there.
        assert!(is_mount_point((42, 1), (8, 2)));
        // Its own parent: `/` (or a bind of it).
        assert!(is_mount_point((8, 2), (8, 2)));
        // On the real file systems: /proc is mounted on /, a fresh
        // temporary directory is not a mount point.
        let p = Path::new("/proc");
        if p.is_dir() {
            let (d, par) = (dev_ino(p).unwrap(), dev_ino(Path::new("/")).unwrap());
            assert!(is_mount_point(d, par));
            let e = crate::check_dest(p, true).unwrap_err().to_string();
            assert!(e.contains("/proc") && e.contains("mount point"), "{e}");
        }
        let t = tempfile::tempdir().unwrap();
        let sub = t.path().join("r");
        fs::create_dir(&sub).unwrap();
        assert!(!is_mount_point(
            dev_ino(&sub).unwrap(),
            dev_ino(t.path()).unwrap()
        ));
        crate::check_dest(&sub, false).unwrap();
    }

    #[test]
    fn free_space_is_read_and_a_run_larger_than_it_is_refused() {
        let t = tempfile::tempdir().unwrap();
        assert!(free_bytes(t.path()).unwrap() > 0);
        check_free_space(t.path(), 1).unwrap();
        let e = check_free_space(t.path(), u64::MAX)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(&t.path().display().to_string()) && e.contains("MB free"),
            "{e}"
        );
    }

    #[test]
    fn an_in_place_directory_must_take_a_file() {
        let t = tempfile::tempdir().unwrap();
        let d = t.path().join("a/b");
        prepare_out_dir(&d).unwrap();
        assert_eq!(fs::read_dir(&d).unwrap().count(), 0, "the probe is removed");
        let file = t.path().join("f");
        fs::write(&file, "x").unwrap();
        let e = prepare_out_dir(&file).unwrap_err().to_string();
        assert!(e.contains("not a directory"), "{e}");
        // /proc takes no new directories, not even from root.
        let e = prepare_out_dir(Path::new("/proc/isac-test/out"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("/proc/isac-test"), "{e}");
    }
}
