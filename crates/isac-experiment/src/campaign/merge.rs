//! `isac campaign merge`: the shard directories of one campaign combined
//! into the `summary.json` the unsharded campaign would have written.

use super::{aggregate, shard_of, CampaignSpec, ShardMarker};
use crate::error::CampaignError;
use anyhow::{bail, Context, Result};
use isac_eval::CampaignSummary;
use isac_record::write_json;
use std::fs;
use std::path::{Path, PathBuf};

/// What a merge produced.
#[derive(Debug, Clone)]
pub struct MergeOutput {
    /// Where `summary.json` was written.
    pub dir: PathBuf,
    /// The campaign.
    pub spec: CampaignSpec,
    /// The aggregate.
    pub summary: CampaignSummary,
    /// Number of shards merged.
    pub shards: u64,
}

/// Shard markers in `dir`.
fn markers(dir: &Path) -> Result<Vec<(PathBuf, ShardMarker)>> {
    let mut out = vec![];
    let entries = fs::read_dir(dir).with_context(|| format!("{}: cannot list", dir.display()))?;
    for e in entries {
        let p = e?.path();
        let name = p
            .file_name()
            .map(|n| n.to_string_lossy().to_string())
            .unwrap_or_default();
        if name.starts_with("shard-") && name.ends_with(".json") {
            let text =
                fs::read_to_string(&p).with_context(|| format!("{}: cannot read", p.display()))?;
            let m: ShardMarker = serde_json::from_str(&text)
                .map_err(|e| anyhow::anyhow!("{}: line {}: {e}", p.display(), e.line()))?;
            out.push((p, m));
        }
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(out)
}

/// Combine the shard directories of one campaign into the `summary.json` the
/// unsharded campaign would have written (to `out`, default the first directory).
pub fn merge(dirs: &[PathBuf], out: Option<&Path>) -> Result<MergeOutput> {
    let Some(first_dir) = dirs.first() else {
        bail!("campaign merge: give at least one shard directory");
    };
    let mut found: Vec<(PathBuf, PathBuf, ShardMarker)> = vec![];
    for d in dirs {
        let ms = markers(d)?;
        if ms.is_empty() {
            return Err(CampaignError::NoShardMarker { dir: d.clone() }.into());
        }
        found.extend(ms.into_iter().map(|(p, m)| (d.clone(), p, m)));
    }
    let (_, p0, m0) = &found[0];
    let spec = m0.spec.clone();
    let count = m0.shard.count;
    let mut owner: std::collections::BTreeMap<u64, PathBuf> = Default::default();
    for (d, p, m) in &found {
        let same = m.spec.same_settings(&spec)
            && m.spec.seed_start == spec.seed_start
            && m.spec.seeds == spec.seeds
            && m.shard.count == count;
        if !same {
            bail!(
                "{}: belongs to another campaign than {} (settings, seeds or shard count differ)",
                p.display(),
                p0.display()
            );
        }
        owner.entry(m.shard.index).or_insert_with(|| d.clone());
    }
    let missing: Vec<String> = (1..=count)
        .filter(|k| !owner.contains_key(k))
        .map(|k| format!("{k}/{count}"))
        .collect();
    if !missing.is_empty() {
        bail!("campaign merge: shards {} are missing", missing.join(", "));
    }
    let summary = aggregate(&spec, |seed| {
        owner[&shard_of(seed, spec.seed_start, count)].clone()
    })?;
    let dir = out.map_or_else(|| first_dir.clone(), Path::to_path_buf);
    // Refused now if it cannot take files, not after the work.
    isac_record::prepare_out_dir(&dir)?;
    write_json(&dir.join(isac_record::RunFile::Campaign.name()), &spec)?;
    write_json(&dir.join(isac_record::RunFile::Summary.name()), &summary)?;
    Ok(MergeOutput {
        dir,
        spec,
        summary,
        shards: count,
    })
}
