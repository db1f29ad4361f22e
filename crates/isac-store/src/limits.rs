//! What a store runs under: the clock its TTL runs on, the TTLs it accepts
//! and a Redis connection's time limits. Apart from `spec` (which store a
//! run opens) so that the Redis store reads them without depending on the
//! module that opens it.

use serde::{Deserialize, Serialize};
use std::time::Duration;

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

#[cfg(test)]
mod tests {
    use super::*;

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
    }
}
