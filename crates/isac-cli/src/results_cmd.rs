//! `isac results --out docs/`: regenerate every table and figure the README
//! and docs quote, from fresh runs, into `results.md` and `figures/`.
//!
//! Glue only: each table is one or two library calls (run, live run,
//! campaign, characterize, the PHY benchmark, plot) whose command line is
//! built from the same values as the call, so the stamp under a table is
//! the exact command that regenerates that table alone. The page itself is
//! rendered by [`crate::results_page`].

use crate::results_page::{self, Measured, SpeedRow};
use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use isac_eval::CampaignSummary;
use isac_experiment::campaign::{campaign, CampaignOptions};
use isac_experiment::characterize as ch;
use isac_pipeline::live::{run_live_observed, LiveOptions};
use isac_pipeline::observe::NoRunObserver;
use isac_pipeline::run::{run_observed, C2Link, RunOptions};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The marker that makes a scratch directory this command's to replace.
const WORK_MARKER: &str = ".isac-results";

/// `isac results` arguments.
#[derive(Debug, clap::Args)]
pub struct ResultsArgs {
    /// Directory to write results.md and figures/ into (the repository's docs/).
    #[arg(long, default_value = "docs")]
    pub out: PathBuf,
    /// Shortened configuration (CI): 2 seeds, two RCS levels on one seed,
    /// a short benchmark and a 6.4 s swarm-50.
    #[arg(long)]
    pub quick: bool,
    /// Directory holding the reference scenario files.
    #[arg(long, default_value = "scenarios")]
    pub scenarios: PathBuf,
    /// Scratch directory of the runs and campaigns (replaced on every call).
    #[arg(long, default_value = "runs/results")]
    pub work: PathBuf,
    /// Worker threads of the campaigns [default: available cores].
    #[arg(long)]
    pub jobs: Option<usize>,
}

/// What one call measures: the shortened or the full configuration.
#[derive(Debug, Clone)]
pub(crate) struct Plan {
    /// Seeds of every campaign.
    pub seeds: u64,
    /// Seeds of the swarm-50 campaign.
    pub swarm_seeds: u64,
    /// RCS levels of the characterization, dBsm.
    pub rcs_dbsm: Vec<f64>,
    /// Channel seeds of the characterization.
    pub char_seeds: Vec<u64>,
    /// Timed CPIs of the PHY benchmark.
    pub bench_iterations: usize,
    /// Wall time spent timing each kernel of `isac bench kernels`, ms.
    pub kernel_budget_ms: f64,
    /// Extra overrides of every swarm-50 run (the shortened scene).
    pub swarm_set: Vec<String>,
    /// The generator's own command line.
    pub command: String,
}

impl Plan {
    fn new(a: &ResultsArgs) -> Plan {
        let mut command = format!("isac results --out {}", a.out.display());
        if a.quick {
            command.push_str(" --quick");
        }
        if a.quick {
            Plan {
                seeds: 2,
                swarm_seeds: 1,
                rcs_dbsm: vec![20.0, -20.0],
                char_seeds: vec![1],
                bench_iterations: 10,
                kernel_budget_ms: 20.0,
                swarm_set: vec!["scene.duration_s=6.4".into()],
                command,
            }
        } else {
            Plan {
                seeds: 10,
                swarm_seeds: 10,
                rcs_dbsm: vec![20.0, 10.0, 0.0, -10.0, -20.0],
                char_seeds: (1..=10).collect(),
                bench_iterations: 200,
                kernel_budget_ms: 500.0,
                swarm_set: Vec::new(),
                command,
            }
        }
    }
}

/// One shell word, quoted when it needs to be.
fn word(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=,:+".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

/// `--set K=V` / `--vs K=V` words.
fn flags(name: &str, kvs: &[String]) -> String {
    kvs.iter()
        .map(|kv| format!(" {name} {}", word(kv)))
        .collect()
}

/// The step list and its progress bar (hidden when stderr is not a terminal).
struct Steps {
    bar: ProgressBar,
    started: Instant,
}

impl Steps {
    fn new(n: u64) -> Steps {
        let bar = ProgressBar::new(n);
        bar.set_style(
            ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} {wide_msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        Steps {
            bar,
            started: Instant::now(),
        }
    }

    /// Run one step, logging and showing it.
    fn step<T>(&self, what: &str, f: impl FnOnce() -> Result<T>) -> Result<T> {
        // A step that runs a staged chain installs the signal handlers; from
        // then on Ctrl-C / SIGTERM only raise a flag, so look at it here.
        if crate::signals::exit_code().is_some() {
            anyhow::bail!("results: stopped by a signal before `{what}`; docs left as they were");
        }
        self.bar.set_message(what.to_string());
        tracing::info!("results: {what}");
        let t = Instant::now();
        let v = f().with_context(|| format!("results: {what}"))?;
        tracing::info!(
            "results: {what}: done in {:.1} s ({:.1} s so far)",
            t.elapsed().as_secs_f64(),
            self.started.elapsed().as_secs_f64()
        );
        self.bar.inc(1);
        Ok(v)
    }
}

/// `isac characterize` of the reference scenes over `seeds` and `rcs_dbsm`
/// with `set`, written into `out`: its command line and result.
fn characterize(
    ctx: &Ctx,
    out: &Path,
    seeds: &[u64],
    rcs_dbsm: &[f64],
    set: Vec<String>,
) -> Result<(
    String,
    isac_eval::detector::characterization::Characterization,
)> {
    let join = |v: Vec<String>| v.join(",");
    let (absent, target) = (ctx.scenario("target-absent"), ctx.scenario("single-target"));
    let cmd = format!(
        "isac characterize --absent {} --target {} --seeds {} --rcs-dbsm={}{} --out {}",
        word(&absent),
        word(&target),
        join(seeds.iter().map(u64::to_string).collect()),
        join(rcs_dbsm.iter().map(|r| format!("{r}")).collect()),
        flags("--set", &set),
        word(&out.display().to_string())
    );
    let c = ch::characterize(&ch::CharacterizeOptions {
        absent_scenario: absent,
        target_scenario: target,
        overrides: isac_scenario::Overrides::parse(&set)?,
        rcs_levels_dbsm: rcs_dbsm.to_vec(),
        seeds: seeds.to_vec(),
        ..ch::CharacterizeOptions::default()
    })?;
    isac_eval::detector::characterization::write_characterization(
        &out.join(isac_record::RunFile::Characterization.name()),
        &c,
    )?;
    Ok((cmd, c))
}

/// Replace the scratch directory: only one this command made (marked) or an empty one.
fn fresh_work_dir(work: &Path) -> Result<()> {
    if work.exists() {
        let ours = work.join(WORK_MARKER).is_file();
        let empty = std::fs::read_dir(work)
            .with_context(|| format!("--work {}: cannot read", work.display()))?
            .next()
            .is_none();
        if !ours && !empty {
            bail!(
                "--work {}: exists and was not made by `isac results` (no {WORK_MARKER}); give another directory",
                work.display()
            );
        }
        std::fs::remove_dir_all(work)
            .with_context(|| format!("--work {}: cannot remove", work.display()))?;
    }
    std::fs::create_dir_all(work)
        .with_context(|| format!("--work {}: cannot create", work.display()))?;
    std::fs::write(
        work.join(WORK_MARKER),
        "scratch of `isac results`, replaced by its next call\n",
    )?;
    Ok(())
}

/// The short commit of the working directory, "unknown" without git;
/// marked when tracked files differ from it.
fn commit() -> String {
    let git = |args: &[&str]| {
        std::process::Command::new("git")
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    match git(&["rev-parse", "--short", "HEAD"]) {
        Some(c) if !c.is_empty() => match git(&["status", "--porcelain", "--untracked-files=no"]) {
            Some(s) if !s.is_empty() => format!("{c} (with uncommitted changes)"),
            _ => c,
        },
        _ => "unknown".into(),
    }
}

/// A campaign of `scenario` and its command line.
fn run_campaign(
    ctx: &Ctx,
    scenario: &str,
    seeds: u64,
    set: &[String],
    vs: &[String],
) -> Result<(String, CampaignSummary)> {
    let file = ctx.scenario(scenario);
    let cmd = format!(
        "isac campaign {} --seeds {seeds}{}{}",
        word(&file),
        flags("--set", set),
        flags("--vs", vs)
    );
    let tag = format!(
        "campaign-{scenario}{}{}",
        if set.is_empty() { "" } else { "-set" },
        if vs.is_empty() { "" } else { "-vs" }
    );
    let dir = ctx.work.join(format!("{tag}-{}", ctx.next_id()));
    let o = campaign(&CampaignOptions {
        scenario_file: file,
        scenario_text: None,
        seeds,
        seed_start: 1,
        out_dir: Some(dir),
        overrides: isac_scenario::Overrides::parse(set)?,
        vs: isac_scenario::Overrides::parse(vs)?,
        shard: None,
        jobs: ctx.jobs,
        progress: false,
    })?;
    let s = o
        .summary
        .ok_or_else(|| anyhow::anyhow!("{cmd}: the campaign wrote no summary"))?;
    Ok((cmd, s))
}

/// The one-UE scene `single` and its several-UE scene `several` (same
/// UAVs), each a campaign of arm A alone, compared seed by seed.
fn pairs_comparison(
    ctx: &Ctx,
    single: &str,
    several: &str,
    seeds: u64,
    set: &[String],
) -> Result<crate::results_pairs::PairsComparison> {
    let mut commands = Vec::new();
    let mut dirs = Vec::new();
    for scene in [single, several] {
        let file = ctx.scenario(scene);
        let dir = ctx.work.join(format!("pairs-{scene}-{}", ctx.next_id()));
        commands.push(format!(
            "isac campaign {} --seeds {seeds}{} --out {}",
            word(&file),
            flags("--set", set),
            word(&dir.display().to_string())
        ));
        campaign(&CampaignOptions {
            scenario_file: file,
            scenario_text: None,
            seeds,
            seed_start: 1,
            out_dir: Some(dir.clone()),
            overrides: isac_scenario::Overrides::parse(set)?,
            vs: isac_scenario::Overrides::default(),
            shard: None,
            jobs: ctx.jobs,
            progress: false,
        })?;
        dirs.push(dir);
    }
    commands.push(format!(
        "isac campaign compare {} {}",
        word(&dirs[0].display().to_string()),
        word(&dirs[1].display().to_string())
    ));
    let c = isac_experiment::campaign::compare(&dirs[0], &dirs[1], None)?;
    Ok(crate::results_pairs::PairsComparison {
        scene: several.to_string(),
        commands,
        summary: c.summary,
    })
}

/// What every step needs.
struct Ctx {
    scenarios: PathBuf,
    work: PathBuf,
    jobs: Option<usize>,
    ids: std::cell::Cell<u32>,
}

impl Ctx {
    /// The file of a reference scenario.
    fn scenario(&self, name: &str) -> String {
        self.scenarios
            .join(format!("{name}.toml"))
            .display()
            .to_string()
    }

    fn next_id(&self) -> u32 {
        let id = self.ids.get() + 1;
        self.ids.set(id);
        id
    }
}

/// One run of `scenario` seed 1 (in process, or on the real links) and its speed row.
fn speed_run(
    ctx: &Ctx,
    label: &str,
    scenario: &str,
    set: &[String],
    links_real: bool,
) -> Result<(SpeedRow, PathBuf)> {
    let file = ctx.scenario(scenario);
    let dir = ctx.work.join(format!(
        "{scenario}-{}",
        if links_real {
            "links-real"
        } else {
            "in-process"
        }
    ));
    let opts = RunOptions {
        overrides: isac_scenario::Overrides::parse(set)?,
        out_dir: Some(dir.clone()),
        c2: C2Link::Embedded,
        force: true,
        ..RunOptions::new(file.clone(), 1)
    };
    let command = format!(
        "isac run {}{}{} --out {}",
        word(&file),
        flags("--set", set),
        if links_real { " --links real" } else { "" },
        word(&dir.display().to_string())
    );
    let speed = if links_real {
        let lo = LiveOptions {
            stop: crate::signals::stop_flag(),
            ..LiveOptions::default()
        };
        let (_, report) = run_live_observed(&opts, &lo, &mut NoRunObserver)?;
        if report.interrupted {
            bail!("{command}: interrupted");
        }
        report.speed_report
    } else {
        run_observed(&opts, &mut NoRunObserver)?.timing
    };
    Ok((
        SpeedRow {
            label: label.to_string(),
            command,
            speed,
            floor_ms: 0.0,
        },
        dir,
    ))
}

/// Runs behind each speed row; the row quoted is the run of median ratio to
/// its floor, so one slow or one lucky run (another process on the core, a
/// cold page cache) does not move it.
pub const SPEED_RUNS: usize = 5;

/// CPIs of the FFT floor measured before each speed run (`isac bench phy`'s
/// floor, its median).
pub const FLOOR_ITERATIONS: usize = 50;

/// Among [`SPEED_RUNS`] runs of `run`, each after a fresh FFT floor of
/// `floor_scenario` (this machine's speed drifts within minutes, so a run is
/// divided by a floor measured beside it), the run of median wall time per
/// CPI over its floor.
fn median_run<T>(
    floor_scenario: &str,
    mut run: impl FnMut() -> Result<(SpeedRow, T)>,
) -> Result<(SpeedRow, T)> {
    let mut runs = Vec::with_capacity(SPEED_RUNS);
    for _ in 0..SPEED_RUNS {
        let floor = crate::bench_cmd::phy_bench(floor_scenario, FLOOR_ITERATIONS)?;
        let (mut row, extra) = run()?;
        row.floor_ms = floor.fft_floor_ms_median;
        runs.push((row, extra));
    }
    let key = |r: &SpeedRow| crate::results_page::whole_ms_per_cpi(&r.speed) / r.floor_ms;
    runs.sort_by(|a, b| key(&a.0).total_cmp(&key(&b.0)));
    Ok(runs.swap_remove(SPEED_RUNS / 2))
}

/// paper-3uav in process with the whole process (its runtime's threads
/// too) on one CPU: `isac run` in a child process pinned to the first CPU
/// this process may use, the way `taskset -c CPU isac run ...` pins it.
fn speed_run_one_core(ctx: &Ctx, label: &str, scenario: &str) -> Result<SpeedRow> {
    let file = ctx.scenario(scenario);
    let dir = ctx.work.join(format!("{scenario}-one-core"));
    let cpu = crate::pin::first_allowed_cpu()?;
    let command = format!(
        "taskset -c {cpu} isac run {} --out {}",
        word(&file),
        word(&dir.display().to_string())
    );
    let exe = std::env::current_exe().context("the path of this isac binary")?;
    let mut child = std::process::Command::new(exe);
    child
        .arg("run")
        .arg(&file)
        .arg("--out")
        .arg(&dir)
        .arg("--force")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped());
    crate::pin::pin_child_to(&mut child, cpu);
    let out = child
        .output()
        .with_context(|| format!("{command}: cannot start"))?;
    if !out.status.success() {
        bail!(
            "{command}: {}; its last words: {}",
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    let timing = dir.join(isac_record::RunFile::Timing.name());
    let text = std::fs::read_to_string(&timing)
        .with_context(|| format!("{command}: cannot read {}", timing.display()))?;
    let speed = serde_json::from_str(&text)
        .with_context(|| format!("{command}: {} is not a run's timing", timing.display()))?;
    Ok(SpeedRow {
        label: label.to_string(),
        command,
        speed,
        floor_ms: 0.0,
    })
}

/// `isac results`.
pub fn results(a: ResultsArgs) -> Result<()> {
    let plan = Plan::new(&a);
    if !a.scenarios.join("paper-3uav.toml").is_file() {
        bail!(
            "--scenarios {}: no paper-3uav.toml there (run from the repository root, or name the scenarios directory)",
            a.scenarios.display()
        );
    }
    // One `isac results` per scratch directory: a second would remove the
    // first's runs from under it.
    let _lock = isac_record::ExclusiveLock::acquire(
        &a.work.with_extension("lock"),
        &format!("--work {}", a.work.display()),
    )?;
    fresh_work_dir(&a.work)?;
    let figures = a.out.join("figures");
    std::fs::create_dir_all(&figures)
        .with_context(|| format!("--out {}: cannot create", figures.display()))?;
    let ctx = Ctx {
        scenarios: a.scenarios.clone(),
        work: a.work.clone(),
        jobs: a.jobs,
        ids: std::cell::Cell::new(0),
    };
    let steps = Steps::new(20);
    let commit = commit();

    let (bench_cmd, bench) = steps.step("PHY benchmark (the FFT floor)", || {
        let cmd = format!(
            "isac bench phy {} --iterations {}",
            word(&ctx.scenario("paper-3uav")),
            plan.bench_iterations
        );
        Ok((
            cmd,
            crate::bench_cmd::phy_bench(&ctx.scenario("paper-3uav"), plan.bench_iterations)?,
        ))
    })?;
    let kernels = steps.step("kernel benchmarks (beside the FFT floor)", || {
        let (paper, swarm) = (ctx.scenario("paper-3uav"), ctx.scenario("swarm-50"));
        let cmd = format!(
            "isac bench kernels --paper {} --swarm {} --iterations {} --budget-ms {}",
            word(&paper),
            word(&swarm),
            plan.bench_iterations,
            plan.kernel_budget_ms
        );
        Ok((
            cmd,
            crate::bench_cmd::kernel_bench(&paper, &swarm, &bench, plan.kernel_budget_ms)?,
        ))
    })?;
    let paper = ctx.scenario("paper-3uav");
    let (in_process, run_dir) = steps.step("paper-3uav, in process", || {
        median_run(&paper, || {
            speed_run(&ctx, "paper-3uav, in process", "paper-3uav", &[], false)
        })
    })?;
    let (one_core, ()) = steps.step("paper-3uav, in process, one core", || {
        median_run(&paper, || {
            speed_run_one_core(&ctx, "paper-3uav, in process, one core", "paper-3uav")
                .map(|r| (r, ()))
        })
    })?;
    let (links_real, _) = steps.step("paper-3uav, --links real", || {
        median_run(&paper, || {
            speed_run(&ctx, "paper-3uav, `--links real`", "paper-3uav", &[], true)
        })
    })?;
    let (swarm_speed, _) = steps.step("swarm-50, --links real", || {
        median_run(&paper, || {
            speed_run(
                &ctx,
                "swarm-50, `--links real`",
                "swarm-50",
                &plan.swarm_set,
                true,
            )
        })
    })?;
    let figure_cmd = format!(
        "{} && isac plot {} --out {}",
        in_process.command,
        word(&run_dir.display().to_string()),
        word(&figures.display().to_string())
    );
    let figs = steps.step("figures of the paper-3uav run", || {
        isac_plot::plot_dir(&run_dir, &figures, &crate::plot_cmd::plot_options())
    })?;

    let paper_set = vec!["tracker.preset=paper".to_string()];
    let default_vs = vec!["tracker.preset=default".to_string()];
    let oracle_vs = vec!["eval.oracle=own".to_string()];
    let presets_3uav = steps.step("campaign paper-3uav, paper vs default preset", || {
        run_campaign(&ctx, "paper-3uav", plan.seeds, &paper_set, &default_vs)
    })?;
    let ideal = steps.step("campaign paper-3uav-ideal, paper preset", || {
        run_campaign(&ctx, "paper-3uav-ideal", plan.seeds, &paper_set, &[])
    })?;
    let presets_diag = steps.step("campaign paper-3uav-diagonal, paper vs default", || {
        run_campaign(
            &ctx,
            "paper-3uav-diagonal",
            plan.seeds,
            &paper_set,
            &default_vs,
        )
    })?;
    let oracle_3uav = steps.step("campaign paper-3uav, oracle association", || {
        run_campaign(&ctx, "paper-3uav", plan.seeds, &[], &oracle_vs)
    })?;
    let oracle_diag = steps.step("campaign paper-3uav-diagonal, oracle association", || {
        run_campaign(&ctx, "paper-3uav-diagonal", plan.seeds, &[], &oracle_vs)
    })?;
    let swarm = steps.step("campaign swarm-50, oracle association", || {
        run_campaign(
            &ctx,
            "swarm-50",
            plan.swarm_seeds,
            &plan.swarm_set,
            &oracle_vs,
        )
    })?;
    let mut pairs = Vec::new();
    for (single, several, n, set) in [
        ("paper-3uav", "paper-3uav-multistatic", plan.seeds, &[][..]),
        (
            "mirror-2uav",
            "mirror-2uav-multistatic",
            plan.seeds,
            &[][..],
        ),
        (
            "swarm-50",
            "swarm-50-multistatic",
            plan.swarm_seeds,
            &plan.swarm_set[..],
        ),
    ] {
        pairs.push(
            steps.step(&format!("campaigns {single} and {several}"), || {
                pairs_comparison(&ctx, single, several, n, set)
            })?,
        );
    }
    let wall = steps.step("campaign paper-3uav, wall-clock replay", || {
        run_campaign(
            &ctx,
            "paper-3uav",
            plan.seeds,
            &["tracker.coast_bridging=false".to_string()],
            &[
                "eval.timeline=wall".to_string(),
                "eval.dilation=17".to_string(),
            ],
        )
    })?;
    let paper = "channel.profile=paper".to_string();
    let (char_cmd, characterization) = steps.step("detector characterization", || {
        characterize(
            &ctx,
            &a.work.join("characterize"),
            &plan.char_seeds,
            &plan.rcs_dbsm,
            vec![paper.clone()],
        )
    })?;
    let pfa_no_walk = steps.step("false alarms without the timing wander", || {
        let set = vec![
            paper.clone(),
            "channel.realism.timing_walk_step_s=0".to_string(),
        ];
        let out = a.work.join("characterize-no-walk");
        let (cmd, c) = characterize(&ctx, &out, &plan.char_seeds, &[20.0], set)?;
        Ok((cmd, c.pfa_realized))
    })?;

    let m = Measured {
        command: plan.command.clone(),
        commit,
        bench_cmd,
        bench,
        speed: vec![in_process, one_core, links_real, swarm_speed],
        kernels,
        presets_3uav,
        ideal,
        presets_diag,
        oracle_3uav,
        oracle_diag,
        swarm,
        wall,
        char_cmd,
        characterization,
        pfa_no_walk,
        pairs,
        figure_cmd,
        figures: figs
            .iter()
            .map(|f| {
                let rel = f.path.strip_prefix(&a.out).unwrap_or(&f.path);
                (f.name.clone(), rel.display().to_string())
            })
            .collect(),
    };
    let page = steps.step("write results.md", || {
        let page = results_page::render(&m);
        let path = a.out.join("results.md");
        let tmp = a.out.join(".results.md.tmp");
        std::fs::write(&tmp, &page).with_context(|| format!("{}: cannot write", tmp.display()))?;
        std::fs::rename(&tmp, &path)
            .with_context(|| format!("{}: cannot write", path.display()))?;
        Ok(path)
    })?;
    steps.bar.finish_and_clear();
    println!(
        "wrote {} and {} figure{} in {} ({:.0} s; scratch runs in {})",
        page.display(),
        m.figures.len(),
        if m.figures.len() == 1 { "" } else { "s" },
        figures.display(),
        steps.started.elapsed().as_secs_f64(),
        a.work.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn words_are_quoted_only_when_needed() {
        assert_eq!(
            word("scenarios/paper-3uav.toml"),
            "scenarios/paper-3uav.toml"
        );
        assert_eq!(word("tracker.preset=paper"), "tracker.preset=paper");
        assert_eq!(word("a b"), "'a b'");
        assert_eq!(word("it's"), r"'it'\''s'");
        assert_eq!(
            flags("--set", &["a=1".into(), "b=2".into()]),
            " --set a=1 --set b=2"
        );
    }

    #[test]
    fn a_foreign_work_directory_is_refused_and_ours_replaced() {
        let tmp = tempfile::tempdir().unwrap();
        let foreign = tmp.path().join("foreign");
        std::fs::create_dir_all(&foreign).unwrap();
        std::fs::write(foreign.join("keep.txt"), "x").unwrap();
        let e = fresh_work_dir(&foreign).unwrap_err().to_string();
        assert!(e.contains("was not made by `isac results`"), "{e}");
        assert!(foreign.join("keep.txt").is_file());

        let ours = tmp.path().join("ours");
        fresh_work_dir(&ours).unwrap();
        std::fs::write(ours.join("old-run"), "x").unwrap();
        fresh_work_dir(&ours).unwrap();
        assert!(!ours.join("old-run").exists());
        assert!(ours.join(WORK_MARKER).is_file());
    }
}
