//! `isac plot DIR`: the figures of a run or campaign directory, and the
//! figures section `isac report` appends to report.md.

use anyhow::Result;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The arguments of `isac plot`.
#[derive(Debug, clap::Args)]
pub struct PlotArgs {
    /// A run directory (`isac run`) or a campaign directory (`isac campaign`).
    pub dir: PathBuf,
    /// Output directory [default: DIR/figures].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// CPI of the range-Doppler map [default: the CPI with most detections].
    #[arg(long)]
    pub cpi: Option<u64>,
    /// Bistatic pair (1-based UE index) of the range-Doppler map, in a run
    /// of several UEs [default: 1].
    #[arg(long)]
    pub pair: Option<usize>,
    /// Skip the transit GIF.
    #[arg(long)]
    pub no_gif: bool,
    /// Figure format: png or svg (the transit animation is always GIF).
    #[arg(long, default_value = "png", value_parser = ["png", "svg"])]
    pub format: String,
}

/// The default figures, with the range-Doppler map of a CPI rebuilt from
/// the run's manifest (its channel and PHY of that CPI alone).
pub fn plot_options() -> isac_plot::PlotOptions {
    isac_plot::PlotOptions {
        rd_map: Some(rd_map_of),
        ..isac_plot::PlotOptions::default()
    }
}

fn rd_map_of(run: &isac_plot::RunDir, k: u64, pair: usize) -> Result<isac_phy::RdMap> {
    Ok(isac_pipeline::engine::Sensing::map_of_pair_cpi(
        &isac_scenario::Scenario::of_manifest(&run.manifest)?,
        run.seed,
        k,
        pair,
    )?)
}

/// Draw and list the figures.
pub fn plot(a: PlotArgs) -> Result<()> {
    let out = a.out.clone().unwrap_or_else(|| a.dir.join("figures"));
    let figs = isac_plot::plot_dir(
        &a.dir,
        &out,
        &isac_plot::PlotOptions {
            format: a.format.parse().map_err(anyhow::Error::msg)?,
            rd_cpi: a.cpi,
            rd_pair: a.pair,
            no_gif: a.no_gif,
            ..plot_options()
        },
    )?;
    for f in &figs {
        println!(
            "wrote {} ({} x {} px): {}",
            f.path.display(),
            f.size.0,
            f.size.1,
            f.name
        );
    }
    Ok(())
}

/// Draw `dir`'s figures into `dir/figures` and append a section linking
/// them to the report at `report`. A figure that cannot be drawn is named
/// in the section instead (the report itself never fails for a figure).
pub fn append_figures(dir: &Path, report: &Path) -> Result<usize> {
    let out = dir.join("figures");
    let mut f = std::fs::OpenOptions::new().append(true).open(report)?;
    writeln!(f, "\n## Figures\n")?;
    match isac_plot::plot_dir(dir, &out, &plot_options()) {
        Ok(figs) => {
            for fig in &figs {
                let rel = fig.path.strip_prefix(dir).unwrap_or(&fig.path);
                writeln!(f, "![{}]({})\n", fig.name, rel.display())?;
            }
            Ok(figs.len())
        }
        Err(e) => {
            tracing::warn!("report: no figures: {e:#}");
            writeln!(f, "No figures: {e:#}.")?;
            Ok(0)
        }
    }
}
