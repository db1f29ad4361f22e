//! The page `isac results` writes: every table from the measured values,
//! each stamped with the command that regenerates it alone. No number is
//! written that was not measured in the same call (or read from the
//! paper's values in `isac_eval::paper`); an undefined value prints `-`.

use isac_eval::detector::characterization::Characterization;
use isac_eval::paper::paper;
use isac_eval::report::paper_table;
use isac_eval::CampaignSummary;
use isac_record::Speed;
use std::fmt::Write as _;

/// One whole-chain run's speed and its command.
pub struct SpeedRow {
    /// What ran.
    pub label: String,
    /// Its command line.
    pub command: String,
    /// Its speed.
    pub speed: Speed,
    /// The FFT floor measured just before this run, ms (set by the median of runs).
    pub floor_ms: f64,
}

/// Everything one `isac results` call measured, with the commands.
pub struct Measured {
    /// The generator's command line.
    pub command: String,
    /// Short commit of the code that ran.
    pub commit: String,
    /// `isac bench phy` command line.
    pub bench_cmd: String,
    /// Its result (the FFT floor).
    pub bench: isac_phy::PhyBench,
    /// Whole-chain runs.
    pub speed: Vec<SpeedRow>,
    /// `isac bench kernels` command line and its result: every hot kernel
    /// the criterion benches time, against the FFT floor of `bench`.
    pub kernels: (String, crate::bench_cmd::KernelBench),
    /// paper-3uav: paper preset (arm A), default preset (arm B, paired).
    pub presets_3uav: (String, CampaignSummary),
    /// paper-3uav-ideal, paper preset.
    pub ideal: (String, CampaignSummary),
    /// paper-3uav-diagonal: paper preset against default.
    pub presets_diag: (String, CampaignSummary),
    /// paper-3uav: default against oracle association.
    pub oracle_3uav: (String, CampaignSummary),
    /// paper-3uav-diagonal: default against oracle association.
    pub oracle_diag: (String, CampaignSummary),
    /// swarm-50: default against oracle association.
    pub swarm: (String, CampaignSummary),
    /// paper-3uav without coast bridging: sensor timeline against the wall clock x 17.
    pub wall: (String, CampaignSummary),
    /// `isac characterize` command line.
    pub char_cmd: String,
    /// Its result.
    pub characterization: Characterization,
    /// The same target-absent measurement with the paper profile's timing
    /// wander of the static paths off: its command line and realized Pfa.
    pub pfa_no_walk: (String, f64),
    /// Several-UE scenes against their one-UE scenes.
    pub pairs: Vec<crate::results_pairs::PairsComparison>,
    /// The command that draws the figures.
    pub figure_cmd: String,
    /// (name, path relative to the page) of each figure.
    pub figures: Vec<(String, String)>,
}

/// A finite number with `dp` decimals, else `-`.
pub(crate) fn num(v: Option<f64>, dp: usize) -> String {
    match v {
        Some(x) if x.is_finite() => {
            let s = format!("{x:.dp$}");
            // `-0.0` reads as a sign that is not there.
            if s.trim_start_matches('-')
                .chars()
                .all(|c| c == '0' || c == '.')
            {
                s.trim_start_matches('-').to_string()
            } else {
                s
            }
        }
        _ => "-".into(),
    }
}

/// Which arm of a campaign.
#[derive(Clone, Copy)]
pub(crate) enum Arm {
    A,
    B,
}

/// Mean of `key` in one arm, scaled.
pub(crate) fn mean(c: &CampaignSummary, arm: Arm, key: &str, scale: f64) -> Option<f64> {
    let m = match arm {
        Arm::A => Some(&c.metrics),
        Arm::B => c.metrics_b.as_ref(),
    }?;
    m.get(key).map(|s| s.mean * scale)
}

/// `mean ± sd` of `key` in arm A, scaled.
fn mean_sd(c: &CampaignSummary, key: &str, scale: f64, dp: usize) -> String {
    match c.metrics.get(key) {
        None => "-".into(),
        Some(m) => match m.sd {
            Some(sd) if sd.is_finite() => format!(
                "{} ± {}",
                num(Some(m.mean * scale), dp),
                num(Some(sd * scale), dp)
            ),
            _ => num(Some(m.mean * scale), dp),
        },
    }
}

/// The cells ` A mean | B mean | p |` of `key` in a paired campaign, `dp`
/// decimals after scaling by `scale`: one scene's three columns of a
/// paired table.
pub(crate) fn paired_cells(c: &CampaignSummary, key: &str, scale: f64, dp: usize) -> String {
    format!(
        " {} | {} | {} |",
        num(mean(c, Arm::A, key, scale), dp),
        num(mean(c, Arm::B, key, scale), dp),
        p(c, key)
    )
}

/// The paired p of `key` (B against A).
pub(crate) fn p(c: &CampaignSummary, key: &str) -> String {
    c.comparison
        .as_ref()
        .and_then(|m| m.get(key))
        .and_then(|x| x.p_value)
        .map_or_else(|| "-".into(), |v| num(Some(v), 3))
}

/// The mean over targets of arm A's per-target `field` means.
pub(crate) fn target_mean(c: &CampaignSummary, arm: Arm, field: &str) -> Option<f64> {
    let m = match arm {
        Arm::A => Some(&c.metrics),
        Arm::B => c.metrics_b.as_ref(),
    }?;
    let v: Vec<f64> = m
        .iter()
        .filter(|(k, _)| k.starts_with("targets.") && k.ends_with(&format!(".{field}")))
        .map(|(_, s)| s.mean)
        .filter(|x| x.is_finite())
        .collect();
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// "N seed(s)".
fn seeds(n: usize) -> String {
    format!("{n} seed{}", if n == 1 { "" } else { "s" })
}

/// A campaign command without its `--vs` arm: the runs of its arm A alone.
fn without_vs(cmd: &str) -> String {
    cmd.split(" --vs ").next().unwrap_or(cmd).to_string()
}

/// The regenerate stamp under a table.
pub(crate) fn stamp(out: &mut String, cmds: &[&str]) {
    stamp_as(out, "this table", cmds);
}

/// A positive finite number to `digits` significant digits (at most 6
/// decimals), else `-`.
fn sig(v: f64, digits: usize) -> String {
    if !(v.is_finite() && v > 0.0) {
        return "-".into();
    }
    let dp = (digits as i32 - 1 - v.log10().floor() as i32).clamp(0, 6) as usize;
    format!("{v:.dp$}")
}

/// The regenerate stamp under `what`.
fn stamp_as(out: &mut String, what: &str, cmds: &[&str]) {
    let _ = write!(out, "\nRegenerate {what} alone:\n\n```\n");
    for c in cmds {
        out.push_str(c);
        out.push('\n');
    }
    out.push_str("```\n\n");
}

fn speed_section(out: &mut String, m: &Measured) {
    let ratio = |ms: f64, floor: f64| {
        if floor > 0.0 {
            format!("{}x", num(Some(ms / floor), 2))
        } else {
            "-".into()
        }
    };
    out.push_str("## Speed\n\n");
    out.push_str(&format!(
        "Real-time factor (sensor time over wall time, > 1 is faster than real time), the \
         whole run's wall time per CPI (set-up, the embedded SAPIENT fusion node and the \
         run directory included) and each stage's wall time per CPI, each as a multiple of \
         the FFT floor (the bare range and Doppler FFTs of one CPI, as `isac bench phy` \
         times them). This machine's speed drifts from one minute to the next, so each run \
         is divided by a floor measured just before it (median of {floor_iters}), and each \
         run row is the run of median ratio among {runs} runs of its command; the PHY \
         row uses its own call's floor. The one-core row pins the whole process, its \
         runtime threads too, to one CPU; the other rows may use every core.\n\n",
        floor_iters = crate::results_cmd::FLOOR_ITERATIONS,
        runs = crate::results_cmd::SPEED_RUNS
    ));
    out.push_str(
        "| run | real-time factor | whole run / FFT floor | channel / FFT floor | PHY / FFT floor | tracker / FFT floor | FFT floor, ms |\n\
         |---|---|---|---|---|---|---|\n",
    );
    let call_floor = m.bench.fft_floor_ms_median;
    let _ = writeln!(
        out,
        "| PHY chain alone, one CPI (median of {}) | {}x | {} | | {} | | {} |",
        m.bench.iterations,
        num(Some(m.bench.realtime_factor), 1),
        ratio(m.bench.cpi_ms_median, call_floor),
        ratio(m.bench.cpi_ms_median, call_floor),
        num(Some(call_floor), 3)
    );
    for r in &m.speed {
        let s = &r.speed.stage_ms_per_cpi;
        let floor = r.floor_ms;
        let _ = writeln!(
            out,
            "| {} | {}x | {} | {} | {} | {} | {} |",
            r.label,
            num(Some(r.speed.realtime_factor), 1),
            ratio(whole_ms_per_cpi(&r.speed), floor),
            ratio(s.channel, floor),
            ratio(s.phy, floor),
            ratio(s.tracker, floor),
            num(Some(floor), 3)
        );
    }
    let mut cmds = vec![m.bench_cmd.as_str()];
    cmds.extend(m.speed.iter().map(|r| r.command.as_str()));
    stamp(out, &cmds);
    kernel_table(out, &m.kernels.0, &m.kernels.1);
}

/// A run's wall time per CPI, ms (0 for a run of no CPI).
pub fn whole_ms_per_cpi(s: &Speed) -> f64 {
    if s.cpis > 0 {
        1e3 * s.wall_s / s.cpis as f64
    } else {
        0.0
    }
}

/// The per-kernel table: each criterion bench's case timed in this call,
/// beside the FFT floor of this call.
fn kernel_table(out: &mut String, cmd: &str, k: &crate::bench_cmd::KernelBench) {
    let _ = writeln!(
        out,
        "Each hot kernel's median wall time per call, timed in this call on the same \
         case object its criterion bench runs (`cargo bench -p CRATE -- KERNEL`; a \
         `tracker step/ASSOCIATION/TARGETS` row is one step, a whole 24-CPI synthetic \
         run's time over its steps), and as a multiple of the FFT floor of this call \
         ({} ms).\n",
        num(Some(k.fft_floor_ms), 3)
    );
    out.push_str(
        "| kernel | criterion bench | time per call, ms | / FFT floor |\n|---|---|---|---|\n",
    );
    for r in &k.kernels {
        let _ = writeln!(
            out,
            "| {} | `cargo bench -p {}` | {} | {}x |",
            r.kernel,
            r.bench_crate,
            sig(r.ms_median, 3),
            sig(r.over_fft_floor, 3)
        );
    }
    stamp(out, &[cmd]);
}

fn paper_section(out: &mut String, m: &Measured) {
    let (cmd_p, p3) = &m.presets_3uav;
    let (cmd_i, id) = &m.ideal;
    out.push_str("## The paper's tables beside ours\n\n");
    let _ = writeln!(
        out,
        "Mean ± sd over {}, the paper's tracker (`tracker.preset=paper`) on the \
         paper-fidelity channel (`paper-3uav`) and on the exact one (`paper-3uav-ideal`). \
         The paper's values are its 3-D arm ({} and its set-level and availability \
         text); every other table of the paper is in `isac report DIR` of a campaign \
         directory.\n",
        seeds(p3.runs),
        paper_table("tab:mt:basecmp")
    );
    out.push_str(
        "| metric | paper | ours, paper profile | ours, ideal profile |\n|---|---|---|---|\n",
    );
    let rows: &[(&str, &str, &str, f64, usize)] = &[
        ("coverage %", "MTcovPooled", "coverage", 100.0, 1),
        ("IDF1", "MTidfOne", "idf1", 1.0, 3),
        (
            "identifiers / target",
            "MTidentifiers",
            "identifiers_per_target",
            1.0,
            2,
        ),
        (
            "identity switches / run",
            "MTidsw",
            "identity_switches",
            1.0,
            1,
        ),
        ("horizontal RMSE m", "MTrmse", "horizontal_rmse_m", 1.0, 2),
        (
            "primary-identity RMSE m",
            "MTprimaryRmse",
            "primary_identity_rmse_m",
            1.0,
            2,
        ),
        ("GOSPA m", "MTgospa", "gospa.mean_m", 1.0, 2),
        (
            "GOSPA localisation m",
            "MTgospaLoc",
            "gospa.localisation_m",
            1.0,
            2,
        ),
        ("GOSPA missed m", "MTgospaMissed", "gospa.missed_m", 1.0, 2),
        ("GOSPA false m", "MTgospaFalse", "gospa.false_m", 1.0, 2),
        (
            "UAV-A availability %",
            "MTaPd",
            "targets.UAV-A.availability",
            100.0,
            1,
        ),
        (
            "UAV-B availability %",
            "MTbPd",
            "targets.UAV-B.availability",
            100.0,
            1,
        ),
        (
            "UAV-C availability %",
            "MTcPd",
            "targets.UAV-C.availability",
            100.0,
            1,
        ),
        (
            "UAV-C served %",
            "MTcservedGtGated",
            "targets.UAV-C.served_fraction",
            100.0,
            1,
        ),
        (
            "contested %, with elevation",
            "MTcontested",
            "contested_fraction",
            100.0,
            1,
        ),
        (
            "contested %, without elevation",
            "MTcontestedNoEl",
            "contested_fraction_no_elevation",
            100.0,
            1,
        ),
    ];
    for (label, macro_name, key, scale, dp) in rows {
        let _ = writeln!(
            out,
            "| {label} | {} | {} | {} |",
            paper(macro_name),
            mean_sd(p3, key, *scale, *dp),
            mean_sd(id, key, *scale, *dp)
        );
    }
    // The paper-profile column is arm A of the presets campaign: the same
    // runs as this command without its --vs.
    stamp(out, &[&without_vs(cmd_p), cmd_i]);
}

fn characterization_section(out: &mut String, m: &Measured) {
    let c = &m.characterization;
    out.push_str("## Detector characterization\n\n");
    let _ = writeln!(
        out,
        "Pd against RCS on the single-target scene and the realized false-alarm rate on \
         the target-absent scene, both on the paper profile, over channel seeds {} \
         (the procedure of the paper's appendix on detector characterization).\n",
        c.seeds
            .iter()
            .map(u64::to_string)
            .collect::<Vec<_>>()
            .join(", ")
    );
    out.push_str(
        "| RCS dBsm | Pd | median cell S/N dB | detected / observable CPIs |\n|---|---|---|---|\n",
    );
    let row =
        |out: &mut String, label: String, pt: &isac_eval::detector::characterization::PdPoint| {
            let _ = writeln!(
                out,
                "| {label} | {} | {} | {} / {} |",
                num(Some(pt.pd), 3),
                num(pt.snr_db_median, 1),
                pt.detected_cpis,
                pt.observable_cpis
            );
        };
    for pt in &c.pd_curve {
        row(out, num(Some(pt.rcs_dbsm), 1), pt);
    }
    row(
        out,
        format!(
            "{} (operating point)",
            num(Some(c.operating_point.rcs_dbsm), 1)
        ),
        &c.operating_point,
    );
    let _ = writeln!(
        out,
        "\nRealized Pfa {:.2e} at nominal {:.0e} ({} threshold crossings in {} cells over {} \
         target-absent CPIs); {} false detections per CPI after non-maximum suppression.",
        c.pfa_realized,
        c.pfa_nominal,
        c.false_crossers,
        c.cells_tested,
        c.absent_cpis,
        num(Some(c.false_detections_per_cpi), 2)
    );
    let _ = writeln!(
        out,
        "\nWith the profile's timing wander of the static paths off \
         (`--set channel.realism.timing_walk_step_s=0`) the realized Pfa is {:.2e}: the excess \
         over that is the wander's residual, the part of the direct and ground paths that \
         changes from occasion to occasion and so is not removed by the deflation.",
        m.pfa_no_walk.1
    );
    stamp(out, &[&m.char_cmd, &m.pfa_no_walk.0]);
}

fn presets_section(out: &mut String, m: &Measured) {
    let (cmd_a, a) = &m.presets_3uav;
    let (cmd_d, d) = &m.presets_diag;
    out.push_str("## Tracker presets: default vs paper\n\n");
    let _ = writeln!(
        out,
        "The paper's tracker (`tracker.preset=paper`, arm A) against the default preset \
         (arm B) on the same detections, {}; p is the exact paired sign-flip p the \
         campaign computes (`-`: no spread to test). Swaps are `track_quality.swaps`.\n",
        seeds(a.runs)
    );
    out.push_str(
        "| metric | paper-3uav: paper | default | p | diagonal: paper | default | p |\n\
         |---|---|---|---|---|---|---|\n",
    );
    let rows: &[(&str, &str, f64, usize)] = &[
        ("coverage %", "coverage", 100.0, 1),
        ("IDF1", "idf1", 1.0, 3),
        ("identifiers / target", "identifiers_per_target", 1.0, 2),
        ("track swaps / run", "track_quality.swaps", 1.0, 2),
        ("identity switches / run", "identity_switches", 1.0, 2),
        ("GOSPA m", "gospa.mean_m", 1.0, 2),
    ];
    for &(label, key, scale, dp) in rows {
        let (ca, cd) = (
            paired_cells(a, key, scale, dp),
            paired_cells(d, key, scale, dp),
        );
        let _ = writeln!(out, "| {label} |{ca}{cd}");
    }
    stamp(out, &[cmd_a, cmd_d]);
}

fn swarm_section(out: &mut String, m: &Measured) {
    let (cmd, s) = &m.swarm;
    out.push_str("## Swarm-50\n\n");
    let _ = writeln!(
        out,
        "The default chain on 50 UAVs (`scenarios/swarm-50.toml`), mean over {}. \
         Target availability is the mean over the targets of the share of their CPIs \
         with an own detection: what the detector leaves the tracker.\n",
        seeds(s.runs)
    );
    out.push_str("| metric | default |\n|---|---|\n");
    let rows: &[(&str, &str, f64, usize)] = &[
        ("coverage %", "coverage", 100.0, 1),
        ("IDF1", "idf1", 1.0, 3),
        ("identifiers / target", "identifiers_per_target", 1.0, 2),
        ("identity switches / run", "identity_switches", 1.0, 1),
        ("GOSPA m", "gospa.mean_m", 1.0, 2),
    ];
    for (label, key, scale, dp) in rows {
        let v = num(mean(s, Arm::A, key, *scale), *dp);
        let _ = writeln!(out, "| {label} | {v} |");
    }
    let avail = target_mean(s, Arm::A, "availability").map(|v| 100.0 * v);
    let _ = writeln!(out, "| target availability % | {} |", num(avail, 1));
    stamp(out, &[&without_vs(cmd)]);
}

fn oracle_section(out: &mut String, m: &Measured) {
    out.push_str("## Oracle association\n\n");
    out.push_str(
        "`eval.oracle=own` replays each run with one tracker per UAV fed only the detection \
         the truth assigns to it, so association cannot fail while birth, coasting and \
         deletion stay the default's: the gap between the columns is the association's \
         share of the shortfall. It is a reference, not a bound: a tracker alone on its \
         target cannot see the other targets' tracks, so a miss where its target's echo \
         merged into a stronger one's is not excused as the default's unresolved-target \
         model excuses it, and the oracle can fall below the default where targets merge \
         (docs/tracker.md, \"Oracle association\"). Paired on the same detections; p of \
         the coverage.\n\n",
    );
    out.push_str(
        "| scene | seeds | default: coverage % / IDF1 / identifiers | oracle: coverage % / IDF1 / identifiers | p (coverage) |\n\
         |---|---|---|---|---|\n",
    );
    let cell = |c: &CampaignSummary, arm: Arm| {
        format!(
            "{} / {} / {}",
            num(mean(c, arm, "coverage", 100.0), 1),
            num(mean(c, arm, "idf1", 1.0), 3),
            num(mean(c, arm, "identifiers_per_target", 1.0), 2)
        )
    };
    let scenes = [
        ("paper-3uav", &m.oracle_3uav),
        ("paper-3uav-diagonal", &m.oracle_diag),
        ("swarm-50", &m.swarm),
    ];
    for (name, (_, c)) in scenes {
        let _ = writeln!(
            out,
            "| {name} | {} | {} | {} | {} |",
            c.runs,
            cell(c, Arm::A),
            cell(c, Arm::B),
            p(c, "coverage")
        );
    }
    stamp(out, &scenes.map(|(_, (cmd, _))| cmd.as_str()));
}

fn wall_section(out: &mut String, m: &Measured) {
    let (cmd, c) = &m.wall;
    out.push_str("## Wall-clock replay\n\n");
    let _ = writeln!(
        out,
        "Each run of paper-3uav (coast bridging off, as in the paper's cadence \
         experiment) replayed on the wall clock at 17x sensor time, the paper's \
         dilation, with a 5 s track-store TTL and 1 s polls, against the same \
         detections scored on the sensor timeline; mean over {}, paired. The \
         sensor timeline scores every CPI, so it has no coverage ceiling (the paper \
         prints 100). The paper's values are its {}.\n",
        seeds(c.runs),
        paper_table("tab:cadence")
    );
    out.push_str(
        "| metric | paper, sensor | ours, sensor | paper, wall | ours, wall | p |\n\
         |---|---|---|---|---|---|\n",
    );
    let rows: &[(&str, &str, &str, &str, f64, usize)] = &[
        (
            "coverage ceiling %",
            "MTceilingSim",
            "MTceilingWall",
            "coverage_ceiling",
            100.0,
            1,
        ),
        ("coverage %", "MTcovSim", "MTcovWall", "coverage", 100.0, 1),
        ("IDF1", "MTidfSim", "MTidfWall", "idf1", 1.0, 3),
        (
            "identifiers / target",
            "MTidsPerTgtSim",
            "MTidsPerTgtWall",
            "identifiers_per_target",
            1.0,
            2,
        ),
        (
            "fragmentations / run",
            "MTfmSim",
            "MTfmWall",
            "fragmentations",
            1.0,
            1,
        ),
        (
            "GOSPA missed m",
            "MTgospaMissedSim",
            "MTgospaMissedWall",
            "gospa.missed_m",
            1.0,
            2,
        ),
    ];
    for (label, sim, wall, key, scale, dp) in rows {
        let _ = writeln!(
            out,
            "| {label} | {} | {} | {} | {} | {} |",
            paper(sim),
            num(mean(c, Arm::A, key, *scale), *dp),
            paper(wall),
            num(mean(c, Arm::B, key, *scale), *dp),
            p(c, key)
        );
    }
    stamp(out, &[cmd]);
}

fn figures_section(out: &mut String, m: &Measured) {
    out.push_str("## Figures\n\n");
    out.push_str("The figures of the README and docs: paper-3uav, seed 1, the default chain.\n\n");
    for (name, path) in &m.figures {
        if path.ends_with(".png") {
            let _ = writeln!(out, "![{name}]({path})\n");
        } else {
            let _ = writeln!(out, "- [{name}]({path})\n");
        }
    }
    stamp_as(out, "these figures", &[&m.figure_cmd]);
}

/// The whole page.
pub fn render(m: &Measured) -> String {
    let mut out = String::new();
    out.push_str("# Results\n\n");
    let _ = writeln!(
        out,
        "<!-- Generated by `{}`; edit the generator (crates/isac-cli/src/results_cmd.rs), not this page. -->\n",
        m.command
    );
    let _ = writeln!(
        out,
        "Every table and figure the README and docs quote, measured from fresh runs by \
         `{}`. Commit `{}`. FFT floor of this machine in this call: {} ms \
         (`isac bench phy`, `fft_floor_ms_median`); speed is stated only as ratios to it \
         and to real time, which are comparable across machines where absolute times are not. \
         Each table names the command that regenerates it alone; `-` marks a value \
         undefined on every seed. How to read these against the paper: \
         [notes/paper-comparison.md](notes/paper-comparison.md); Stone Soup's tracker on the \
         same detections (needs Python): [notes/stonesoup.md](notes/stonesoup.md).\n",
        m.command,
        m.commit,
        num(Some(m.bench.fft_floor_ms_median), 2)
    );
    speed_section(&mut out, m);
    paper_section(&mut out, m);
    characterization_section(&mut out, m);
    presets_section(&mut out, m);
    swarm_section(&mut out, m);
    crate::results_pairs::section(&mut out, &m.pairs);
    oracle_section(&mut out, m);
    wall_section(&mut out, m);
    figures_section(&mut out, m);
    while out.ends_with("\n\n") {
        out.pop();
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_kernel_table_has_a_row_per_kernel_with_positive_ratios() {
        use crate::bench_cmd::{KernelBench, KernelTime};
        let row = |kernel: &str, ms: f64| KernelTime {
            kernel: kernel.into(),
            bench_crate: "isac-dsp".into(),
            per: "call".into(),
            ms_median: ms,
            calls: 5,
            over_fft_floor: ms / 0.5,
        };
        let k = KernelBench {
            fft_floor_ms: 0.5,
            floor_scenario: "paper-3uav".into(),
            budget_ms: 1.0,
            kernels: vec![row("a", 1.0), row("tracker step/gnn/3", 0.0004)],
        };
        let mut out = String::new();
        kernel_table(&mut out, "isac bench kernels", &k);
        assert!(
            out.contains("| a | `cargo bench -p isac-dsp` | 1.00 | 2.00x |"),
            "{out}"
        );
        assert!(
            out.contains(
                "| tracker step/gnn/3 | `cargo bench -p isac-dsp` | 0.000400 | 0.000800x |"
            ),
            "{out}"
        );
        assert!(out.contains("Regenerate this table alone:\n\n```\nisac bench kernels\n"));
    }

    #[test]
    fn small_ratios_keep_their_significant_digits() {
        assert_eq!(sig(0.0012345, 3), "0.00123");
        assert_eq!(sig(12.345, 3), "12.3");
        assert_eq!(sig(1234.7, 3), "1235");
        assert_eq!(sig(0.0, 3), "-");
        assert_eq!(sig(f64::NAN, 3), "-");
    }

    #[test]
    fn numbers_never_print_nan_or_a_negative_zero() {
        assert_eq!(num(Some(f64::NAN), 2), "-");
        assert_eq!(num(Some(f64::INFINITY), 2), "-");
        assert_eq!(num(None, 1), "-");
        assert_eq!(num(Some(-0.0001), 2), "0.00");
        assert_eq!(num(Some(-1.5), 1), "-1.5");
        assert_eq!(num(Some(0.9550000000000001), 3), "0.955");
    }
}
