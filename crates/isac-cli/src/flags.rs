//! Library errors in the CLI's words. The libraries return error kinds that
//! name settings (an override, a shard, the compared arm); where a flag of
//! this binary sets that value, the message here says the flag.

use isac_experiment::error::{CampaignError, ReplayError};
use isac_record::RecordError;
use isac_scenario::budget::BudgetError;
use isac_scenario::ScenarioError;
use std::error::Error;

/// One link of an error chain as the user should read it.
pub fn in_flag_terms(e: &(dyn Error + 'static)) -> String {
    if let Some(s) = e.downcast_ref::<ScenarioError>() {
        match s {
            ScenarioError::Override { arg, message } => return format!("--set `{arg}`: {message}"),
            ScenarioError::FromOverride { inner, arg } => {
                return format!("{} (from --set {arg})", in_flag_terms(inner.as_ref()))
            }
            _ => {}
        }
    }
    if let Some(r) = e.downcast_ref::<ReplayError>() {
        match r {
            ReplayError::Key { key, message } => return format!("--set `{key}`: {message}"),
            ReplayError::NoWallClock { file, line } => {
                return format!(
                    "{file}: line {line}: no `wall_s` recorded; use --dilation X for a simulated \
                     wall clock"
                )
            }
            _ => {}
        }
    }
    if let Some(r) = e.downcast_ref::<RecordError>() {
        match r {
            RecordError::NotADirectory { dir } => {
                return format!("{dir}: exists and is not a directory; --out must name a directory (new or a run's)")
            }
            RecordError::NotEmpty { dir } => {
                return format!("{dir}: exists and is not empty (an earlier run?); pass --force to replace it, or choose another --out")
            }
            RecordError::NotARun { dir } => {
                return format!("{dir}: --force replaces only run directories (with manifest.json or summary.json); this one holds other files")
            }
            RecordError::NoSpace { dir, free_mb, needed_mb } => {
                return format!("{dir}: has {free_mb} MB free and the run projects {needed_mb} MB of output; free space or choose another --out")
            }
            RecordError::MountPoint { dir } => {
                return format!("{dir}: is a mount point: a finished run is renamed onto its directory, which a mount point refuses; choose a directory inside it, e.g. --out DIR/run")
            }
            RecordError::Locked { dir, holder } => {
                return format!("{dir}: another isac process ({holder}) is writing this run directory; wait for it, or choose another --out")
            }
            _ => {}
        }
    }
    if let Some(b) = e.downcast_ref::<BudgetError>() {
        return match b {
            BudgetError::Cpis { what, limit } => format!(
                "{what}: more than the limit of {limit} CPIs; shorten scene.duration_s or raise \
                 --max-cpis"
            ),
            BudgetError::Output { what, limit } => format!(
                "{what}: more than the limit of {limit}; shorten scene.duration_s or raise \
                 --max-output-mb"
            ),
        };
    }
    if let Some(c) = e.downcast_ref::<CampaignError>() {
        return match c {
            CampaignError::Shard { given, message } => format!("--shard `{given}`: {message}"),
            CampaignError::NoSeeds => "--seeds must be at least 1".into(),
            CampaignError::SeedOverflow { start, count } => format!(
                "--seed-start {start} with --seeds {count}: the last seed would pass {} (the \
                 largest seed)",
                u64::MAX
            ),
            CampaignError::EvalKeyOnArmA { key } => format!(
                "--set `{key}`: eval.* keys are replay settings; use them with --vs or `isac replay`"
            ),
            CampaignError::MixedArmB { key } => format!(
                "--vs `{key}`: eval.* keys rescore a replay, but other --vs keys change the scene \
                 (fresh runs); compare them in separate campaigns"
            ),
            CampaignError::ArmB(_) => "--vs".into(),
            CampaignError::EmptyShard { shard, seeds } => format!(
                "--shard {shard}: none of the {seeds} seeds falls in this slice; use fewer shards"
            ),
            CampaignError::OtherSettings { path } => format!(
                "{}: this directory holds a campaign with other settings (scenario text, --set or \
                 --vs differ); choose another --out",
                path.display()
            ),
            CampaignError::NoShardMarker { dir } => format!(
                "{}: no shard-K-of-N.json marker (is it a finished --shard directory?)",
                dir.display()
            ),
        };
    }
    e.to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn override_kinds_are_said_with_their_flag() {
        let inner = ScenarioError::Field {
            file: "a.toml".into(),
            field: "targets[1].speed_mps".into(),
            message: "must be positive, got -3".into(),
        };
        let e = ScenarioError::FromOverride {
            inner: Box::new(inner),
            arg: "targets[1].speed_mps=-3".into(),
        };
        assert!(e
            .to_string()
            .ends_with("(from override targets[1].speed_mps=-3)"));
        assert_eq!(
            in_flag_terms(&e),
            "a.toml: field `targets[1].speed_mps`: must be positive, got -3 \
             (from --set targets[1].speed_mps=-3)"
        );
        let shard: CampaignError = "3/2"
            .parse::<isac_experiment::campaign::Shard>()
            .unwrap_err();
        assert_eq!(in_flag_terms(&shard), "--shard `3/2`: need 1 <= K <= N");
        assert!(!shard.to_string().contains("--"), "{shard}");
        let wall = ReplayError::NoWallClock {
            file: "detections.jsonl".into(),
            line: 4,
        };
        assert!(in_flag_terms(&wall).contains("--dilation X"));
        assert!(!wall.to_string().contains("--"), "{wall}");
    }
}
