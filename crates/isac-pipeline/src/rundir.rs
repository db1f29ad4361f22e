//! Run directories you can trust: names that are safe paths, a size check
//! before anything exists, and atomic creation (written into a sibling
//! `NAME.incomplete/` holding the `INCOMPLETE` marker, renamed into place
//! only when the run finished).

use anyhow::{bail, Context, Result};
use isac_record::INCOMPLETE_MARKER;
use isac_scenario::Scenario;
use std::fs;
use std::path::{Path, PathBuf};

/// Longest default directory name, bytes; longer names keep a prefix and a hash.
pub const MAX_NAME_BYTES: usize = 96;

/// Output bytes a run writes per CPI on top of the per-target share
/// (detections.jsonl header fields, metrics_per_cpi.csv, SAPIENT status): the
/// ~630 MB the issue measured for 1.56 M mostly target-free CPIs, rounded up.
pub const BYTES_PER_CPI: u64 = 500;
/// Output bytes per CPI and target (detections, truth, tracks.csv/jsonl,
/// SAPIENT reports): paper-3uav seed 1 writes 315 kB for 65 CPIs and 182
/// target-CPIs, which these two constants project as 396 kB.
pub const BYTES_PER_CPI_TARGET: u64 = 2_000;
/// Wall time per million range-Doppler cells (x antennas) of a CPI, s, on one
/// core of a release build: the projection's rate, not a promise.
pub const SECONDS_PER_MCELL: f64 = 0.003;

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
    shorten(&out, s)
}

/// `name` cut to [`MAX_NAME_BYTES`] with `-<hash of original>` at the end
/// when it is longer (`name` is ASCII).
fn shorten(name: &str, original: &str) -> String {
    if name.len() <= MAX_NAME_BYTES {
        return name.to_string();
    }
    let h = short_hash(&[original.to_string()]);
    format!("{}-{h}", &name[..MAX_NAME_BYTES - h.len() - 1])
}

/// `runs/<scenario>-seed<N>`, with `-set-<hash>` of the overrides when there
/// are any (so runs with other settings never share a directory).
pub fn default_run_dir(scenario_name: &str, seed: u64, overrides: &[String]) -> PathBuf {
    let mut n = format!("{scenario_name}-seed{seed}");
    if !overrides.is_empty() {
        n += &format!("-set-{}", short_hash(overrides));
    }
    Path::new("runs").join(sanitize_component(&n))
}

/// The limits a run must fit before it starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Budget {
    /// Most CPIs of one run.
    pub max_cpis: u64,
    /// Most projected output, bytes.
    pub max_output_bytes: u64,
}

impl Default for Budget {
    /// 100 000 CPIs (about 18 h of sensor time at the paper's 0.64 s CPI) and 2 GB.
    fn default() -> Self {
        Budget {
            max_cpis: 100_000,
            max_output_bytes: 2_000_000_000,
        }
    }
}

/// What a run of a scenario is projected to cost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// CPIs.
    pub cpis: u64,
    /// Range-Doppler cells per CPI and antenna.
    pub cells_per_cpi: u64,
    /// Projected bytes written.
    pub output_bytes: u64,
    /// Projected wall time, s (one core, release build).
    pub wall_s: f64,
}

/// Project the cost of running `s`.
pub fn project(s: &Scenario) -> Projection {
    let w = &s.waveform.params;
    let cells = (w.range_fft_size as u64).saturating_mul(w.doppler_fft_size as u64);
    let antennas = (s.gnb.rows as u64).saturating_mul(s.gnb.columns as u64);
    // Each target writes only while it flies.
    let cpi_s = s.waveform.cpi_duration_s;
    let target_cpis: u64 = s
        .targets
        .iter()
        .map(|t| {
            let live_s = (t.trajectory.end_time_s().min(s.scene.duration_s)
                - t.trajectory.start_time_s.max(0.0))
            .max(0.0);
            ((live_s / cpi_s).ceil() as u64).min(s.cpi_count)
        })
        .sum();
    let output_bytes = s
        .cpi_count
        .saturating_mul(BYTES_PER_CPI)
        .saturating_add(target_cpis.saturating_mul(BYTES_PER_CPI_TARGET));
    Projection {
        cpis: s.cpi_count,
        cells_per_cpi: cells,
        output_bytes,
        wall_s: s.cpi_count as f64 * cells as f64 * antennas as f64 * 1e-6 * SECONDS_PER_MCELL,
    }
}

/// Human size: `630 MB`.
fn mb(bytes: u64) -> String {
    format!("{:.0} MB", bytes as f64 / 1e6)
}

/// Human duration: `5.2 h`, `14 min`, `30 s`.
pub fn human_s(s: f64) -> String {
    if s >= 7200.0 {
        format!("{:.1} h", s / 3600.0)
    } else if s >= 120.0 {
        format!("{:.0} min", s / 60.0)
    } else {
        format!("{s:.0} s")
    }
}

/// Check `s` against `budget`; the error names the key that sets the size and
/// the flag that raises the limit.
pub fn check_budget(s: &Scenario, budget: &Budget) -> Result<Projection> {
    let p = project(s);
    let what = format!(
        "scene.duration_s = {} s is {} CPIs of {} range-Doppler cells (projected {} of output, ~{} of compute)",
        s.scene.duration_s,
        p.cpis,
        p.cells_per_cpi,
        mb(p.output_bytes),
        human_s(p.wall_s)
    );
    if p.cpis > budget.max_cpis {
        bail!(
            "{what}: more than the limit of {} CPIs; shorten scene.duration_s or raise --max-cpis",
            budget.max_cpis
        );
    }
    if p.output_bytes > budget.max_output_bytes {
        bail!(
            "{what}: more than the limit of {}; shorten scene.duration_s or raise --max-output-mb",
            mb(budget.max_output_bytes)
        );
    }
    Ok(p)
}

/// `true` when `dir` is missing or an empty directory.
fn is_empty_dir(dir: &Path) -> Result<bool> {
    match fs::read_dir(dir) {
        Ok(mut it) => Ok(it.next().is_none()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(true),
        Err(e) => Err(e).with_context(|| format!("{}: cannot read", dir.display())),
    }
}

/// `true` when `dir` looks like something isac wrote (so `--force` may replace it).
fn is_run_dir(dir: &Path) -> bool {
    [
        "manifest.json",
        "summary.json",
        INCOMPLETE_MARKER,
        "campaign.json",
    ]
    .iter()
    .any(|f| dir.join(f).exists())
}

/// Refuse `dest` when it exists and is not empty, unless `force` (and then
/// only when it is a run directory, never an arbitrary one).
pub fn check_dest(dest: &Path, force: bool) -> Result<()> {
    if dest.exists() && !dest.is_dir() {
        bail!("{}: exists and is not a directory", dest.display());
    }
    if is_empty_dir(dest)? {
        return Ok(());
    }
    if !force {
        bail!(
            "{}: exists and is not empty (an earlier run?); pass --force to replace it, or choose another --out",
            dest.display()
        );
    }
    if !is_run_dir(dest) {
        bail!(
            "{}: --force replaces only run directories (with manifest.json or summary.json); this one holds other files",
            dest.display()
        );
    }
    Ok(())
}

/// A run directory being written: files go into `NAME.incomplete/` beside the
/// destination, which holds the `INCOMPLETE` marker until [`Staging::commit`]
/// renames it into place. Dropped without a commit (an error), the staging
/// directory is removed; a killed process leaves it, marked.
#[derive(Debug)]
pub struct Staging {
    tmp: PathBuf,
    dest: PathBuf,
    force: bool,
    committed: bool,
}

impl Staging {
    /// Check `dest` (see [`check_dest`]) and create the staging directory.
    pub fn begin(dest: &Path, force: bool) -> Result<Staging> {
        let Some(name) = dest.file_name() else {
            bail!(
                "{}: the output must name a directory, e.g. runs/mine",
                dest.display()
            );
        };
        check_dest(dest, force)?;
        let parent = match dest.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        fs::create_dir_all(&parent)
            .with_context(|| format!("{}: cannot create", parent.display()))?;
        let tmp = parent.join(format!("{}.incomplete", name.to_string_lossy()));
        if tmp.exists() {
            if !tmp.join(INCOMPLETE_MARKER).exists() {
                bail!(
                    "{}: exists and is not a staging directory of isac; remove it",
                    tmp.display()
                );
            }
            fs::remove_dir_all(&tmp).with_context(|| {
                format!(
                    "{}: cannot remove the stale staging directory",
                    tmp.display()
                )
            })?;
        }
        fs::create_dir(&tmp).with_context(|| format!("{}: cannot create", tmp.display()))?;
        fs::write(
            tmp.join(INCOMPLETE_MARKER),
            format!(
                "isac is writing this run (pid {}); it becomes {} when it finishes.\n\
                 If no isac process is running, the run was interrupted: remove this directory.\n",
                std::process::id(),
                dest.display()
            ),
        )
        .with_context(|| format!("{}: cannot write the marker", tmp.display()))?;
        Ok(Staging {
            tmp,
            dest: dest.to_path_buf(),
            force,
            committed: false,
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
    pub fn commit(mut self) -> Result<PathBuf> {
        check_dest(&self.dest, self.force)?;
        if self.dest.exists() {
            fs::remove_dir_all(&self.dest)
                .with_context(|| format!("{}: cannot replace", self.dest.display()))?;
        }
        fs::rename(&self.tmp, &self.dest).with_context(|| {
            format!(
                "{}: cannot rename to {}",
                self.tmp.display(),
                self.dest.display()
            )
        })?;
        self.committed = true;
        fs::remove_file(self.dest.join(INCOMPLETE_MARKER))
            .with_context(|| format!("{}: cannot remove the marker", self.dest.display()))?;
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
        assert!(a
            .to_string_lossy()
            .starts_with("runs/paper-3uav-seed1-set-"));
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
        let e = Staging::begin(&dest, false).unwrap_err().to_string();
        assert!(e.contains("--force"), "{e}");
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
}
