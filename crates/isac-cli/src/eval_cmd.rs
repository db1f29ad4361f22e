//! `isac replay`, `isac campaign` (and `campaign merge`), `isac report`, `isac score`:
//! argument structs, one library call each, and the printed tables.

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use isac_eval::{flatten_summary, CampaignSummary, Summary};
use isac_eval::{EvalSettings, Timeline};
use isac_experiment::campaign::{campaign, compare, merge, write_report, CampaignOptions, Shard};
use isac_experiment::replay::{replay, ReplayOptions};
use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// `print!` that ignores a closed stdout (`isac ... | head`) instead of panicking.
macro_rules! out {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout(), $($t)*);
    }};
}

/// `println!` that ignores a closed stdout.
macro_rules! outln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

/// `isac replay` arguments.
#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// Run directory written by `isac run` (or by a replay).
    pub run_dir: PathBuf,
    /// Change a tracker or evaluation setting: `tracker.KEY=V` or `eval.KEY=V`
    /// (`eval.oracle=own|nearest`: one tracker per target, fed by the truth).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Clock of publication and scoring [default: sensor; wall when --dilation is given].
    #[arg(long, value_enum)]
    pub timeline: Option<crate::args::TimelineArg>,
    /// Wall timeline: sensor time x X instead of the recorded wall clock (paper: 17).
    #[arg(long, value_name = "X")]
    pub dilation: Option<f64>,
    /// Track-store TTL on the wall clock, s.
    #[arg(long, default_value_t = 5.0)]
    pub ttl_s: f64,
    /// Metric poll period on the wall clock, s.
    #[arg(long, default_value_t = 1.0)]
    pub poll_s: f64,
    /// Output directory [default: <RUN_DIR>-replay-<timeline>[-set-<the --set values>]].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace the output directory when it holds an earlier replay.
    #[arg(long)]
    pub force: bool,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// `isac campaign` arguments (or its `merge` form).
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct CampaignCmd {
    /// `merge DIR...`: combine shard directories.
    #[command(subcommand)]
    pub sub: Option<CampaignSub>,
    /// Run a campaign.
    #[command(flatten)]
    pub run: CampaignArgs,
}

/// Campaign subcommands.
#[derive(Debug, Subcommand)]
pub enum CampaignSub {
    /// Combine finished `--shard K/N` directories into the unsharded summary.json.
    Merge(MergeArgs),
    /// Compare two campaigns of one scene and settings (e.g. two builds), paired by seed.
    Compare(CompareArgs),
}

/// `isac campaign compare A B` arguments.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// The baseline campaign directory.
    pub a: PathBuf,
    /// The campaign compared against it (same scenario, --set and seeds).
    pub b: PathBuf,
    /// Also write summary.json (and A's campaign.json) here, for `isac report`.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the comparison as JSON.
    #[arg(long)]
    pub json: bool,
}

/// `isac campaign SCENARIO ...` arguments.
#[derive(Debug, Args)]
pub struct CampaignArgs {
    /// Scenario file (TOML).
    #[arg(required = true)]
    pub scenario: Option<String>,
    /// Number of seeds.
    #[arg(long, default_value_t = 10)]
    pub seeds: u64,
    /// First seed.
    #[arg(long, default_value_t = 1)]
    pub seed_start: u64,
    /// Output directory [default: campaigns/<scenario>[-set-..][-vs-..]].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Scenario override for both arms.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Arm B setting: tracker.* / eval.* keys replay arm A (paired); others are fresh runs.
    #[arg(long = "vs", value_name = "KEY=VALUE")]
    pub vs: Vec<String>,
    /// Run only slice K of N of the seeds (1-based), e.g. for Slurm array task K.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<Shard>,
    /// Worker threads [default: available cores].
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Print the campaign summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// `isac campaign merge` arguments.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Shard directories (one shared directory is fine).
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where to write summary.json [default: the first directory].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the campaign summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// `isac report` arguments.
#[derive(Debug, Args)]
pub struct ReportArgs {
    /// A run, replay or campaign directory (holding summary.json).
    pub dir: PathBuf,
    /// Also print the markdown.
    #[arg(long)]
    pub print: bool,
}

/// A printed result: `v` to `dp` decimals with `unit`, or `n/a` when it is
/// undefined (a table's note then says why); never `NaN`.
pub(crate) fn cell(v: f64, dp: usize, unit: &str) -> String {
    if v.is_finite() {
        format!("{v:.dp$}{unit}")
    } else {
        "n/a".into()
    }
}

fn fmt(v: Option<f64>, dp: usize) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x:.dp$}"),
        _ => "-".into(),
    }
}

/// Metric rows of the printed tables: (label, dotted key, scale, decimals).
fn rows(targets: &[String]) -> Vec<(String, String, f64, usize)> {
    let mut r: Vec<(String, String, f64, usize)> = [
        ("coverage %", "coverage", 100.0, 1),
        ("coverage ceiling %", "coverage_ceiling", 100.0, 1),
        ("IDF1", "idf1", 1.0, 3),
        ("identifiers/target", "identifiers_per_target", 1.0, 2),
        ("identity switches", "identity_switches", 1.0, 1),
        ("fragmentations", "fragmentations", 1.0, 1),
        ("mostly tracked", "mostly_tracked", 1.0, 1),
        ("mostly lost", "mostly_lost", 1.0, 1),
        ("GOSPA m", "gospa.mean_m", 1.0, 2),
        ("  localisation m", "gospa.localisation_m", 1.0, 2),
        ("  missed m", "gospa.missed_m", 1.0, 2),
        ("  false m", "gospa.false_m", 1.0, 2),
        ("horizontal RMSE m", "horizontal_rmse_m", 1.0, 2),
        ("primary-id RMSE m", "primary_identity_rmse_m", 1.0, 2),
        ("contested %", "contested_fraction", 100.0, 1),
    ]
    .iter()
    .map(|(l, k, s, d)| (l.to_string(), k.to_string(), *s, *d))
    .collect();
    for t in targets {
        for (f, l) in [
            ("availability", "avail %"),
            ("coverage", "coverage %"),
            ("served_fraction", "served %"),
        ] {
            r.push((format!("{t} {l}"), format!("targets.{t}.{f}"), 100.0, 1));
        }
    }
    r
}

fn target_names(s: &Summary) -> Vec<String> {
    s.targets.keys().cloned().collect()
}

fn print_run_table(cols: &[(&str, &BTreeMap<String, f64>)], targets: &[String]) {
    out!("{:<26}", "metric");
    for (h, _) in cols {
        out!(" {h:>12}");
    }
    outln!();
    for (label, key, scale, dp) in rows(targets) {
        if cols.iter().all(|(_, m)| !m.contains_key(&key)) {
            continue;
        }
        out!("{label:<26}");
        for (_, m) in cols {
            out!(" {:>12}", fmt(m.get(&key).map(|v| v * scale), dp));
        }
        outln!();
    }
}

/// `isac replay`.
pub fn replay_cmd(a: ReplayArgs) -> Result<()> {
    use crate::args::TimelineArg;
    let timeline = match (a.timeline, a.dilation) {
        (Some(TimelineArg::Sensor), Some(_)) => bail!("--dilation applies to --timeline wall"),
        (Some(TimelineArg::Sensor), None) | (None, None) => Timeline::Sensor,
        _ => Timeline::Wall,
    };
    let settings = EvalSettings {
        timeline,
        dilation: a.dilation,
        ttl_s: a.ttl_s,
        poll_s: a.poll_s,
        ..EvalSettings::default()
    };
    let o = replay(&ReplayOptions {
        run_dir: a.run_dir.clone(),
        overrides: isac_scenario::Overrides::parse(&a.set)?,
        settings,
        out_dir: a.out,
        force: a.force,
    })?;
    if a.json {
        let scored = isac_pipeline::report::RunReport::scored(
            o.result.summary.clone(),
            isac_pipeline::report::RunBlocks {
                tracker: o.result.tracker.clone(),
                ..Default::default()
            },
        );
        outln!("{}", serde_json::to_string_pretty(&scored)?);
        return Ok(());
    }
    let st = &o.info.settings;
    let clock = match (st.timeline, st.dilation) {
        (Timeline::Sensor, _) => "sensor timeline".to_string(),
        (Timeline::Wall, None) => "recorded wall clock".to_string(),
        (Timeline::Wall, Some(x)) => format!("wall clock = sensor time x {x}"),
    };
    outln!(
        "replayed {} -> {} on the {clock}: {} {}, CPI gap mean {} s (max {} s), TTL {} s, coverage ceiling {} %",
        a.run_dir.display(),
        o.dir.display(),
        o.result.polls,
        if st.timeline == Timeline::Wall { "polls" } else { "CPIs" },
        fmt(o.result.gap_mean_s, 2),
        fmt(o.result.gap_max_s, 2),
        st.ttl_s,
        fmt(o.result.coverage_ceiling.map(|c| 100.0 * c), 1)
    );
    if st.oracle != isac_eval::Oracle::Off {
        let c = o
            .result
            .tracker
            .as_ref()
            .and_then(|c| c.oracle())
            .cloned()
            .unwrap_or_default();
        outln!(
            "oracle association ({}): one tracker per target; target-CPIs {}, fed {}, detections shared {}, detections unused {}",
            st.oracle,
            c.target_cpis,
            c.fed,
            c.shared,
            c.unused
        );
    }
    let replayed = flatten_summary(&o.result.summary);
    let original = isac_experiment::campaign::read_summary(
        &a.run_dir.join(isac_record::RunFile::Summary.name()),
    )
    .ok()
    .map(|s| flatten_summary(&s));
    let targets = target_names(&o.result.summary);
    match &original {
        Some(orig) => print_run_table(&[("run", orig), ("replay", &replayed)], &targets),
        None => print_run_table(&[("replay", &replayed)], &targets),
    }
    outln!(
        "summary: {}",
        o.dir.join(isac_record::RunFile::Summary.name()).display()
    );
    Ok(())
}

fn print_campaign_table(c: &CampaignSummary, targets: &[String]) {
    let two = c.metrics_b.is_some();
    out!("{:<26} {:>16}", "metric", "A mean ± sd");
    if two {
        out!(
            " {:>16} {:>9} {:>7} {:>6}",
            "B mean ± sd",
            "B - A",
            "p",
            "B>A"
        );
    }
    outln!();
    let cell = |m: Option<&isac_eval::MetricStats>, scale: f64, dp: usize| match m {
        None => "-".to_string(),
        Some(m) => match m.sd {
            Some(sd) => format!("{:.dp$} ± {:.dp$}", m.mean * scale, sd * scale),
            None => format!("{:.dp$}", m.mean * scale),
        },
    };
    for (label, key, scale, dp) in rows(targets) {
        let a = c.metrics.get(&key);
        let b = c.metrics_b.as_ref().and_then(|m| m.get(&key));
        if a.is_none() && b.is_none() {
            continue;
        }
        out!("{label:<26} {:>16}", cell(a, scale, dp));
        if two {
            let cmp = c.comparison.as_ref().and_then(|m| m.get(&key));
            out!(
                " {:>16} {:>9} {:>7} {:>6}",
                cell(b, scale, dp),
                fmt(cmp.map(|x| x.diff_mean * scale), dp),
                fmt(cmp.and_then(|x| x.p_value), 3),
                cmp.and_then(|x| x.b_greater.map(|n| format!("{n}/{}", x.n_a)))
                    .unwrap_or_else(|| "-".into()),
            );
        }
        outln!();
    }
}

/// `isac campaign` / `isac campaign merge`.
pub fn campaign_cmd(c: CampaignCmd) -> Result<()> {
    match c.sub {
        Some(CampaignSub::Merge(m)) => return merge_cmd(m),
        Some(CampaignSub::Compare(m)) => return compare_cmd(m),
        None => {}
    }
    let a = c.run;
    let Some(scenario) = a.scenario else {
        bail!(
            "campaign: give a SCENARIO file (or `campaign merge DIR...` / `campaign compare A B`)"
        );
    };
    let o = campaign(&CampaignOptions {
        scenario_file: scenario,
        scenario_text: None,
        seeds: a.seeds,
        seed_start: a.seed_start,
        out_dir: a.out,
        overrides: isac_scenario::Overrides::parse(&a.set)?,
        vs: isac_scenario::Overrides::parse(&a.vs)?,
        shard: a.shard,
        jobs: a.jobs,
        progress: std::io::stderr().is_terminal(),
    })?;
    let arm = match o.spec.arm_b {
        None => String::new(),
        Some(k) => format!(
            "; arm B {} ({})",
            o.spec.vs.texts().join(" "),
            match k {
                isac_experiment::campaign::ArmB::Replay =>
                    "replay of arm A's detections, paired sign-flip",
                isac_experiment::campaign::ArmB::Fresh => "fresh runs, Welch",
            }
        ),
    };
    match &o.summary {
        None => {
            outln!(
                "shard {}: seeds {:?} in {}: ran {} runs + {} arm-B in {:.1} s{arm}; merge with `isac campaign merge`",
                a.shard.map_or("-".into(), |s| format!("{}/{}", s.index, s.count)),
                o.seeds,
                o.dir.display(),
                o.ran_a.len(),
                o.ran_b.len(),
                o.elapsed_s
            );
        }
        Some(s) if a.json => outln!("{}", serde_json::to_string_pretty(s)?),
        Some(s) => {
            outln!(
                "campaign {}: {} seeds ({} run now, {} arm-B now) in {:.1} s{arm}",
                o.dir.display(),
                s.runs,
                o.ran_a.len(),
                o.ran_b.len(),
                o.elapsed_s
            );
            print_campaign_table(s, &o.spec.targets);
            outln!(
                "summary: {}",
                o.dir.join(isac_record::RunFile::Summary.name()).display()
            );
        }
    }
    Ok(())
}

/// `isac campaign compare A B`.
pub fn compare_cmd(m: CompareArgs) -> Result<()> {
    let o = compare(&m.a, &m.b, m.out.as_deref())?;
    if m.json {
        outln!("{}", serde_json::to_string_pretty(&o.summary)?);
        return Ok(());
    }
    outln!(
        "campaign compare: A {} against B {}: {} seeds in common, paired by seed (sign-flip)",
        m.a.display(),
        m.b.display(),
        o.seeds.len()
    );
    print_campaign_table(&o.summary, &o.spec.targets);
    if let Some(d) = &o.out {
        outln!(
            "summary: {}",
            d.join(isac_record::RunFile::Summary.name()).display()
        );
    }
    Ok(())
}

/// `isac campaign merge` / `isac campaign-merge`.
pub fn merge_cmd(m: MergeArgs) -> Result<()> {
    let o = merge(&m.dirs, m.out.as_deref())?;
    if m.json {
        outln!("{}", serde_json::to_string_pretty(&o.summary)?);
        return Ok(());
    }
    outln!(
        "merged {} shards ({} seeds) into {}",
        o.shards,
        o.summary.runs,
        o.dir.display()
    );
    print_campaign_table(&o.summary, &o.spec.targets);
    outln!(
        "summary: {}",
        o.dir.join(isac_record::RunFile::Summary.name()).display()
    );
    Ok(())
}

/// `isac report`.
pub fn report_cmd(a: ReportArgs) -> Result<()> {
    let o = write_report(&a.dir)?;
    let figures = crate::plot_cmd::append_figures(&a.dir, &o.path)?;
    if a.print {
        out!("{}", o.markdown);
    }
    outln!(
        "wrote {} ({} report, {figures} figure{})",
        o.path.display(),
        o.kind,
        if figures == 1 { "" } else { "s" }
    );
    Ok(())
}

/// `isac score`: the files checked as replay checks a run directory (each
/// value in range, every record on the scenario's CPI grid, the detections
/// every CPI once and in order), then scored; a bad record is refused
/// naming its file, line and field, never dropped.
pub fn score_cmd(
    scenario: &str,
    truth: &Path,
    tracks: &Path,
    detections: Option<&Path>,
    set: &[String],
) -> Result<()> {
    let (s, _) = isac_scenario::catalog::load(scenario, &isac_scenario::Overrides::parse(set)?)?;
    let grid = s.cpi_grid();
    isac_record::check_file_complete(truth)?;
    let text = std::fs::read_to_string(truth)
        .with_context(|| format!("{}: cannot read", truth.display()))?;
    let name = truth.display().to_string();
    let truth_rows = isac_record::read_truth_csv(&text, &name)?;
    isac_record::check_truth_on_grid(&truth_rows, &name, &grid)?;
    let track_rows = isac_record::read_tracks_jsonl(tracks)?;
    isac_record::check_tracks_on_grid(&track_rows, &tracks.display().to_string(), &grid)?;
    let reports = match detections {
        Some(d) => {
            let mut r = isac_record::read_reports(d)?;
            isac_record::check_reports_on_grid(&r, &d.display().to_string(), &grid)?;
            // A scene of several UEs: scored on each CPI's pair 1 report,
            // as the run's recorder scored it.
            r.retain(|x| x.pair.is_none_or(|p| p <= 1));
            r
        }
        None => Vec::new(),
    };
    let sum = isac_pipeline::run::score_run(&s, &truth_rows, &track_rows, &reports)?;
    // The one-line summary (swaps, never-tracked targets) for a reader, on
    // stderr so that stdout stays JSON.
    eprintln!("{}", isac_eval::summary_line(&sum));
    outln!("{}", serde_json::to_string_pretty(&sum)?);
    Ok(())
}
