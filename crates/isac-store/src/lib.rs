//! Track stores of isac-uav: the published track records as keys with a
//! time-to-live (the paper's key-value store, 5 s TTL), embedded in memory
//! ([`isac_runtime::MemoryTrackStore`]) or in a Redis server
//! ([`RedisTrackStore`]), chosen by a [`StoreSpec`]. The keys and values are
//! documented in `docs/store.md` so that a consumer outside the process can
//! read them.
//!
//! With the `testkit` feature (tests only; product builds leave it off):
//! `server`, a throwaway `redis-server` and the fault servers the tests put
//! in front of the store.
#![deny(missing_docs)]

mod limits;
pub mod redis_store;
#[cfg(feature = "testkit")]
pub mod server;
pub mod spec;

pub use redis_store::{RedisTrackStore, StoredRecord};
pub use spec::{
    check_store_settings, check_ttl_s, open_store, RedisLimits, StoreClock, StoreSpec, MAX_TTL_S,
};
