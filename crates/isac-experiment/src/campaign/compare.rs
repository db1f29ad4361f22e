//! `isac campaign compare A B`: two finished campaigns of the same scene,
//! settings and seeds (typically made by two builds), or of two scenes on
//! the same UAVs (a scene and its several-UE version), compared seed by seed.
//!
//! Each seed is one pair: the same scene drawn with the same random streams,
//! so an exact sign-flip test over the per-seed differences is the paired
//! test a change that moves output bits needs (issue rules: "both builds'
//! full runs"). Only arm A of each campaign is read.

use super::{read_spec, seed_dirs, seed_metrics, CampaignSpec};
use anyhow::{bail, Result};
use isac_eval::CampaignSummary;
use isac_record::write_json;
use std::path::{Path, PathBuf};

/// What a comparison produced.
#[derive(Debug, Clone)]
pub struct CompareOutput {
    /// Campaign A's record (the baseline).
    pub spec: CampaignSpec,
    /// The seeds compared (those both campaigns finished), ascending.
    pub seeds: Vec<u64>,
    /// A's metrics, B's and the paired comparison.
    pub summary: CampaignSummary,
    /// Where `summary.json` and `campaign.json` were written, when asked.
    pub out: Option<PathBuf>,
}

/// Two campaigns' scenes fly the same UAVs on the same CPI grid (e.g. a
/// scene and its several-UE version): their seeds pair, as each seed draws
/// the same targets and, for pair 1, the same streams.
fn same_uavs(a: &CampaignSpec, b: &CampaignSpec) -> bool {
    let load = |s: &CampaignSpec| {
        isac_scenario::Scenario::from_toml_str(&s.scenario_source, &s.scenario_file, &s.overrides)
            .ok()
    };
    let (Some(x), Some(y)) = (load(a), load(b)) else {
        return false;
    };
    let targets = |s: &isac_scenario::Scenario| serde_json::to_value(&s.targets).ok();
    x.cpi_count == y.cpi_count
        && x.cpi_time_s(0) == y.cpi_time_s(0)
        && x.waveform.cpi_duration_s == y.waveform.cpi_duration_s
        && targets(&x).is_some()
        && targets(&x) == targets(&y)
}

/// Compare campaign `b` against the baseline `a` over their common seeds,
/// paired by seed; writes `summary.json` (and A's `campaign.json`) into
/// `out` when given. Refused when the two differ in settings, or in scene
/// unless both scenes fly the same UAVs on the same CPI grid.
pub fn compare(a: &Path, b: &Path, out: Option<&Path>) -> Result<CompareOutput> {
    let (sa, sb) = (read_spec(a)?, read_spec(b)?);
    let mut differs = Vec::new();
    if sa.scenario_source != sb.scenario_source && !same_uavs(&sa, &sb) {
        differs.push(format!(
            "scenario ({} against {})",
            sa.scenario_file, sb.scenario_file
        ));
    }
    if sa.overrides != sb.overrides {
        differs.push(format!(
            "--set ({:?} against {:?})",
            sa.overrides.texts(),
            sb.overrides.texts()
        ));
    }
    if !differs.is_empty() {
        bail!(
            "campaign compare: {} and {} are not the same campaign: {} differ{}; compare settings with `isac campaign --vs` instead",
            a.display(),
            b.display(),
            differs.join(" and "),
            if differs.len() == 1 { "s" } else { "" }
        );
    }
    let in_b: std::collections::BTreeSet<u64> = sb.seed_list().into_iter().collect();
    let mut seeds = Vec::new();
    let (mut ma, mut mb) = (Vec::new(), Vec::new());
    for seed in sa.seed_list().into_iter().filter(|s| in_b.contains(s)) {
        let file = isac_record::RunFile::Summary.name();
        let (pa, pb) = (
            seed_dirs(a, seed).0.join(file),
            seed_dirs(b, seed).0.join(file),
        );
        if !(pa.is_file() && pb.is_file()) {
            continue;
        }
        ma.push((seed, seed_metrics(&pa)?));
        mb.push((seed, seed_metrics(&pb)?));
        seeds.push(seed);
    }
    if seeds.is_empty() {
        bail!(
            "campaign compare: {} and {} have no finished seed in common",
            a.display(),
            b.display()
        );
    }
    let summary = isac_eval::campaign_of_metrics(&ma, Some(&mb), true, &Default::default())?;
    if let Some(dir) = out {
        isac_record::prepare_out_dir(dir)?;
        write_json(&dir.join(isac_record::RunFile::Campaign.name()), &sa)?;
        write_json(&dir.join(isac_record::RunFile::Summary.name()), &summary)?;
    }
    Ok(CompareOutput {
        spec: sa,
        seeds,
        summary,
        out: out.map(Path::to_path_buf),
    })
}
