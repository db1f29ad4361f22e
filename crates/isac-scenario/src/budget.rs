//! The size check a run must pass before anything exists: the CPIs and the
//! output it is projected to write, against limits the user can raise.
//! (The run directory itself is isac-record's `RunDirWriter`.)

use crate::Scenario;

/// A run that does not fit its [`Budget`]: which limit it passed, with the
/// key that sets the size (the CLI adds the flag that raises the limit).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BudgetError {
    /// More CPIs than [`Budget::max_cpis`].
    #[error("{what}: more than the limit of {limit} CPIs; shorten scene.duration_s or raise the CPI limit")]
    Cpis {
        /// The projection: the key, its value and what it comes to.
        what: String,
        /// The limit, CPIs.
        limit: u64,
    },
    /// More output than [`Budget::max_output_bytes`].
    #[error("{what}: more than the limit of {limit}; shorten scene.duration_s or raise the output limit")]
    Output {
        /// The projection: the key, its value and what it comes to.
        what: String,
        /// The limit, as `N MB`.
        limit: String,
    },
}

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
/// the limit it passed.
pub fn check_budget(s: &Scenario, budget: &Budget) -> Result<Projection, BudgetError> {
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
        return Err(BudgetError::Cpis {
            what,
            limit: budget.max_cpis,
        });
    }
    if p.output_bytes > budget.max_output_bytes {
        return Err(BudgetError::Output {
            what,
            limit: mb(budget.max_output_bytes),
        });
    }
    Ok(p)
}
