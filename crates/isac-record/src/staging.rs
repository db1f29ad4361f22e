//! Run directories you can trust: names that are safe paths, atomic creation
//! (written into a sibling `NAME.incomplete/` holding the `INCOMPLETE`
//! marker, renamed into place only when the run finished) and one writer at
//! a time (the marker is held under an exclusive advisory lock for the
//! writer's whole life, so a second writer is refused at once, naming the
//! holder's pid; a killed writer's lock dies with it).

use crate::complete::INCOMPLETE_MARKER;
use crate::error::{dest_err, RecordError};
use crate::layout::RunFile;
use crate::preflight::{can_modify, check_replaceable};
use std::fs::{self, File};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// Longest default directory name, bytes; longer names keep a prefix and a hash.
pub const MAX_NAME_BYTES: usize = 96;

/// FNV-1a of `parts` (each followed by a NUL), as 8 hex digits.
pub fn short_hash(parts: &[String]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for p in parts {
        for b in p.bytes().chain([0u8]) {
            h = (h ^ b as u64).wrapping_mul(0x1000_0000_01b3);
        }
    }
    format!("{:08x}", (h ^ (h >> 32)) as u32)
}

/// `s` as one safe path component: ASCII letters, digits and `._=-` kept,
/// everything else (`/`, `\`, `,`, spaces, ...) becomes `_`, no leading dot
/// (so never `.` or `..`), never empty; longer than [`MAX_NAME_BYTES`] it is
/// cut and a hash of the whole name appended.
pub fn sanitize_component(s: &str) -> String {
    let mut out: String = s
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._=-".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    while out.starts_with('.') {
        out.replace_range(0..1, "_");
    }
    if out.is_empty() {
        out = "run".into();
    }
    if out.len() <= MAX_NAME_BYTES {
        return out;
    }
    let h = short_hash(&[s.to_string()]);
    format!("{}-{h}", &out[..MAX_NAME_BYTES - h.len() - 1])
}

/// `runs/<scenario>-seed<N>`, with `-set-<overrides>` when there are any,
/// readable as a campaign's name is (`-set-tracker.gate=9`), so runs with
/// other settings never share a directory.
pub fn default_run_dir(scenario_name: &str, seed: u64, overrides: &[String]) -> PathBuf {
    let mut n = format!("{scenario_name}-seed{seed}");
    if !overrides.is_empty() {
        n += &readable_set(overrides);
    }
    Path::new("runs").join(sanitize_component(&n))
}

/// `-set-<overrides joined by ->`, with their hash appended when making
/// them a path component had to replace characters (so two settings that
/// differ only there still get two names).
pub fn readable_set(overrides: &[String]) -> String {
    let joined = overrides.join("-");
    let safe = sanitize_component(&joined);
    if safe == joined {
        format!("-set-{joined}")
    } else {
        format!("-set-{safe}-{}", short_hash(overrides))
    }
}

/// `true` when `dir` is missing or an empty directory.
fn is_empty_dir(dir: &Path) -> Result<bool, RecordError> {
    match fs::read_dir(dir) {
        Ok(mut it) => Ok(it.next().is_none()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(true),
        Err(e) => Err(dest_err(dir, format!("cannot read ({e})"))),
    }
}

/// `true` when `dir` looks like something isac wrote (so a forced run may replace it).
pub fn is_run_dir(dir: &Path) -> bool {
    dir.join(INCOMPLETE_MARKER).exists()
        || RunFile::MARKS_A_RUN
            .iter()
            .any(|f| dir.join(f.name()).exists())
}

/// Refuse `dest` when it exists and is not empty, unless `force` (and then
/// only when it is a run directory, never an arbitrary one), or when it
/// exists and could not be replaced at the end of the run (a mount point, a
/// read-only directory).
pub fn check_dest(dest: &Path, force: bool) -> Result<(), RecordError> {
    if dest.exists() && !dest.is_dir() {
        return Err(RecordError::NotADirectory {
            dir: dest.display().to_string(),
        });
    }
    if dest.is_dir() {
        check_replaceable(dest)?;
    }
    if is_empty_dir(dest)? {
        return Ok(());
    }
    if !force {
        return Err(RecordError::NotEmpty {
            dir: dest.display().to_string(),
        });
    }
    if !is_run_dir(dest) {
        return Err(RecordError::NotARun {
            dir: dest.display().to_string(),
        });
    }
    Ok(())
}

/// An exclusive, non-blocking advisory lock on `file` (released when the
/// file is closed, also when the process dies). `Ok(false)`: another
/// process holds it.
fn try_lock(file: &File) -> std::io::Result<bool> {
    use std::os::fd::AsRawFd;
    // SAFETY: flock on a file descriptor this `File` owns for the call's duration.
    let rc = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
    if rc == 0 {
        return Ok(true);
    }
    let e = std::io::Error::last_os_error();
    if e.raw_os_error() == Some(libc::EWOULDBLOCK) {
        Ok(false)
    } else {
        Err(e)
    }
}

/// An exclusive lock on a file beside a directory a long job owns (a
/// scratch directory it replaces): held for the job's life, released when
/// dropped or when the process dies. A second job is refused naming the
/// holder's pid.
#[derive(Debug)]
pub struct ExclusiveLock {
    _file: File,
}

impl ExclusiveLock {
    /// Take the lock `path` (created if missing) for `what`, or say who holds it.
    pub fn acquire(path: &Path, what: &str) -> Result<ExclusiveLock, RecordError> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            fs::create_dir_all(dir).map_err(|e| dest_err(dir, format!("cannot create ({e})")))?;
        }
        let mut file = fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(path)
            .map_err(|e| dest_err(path, format!("cannot open the lock ({e})")))?;
        match try_lock(&file) {
            Ok(true) => {}
            Ok(false) => {
                let who = holder_pid(path).map_or("another process".into(), |p| format!("pid {p}"));
                return Err(dest_err(path, format!("{what} is in use by {who}")));
            }
            Err(e) => return Err(dest_err(path, format!("cannot lock ({e})"))),
        }
        file.set_len(0)
            .and_then(|_| writeln!(file, "{what} (pid {})", std::process::id()))
            .map_err(|e| dest_err(path, format!("cannot write the lock ({e})")))?;
        Ok(ExclusiveLock { _file: file })
    }
}

/// The pid a marker names (`... (pid N) ...`), if any.
fn holder_pid(marker: &Path) -> Option<u32> {
    let mut text = String::new();
    File::open(marker).ok()?.read_to_string(&mut text).ok()?;
    let at = text.find("(pid ")? + 5;
    text[at..].split(')').next()?.trim().parse().ok()
}

/// A run directory being written: files go into `NAME.incomplete/` beside the
/// destination, which holds the `INCOMPLETE` marker (locked) until
/// [`Staging::commit`] renames it into place. Dropped without a commit (an
/// error), the staging directory is removed; a killed process leaves it,
/// marked and unlocked, and the next writer replaces it.
#[derive(Debug)]
pub struct Staging {
    tmp: PathBuf,
    dest: PathBuf,
    force: bool,
    committed: bool,
    /// The locked marker, held open for the writer's whole life.
    _lock: File,
}

impl Staging {
    /// Check `dest` (see [`check_dest`]), refuse it when another writer holds
    /// it, and create the staging directory.
    pub fn begin(dest: &Path, force: bool) -> Result<Staging, RecordError> {
        let Some(name) = dest.file_name() else {
            return Err(dest_err(
                dest,
                "the output must name a directory, e.g. runs/mine",
            ));
        };
        let parent = match dest.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        if parent.exists() && !parent.is_dir() {
            return Err(dest_err(
                &parent,
                "is not a directory, so the output cannot be created in it",
            ));
        }
        let tmp = parent.join(format!("{}.incomplete", name.to_string_lossy()));
        let marker = tmp.join(INCOMPLETE_MARKER);
        if tmp.exists() {
            match File::open(&marker) {
                Ok(f) => {
                    if !try_lock(&f).map_err(|e| RecordError::io(&marker, e))? {
                        let pid = holder_pid(&marker)
                            .map_or_else(|| "another process".to_string(), |p| format!("pid {p}"));
                        return Err(RecordError::Locked {
                            dir: dest.display().to_string(),
                            holder: pid,
                        });
                    }
                }
                Err(_) => {
                    return Err(dest_err(
                        &tmp,
                        "exists and is not a staging directory of isac (or another writer is creating it); remove it",
                    ))
                }
            }
        }
        check_dest(dest, force)?;
        fs::create_dir_all(&parent)
            .map_err(|e| dest_err(&parent, format!("cannot create ({e})")))?;
        can_modify(&parent).map_err(|e| dest_err(&parent, format!("is not writable ({e})")))?;
        if tmp.exists() {
            fs::remove_dir_all(&tmp).map_err(|e| {
                dest_err(
                    &tmp,
                    format!("cannot remove the stale staging directory ({e})"),
                )
            })?;
        }
        // create_dir (not _all): of two writers racing here, one fails.
        fs::create_dir(&tmp).map_err(|e| {
            if e.kind() == std::io::ErrorKind::AlreadyExists {
                RecordError::Locked {
                    dir: dest.display().to_string(),
                    holder: "another process".into(),
                }
            } else {
                dest_err(&tmp, format!("cannot create ({e})"))
            }
        })?;
        let mut lock = File::create(&marker).map_err(|e| RecordError::io(&marker, e))?;
        if !try_lock(&lock).map_err(|e| RecordError::io(&marker, e))? {
            return Err(RecordError::Locked {
                dir: dest.display().to_string(),
                holder: "another process".into(),
            });
        }
        write!(
            lock,
            "isac is writing this run (pid {}); it becomes {} when it finishes.\n\
             If no isac process is running, the run was interrupted: remove this directory.\n",
            std::process::id(),
            dest.display()
        )
        .and_then(|_| lock.flush())
        .map_err(|e| RecordError::io(&marker, e))?;
        Ok(Staging {
            tmp,
            dest: dest.to_path_buf(),
            force,
            committed: false,
            _lock: lock,
        })
    }

    /// Where to write the run's files now.
    pub fn path(&self) -> &Path {
        &self.tmp
    }

    /// The final directory.
    pub fn dest(&self) -> &Path {
        &self.dest
    }

    /// Move the finished directory into place and drop the marker (in that
    /// order, so no unmarked partial directory ever exists).
    pub fn commit(mut self) -> Result<PathBuf, RecordError> {
        check_dest(&self.dest, self.force)?;
        if self.dest.exists() {
            fs::remove_dir_all(&self.dest)
                .map_err(|e| dest_err(&self.dest, format!("cannot replace ({e})")))?;
        }
        fs::rename(&self.tmp, &self.dest).map_err(|e| {
            dest_err(
                &self.tmp,
                format!("cannot rename to {} ({e})", self.dest.display()),
            )
        })?;
        self.committed = true;
        let marker = self.dest.join(INCOMPLETE_MARKER);
        fs::remove_file(&marker)
            .map_err(|e| dest_err(&self.dest, format!("cannot remove the marker ({e})")))?;
        Ok(self.dest.clone())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.tmp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_become_one_safe_component() {
        assert_eq!(sanitize_component("../../escape"), "_._.._escape");
        assert_eq!(sanitize_component("A,B c"), "A_B_c");
        assert_eq!(sanitize_component(""), "run");
        let long = "x".repeat(300);
        let s = sanitize_component(&long);
        assert_eq!(s.len(), MAX_NAME_BYTES);
        assert_ne!(s, sanitize_component(&"x".repeat(301)));
        let d = default_run_dir("paper-3uav", 1, &[]);
        assert_eq!(d, Path::new("runs/paper-3uav-seed1"));
        let a = default_run_dir("paper-3uav", 1, &["tracker.gate=9".into()]);
        let b = default_run_dir("paper-3uav", 1, &["tracker.gate=10".into()]);
        assert_ne!(a, b);
        assert_eq!(a, Path::new("runs/paper-3uav-seed1-set-tracker.gate=9"));
        // Characters a path cannot hold are replaced, and the hash keeps
        // settings apart that differ only there.
        let c = default_run_dir("paper-3uav", 1, &["x.y=\"a b\"".into()]);
        let d = default_run_dir("paper-3uav", 1, &["x.y=\"a_b\"".into()]);
        assert_ne!(c, d);
        assert!(c
            .to_string_lossy()
            .starts_with("runs/paper-3uav-seed1-set-x.y=_a_b_-"));
    }

    #[test]
    fn an_exclusive_lock_refuses_a_second_holder_naming_the_first() {
        let root = tempfile::tempdir().unwrap();
        let p = root.path().join("work.lock");
        let held = ExclusiveLock::acquire(&p, "scratch").unwrap();
        let e = ExclusiveLock::acquire(&p, "scratch")
            .unwrap_err()
            .to_string();
        assert!(e.contains(&format!("pid {}", std::process::id())), "{e}");
        drop(held);
        ExclusiveLock::acquire(&p, "scratch").unwrap();
    }

    #[test]
    fn staging_commits_atomically_and_refuses_a_full_destination() {
        let root = tempfile::tempdir().unwrap();
        let dest = root.path().join("r");
        let st = Staging::begin(&dest, false).unwrap();
        assert!(st.path().join(INCOMPLETE_MARKER).exists());
        fs::write(st.path().join("manifest.json"), "{}").unwrap();
        assert!(!dest.exists());
        st.commit().unwrap();
        assert!(dest.join("manifest.json").exists());
        assert!(!dest.join(INCOMPLETE_MARKER).exists());
        assert!(!root.path().join("r.incomplete").exists());
        let e = Staging::begin(&dest, false).unwrap_err();
        assert!(matches!(e, RecordError::NotEmpty { .. }), "{e}");
        assert!(e.to_string().contains("ask to replace it"), "{e}");
        // Dropped without commit: nothing left, the old run untouched.
        drop(Staging::begin(&dest, true).unwrap());
        assert!(!root.path().join("r.incomplete").exists());
        assert!(dest.join("manifest.json").exists());
        // --force never replaces a directory that is not a run.
        let other = root.path().join("o");
        fs::create_dir(&other).unwrap();
        fs::write(other.join("thesis.tex"), "x").unwrap();
        let e = Staging::begin(&other, true).unwrap_err().to_string();
        assert!(e.contains("only run directories"), "{e}");
    }

    #[test]
    fn a_second_writer_is_refused_while_the_first_holds_the_directory() {
        let root = tempfile::tempdir().unwrap();
        let dest = root.path().join("r");
        let first = Staging::begin(&dest, false).unwrap();
        fs::write(first.path().join("manifest.json"), "first").unwrap();
        for force in [false, true] {
            let e = Staging::begin(&dest, force).unwrap_err();
            let msg = e.to_string();
            assert!(matches!(e, RecordError::Locked { .. }), "{msg}");
            assert!(
                msg.contains(&format!("pid {}", std::process::id())) && msg.contains("r"),
                "{msg}"
            );
        }
        // The first writer's files are untouched and it still commits.
        assert_eq!(
            fs::read_to_string(first.path().join("manifest.json")).unwrap(),
            "first"
        );
        first.commit().unwrap();
        assert_eq!(
            fs::read_to_string(dest.join("manifest.json")).unwrap(),
            "first"
        );
    }

    #[test]
    fn a_dead_writers_staging_directory_is_replaced() {
        let root = tempfile::tempdir().unwrap();
        let dest = root.path().join("r");
        // What a killed writer leaves: the directory and its marker, unlocked.
        let tmp = root.path().join("r.incomplete");
        fs::create_dir(&tmp).unwrap();
        fs::write(
            tmp.join(INCOMPLETE_MARKER),
            "isac is writing this run (pid 1)",
        )
        .unwrap();
        fs::write(tmp.join("truth.csv"), "stale").unwrap();
        let st = Staging::begin(&dest, false).unwrap();
        assert!(!st.path().join("truth.csv").exists());
        st.commit().unwrap();
    }

    #[test]
    fn unusable_outputs_are_refused_at_begin_naming_the_path() {
        let root = tempfile::tempdir().unwrap();
        // An --out that is an existing file.
        let file = root.path().join("notes.txt");
        fs::write(&file, "mine").unwrap();
        let e = Staging::begin(&file, true).unwrap_err().to_string();
        assert!(
            e.contains("notes.txt") && e.contains("not a directory"),
            "{e}"
        );
        assert_eq!(fs::read_to_string(&file).unwrap(), "mine");
        // An --out under a regular file.
        let e = Staging::begin(&file.join("run"), false)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("notes.txt") && e.contains("not a directory"),
            "{e}"
        );
        // An --out where nothing may be created, even by root.
        let e = Staging::begin(Path::new("/proc/isac-test/run"), false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("/proc/isac-test"), "{e}");
        // An --out that is a mount point (refused for its replace, even with --force).
        if Path::new("/proc").is_dir() {
            let e = Staging::begin(Path::new("/proc"), true)
                .unwrap_err()
                .to_string();
            assert!(e.contains("mount point"), "{e}");
        }
    }

    #[test]
    fn a_read_only_parent_is_refused_at_begin() {
        use std::os::unix::fs::PermissionsExt;
        let root = tempfile::tempdir().unwrap();
        let ro = root.path().join("ro");
        fs::create_dir(&ro).unwrap();
        fs::set_permissions(&ro, fs::Permissions::from_mode(0o555)).unwrap();
        if can_modify(&ro).is_ok() {
            // Root writes through permission bits; the /proc case above
            // covers a parent that refuses even root.
            eprintln!("skipping: running as root, chmod 555 does not stop writes");
            return;
        }
        let e = Staging::begin(&ro.join("run"), false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("ro") && e.contains("not writable"), "{e}");
        fs::set_permissions(&ro, fs::Permissions::from_mode(0o755)).unwrap();
    }
}
