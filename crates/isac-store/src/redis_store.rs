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

use crate::spec::StoreClock;
use isac_runtime::{RuntimeError, StoreStats, TrackStore};
use isac_types::TrackRecord;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::time::Duration;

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

/// A [`TrackStore`] in a Redis server.
pub struct RedisTrackStore {
    con: redis::Connection,
    url: String,
    prefix: String,
    ttl_s: f64,
    clock: StoreClock,
    /// What this store wrote and when: expiry on `put` follows the embedded
    /// store's rule exactly without a read per write.
    written: BTreeMap<u64, f64>,
    stats: StoreStats,
}

impl RedisTrackStore {
    /// Redis expiry of a key on the sensor clock, s (the keys of a finished
    /// run vanish this long after their last write).
    pub const BACKSTOP_S: f64 = 300.0;

    /// Connect to `url` (`redis://HOST:PORT`), clear what an earlier run left
    /// under `prefix` and write `{prefix}:meta`.
    pub fn connect(
        url: &str,
        prefix: &str,
        ttl_s: f64,
        clock: StoreClock,
    ) -> Result<RedisTrackStore, RuntimeError> {
        let err = |e: redis::RedisError| RuntimeError::stage(format!("track store {url}"), e);
        let client = redis::Client::open(url).map_err(err)?;
        let con = client
            .get_connection_with_timeout(Duration::from_secs(3))
            .map_err(err)?;
        let mut store = RedisTrackStore {
            con,
            url: url.to_string(),
            prefix: prefix.to_string(),
            ttl_s,
            clock,
            written: BTreeMap::new(),
            stats: StoreStats::default(),
        };
        store.clear()?;
        let meta = serde_json::json!({ "ttl_s": ttl_s, "clock": clock });
        redis::cmd("SET")
            .arg(store.meta_key())
            .arg(meta.to_string())
            .query::<()>(&mut store.con)
            .map_err(|e| store.err(e))?;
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

    fn err(&self, e: redis::RedisError) -> RuntimeError {
        RuntimeError::stage(format!("track store {}", self.url), e)
    }

    /// Delete every key of this prefix that the layout names.
    fn clear(&mut self) -> Result<(), RuntimeError> {
        let ids: Vec<u64> = redis::cmd("SMEMBERS")
            .arg(self.index_key())
            .query(&mut self.con)
            .map_err(|e| self.err(e))?;
        let mut p = redis::pipe();
        for id in ids {
            p.cmd("DEL").arg(self.track_key(id)).ignore();
        }
        for k in [self.index_key(), self.clock_key(), self.meta_key()] {
            p.cmd("DEL").arg(k).ignore();
        }
        p.query::<()>(&mut self.con).map_err(|e| self.err(e))
    }

    fn expiry_ms(&self) -> u64 {
        let s = match self.clock {
            StoreClock::Wall => self.ttl_s,
            StoreClock::Sensor => Self::BACKSTOP_S.max(self.ttl_s),
        };
        ((s * 1e3).ceil() as u64).max(1)
    }

    /// Queue the removal of `ids` (expired) on `p`.
    fn remove(&mut self, p: &mut redis::Pipeline, ids: &[u64]) {
        for &id in ids {
            self.written.remove(&id);
            p.cmd("DEL").arg(self.track_key(id)).ignore();
            p.cmd("SREM").arg(self.index_key()).arg(id).ignore();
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
        self.remove(&mut p, &dead);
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
        p.query::<()>(&mut self.con).map_err(|e| self.err(e))?;
        self.written.insert(record.id, now_s);
        self.stats.puts += 1;
        Ok(())
    }

    fn live(&mut self, now_s: f64) -> Result<Vec<TrackRecord>, RuntimeError> {
        let (_, ids): ((), Vec<u64>) = redis::pipe()
            .cmd("SET")
            .arg(self.clock_key())
            .arg(serde_json::to_string(&now_s).unwrap_or_else(|_| "null".into()))
            .cmd("SMEMBERS")
            .arg(self.index_key())
            .query(&mut self.con)
            .map_err(|e| self.err(e))?;
        let mut ids = ids;
        ids.sort_unstable();
        let values: Vec<Option<String>> = if ids.is_empty() {
            Vec::new()
        } else {
            let keys: Vec<String> = ids.iter().map(|&id| self.track_key(id)).collect();
            redis::cmd("MGET")
                .arg(&keys)
                .query(&mut self.con)
                .map_err(|e| self.err(e))?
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
            self.remove(&mut p, &dead);
            p.query::<()>(&mut self.con).map_err(|e| self.err(e))?;
        }
        Ok(live)
    }

    fn stats(&self) -> StoreStats {
        self.stats
    }
}
