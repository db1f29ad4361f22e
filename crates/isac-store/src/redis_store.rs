//! The Redis track store. Every published record is one key holding a JSON
//! value, with the track ids in a set so that a reader needs no `KEYS` scan
//! (layout in `docs/store.md`):
//!
//! * `{prefix}:track:{id}` -> [`StoredRecord`] as JSON, with a Redis expiry;
//! * `{prefix}:tracks` -> set of the ids written and not yet expired;
//! * `{prefix}:clock` -> the store clock's latest reading, seconds (JSON number);
//! * `{prefix}:meta` -> `{"ttl_s": .., "clock": "sensor"|"wall"}`.
//!
//! Liveness is decided exactly as in the embedded store: a record written at
//! `written_s` is alive while `now_s - written_s < ttl_s`, on the configured
//! clock. On the wall clock the key's Redis expiry is the TTL itself; on the
//! sensor clock it is a wall-clock backstop ([`RedisTrackStore::BACKSTOP_S`])
//! so that the keys of a finished run disappear.

use crate::limits::{check_ttl_s, RedisLimits, StoreClock};
use isac_runtime::{RuntimeError, StoreStats, TrackStore};
use isac_types::TrackRecord;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::time::Instant;

/// The JSON value of a track key.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StoredRecord {
    /// When it was written, seconds on the store clock.
    pub written_s: f64,
    /// Which clock `written_s` is on.
    pub clock: StoreClock,
    /// The published record.
    pub record: TrackRecord,
}

/// A [`TrackStore`] in a Redis server. Every command runs under the read and
/// write timeouts of its [`RedisLimits`]; a command that fails on the
/// connection (refused, dropped, timed out) is retried on a fresh connection
/// with a doubling backoff, within the limits' attempts and time budget. All
/// the commands this store sends are idempotent, so a retry never doubles a
/// write.
pub struct RedisTrackStore {
    client: redis::Client,
    /// `None` after a connection error: the next command reconnects.
    con: Option<redis::Connection>,
    url: String,
    prefix: String,
    ttl_s: f64,
    clock: StoreClock,
    limits: RedisLimits,
    /// What this store wrote and when: expiry on `put` follows the embedded
    /// store's rule exactly without a read per write.
    written: BTreeMap<u64, f64>,
    stats: StoreStats,
    /// Connections opened so far.
    opened: u64,
}

/// Whether `e` is the connection's fault (worth a new connection) rather
/// than the server refusing the command.
fn is_transient(e: &redis::RedisError) -> bool {
    e.is_io_error() || e.is_timeout() || e.is_connection_dropped() || e.is_connection_refusal()
}

impl RedisTrackStore {
    /// Redis expiry of a key on the sensor clock, s (the keys of a finished
    /// run vanish this long after their last write).
    pub const BACKSTOP_S: f64 = 300.0;

    /// Connect to `url` (`redis://HOST:PORT`) with the default
    /// [`RedisLimits`], clear what an earlier run left under `prefix` and
    /// write `{prefix}:meta`.
    pub fn connect(
        url: &str,
        prefix: &str,
        ttl_s: f64,
        clock: StoreClock,
    ) -> Result<RedisTrackStore, RuntimeError> {
        Self::connect_with(url, prefix, ttl_s, clock, RedisLimits::default())
    }

    /// [`RedisTrackStore::connect`] under `limits`; `ttl_s` and `limits` are
    /// checked first ([`check_ttl_s`], [`RedisLimits::check`]).
    pub fn connect_with(
        url: &str,
        prefix: &str,
        ttl_s: f64,
        clock: StoreClock,
        limits: RedisLimits,
    ) -> Result<RedisTrackStore, RuntimeError> {
        let setting = |e: String| RuntimeError::stage(format!("track store {url}"), e);
        check_ttl_s(ttl_s).map_err(setting)?;
        limits.check().map_err(setting)?;
        let client = redis::Client::open(url)
            .map_err(|e| RuntimeError::stage(format!("track store {url}"), e))?;
        let mut store = RedisTrackStore {
            client,
            con: None,
            url: url.to_string(),
            prefix: prefix.to_string(),
            ttl_s,
            clock,
            limits,
            written: BTreeMap::new(),
            stats: StoreStats::default(),
            opened: 0,
        };
        store.clear()?;
        let meta = serde_json::json!({ "ttl_s": ttl_s, "clock": clock });
        let mut set_meta = redis::cmd("SET");
        set_meta.arg(store.meta_key()).arg(meta.to_string());
        store.run("write the meta key", |c| set_meta.query::<()>(c))?;
        tracing::info!(url, prefix, ttl_s, ?clock, "redis track store");
        Ok(store)
    }

    /// The key of track `id`.
    pub fn track_key(&self, id: u64) -> String {
        format!("{}:track:{id}", self.prefix)
    }

    /// The key of the id set.
    pub fn index_key(&self) -> String {
        format!("{}:tracks", self.prefix)
    }

    /// The key of the clock reading.
    pub fn clock_key(&self) -> String {
        format!("{}:clock", self.prefix)
    }

    /// The key of the store's settings.
    pub fn meta_key(&self) -> String {
        format!("{}:meta", self.prefix)
    }

    /// New connections made after a connection error (retries that reconnected).
    pub fn reconnects(&self) -> u64 {
        self.opened.saturating_sub(1)
    }

    /// A connection under the limits' timeouts.
    fn open(&self) -> redis::RedisResult<redis::Connection> {
        let con = self
            .client
            .get_connection_with_timeout(self.limits.connect_timeout)?;
        con.set_read_timeout(Some(self.limits.io_timeout))?;
        con.set_write_timeout(Some(self.limits.io_timeout))?;
        Ok(con)
    }

    /// Run `f` on the connection, reconnecting and retrying after a
    /// connection error within the limits; the error names the server,
    /// what was being done and the attempts made.
    fn run<T>(
        &mut self,
        what: &str,
        mut f: impl FnMut(&mut redis::Connection) -> redis::RedisResult<T>,
    ) -> Result<T, RuntimeError> {
        let t0 = Instant::now();
        let mut backoff = self.limits.backoff;
        let mut attempt = 1;
        loop {
            let result = match self.con.as_mut() {
                Some(c) => f(c),
                None => match self.open() {
                    Ok(mut c) => {
                        self.opened += 1;
                        let r = f(&mut c);
                        self.con = Some(c);
                        r
                    }
                    Err(e) => Err(e),
                },
            };
            let e = match result {
                Ok(v) => return Ok(v),
                Err(e) => e,
            };
            if !is_transient(&e) {
                return Err(RuntimeError::stage(
                    format!("track store {}", self.url),
                    format!("{what}: {e}"),
                ));
            }
            // A timed-out or dropped connection may hold half a reply.
            self.con = None;
            let spent = t0.elapsed();
            if attempt >= self.limits.attempts || spent + backoff >= self.limits.budget {
                return Err(RuntimeError::stage(
                    format!("track store {}", self.url),
                    format!(
                        "{what}: {e} (gave up after {attempt} attempts in {:.1} s)",
                        spent.as_secs_f64()
                    ),
                ));
            }
            tracing::warn!(url = %self.url, what, attempt, error = %e,
                backoff_ms = backoff.as_millis() as u64, "redis: retrying on a new connection");
            std::thread::sleep(backoff);
            backoff = backoff.saturating_mul(2);
            attempt += 1;
        }
    }

    /// Delete every key of this prefix that the layout names.
    fn clear(&mut self) -> Result<(), RuntimeError> {
        let mut members = redis::cmd("SMEMBERS");
        members.arg(self.index_key());
        let ids: Vec<u64> = self.run("read the track index", |c| members.query(c))?;
        let mut p = redis::pipe();
        for id in ids {
            p.cmd("DEL").arg(self.track_key(id)).ignore();
        }
        for k in [self.index_key(), self.clock_key(), self.meta_key()] {
            p.cmd("DEL").arg(k).ignore();
        }
        self.run("clear the previous run's keys", |c| p.query::<()>(c))
    }

    fn expiry_ms(&self) -> u64 {
        let s = match self.clock {
            StoreClock::Wall => self.ttl_s,
            StoreClock::Sensor => Self::BACKSTOP_S.max(self.ttl_s),
        };
        ((s * 1e3).ceil() as u64).max(1)
    }

    /// Queue the removal of `ids` (expired) on `p`.
    fn queue_removal(&self, p: &mut redis::Pipeline, ids: &[u64]) {
        for &id in ids {
            p.cmd("DEL").arg(self.track_key(id)).ignore();
            p.cmd("SREM").arg(self.index_key()).arg(id).ignore();
        }
    }

    /// Forget `ids` (their removal went through).
    fn removed(&mut self, ids: &[u64]) {
        for id in ids {
            self.written.remove(id);
        }
        self.stats.expired += ids.len() as u64;
    }
}

impl TrackStore for RedisTrackStore {
    fn put(&mut self, record: &TrackRecord, now_s: f64) -> Result<(), RuntimeError> {
        let ttl = self.ttl_s;
        let dead: Vec<u64> = self
            .written
            .iter()
            .filter(|(_, &w)| now_s - w >= ttl)
            .map(|(&id, _)| id)
            .collect();
        let mut p = redis::pipe();
        self.queue_removal(&mut p, &dead);
        let value = StoredRecord {
            written_s: now_s,
            clock: self.clock,
            record: record.clone(),
        };
        let json = serde_json::to_string(&value)
            .map_err(|e| RuntimeError::stage("track store", format!("encode record: {e}")))?;
        p.cmd("SET")
            .arg(self.track_key(record.id))
            .arg(json)
            .arg("PX")
            .arg(self.expiry_ms())
            .ignore();
        p.cmd("SADD").arg(self.index_key()).arg(record.id).ignore();
        self.run("write a track", |c| p.query::<()>(c))?;
        self.removed(&dead);
        self.written.insert(record.id, now_s);
        self.stats.puts += 1;
        Ok(())
    }

    fn live(&mut self, now_s: f64) -> Result<Vec<TrackRecord>, RuntimeError> {
        let mut read = redis::pipe();
        read.cmd("SET")
            .arg(self.clock_key())
            .arg(serde_json::to_string(&now_s).unwrap_or_else(|_| "null".into()))
            .cmd("SMEMBERS")
            .arg(self.index_key());
        let (_, ids): ((), Vec<u64>) = self.run("read the track index", |c| read.query(c))?;
        let mut ids = ids;
        ids.sort_unstable();
        let values: Vec<Option<String>> = if ids.is_empty() {
            Vec::new()
        } else {
            let keys: Vec<String> = ids.iter().map(|&id| self.track_key(id)).collect();
            let mut mget = redis::cmd("MGET");
            mget.arg(&keys);
            self.run("read the live tracks", |c| mget.query(c))?
        };
        let mut live = Vec::with_capacity(ids.len());
        let mut dead = Vec::new();
        for (&id, v) in ids.iter().zip(values) {
            let Some(v) = v else {
                // Redis expired the key itself.
                dead.push(id);
                continue;
            };
            let stored: StoredRecord =
                serde_json::from_str(&v).map_err(|e| RuntimeError::Malformed {
                    from: format!("{} key {}", self.url, self.track_key(id)),
                    message: e.to_string(),
                })?;
            if now_s - stored.written_s >= self.ttl_s {
                dead.push(id);
            } else {
                live.push(stored.record);
            }
        }
        if !dead.is_empty() {
            let mut p = redis::pipe();
            self.queue_removal(&mut p, &dead);
            self.run("remove expired tracks", |c| p.query::<()>(c))?;
            self.removed(&dead);
        }
        Ok(live)
    }

    fn stats(&self) -> StoreStats {
        self.stats
    }
}
