//! Which store a run uses, and on which clock its TTL runs.

use crate::redis_store::RedisTrackStore;
use isac_runtime::{MemoryTrackStore, RuntimeError, TrackStore};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::time::Duration;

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
                "store clock `{other}` is neither `sensor` nor `wall`"
            )),
        }
    }
}

/// Longest TTL a store accepts, s. Redis takes a key's expiry in
/// milliseconds (`SET .. PX`) as a signed 64-bit count that it adds to the
/// current Unix time in ms; 1e12 s (about 31,700 years, 1e15 ms) keeps that
/// sum far from overflow and the conversion from seconds exact.
pub const MAX_TTL_S: f64 = 1e12;

/// `x` as typed on a command line: plain for everyday magnitudes,
/// scientific (`1e308`) for the extreme ones.
fn shown(x: f64) -> String {
    if x != 0.0 && x.is_finite() && !(1e-3..1e6).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        x.to_string()
    }
}

/// Check a TTL before anything is opened: finite, positive, at most
/// [`MAX_TTL_S`]; the error names the setting and the value.
pub fn check_ttl_s(ttl_s: f64) -> Result<(), String> {
    if ttl_s.is_finite() && ttl_s > 0.0 && ttl_s <= MAX_TTL_S {
        Ok(())
    } else {
        Err(format!(
            "store TTL `{}` s is not a TTL; give a positive number of seconds up to \
             {MAX_TTL_S:e} (Redis keeps expiries as 64-bit milliseconds)",
            shown(ttl_s)
        ))
    }
}

/// Time limits of a Redis store's connection: every command has a read and
/// a write timeout, and a command that fails on the connection is retried
/// on a new one with a doubling backoff, at most `attempts` times and not
/// beyond `budget` in all. A stalled or dead server therefore costs a run at
/// most about `budget` plus one connect and one timeout, never forever.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RedisLimits {
    /// TCP connect plus the connection's handshake.
    pub connect_timeout: Duration,
    /// Read and write timeout of every command.
    pub io_timeout: Duration,
    /// Attempts per command, the first included.
    pub attempts: u32,
    /// Wait before the first retry (doubled before each next one).
    pub backoff: Duration,
    /// No retry starts later than this after a command's first attempt.
    pub budget: Duration,
}

impl Default for RedisLimits {
    fn default() -> Self {
        RedisLimits {
            connect_timeout: Duration::from_secs(2),
            io_timeout: Duration::from_secs(2),
            attempts: 3,
            backoff: Duration::from_millis(100),
            budget: Duration::from_secs(5),
        }
    }
}

impl RedisLimits {
    /// Refuse limits that would disable a timeout or the retry bound.
    pub fn check(&self) -> Result<(), String> {
        if self.connect_timeout.is_zero() || self.io_timeout.is_zero() {
            return Err(format!(
                "redis limits: timeouts must be positive (connect {:?}, io {:?})",
                self.connect_timeout, self.io_timeout
            ));
        }
        if self.attempts == 0 || self.attempts > 10 {
            return Err(format!(
                "redis limits: attempts must be 1 to 10, got {}",
                self.attempts
            ));
        }
        if self.budget > Duration::from_secs(60) {
            return Err(format!(
                "redis limits: the retry budget must be at most 60 s, got {:?}",
                self.budget
            ));
        }
        Ok(())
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
    fn ttls_redis_cannot_keep_are_refused_naming_the_setting_and_value() {
        for bad in [0.0, -5.0, f64::NAN, f64::INFINITY, 1e308, 2e12] {
            let e = check_ttl_s(bad).unwrap_err();
            assert!(
                e.contains("store TTL") && e.contains(&format!("`{}`", shown(bad))),
                "{e}"
            );
        }
        for good in [1e-3, 5.0, MAX_TTL_S] {
            check_ttl_s(good).unwrap();
        }
        // The longest TTL still fits Redis's signed 64-bit milliseconds
        // after adding today's Unix time in ms (about 1.8e12).
        assert!(MAX_TTL_S * 1e3 + 1e13 < i64::MAX as f64);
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
        assert_eq!(shown(5.0), "5");
        assert_eq!(shown(-5.0), "-5");
    }

    #[test]
    fn limits_without_a_bound_are_refused() {
        RedisLimits::default().check().unwrap();
        let zero = RedisLimits {
            io_timeout: Duration::ZERO,
            ..RedisLimits::default()
        };
        assert!(zero.check().unwrap_err().contains("timeouts"));
        let many = RedisLimits {
            attempts: 0,
            ..RedisLimits::default()
        };
        assert!(many.check().unwrap_err().contains("attempts"));
        let spec = StoreSpec::Redis("redis://127.0.0.1:1".into());
        assert!(check_store_settings(&spec, 5.0, &zero).is_err());
        // The embedded store has no connection to limit.
        check_store_settings(&StoreSpec::Memory, 5.0, &zero).unwrap();
    }
}
