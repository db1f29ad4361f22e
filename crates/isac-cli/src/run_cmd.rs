//! `isac run`: the main job, and its printed summary.

use anyhow::Result;
use isac_pipeline::observe::RunObserver;
use isac_pipeline::run::{run_observed as run_chain, C2Link, E2Link, RunOptions};
use std::io::IsTerminal;
use std::path::PathBuf;

fn pct(v: f64) -> String {
    format!("{:>7}", crate::eval_cmd::cell(v * 100.0, 1, " %"))
}

/// The arguments of `isac run` that shape the run.
pub struct RunArgs {
    pub scenario: String,
    pub seed: u64,
    pub out: Option<PathBuf>,
    pub set: Vec<String>,
    pub e2: crate::args::E2Arg,
    pub c2: C2Link,
    pub pd_curve: Option<PathBuf>,
    pub force: bool,
    pub budget: isac_scenario::budget::Budget,
    pub threads: usize,
}

/// `isac run` (the one-loop chain), with `observer` told about the run as it goes (the dashboard).
pub fn run_with(a: RunArgs, json: bool, observer: &mut dyn RunObserver) -> Result<()> {
    let e2: E2Link = a.e2.into();
    let c2 = a.c2;
    let pd_curve = a
        .pd_curve
        .as_deref()
        .map(|p| isac_eval::detector::characterization::pd_curve(Some(p)))
        .transpose()?;
    let o = run_chain(
        &RunOptions {
            scenario_file: a.scenario,
            scenario_text: None,
            overrides: isac_scenario::Overrides::parse(&a.set)?,
            seed: a.seed,
            out_dir: a.out,
            progress: std::io::stderr().is_terminal(),
            e2,
            c2,
            pd_curve,
            force: a.force,
            budget: a.budget,
            threads: a.threads,
        },
        observer,
    )?;
    if json {
        // The metrics and the parts' blocks (the speed is in the file only).
        let scored = isac_pipeline::report::RunReport::scored(o.summary.clone(), o.blocks.clone());
        println!("{}", serde_json::to_string_pretty(&scored)?);
        if let Some(why) = crate::summary_print::run_failures(&o) {
            anyhow::bail!("{why} (the run is written to {})", o.dir.display());
        }
        return Ok(());
    }
    if crate::quiet() {
        if let Some(why) = crate::summary_print::run_failures(&o) {
            anyhow::bail!("{why} (the run is written to {})", o.dir.display());
        }
        return Ok(());
    }
    println!("wrote {}: {}", o.dir.display(), o.timing.line());
    if o.dropped > 0 {
        println!(
            "detector capacity caps dropped {} cells (see `dropped` in detections.jsonl)",
            o.dropped
        );
    }
    println!();
    println!("detections (own detection under a one-to-one assignment, gate at the truth):");
    println!(
        "{:<10} {:>5} {:>8} {:>8} {:>10} {:>8} {:>9} {:>10} {:>8} {:>8}",
        "target",
        "live",
        "avail",
        "resolv",
        "avail|res",
        "SNR dB",
        "|dR| m",
        "|dv| m/s",
        "|daz|",
        "|del|"
    );
    for d in &o.detections {
        let n = crate::eval_cmd::cell;
        println!(
            "{:<10} {:>5} {:>8} {:>8} {:>10} {:>8} {:>9} {:>10} {:>8} {:>8}",
            d.name,
            d.live_cpis,
            pct(d.availability),
            pct(d.resolvable),
            pct(d.availability_when_resolvable),
            n(d.snr_db_median, 1, ""),
            n(d.range_error_median_m, 2, ""),
            n(d.range_rate_error_median_mps, 3, ""),
            n(d.azimuth_error_median_deg, 2, ""),
            n(d.elevation_error_median_deg, 2, "")
        );
    }
    for note in o.detections.iter().filter_map(|d| d.not_observable_note()) {
        println!("  {note}");
    }
    let live: u64 = o.detections.iter().map(|d| d.live_cpis).sum();
    if live > 0 {
        let share = |f: fn(&isac_eval::detector::TargetDetections) -> f64| {
            o.detections
                .iter()
                .map(|d| f(d) * d.live_cpis as f64)
                .sum::<f64>()
                / live as f64
        };
        println!(
            "all target-CPIs: available {}, resolvable {} (in the gate, outside the notch, not suppressed by the detector's NMS rule)",
            pct(share(|d| d.availability)),
            pct(share(|d| d.resolvable)),
        );
    }
    println!();
    print!("{}", crate::summary_print::metric_table(&o.summary));
    println!("{}", isac_eval::summary_line(&o.summary));
    print!("{}", crate::summary_print::link_lines(&o.blocks));
    println!(
        "summary: {}",
        o.dir.join(isac_record::RunFile::Summary.name()).display()
    );
    if let Some(why) = crate::summary_print::run_failures(&o) {
        anyhow::bail!("{why} (the run is written to {})", o.dir.display());
    }
    Ok(())
}
