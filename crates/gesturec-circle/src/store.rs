//! Store: the central message board of section 4.2.3/4.3.6 through which the
//! robots agree on the group and the command.
//!
//! Takes: records posted by robots (selected or not, command readings,
//! decisions), each stamped with the shared time base, under a round number.
//! Gives: every record of a round back to any robot. Two implementations: an
//! in-process memory store (the embedded default) and Redis, where keys are
//! namespaced `gesturec:circle:<namespace>:r<round>:<kind>` and expire. Never:
//! decides anything (the robots do, identically, from the same records), talks
//! to any address other than the one it was given, or blocks without a timeout.

use crate::command::Direction;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap};
use std::fmt;
use std::time::Duration;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SelectionRecord {
    pub robot: String,
    pub selected: bool,
    pub t: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CommandRecord {
    pub robot: String,
    /// Face sizes, positive = user's left.
    pub lateral: f64,
    pub weight: f64,
    pub direction: Direction,
    pub t: f64,
}

/// A round's outcome as computed by one robot (first writer wins in the store;
/// every robot computes the same from the same records).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Decision {
    pub round: u64,
    pub selected: Vec<String>,
    pub command: Option<Direction>,
    /// When the decision was taken (end of the command interval).
    pub t: f64,
    pub decided_by: String,
}

#[derive(Debug, Clone, PartialEq)]
pub struct StoreError(pub String);

impl fmt::Display for StoreError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "store: {}", self.0)
    }
}

impl std::error::Error for StoreError {}

pub trait Store {
    /// Post (or replace) this robot's selection record for a round.
    fn post_selection(&mut self, round: u64, rec: &SelectionRecord) -> Result<(), StoreError>;
    fn selections(&mut self, round: u64) -> Result<Vec<SelectionRecord>, StoreError>;
    /// Post (or replace) this robot's command reading for a round.
    fn post_command(&mut self, round: u64, rec: &CommandRecord) -> Result<(), StoreError>;
    fn commands(&mut self, round: u64) -> Result<Vec<CommandRecord>, StoreError>;
    /// Record a decision unless one is already there.
    fn post_decision(&mut self, d: &Decision) -> Result<(), StoreError>;
    fn decision(&mut self, round: u64) -> Result<Option<Decision>, StoreError>;
    /// Time of the earliest `selected: true` record of a round (the start of
    /// the selection interval) and the robot that posted it.
    fn earliest_selected(&mut self, round: u64) -> Result<Option<(f64, String)>, StoreError> {
        Ok(self
            .selections(round)?
            .into_iter()
            .filter(|s| s.selected && s.t.is_finite())
            .min_by(|a, b| a.t.total_cmp(&b.t))
            .map(|s| (s.t, s.robot)))
    }
    /// Only the time of `earliest_selected` (what the timers need).
    fn first_selected_t(&mut self, round: u64) -> Result<Option<f64>, StoreError> {
        Ok(self.earliest_selected(round)?.map(|x| x.0))
    }
    /// Time of the earliest command record of a round.
    fn earliest_command(&mut self, round: u64) -> Result<Option<f64>, StoreError> {
        Ok(self
            .commands(round)?
            .into_iter()
            .map(|c| c.t)
            .filter(|t| t.is_finite())
            .min_by(|a, b| a.total_cmp(b)))
    }
    /// A counter that changes whenever anything is written through this
    /// handle (the in-process driver uses it to know when robots must look
    /// again). None means "unknown: look again every time".
    fn version(&self) -> Option<u64> {
        None
    }
    /// As `version`, but changes only when something a timer depends on
    /// (the earliest selected or command record of a round) changed.
    fn timer_version(&self) -> Option<u64> {
        self.version()
    }
}

#[derive(Debug, Default, Clone)]
struct RoundData {
    selections: BTreeMap<String, SelectionRecord>,
    commands: BTreeMap<String, CommandRecord>,
    decision: Option<Decision>,
    /// Cached minima (recomputed on every post), so that the timers of every
    /// robot can be looked up in constant time.
    first_selected: Option<(f64, String)>,
    first_command: Option<f64>,
}

/// In-process store, used by `gesturec circle` and the evaluation.
#[derive(Debug, Default, Clone)]
pub struct MemoryStore {
    rounds: HashMap<u64, RoundData>,
    version: u64,
    timer_version: u64,
}

impl MemoryStore {
    pub fn new() -> Self {
        Self::default()
    }
}

impl Store for MemoryStore {
    fn post_selection(&mut self, round: u64, rec: &SelectionRecord) -> Result<(), StoreError> {
        self.rounds
            .entry(round)
            .or_default()
            .selections
            .insert(rec.robot.clone(), rec.clone());
        if let Some(r) = self.rounds.get_mut(&round) {
            let first = r
                .selections
                .values()
                .filter(|s| s.selected && s.t.is_finite())
                .min_by(|a, b| a.t.total_cmp(&b.t))
                .map(|s| (s.t, s.robot.clone()));
            if first != r.first_selected {
                self.timer_version += 1;
                r.first_selected = first;
            }
        }
        self.version += 1;
        Ok(())
    }
    fn selections(&mut self, round: u64) -> Result<Vec<SelectionRecord>, StoreError> {
        Ok(self
            .rounds
            .get(&round)
            .map(|r| r.selections.values().cloned().collect())
            .unwrap_or_default())
    }
    fn post_command(&mut self, round: u64, rec: &CommandRecord) -> Result<(), StoreError> {
        self.rounds
            .entry(round)
            .or_default()
            .commands
            .insert(rec.robot.clone(), rec.clone());
        if let Some(r) = self.rounds.get_mut(&round) {
            let first = r
                .commands
                .values()
                .map(|c| c.t)
                .filter(|t| t.is_finite())
                .min_by(|a, b| a.total_cmp(b));
            if first != r.first_command {
                self.timer_version += 1;
                r.first_command = first;
            }
        }
        self.version += 1;
        Ok(())
    }
    fn commands(&mut self, round: u64) -> Result<Vec<CommandRecord>, StoreError> {
        Ok(self
            .rounds
            .get(&round)
            .map(|r| r.commands.values().cloned().collect())
            .unwrap_or_default())
    }
    fn post_decision(&mut self, d: &Decision) -> Result<(), StoreError> {
        let r = self.rounds.entry(d.round).or_default();
        if r.decision.is_none() {
            r.decision = Some(d.clone());
            self.version += 1;
        }
        Ok(())
    }
    fn decision(&mut self, round: u64) -> Result<Option<Decision>, StoreError> {
        Ok(self.rounds.get(&round).and_then(|r| r.decision.clone()))
    }
    fn earliest_selected(&mut self, round: u64) -> Result<Option<(f64, String)>, StoreError> {
        Ok(self
            .rounds
            .get(&round)
            .and_then(|r| r.first_selected.clone()))
    }
    fn first_selected_t(&mut self, round: u64) -> Result<Option<f64>, StoreError> {
        Ok(self
            .rounds
            .get(&round)
            .and_then(|r| r.first_selected.as_ref().map(|x| x.0)))
    }
    fn earliest_command(&mut self, round: u64) -> Result<Option<f64>, StoreError> {
        Ok(self.rounds.get(&round).and_then(|r| r.first_command))
    }
    fn version(&self) -> Option<u64> {
        Some(self.version)
    }
    fn timer_version(&self) -> Option<u64> {
        Some(self.timer_version)
    }
}

/// Redis-backed store (section 4.2.3: a central Redis database).
///
/// Keys, for namespace `N` and round `k`:
/// - `gesturec:circle:N:epoch` — wall-clock milliseconds of time 0 of the
///   shared time base, set once by the first robot (`SET NX`).
/// - `gesturec:circle:N:r<k>:selected` — hash robot id → JSON
///   `{"robot","selected","t"}`.
/// - `gesturec:circle:N:r<k>:command` — hash robot id → JSON
///   `{"robot","lateral","weight","direction","t"}`.
/// - `gesturec:circle:N:r<k>:decision` — JSON decision, first writer wins.
///
/// Every write refreshes the key's expiry (`ttl` seconds).
pub struct RedisStore {
    conn: redis::Connection,
    prefix: String,
    ttl: u64,
    writes: u64,
}

fn rerr(e: redis::RedisError) -> StoreError {
    StoreError(format!("redis: {e}"))
}

impl RedisStore {
    /// Connect with a timeout. `namespace` is the round name given on the
    /// command line; it must be a plain word (letters, digits, `-_.`).
    pub fn connect(
        url: &str,
        namespace: &str,
        ttl: u64,
        timeout: Duration,
    ) -> Result<Self, StoreError> {
        if namespace.is_empty()
            || namespace.len() > 64
            || !namespace
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
        {
            return Err(StoreError(format!(
                "round name {namespace:?} must be 1 to 64 letters, digits, '-', '_' or '.'"
            )));
        }
        let client = redis::Client::open(url).map_err(rerr)?;
        let conn = client.get_connection_with_timeout(timeout).map_err(rerr)?;
        conn.set_read_timeout(Some(timeout)).map_err(rerr)?;
        conn.set_write_timeout(Some(timeout)).map_err(rerr)?;
        let mut s = RedisStore {
            conn,
            prefix: format!("gesturec:circle:{namespace}:"),
            ttl: ttl.max(1),
            writes: 0,
        };
        redis::cmd("PING")
            .query::<String>(&mut s.conn)
            .map_err(rerr)?;
        Ok(s)
    }

    pub fn key(&self, round: u64, kind: &str) -> String {
        format!("{}r{}:{}", self.prefix, round, kind)
    }

    /// The shared epoch (wall-clock ms of time 0): the first caller's proposal wins.
    pub fn epoch(&mut self, proposal_ms: u64) -> Result<u64, StoreError> {
        let key = format!("{}epoch", self.prefix);
        let _: Option<String> = redis::cmd("SET")
            .arg(&key)
            .arg(proposal_ms)
            .arg("NX")
            .arg("EX")
            .arg(self.ttl)
            .query(&mut self.conn)
            .map_err(rerr)?;
        let v: Option<String> = redis::cmd("GET")
            .arg(&key)
            .query(&mut self.conn)
            .map_err(rerr)?;
        v.and_then(|s| s.parse().ok())
            .ok_or_else(|| StoreError("epoch key vanished".into()))
    }

    fn hset(&mut self, key: String, field: &str, json: String) -> Result<(), StoreError> {
        self.writes += 1;
        redis::pipe()
            .atomic()
            .cmd("HSET")
            .arg(&key)
            .arg(field)
            .arg(json)
            .ignore()
            .cmd("EXPIRE")
            .arg(&key)
            .arg(self.ttl)
            .ignore()
            .query::<()>(&mut self.conn)
            .map_err(rerr)
    }

    fn hvals<T: for<'de> Deserialize<'de>>(&mut self, key: String) -> Result<Vec<T>, StoreError> {
        let vals: Vec<String> = redis::cmd("HVALS")
            .arg(&key)
            .query(&mut self.conn)
            .map_err(rerr)?;
        // A record that does not parse was not written by a robot of this
        // protocol: it is ignored (it cannot vote) rather than trusted.
        Ok(vals
            .iter()
            .filter_map(|v| serde_json::from_str(v).ok())
            .collect())
    }
}

fn to_json<T: Serialize>(x: &T) -> Result<String, StoreError> {
    serde_json::to_string(x).map_err(|e| StoreError(format!("encode: {e}")))
}

impl Store for RedisStore {
    fn post_selection(&mut self, round: u64, rec: &SelectionRecord) -> Result<(), StoreError> {
        let k = self.key(round, "selected");
        let j = to_json(rec)?;
        self.hset(k, &rec.robot, j)
    }
    fn selections(&mut self, round: u64) -> Result<Vec<SelectionRecord>, StoreError> {
        let k = self.key(round, "selected");
        let mut v: Vec<SelectionRecord> = self.hvals(k)?;
        v.sort_by(|a, b| a.robot.cmp(&b.robot));
        Ok(v)
    }
    fn post_command(&mut self, round: u64, rec: &CommandRecord) -> Result<(), StoreError> {
        let k = self.key(round, "command");
        let j = to_json(rec)?;
        self.hset(k, &rec.robot, j)
    }
    fn commands(&mut self, round: u64) -> Result<Vec<CommandRecord>, StoreError> {
        let k = self.key(round, "command");
        let mut v: Vec<CommandRecord> = self.hvals(k)?;
        v.sort_by(|a, b| a.robot.cmp(&b.robot));
        Ok(v)
    }
    fn post_decision(&mut self, d: &Decision) -> Result<(), StoreError> {
        self.writes += 1;
        let k = self.key(d.round, "decision");
        let j = to_json(d)?;
        let _: Option<String> = redis::cmd("SET")
            .arg(&k)
            .arg(j)
            .arg("NX")
            .arg("EX")
            .arg(self.ttl)
            .query(&mut self.conn)
            .map_err(rerr)?;
        Ok(())
    }
    fn decision(&mut self, round: u64) -> Result<Option<Decision>, StoreError> {
        let k = self.key(round, "decision");
        let v: Option<String> = redis::cmd("GET")
            .arg(&k)
            .query(&mut self.conn)
            .map_err(rerr)?;
        Ok(v.and_then(|s| serde_json::from_str(&s).ok()))
    }
    /// Writes made through this handle. Right for the in-process driver,
    /// which owns its (fresh) namespace; robots in other processes do not
    /// use it.
    fn version(&self) -> Option<u64> {
        Some(self.writes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn memory_store_keeps_rounds_apart_and_first_decision() {
        let mut s = MemoryStore::new();
        s.post_selection(
            0,
            &SelectionRecord {
                robot: "a".into(),
                selected: true,
                t: 1.0,
            },
        )
        .unwrap();
        s.post_selection(
            0,
            &SelectionRecord {
                robot: "a".into(),
                selected: false,
                t: 2.0,
            },
        )
        .unwrap();
        s.post_selection(
            1,
            &SelectionRecord {
                robot: "b".into(),
                selected: true,
                t: 3.0,
            },
        )
        .unwrap();
        assert_eq!(s.selections(0).unwrap().len(), 1);
        assert!(!s.selections(0).unwrap()[0].selected);
        assert_eq!(s.selections(1).unwrap()[0].robot, "b");
        let d = |by: &str| Decision {
            round: 0,
            selected: vec![],
            command: None,
            t: 0.0,
            decided_by: by.into(),
        };
        s.post_decision(&d("x")).unwrap();
        s.post_decision(&d("y")).unwrap();
        assert_eq!(s.decision(0).unwrap().unwrap().decided_by, "x");
    }
}
