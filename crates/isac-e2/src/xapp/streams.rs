//! Per-node stream accounting of the xApp: sequence gaps (lost CPIs) and
//! stream epochs. A node's stream is continuous in `sequence` (strictly
//! increasing) and sensor time (never decreasing); a report that breaks
//! either starts a new stream of that node (a restart), which the consumer
//! learns from its epoch. Bounded: at most [`MAX_TRACKED_NODES`] node ids
//! are remembered, the least recently heard forgotten first.

use std::collections::HashMap;

/// Node ids whose streams are remembered.
pub(crate) const MAX_TRACKED_NODES: usize = 1024;

struct NodeStream {
    epoch: u64,
    last_seq: u64,
    last_t_s: f64,
    touched: u64,
}

/// What one report means for its node's stream.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Step {
    /// The stream epoch of the report (0 for the node's first stream).
    pub epoch: u64,
    /// CPIs missing before this report in its stream.
    pub gap: u64,
    /// The report started a new stream of a node heard before.
    pub restart: bool,
}

/// Streams by report node id.
#[derive(Default)]
pub(crate) struct Streams {
    map: HashMap<String, NodeStream>,
    tick: u64,
}

impl Streams {
    fn make_room(&mut self, node: &str) {
        if self.map.len() < MAX_TRACKED_NODES || self.map.contains_key(node) {
            return;
        }
        if let Some(oldest) = self
            .map
            .iter()
            .min_by_key(|(_, s)| s.touched)
            .map(|(k, _)| k.clone())
        {
            self.map.remove(&oldest);
        }
    }

    /// Account one report: `seq` its sequence, `first` its node instance's
    /// first sequence, `t_s` its sensor time.
    pub(crate) fn report(&mut self, node: &str, seq: u64, first: u64, t_s: f64) -> Step {
        self.tick += 1;
        self.make_room(node);
        let tick = self.tick;
        // A NaN time neither breaks nor continues a clock: only a time
        // known to be earlier counts as going back.
        let clock_back = |last: f64| t_s.partial_cmp(&last) == Some(std::cmp::Ordering::Less);
        let step = match self.map.get(node) {
            None => Step {
                epoch: 0,
                gap: seq.saturating_sub(first),
                restart: false,
            },
            Some(s) if seq > s.last_seq && !clock_back(s.last_t_s) => Step {
                epoch: s.epoch,
                gap: seq - s.last_seq - 1,
                restart: false,
            },
            Some(s) => Step {
                epoch: s.epoch + 1,
                gap: seq.saturating_sub(first),
                restart: true,
            },
        };
        self.map.insert(
            node.to_string(),
            NodeStream {
                epoch: step.epoch,
                last_seq: seq,
                last_t_s: t_s,
                touched: tick,
            },
        );
        step
    }

    /// Account a node's end of stream; returns its epoch and the CPIs lost
    /// at its tail (after the last report received, before `next_sequence`).
    pub(crate) fn end(&mut self, node: &str, next_sequence: u64, first: u64) -> (u64, u64) {
        self.tick += 1;
        let tick = self.tick;
        match self.map.get_mut(node) {
            Some(s) => {
                let trailing = next_sequence.saturating_sub(s.last_seq + 1);
                if next_sequence > 0 {
                    s.last_seq = s.last_seq.max(next_sequence - 1);
                }
                s.touched = tick;
                (s.epoch, trailing)
            }
            None => {
                let trailing = next_sequence.saturating_sub(first);
                if next_sequence > 0 {
                    self.make_room(node);
                    self.map.insert(
                        node.to_string(),
                        NodeStream {
                            epoch: 0,
                            last_seq: next_sequence - 1,
                            last_t_s: f64::NEG_INFINITY,
                            touched: tick,
                        },
                    );
                }
                (0, trailing)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_count_within_a_stream_and_a_restart_opens_the_next_epoch() {
        let mut s = Streams::default();
        assert_eq!(s.report("a", 3, 2, 0.1).gap, 1);
        assert_eq!(s.report("a", 4, 2, 0.2).gap, 0);
        let skip = s.report("a", 7, 2, 0.5);
        assert_eq!((skip.epoch, skip.gap, skip.restart), (0, 2, false));
        // The node restarts from its first sequence and t = 0.
        let r = s.report("a", 0, 0, 0.0);
        assert_eq!((r.epoch, r.gap, r.restart), (1, 0, true));
        // A clock going back with the sequence going on is a restart too.
        assert!(s.report("a", 1, 0, -1.0).restart);
        // Another node is its own stream.
        assert_eq!(s.report("b", 0, 0, 9.0).epoch, 0);
        assert_eq!(s.end("a", 5, 0), (2, 3));
        assert_eq!(s.end("c", 4, 1), (0, 3));
    }

    #[test]
    fn the_node_table_stays_bounded() {
        let mut s = Streams::default();
        for k in 0..(MAX_TRACKED_NODES + 50) {
            s.report(&format!("n{k}"), 0, 0, 0.0);
        }
        assert_eq!(s.map.len(), MAX_TRACKED_NODES);
        assert!(s.map.contains_key(&format!("n{}", MAX_TRACKED_NODES + 49)));
        assert!(!s.map.contains_key("n0"));
    }
}
