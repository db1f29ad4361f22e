//! Figures of isac-uav runs and campaigns, drawn with plotters into PNG or
//! SVG (and one GIF) with an embedded font, so no system font is needed.
//!
//! * [`plot_run`]: the track overlay, the SAPIENT feed, a range-Doppler map
//!   of one CPI (run directories keep no maps: the caller's
//!   [`PlotOptions::rd_map`] rebuilds it), the Pd(S/N) curve, the per-CPI
//!   metrics and the transit GIF.
//! * [`plot_campaign`]: the paired-difference plot of a campaign.
//! * [`plot_dir`]: either, by what the directory holds.
#![deny(missing_docs)]

pub mod campaign;
pub mod charts;
pub mod feed;
pub mod labels;
pub mod overlay;
pub mod rundir;
pub mod style;
pub mod text;

use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};

pub use rundir::RunDir;

/// One figure written.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Figure {
    /// What it shows (`track_overlay`, `sapient_feed`, ...).
    pub name: String,
    /// Where it is.
    pub path: PathBuf,
    /// Its size in px.
    pub size: (u32, u32),
}

/// The file format of the figures (the transit animation is always GIF).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Format {
    /// Raster, `.png`.
    #[default]
    Png,
    /// Vector, `.svg` (text stays text).
    Svg,
}

impl Format {
    /// `stem` with this format's extension.
    pub fn file(self, stem: &str) -> String {
        match self {
            Format::Png => format!("{stem}.png"),
            Format::Svg => format!("{stem}.svg"),
        }
    }
}

impl std::str::FromStr for Format {
    type Err = String;
    fn from_str(s: &str) -> Result<Format, String> {
        match s.to_ascii_lowercase().as_str() {
            "png" => Ok(Format::Png),
            "svg" => Ok(Format::Svg),
            other => Err(format!("format: {other:?} is neither png nor svg")),
        }
    }
}

/// Where the range-Doppler map of CPI `k` of pair `pair` (1-based) of a
/// run comes from (the run directory keeps none; the application rebuilds
/// it from the manifest).
pub type RdMapSource = fn(&RunDir, u64, usize) -> Result<isac_phy::RdMap>;

/// What to draw beyond the defaults.
#[derive(Debug, Clone, Default)]
pub struct PlotOptions {
    /// The range-Doppler map of one CPI [default: none, no map figure].
    pub rd_map: Option<RdMapSource>,
    /// PNG or SVG [default: PNG].
    pub format: Format,
    /// CPI of the range-Doppler map [default: the CPI with most detections].
    pub rd_cpi: Option<u64>,
    /// Bistatic pair (1-based UE index) of the range-Doppler map [default: 1].
    pub rd_pair: Option<usize>,
    /// Skip the GIF (the slowest figure).
    pub no_gif: bool,
}

/// The CPI with the most detections in pair `pair`'s reports (1-based;
/// the first of equals).
pub fn busiest_cpi(run: &RunDir, pair: usize) -> u64 {
    let mut best = (0usize, 0u64);
    for r in &run.reports {
        if usize::from(r.pair.unwrap_or(1)) == pair && r.detections.len() > best.0 {
            best = (r.detections.len(), r.cpi);
        }
    }
    best.1
}

/// Draw every figure of the run directory `run` into `out`.
pub fn plot_run(run: &RunDir, out: &Path, opts: &PlotOptions) -> Result<Vec<Figure>> {
    std::fs::create_dir_all(out).with_context(|| format!("{}: cannot create", out.display()))?;
    let mut figs = Vec::new();
    let mut add = |name: &str, file: &str, size: (u32, u32)| -> PathBuf {
        let path = out.join(file);
        figs.push(Figure {
            name: name.into(),
            path: path.clone(),
            size,
        });
        path
    };
    overlay::track_overlay(
        run,
        &add(
            "track_overlay",
            &opts.format.file("track_overlay"),
            overlay::OVERLAY_SIZE,
        ),
    )?;
    if run.feed.is_empty() {
        tracing::warn!(dir = %run.dir.display(), "no sapient.capture: no SAPIENT feed figure");
    } else {
        feed::sapient_feed(
            run,
            &add(
                "sapient_feed",
                &opts.format.file("sapient_feed"),
                feed::FEED_SIZE,
            ),
        )?;
    }
    let pairs = run.pair_count();
    let pair = opts.rd_pair.unwrap_or(1);
    if pair == 0 || pair > pairs {
        bail!("range-Doppler map: pair {pair} is not one of the run's {pairs} (1-based)");
    }
    let k = opts.rd_cpi.unwrap_or_else(|| busiest_cpi(run, pair));
    match opts.rd_map {
        Some(source) => {
            let map = source(run, k, pair)
                .with_context(|| format!("range-Doppler map of CPI {k}, pair {pair}"))?;
            let of_pair = if pairs > 1 {
                format!(", pair {pair} of {pairs}")
            } else {
                String::new()
            };
            charts::rd_map(
                &map,
                &format!(
                    "{}: range-Doppler map{of_pair}, CPI {k} (t = {:.2} s), CFAR detections circled",
                    run.scene.name,
                    run.scene.cpi_time_s(k)
                ),
                &add("rd_map", &opts.format.file("rd_map"), charts::RD_SIZE),
            )?;
        }
        None => tracing::warn!(
            dir = %run.dir.display(),
            "no range-Doppler map source: no range-Doppler map figure"
        ),
    }
    let (curve, source) = pd_curve_for(&run.dir)?;
    charts::pd_curve(
        &curve,
        &format!("detector Pd against cell S/N ({source})"),
        &add("pd_curve", &opts.format.file("pd_curve"), charts::PD_SIZE),
    )?;
    if run.metrics.is_empty() {
        tracing::warn!(dir = %run.dir.display(), "no metrics_per_cpi.csv: no metrics figure");
    } else {
        charts::metrics(
            &run.metrics,
            &format!("{}: per-CPI metrics", run.scene.name),
            &add(
                "metrics",
                &opts.format.file("metrics"),
                charts::METRICS_SIZE,
            ),
        )?;
    }
    if !opts.no_gif {
        overlay::transit_gif(run, &add("transit", "transit.gif", overlay::GIF_SIZE))?;
    }
    Ok(figs)
}

/// The Pd(S/N) curve for a run: its directory's `characterization.json`
/// if there is one, else the paper profile's shipped with isac.
pub fn pd_curve_for(dir: &Path) -> Result<(isac_types::PdCurve, String)> {
    let own = dir.join(isac_record::RunFile::Characterization.name());
    if own.is_file() {
        let c = isac_eval::detector::characterization::read_characterization(&own)?;
        return Ok((
            isac_eval::detector::characterization::pd_curve_of(&c),
            own.display().to_string(),
        ));
    }
    Ok((
        isac_eval::detector::characterization::default_pd_curve(),
        "the paper profile's characterization".into(),
    ))
}

/// Draw a campaign's figure into `out` (`campaign.png` or `.svg`).
pub fn plot_campaign(dir: &Path, out: &Path, format: Format) -> Result<Vec<Figure>> {
    std::fs::create_dir_all(out).with_context(|| format!("{}: cannot create", out.display()))?;
    let c = campaign::read_campaign(dir)?;
    let path = out.join(format.file("campaign"));
    let n = campaign::campaign_figure(&c, &path)?;
    Ok(vec![Figure {
        name: "campaign".into(),
        path,
        size: campaign::campaign_size(n),
    }])
}

/// A run directory (`manifest.json`) or a campaign (`campaign.json`).
pub fn plot_dir(dir: &Path, out: &Path, opts: &PlotOptions) -> Result<Vec<Figure>> {
    if dir.join(isac_record::RunFile::Campaign.name()).is_file() {
        plot_campaign(dir, out, opts.format)
    } else {
        let run = RunDir::load(dir)?;
        plot_run(&run, out, opts)
    }
}
