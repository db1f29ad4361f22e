//! The scenario's UEs as written: one `[ue]` table (a single bistatic pair,
//! the paper's form) or a `[[ue]]` list, read into one type so every later
//! stage sees a list. A single table serializes back as a table, so the
//! recorded scenario of a one-UE run reads as it always has.

use crate::raw::RawUe;
use serde::de::{self, MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// Most UEs a scenario may declare (each one is a sensing chain per CPI).
pub const MAX_UES: usize = 8;

/// The UEs of a scenario, in file order (UE 0 is pair 1 of the run).
#[derive(Debug, Clone)]
pub struct UeList {
    ues: Vec<RawUe>,
    as_list: bool,
}

impl UeList {
    /// One UE written as a `[ue]` table.
    pub fn one(ue: RawUe) -> UeList {
        UeList {
            ues: vec![ue],
            as_list: false,
        }
    }

    /// UEs written as a `[[ue]]` list.
    pub fn list(ues: Vec<RawUe>) -> UeList {
        UeList { ues, as_list: true }
    }

    /// The field name of `key` of UE `k` as the file spells it: `ue.key`
    /// for a table, `ue[k].key` for a list.
    pub fn field(&self, k: usize, key: &str) -> String {
        if self.as_list {
            format!("ue[{k}].{key}")
        } else {
            format!("ue.{key}")
        }
    }

    /// UE `k` as the file spells it: `ue` for a table, `ue[k]` for a list.
    pub fn name(&self, k: usize) -> String {
        if self.as_list {
            format!("ue[{k}]")
        } else {
            "ue".into()
        }
    }

    /// The UE of pair 1 (the validator refuses an empty list).
    pub fn first(&self) -> Option<&RawUe> {
        self.ues.first()
    }

    /// Every UE, in file order.
    pub fn iter(&self) -> std::slice::Iter<'_, RawUe> {
        self.ues.iter()
    }

    /// Number of UEs.
    pub fn len(&self) -> usize {
        self.ues.len()
    }

    /// True when the file wrote an empty `ue = []`.
    pub fn is_empty(&self) -> bool {
        self.ues.is_empty()
    }

    /// UE `k`'s entry, mutable (the per-pair scenarios rewrite it).
    pub fn get_mut(&mut self, k: usize) -> Option<&mut RawUe> {
        self.ues.get_mut(k)
    }
}

impl Serialize for UeList {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match (self.as_list, self.ues.as_slice()) {
            (false, [one]) => one.serialize(s),
            _ => self.ues.serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for UeList {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<UeList, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = UeList;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a [ue] table or a [[ue]] list of tables")
            }
            fn visit_map<A: MapAccess<'de>>(self, m: A) -> Result<UeList, A::Error> {
                RawUe::deserialize(de::value::MapAccessDeserializer::new(m)).map(UeList::one)
            }
            fn visit_seq<A: SeqAccess<'de>>(self, s: A) -> Result<UeList, A::Error> {
                Vec::<RawUe>::deserialize(de::value::SeqAccessDeserializer::new(s))
                    .map(UeList::list)
            }
        }
        d.deserialize_any(V)
    }
}
