//! Campaign aggregation: per-seed summaries -> mean, SD and per-seed values of
//! every metric under a dotted name, and, with a comparison arm, per metric the
//! difference with its test and bootstrap interval.
//!
//! The result depends only on the *set* of `(seed, Summary)` pairs: inputs are
//! keyed by seed (sorted) before any arithmetic, so merging shards in any order
//! reproduces the unsharded campaign bit for bit.

use crate::error::EvalError;
use crate::stats::{bootstrap_diff_interval, mean, sd, sign_flip, welch, StatsConfig};
use crate::summary::Summary;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::BTreeMap;

/// Leaves that are labels rather than metrics, left out of campaigns.
const NOT_METRICS: &[&str] = &["primary_identity"];

/// Flatten a summary's JSON to dotted names (`gospa.mean_m`,
/// `targets.UAV-A.availability`). Numbers are kept, booleans become 0 / 1;
/// nulls, strings and arrays are left out.
pub fn flatten(summary_json: &Value) -> BTreeMap<String, f64> {
    fn walk(prefix: &str, v: &Value, out: &mut BTreeMap<String, f64>) {
        match v {
            Value::Object(map) => {
                for (k, v) in map {
                    if NOT_METRICS.contains(&k.as_str()) {
                        continue;
                    }
                    let name = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    walk(&name, v, out);
                }
            }
            Value::Number(n) => {
                if let Some(x) = n.as_f64() {
                    out.insert(prefix.to_string(), x);
                }
            }
            Value::Bool(b) => {
                out.insert(prefix.to_string(), f64::from(u8::from(*b)));
            }
            _ => {}
        }
    }
    let mut out = BTreeMap::new();
    walk("", summary_json, &mut out);
    out
}

/// [`flatten`] of a typed summary.
pub fn flatten_summary(summary: &Summary) -> BTreeMap<String, f64> {
    // Serializing a plain struct of numbers and maps cannot fail.
    flatten(&serde_json::to_value(summary).unwrap_or(Value::Null))
}

/// One metric over the seeds of one arm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MetricStats {
    /// Mean over the seeds where the metric is defined.
    pub mean: f64,
    /// Sample SD (`null` below two seeds).
    pub sd: Option<f64>,
    /// Seeds where the metric is defined.
    pub n: usize,
    /// Value per seed.
    pub per_seed: BTreeMap<u64, f64>,
}

/// One metric compared between arm A (the base) and arm B (the `--vs` arm).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    /// Mean of arm A (over the paired seeds when paired).
    pub a_mean: f64,
    /// Mean of arm B (over the paired seeds when paired).
    pub b_mean: f64,
    /// `b - a`: mean paired difference, or difference of means when unpaired.
    pub diff_mean: f64,
    /// Two-sided p-value (`null` when the test is undefined).
    pub p_value: Option<f64>,
    /// Why `p_value` is `null`: too few seeds, or no spread to test against.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub p_undefined: Option<String>,
    /// `sign-flip exact`, `sign-flip monte-carlo` or `welch`.
    pub test: String,
    /// Lower end of the percentile bootstrap interval of `b - a`.
    pub ci_low: Option<f64>,
    /// Upper end of that interval.
    pub ci_high: Option<f64>,
    /// Seeds in arm A (paired: pairs).
    pub n_a: usize,
    /// Seeds in arm B (paired: pairs).
    pub n_b: usize,
    /// Welch's t (unpaired only).
    pub t: Option<f64>,
    /// Welch-Satterthwaite degrees of freedom (unpaired only).
    pub df: Option<f64>,
    /// Paired only: seeds on which B exceeds A.
    pub b_greater: Option<usize>,
}

/// A campaign's `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CampaignSummary {
    /// Seeds in arm A.
    pub runs: usize,
    /// Those seeds, sorted.
    pub seeds: Vec<u64>,
    /// Every metric of arm A.
    pub metrics: BTreeMap<String, MetricStats>,
    /// Every metric of arm B, with a comparison arm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub metrics_b: Option<BTreeMap<String, MetricStats>>,
    /// Per-metric comparison, with a comparison arm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub comparison: Option<BTreeMap<String, Comparison>>,
    /// Whether the comparison was paired by seed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub paired: Option<bool>,
    /// The statistical constants used.
    pub stats: StatsConfig,
}

/// Key an arm by seed; a seed given twice must carry the same summary.
/// One seed's metrics by dotted name: a summary [`flatten`]ed, with any
/// blocks of the run report the caller flattened beside it.
pub type SeedMetrics = BTreeMap<String, f64>;

fn by_seed<'a>(
    arm: &'a [(u64, SeedMetrics)],
    name: &str,
) -> Result<BTreeMap<u64, &'a SeedMetrics>, EvalError> {
    let mut out: BTreeMap<u64, &SeedMetrics> = BTreeMap::new();
    for (seed, s) in arm {
        if let Some(prev) = out.insert(*seed, s) {
            if prev != s {
                return Err(EvalError::Campaign(format!(
                    "arm {name}: seed {seed} appears twice with different summaries"
                )));
            }
        }
    }
    Ok(out)
}

fn arm_metrics(arm: &BTreeMap<u64, &SeedMetrics>) -> BTreeMap<String, MetricStats> {
    let mut per: BTreeMap<String, BTreeMap<u64, f64>> = BTreeMap::new();
    for (seed, s) in arm {
        for (k, v) in s.iter() {
            per.entry(k.clone()).or_default().insert(*seed, *v);
        }
    }
    per.into_iter()
        .map(|(k, per_seed)| {
            let v: Vec<f64> = per_seed.values().copied().collect();
            let stats = MetricStats {
                mean: mean(&v).unwrap_or(0.0),
                sd: sd(&v),
                n: v.len(),
                per_seed,
            };
            (k, stats)
        })
        .collect()
}

fn compare(
    a: &MetricStats,
    b: &MetricStats,
    paired: bool,
    cfg: &StatsConfig,
) -> Option<Comparison> {
    if paired {
        let pairs: Vec<(f64, f64)> = a
            .per_seed
            .iter()
            .filter_map(|(s, x)| b.per_seed.get(s).map(|y| (*x, *y)))
            .collect();
        if pairs.is_empty() {
            return None;
        }
        let xa: Vec<f64> = pairs.iter().map(|p| p.0).collect();
        let xb: Vec<f64> = pairs.iter().map(|p| p.1).collect();
        let d: Vec<f64> = pairs.iter().map(|(x, y)| y - x).collect();
        let sf = sign_flip(&d, cfg)?;
        let ci = bootstrap_diff_interval(&xa, &xb, true, cfg);
        // A sign-flip test needs two pairs and a difference that is not
        // zero on every seed (then every flip is the same statistic).
        let p_undefined = if d.len() < 2 {
            Some(format!("n = {} pair: a test needs at least 2", d.len()))
        } else if d.iter().all(|v| *v == 0.0) {
            Some("zero spread: arms equal on every seed".to_string())
        } else {
            None
        };
        Some(Comparison {
            a_mean: mean(&xa)?,
            b_mean: mean(&xb)?,
            diff_mean: mean(&d)?,
            p_value: p_undefined.is_none().then_some(sf.p_value),
            p_undefined,
            test: if sf.exact {
                "sign-flip exact"
            } else {
                "sign-flip monte-carlo"
            }
            .into(),
            ci_low: ci.map(|c| c.0),
            ci_high: ci.map(|c| c.1),
            n_a: pairs.len(),
            n_b: pairs.len(),
            t: None,
            df: None,
            b_greater: Some(d.iter().filter(|v| **v > 0.0).count()),
        })
    } else {
        let xa: Vec<f64> = a.per_seed.values().copied().collect();
        let xb: Vec<f64> = b.per_seed.values().copied().collect();
        let w = welch(&xa, &xb);
        let ci = bootstrap_diff_interval(&xa, &xb, false, cfg);
        let (ma, mb) = (mean(&xa)?, mean(&xb)?);
        // Welch's t needs two seeds per arm and a non-zero standard error.
        let zero_spread = |x: &[f64]| x.iter().all(|v| *v == x[0]);
        let p_undefined = if xa.len() < 2 || xb.len() < 2 {
            Some(format!(
                "n = {} and {}: Welch's t needs at least 2 per arm",
                xa.len(),
                xb.len()
            ))
        } else if zero_spread(&xa) && zero_spread(&xb) {
            Some("zero spread in both arms: no standard error".to_string())
        } else {
            None
        };
        let w = w.filter(|_| p_undefined.is_none());
        Some(Comparison {
            a_mean: ma,
            b_mean: mb,
            diff_mean: mb - ma,
            p_value: w.map(|w| w.p_value),
            p_undefined,
            test: "welch".into(),
            ci_low: ci.map(|c| c.0),
            ci_high: ci.map(|c| c.1),
            n_a: xa.len(),
            n_b: xb.len(),
            t: w.map(|w| w.t),
            df: w.map(|w| w.df),
            b_greater: None,
        })
    }
}

/// Aggregate a campaign with the default [`StatsConfig`].
pub fn campaign_summary(
    per_seed: &[(u64, Summary)],
    comparison: Option<&[(u64, Summary)]>,
    paired: bool,
) -> Result<CampaignSummary, EvalError> {
    campaign_summary_with(per_seed, comparison, paired, &StatsConfig::default())
}

/// Aggregate a campaign: arm A is `per_seed`, arm B the optional `comparison`.
/// Paired comparisons use the seeds present in both arms.
pub fn campaign_summary_with(
    per_seed: &[(u64, Summary)],
    comparison: Option<&[(u64, Summary)]>,
    paired: bool,
    cfg: &StatsConfig,
) -> Result<CampaignSummary, EvalError> {
    let flat = |arm: &[(u64, Summary)]| -> Vec<(u64, SeedMetrics)> {
        arm.iter().map(|(k, s)| (*k, flatten_summary(s))).collect()
    };
    let b = comparison.map(flat);
    campaign_of_metrics(&flat(per_seed), b.as_deref(), paired, cfg)
}

/// [`campaign_summary_with`] over metrics already flattened per seed (a
/// run report's blocks included).
pub fn campaign_of_metrics(
    per_seed: &[(u64, SeedMetrics)],
    comparison: Option<&[(u64, SeedMetrics)]>,
    paired: bool,
    cfg: &StatsConfig,
) -> Result<CampaignSummary, EvalError> {
    let a = by_seed(per_seed, "A")?;
    let metrics = arm_metrics(&a);
    let (metrics_b, cmp) = match comparison {
        None => (None, None),
        Some(b) => {
            let mb = arm_metrics(&by_seed(b, "B")?);
            let cmp: BTreeMap<String, Comparison> = metrics
                .iter()
                .filter_map(|(k, sa)| {
                    let sb = mb.get(k)?;
                    compare(sa, sb, paired, cfg).map(|c| (k.clone(), c))
                })
                .collect();
            (Some(mb), Some(cmp))
        }
    };
    Ok(CampaignSummary {
        runs: a.len(),
        seeds: a.keys().copied().collect(),
        metrics,
        paired: comparison.map(|_| paired),
        metrics_b,
        comparison: cmp,
        stats: cfg.clone(),
    })
}
