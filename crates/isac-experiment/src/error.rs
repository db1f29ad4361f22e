//! What a replay refuses, as kinds the caller can map to its own words
//! (the CLI names its flags).

/// A replay input or setting that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// An override key a replay cannot honour.
    #[error("override `{key}`: {message}")]
    Key {
        /// The key as given.
        key: String,
        /// Why.
        message: String,
    },
    /// A replay or evaluation setting with a bad value.
    #[error("setting `{field}`: {message}")]
    Setting {
        /// The setting (`dilation`, `ttl_s`, `eval.scoring_gate_m`, ...).
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A detection report without the wall-clock stamp a replay on the
    /// recorded wall timeline needs (a simulated wall clock, a dilation,
    /// needs none).
    #[error("{file}: line {line}: no `wall_s` recorded; replay on a simulated wall clock (a dilation) instead")]
    NoWallClock {
        /// The file.
        file: String,
        /// 1-based line.
        line: usize,
    },
    /// A malformed line of a run file.
    #[error("{file}: line {line}: {message}")]
    Input {
        /// The file.
        file: String,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
}

/// Campaign settings or directories that cannot be used. The messages name
/// the settings, not any command-line spelling of them.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    /// A shard is not `K/N` with 1 <= K <= N.
    #[error("shard `{given}`: {message}")]
    Shard {
        /// The shard as given.
        given: String,
        /// What is wrong.
        message: &'static str,
    },
    /// A campaign of no seeds.
    #[error("a campaign needs at least one seed")]
    NoSeeds,
    /// The seed range runs past the largest seed.
    #[error(
        "first seed {start} with {count} seeds: the last seed would pass {} (the largest seed)",
        u64::MAX
    )]
    SeedOverflow {
        /// The first seed.
        start: u64,
        /// Seeds asked for.
        count: u64,
    },
    /// An `eval.*` key among the overrides of arm A (they only rescore).
    #[error("override `{key}`: eval.* keys are replay settings; give them to the compared arm or a replay")]
    EvalKeyOnArmA {
        /// The override as given.
        key: String,
    },
    /// Arm B mixes `eval.*` keys (a rescoring replay) with keys that need fresh runs.
    #[error(
        "compared-arm override `{key}`: eval.* keys rescore a replay, but the arm's other keys \
         change the scene (fresh runs); compare them in separate campaigns"
    )]
    MixedArmB {
        /// The first `eval.*` key.
        key: String,
    },
    /// Arm B's settings give no valid scenario.
    #[error("compared arm")]
    ArmB(#[source] isac_scenario::ScenarioError),
    /// A shard that holds none of the campaign's seeds.
    #[error("shard {shard}: none of the {seeds} seeds falls in this slice; use fewer shards")]
    EmptyShard {
        /// `K/N`.
        shard: String,
        /// Seeds of the whole campaign.
        seeds: u64,
    },
    /// The output directory holds a campaign with other settings.
    #[error(
        "{}: this directory holds a campaign with other settings (scenario text, overrides or \
         compared-arm overrides differ); choose another output directory", path.display()
    )]
    OtherSettings {
        /// The campaign file found.
        path: std::path::PathBuf,
    },
    /// A directory to merge that holds no finished shard.
    #[error("{}: no shard-K-of-N.json marker (is it a finished shard directory?)", dir.display())]
    NoShardMarker {
        /// The directory.
        dir: std::path::PathBuf,
    },
}
