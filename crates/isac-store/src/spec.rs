//! Which store a run uses, and on which clock its TTL runs.

pub use crate::limits::{check_ttl_s, RedisLimits, StoreClock, MAX_TTL_S};
use crate::redis_store::RedisTrackStore;
use isac_runtime::{MemoryTrackStore, RuntimeError, TrackStore};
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
    /// the value and what is accepted.
    pub fn parse(s: &str) -> Result<StoreSpec, String> {
        match s {
            "memory" | "embedded" => Ok(StoreSpec::Memory),
            url if url.starts_with("redis://") => {
                // HOST:PORT spelled out (the client would quietly default a missing port).
                let authority = url["redis://".len()..].split('/').next().unwrap_or("");
                let host_port = authority.rsplit('@').next().unwrap_or("");
                let explicit = host_port
                    .rsplit_once(':')
                    .is_some_and(|(h, p)| !h.is_empty() && p.parse::<u16>().is_ok_and(|p| p > 0));
                if !explicit {
                    return Err(format!(
                        "store `{url}` has no HOST:PORT; give redis://HOST:PORT[/DB]"
                    ));
                }
                redis::Client::open(url).map_err(|e| format!("store `{url}`: {e}"))?;
                Ok(StoreSpec::Redis(url.to_string()))
            }
            other => Err(format!(
                "store `{other}` is neither `memory` nor a redis://HOST:PORT URL"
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

/// Check every store setting before a run starts (the TTL, and the limits
/// when the store is Redis), so that nothing is refused mid-run.
pub fn check_store_settings(
    spec: &StoreSpec,
    ttl_s: f64,
    limits: &RedisLimits,
) -> Result<(), String> {
    check_ttl_s(ttl_s)?;
    if let StoreSpec::Redis(_) = spec {
        limits.check()?;
    }
    Ok(())
}

/// Open the store of `spec` with a `ttl_s` TTL on `clock`; a Redis store
/// keeps its keys under `prefix` (cleared first, see `docs/store.md`) and
/// runs under `limits`.
pub fn open_store(
    spec: &StoreSpec,
    ttl_s: f64,
    clock: StoreClock,
    prefix: &str,
    limits: RedisLimits,
) -> Result<Box<dyn TrackStore + Send>, RuntimeError> {
    check_store_settings(spec, ttl_s, &limits)
        .map_err(|e| RuntimeError::stage(format!("track store {spec}"), e))?;
    Ok(match spec {
        StoreSpec::Memory => Box::new(MemoryTrackStore::new(ttl_s)),
        StoreSpec::Redis(url) => Box::new(RedisTrackStore::connect_with(
            url, prefix, ttl_s, clock, limits,
        )?),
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
        for bad in [
            "redis://127.0.0.1:",
            "redis://127.0.0.1",
            "redis://:6379",
            "redis://h:0",
        ] {
            let e = StoreSpec::parse(bad).unwrap_err();
            assert!(e.contains("HOST:PORT") && e.contains(bad), "{e}");
        }
        StoreSpec::parse("redis://user:pw@127.0.0.1:6380/2").unwrap();
        StoreSpec::parse("redis://[::1]:6380").unwrap();
        let e = StoreSpec::parse("postgres://x").unwrap_err();
        assert!(e.contains("store") && e.contains("postgres://x"), "{e}");
        assert!(!e.contains("--"), "a library names no flag: {e}");
        assert_eq!(StoreClock::parse("wall").unwrap(), StoreClock::Wall);
        assert!(StoreClock::parse("gps")
            .unwrap_err()
            .contains("store clock `gps`"));
        let lim = RedisLimits::default();
        assert!(open_store(&StoreSpec::Memory, 0.0, StoreClock::Sensor, "x", lim).is_err());
    }

    #[test]
    fn a_ttl_redis_cannot_keep_is_refused_before_opening() {
        let e = open_store(
            &StoreSpec::Memory,
            1e308,
            StoreClock::Sensor,
            "x",
            RedisLimits::default(),
        )
        .err()
        .unwrap()
        .to_string();
        assert!(e.contains("`1e308`"), "{e}");
    }

    #[test]
    fn only_a_redis_store_checks_its_limits() {
        let zero = RedisLimits {
            io_timeout: std::time::Duration::ZERO,
            ..RedisLimits::default()
        };
        let spec = StoreSpec::Redis("redis://127.0.0.1:1".into());
        assert!(check_store_settings(&spec, 5.0, &zero).is_err());
        // The embedded store has no connection to limit.
        check_store_settings(&StoreSpec::Memory, 5.0, &zero).unwrap();
    }
}
