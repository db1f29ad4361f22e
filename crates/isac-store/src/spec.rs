//! Which store a run uses, and on which clock its TTL runs.

use crate::redis_store::RedisTrackStore;
use isac_runtime::{MemoryTrackStore, RuntimeError, TrackStore};
use serde::{Deserialize, Serialize};
use std::fmt;

/// Where the published tracks are kept.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum StoreSpec {
    /// The embedded in-memory store (the default).
    #[default]
    Memory,
    /// A Redis server, `redis://HOST:PORT[/DB]`.
    Redis(String),
}

impl StoreSpec {
    /// Parse `memory` (or `embedded`) or a `redis://` URL; the error names
    /// the option and what it accepts.
    pub fn parse(s: &str) -> Result<StoreSpec, String> {
        match s {
            "memory" | "embedded" => Ok(StoreSpec::Memory),
            url if url.starts_with("redis://") => {
                redis::Client::open(url).map_err(|e| format!("--store: `{url}`: {e}"))?;
                Ok(StoreSpec::Redis(url.to_string()))
            }
            other => Err(format!(
                "--store: `{other}` is neither `memory` nor a redis://HOST:PORT URL"
            )),
        }
    }
}

impl fmt::Display for StoreSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StoreSpec::Memory => f.write_str("memory"),
            StoreSpec::Redis(u) => f.write_str(u),
        }
    }
}

/// The clock a store's TTL runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StoreClock {
    /// Sensor time: a record lives `ttl_s` of sensor time (deterministic).
    #[default]
    Sensor,
    /// Wall time since the run started: a record lives `ttl_s` real seconds
    /// (Redis then expires the key itself).
    Wall,
}

impl StoreClock {
    /// Parse `sensor` or `wall`.
    pub fn parse(s: &str) -> Result<StoreClock, String> {
        match s {
            "sensor" => Ok(StoreClock::Sensor),
            "wall" => Ok(StoreClock::Wall),
            other => Err(format!(
                "--store-clock: `{other}` is neither `sensor` nor `wall`"
            )),
        }
    }
}

/// Open the store of `spec` with a `ttl_s` TTL on `clock`; a Redis store
/// keeps its keys under `prefix` (cleared first, see `docs/store.md`).
pub fn open_store(
    spec: &StoreSpec,
    ttl_s: f64,
    clock: StoreClock,
    prefix: &str,
) -> Result<Box<dyn TrackStore + Send>, RuntimeError> {
    if !(ttl_s.is_finite() && ttl_s > 0.0) {
        return Err(RuntimeError::stage(
            "track store",
            format!("ttl_s must be a positive number of seconds, got {ttl_s}"),
        ));
    }
    Ok(match spec {
        StoreSpec::Memory => Box::new(MemoryTrackStore::new(ttl_s)),
        StoreSpec::Redis(url) => Box::new(RedisTrackStore::connect(url, prefix, ttl_s, clock)?),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_parse_and_bad_ones_name_the_option() {
        assert_eq!(StoreSpec::parse("memory").unwrap(), StoreSpec::Memory);
        assert_eq!(
            StoreSpec::parse("redis://127.0.0.1:6380").unwrap(),
            StoreSpec::Redis("redis://127.0.0.1:6380".into())
        );
        let e = StoreSpec::parse("postgres://x").unwrap_err();
        assert!(e.contains("--store") && e.contains("postgres://x"), "{e}");
        assert_eq!(StoreClock::parse("wall").unwrap(), StoreClock::Wall);
        assert!(StoreClock::parse("gps")
            .unwrap_err()
            .contains("--store-clock"));
        assert!(open_store(&StoreSpec::Memory, 0.0, StoreClock::Sensor, "x").is_err());
    }
}
