//! Store: the central message board of section 4.2.3/4.3.6 through which the
//! robots agree on the group and the command.
//!
//! Takes: records posted by robots (selected or not, command readings,
//! decisions), each stamped with the shared time base, under a round number.
//! Gives: every record of a round back to any robot, and the earliest
//! `selected` and command times the timers need. Implementations: an
//! in-process memory store (the embedded default), Redis (keys namespaced
//! `gesturec:circle:<namespace>:r<round>:<kind>`, expiring, errors coded and
//! naming the store without its password, the key and what to do), a read
//! cache for many robots in one process that also checks every record read
//! back (roster, id, time window, weight) and reports refusals, and a
//! fail-soft wrapper that turns a failing server into a partial report.
//! Never: decides anything (the robots do, identically, from the same
//! records), trusts a record it did not check, talks to any address other
//! than the one it was given, shows a password, or blocks without a timeout.

use crate::command::Direction;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap};
use std::fmt;
use std::hash::{BuildHasherDefault, Hasher};
use std::time::Duration;

/// Rounds by number. Every frame of every robot looks its round up (the
/// timers), so the key is hashed by one multiplication instead of SipHash;
/// the maps are only looked up, never iterated, so nothing depends on the
/// hash.
type RoundMap<V> = HashMap<u64, V, BuildHasherDefault<RoundHasher>>;

#[derive(Default, Clone, Copy)]
struct RoundHasher(u64);

impl Hasher for RoundHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0.rotate_left(8) ^ b as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
        }
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0 ^ x).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    }
}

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
    /// The command readings the vote was taken over (absent in records
    /// written before this field existed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub votes: Option<usize>,
    /// The first command record the vote counted (the start of the command
    /// interval).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub command_started: Option<f64>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct StoreError(pub String);

impl fmt::Display for StoreError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.starts_with('C') && self.0.as_bytes().get(5) == Some(&b' ') {
            f.write_str(&self.0)
        } else {
            write!(f, "store: {}", self.0)
        }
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
    rounds: RoundMap<RoundData>,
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
    /// The URL without its password, for messages.
    name: String,
}

/// A Redis error as a coded message that names the store (never the
/// password), the key and what to do.
pub fn redis_error(store: &str, key: Option<&str>, e: &redis::RedisError) -> StoreError {
    let at = key.map(|k| format!(" at key {k}")).unwrap_or_default();
    let msg = if e.code() == Some("WRONGTYPE") || e.kind() == redis::ErrorKind::TypeError {
        format!(
            "C0207 store {store}{at}: the key holds another type of value ({e}); another \
             program uses this namespace: choose another --round, or delete the key"
        )
    } else if e.is_timeout() {
        format!(
            "C0206 store {store}{at}: no answer within --timeout-ms (the server is silent or \
             overloaded): check it, or raise --timeout-ms"
        )
    } else if e.is_connection_refusal() {
        format!(
            "C0206 store {store}: connection refused: is redis-server running at that address? \
             Start it, or give the right --store"
        )
    } else if e.kind() == redis::ErrorKind::AuthenticationFailed {
        format!(
            "C0206 store {store}: authentication failed: check the user and password in --store"
        )
    } else if e.is_connection_dropped() || e.is_io_error() {
        format!(
            "C0209 store {store}{at}: the server closed the connection ({e}); it may have \
             stopped: restart it and run again"
        )
    } else {
        format!("C0206 store {store}{at}: {e}")
    };
    StoreError(msg)
}

/// Refuse a Redis URL whose password holds an unencoded `/`, `#`, `?` or
/// `@` (the URL would be cut there and the wrong host or password used).
pub fn check_redis_url(url: &str) -> Result<(), StoreError> {
    let Some((_, rest)) = url.split_once("://") else {
        return Err(StoreError(format!(
            "C0205 --store {:?}: not a URL (expected redis://HOST:PORT)",
            redact_url(url)
        )));
    };
    if let Some(at) = rest.rfind('@') {
        let userinfo = &rest[..at];
        if userinfo.contains(['/', '#', '?', '@']) {
            return Err(StoreError(format!(
                "C0205 --store {}: the user or password holds an unencoded '/', '#', '?' or '@': \
                 percent-encode them (%2F, %23, %3F, %40)",
                redact_url(url)
            )));
        }
    } else if rest.contains('#') {
        return Err(StoreError(format!(
            "C0205 --store {}: unexpected '#' in the URL: percent-encode it (%23)",
            redact_url(url)
        )));
    }
    Ok(())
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
                "C0204 --round {namespace:?}: must be 1 to 64 letters, digits, '-', '_' or '.'"
            )));
        }
        check_redis_url(url)?;
        let name = redact_url(url);
        let client = redis::Client::open(url).map_err(|e| {
            StoreError(format!("C0205 --store {name}: not a valid Redis URL ({e})"))
        })?;
        let rerr = |e: redis::RedisError| redis_error(&name, None, &e);
        let conn = client.get_connection_with_timeout(timeout).map_err(rerr)?;
        conn.set_read_timeout(Some(timeout)).map_err(rerr)?;
        conn.set_write_timeout(Some(timeout)).map_err(rerr)?;
        let mut s = RedisStore {
            conn,
            prefix: format!("gesturec:circle:{namespace}:"),
            ttl: ttl.max(1),
            writes: 0,
            name: name.clone(),
        };
        redis::cmd("PING")
            .query::<String>(&mut s.conn)
            .map_err(rerr)?;
        Ok(s)
    }

    pub fn key(&self, round: u64, kind: &str) -> String {
        format!("{}r{}:{}", self.prefix, round, kind)
    }

    fn err(&self, key: &str, e: redis::RedisError) -> StoreError {
        redis_error(&self.name, Some(key), &e)
    }

    /// The shared epoch (wall-clock ms of time 0): the first caller's proposal
    /// wins. A value that is not a Unix time in ms within a day of the
    /// proposal (text, u64::MAX written by another client) is refused.
    pub fn epoch(&mut self, proposal_ms: u64) -> Result<u64, StoreError> {
        let key = format!("{}epoch", self.prefix);
        let name = self.name.clone();
        let k2 = key.clone();
        let rerr = |e: redis::RedisError| redis_error(&name, Some(&k2), &e);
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
        let v = v.ok_or_else(|| {
            StoreError(format!(
                "C0208 store {}: key {key} vanished right after it was set: is another program \
                 deleting keys? Run again",
                self.name
            ))
        })?;
        const DAY_MS: u64 = 86_400_000;
        match v.trim().parse::<u64>() {
            Ok(e) if e.abs_diff(proposal_ms) <= DAY_MS => Ok(e),
            _ => Err(StoreError(format!(
                "C0208 store {}: key {key} holds {:?}, not a Unix time in ms within a day of now: \
                 delete it (redis-cli DEL {key}) or give --epoch-ms",
                self.name,
                v.chars().take(40).collect::<String>()
            ))),
        }
    }

    fn hset(&mut self, key: String, field: &str, json: String) -> Result<(), StoreError> {
        self.writes += 1;
        let r = redis::pipe()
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
            .query::<()>(&mut self.conn);
        r.map_err(|e| self.err(&key, e))
    }

    fn hvals<T: for<'de> Deserialize<'de>>(&mut self, key: String) -> Result<Vec<T>, StoreError> {
        let vals: Vec<String> = redis::cmd("HVALS")
            .arg(&key)
            .query(&mut self.conn)
            .map_err(|e| self.err(&key, e))?;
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
            .map_err(|e| self.err(&k, e))?;
        Ok(())
    }
    fn decision(&mut self, round: u64) -> Result<Option<Decision>, StoreError> {
        let k = self.key(round, "decision");
        let v: Option<String> = redis::cmd("GET")
            .arg(&k)
            .query(&mut self.conn)
            .map_err(|e| self.err(&k, e))?;
        Ok(v.and_then(|s| serde_json::from_str(&s).ok()))
    }
    /// Writes made through this handle. Right for the in-process driver,
    /// which owns its (fresh) namespace; robots in other processes do not
    /// use it.
    fn version(&self) -> Option<u64> {
        Some(self.writes)
    }
}

impl Store for Box<dyn Store> {
    fn post_selection(&mut self, round: u64, rec: &SelectionRecord) -> Result<(), StoreError> {
        (**self).post_selection(round, rec)
    }
    fn selections(&mut self, round: u64) -> Result<Vec<SelectionRecord>, StoreError> {
        (**self).selections(round)
    }
    fn post_command(&mut self, round: u64, rec: &CommandRecord) -> Result<(), StoreError> {
        (**self).post_command(round, rec)
    }
    fn commands(&mut self, round: u64) -> Result<Vec<CommandRecord>, StoreError> {
        (**self).commands(round)
    }
    fn post_decision(&mut self, d: &Decision) -> Result<(), StoreError> {
        (**self).post_decision(d)
    }
    fn decision(&mut self, round: u64) -> Result<Option<Decision>, StoreError> {
        (**self).decision(round)
    }
    fn earliest_selected(&mut self, round: u64) -> Result<Option<(f64, String)>, StoreError> {
        (**self).earliest_selected(round)
    }
    fn first_selected_t(&mut self, round: u64) -> Result<Option<f64>, StoreError> {
        (**self).first_selected_t(round)
    }
    fn earliest_command(&mut self, round: u64) -> Result<Option<f64>, StoreError> {
        (**self).earliest_command(round)
    }
    fn version(&self) -> Option<u64> {
        (**self).version()
    }
    fn timer_version(&self) -> Option<u64> {
        (**self).timer_version()
    }
}

/// The store URL as it may be shown: the password (if any) replaced by `***`.
pub fn redact_url(url: &str) -> String {
    let Some((scheme, rest)) = url.split_once("://") else {
        return url.to_string();
    };
    // The authority ends at the first '/' after the last '@' of the userinfo.
    match rest.rfind('@') {
        Some(at) => {
            let (user, host) = rest.split_at(at);
            let user = match user.split_once(':') {
                Some((u, _)) => format!("{u}:***"),
                None => "***".to_string(),
            };
            format!("{scheme}://{user}{host}")
        }
        None => url.to_string(),
    }
}

/// Checks on records read back from a shared store that other clients can
/// write to: the robot id must be known (when a roster is given) and well
/// formed, the time finite and inside the round's window, the weight finite
/// and non-negative. Refused records are counted with the reason (and never
/// vote).
#[derive(Debug, Clone, Default)]
pub struct RecordCheck {
    pub roster: Option<std::collections::HashSet<String>>,
    /// Times of the shared time base a record may carry.
    pub t_window: Option<(f64, f64)>,
}

impl RecordCheck {
    fn check(&self, robot: &str, t: f64) -> Result<(), String> {
        if crate::input::validate_id(robot).is_err() {
            return Err(format!("robot id {robot:?} is not a valid id"));
        }
        if let Some(r) = &self.roster {
            if !r.contains(robot) {
                return Err(format!("robot {robot:?} is not in the roster"));
            }
        }
        if !t.is_finite() {
            return Err(format!("robot {robot:?}: time {t} is not finite"));
        }
        if let Some((lo, hi)) = self.t_window {
            if t < lo || t > hi {
                return Err(format!(
                    "robot {robot:?}: time {t} is outside the round ({lo:.3} to {hi:.3})"
                ));
            }
        }
        Ok(())
    }
}

/// A refused record: where it was and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Refusal {
    pub round: u64,
    pub kind: &'static str,
    pub robot: String,
    pub reason: String,
}

/// `max_age_ms` of a cache whose process is the only writer (never re-read).
const SOLE_WRITER: u64 = u64::MAX;

/// Replace or insert `rec` in records sorted by robot id (a cached round is
/// kept in that order, the order in which `MemoryStore` returns them, so the
/// vote sums in the same order whatever the store).
fn upsert_by_robot<R>(v: &mut Vec<R>, rec: R, robot: impl Fn(&R) -> &String) {
    match v.binary_search_by(|x| robot(x).cmp(robot(&rec))) {
        Ok(i) => v[i] = rec,
        Err(i) => v.insert(i, rec),
    }
}

/// A cached read: wall ms of the fetch, the checked records, their earliest.
type Cached<R, E> = Option<(u64, Vec<R>, Option<E>)>;

#[derive(Debug, Clone, Default)]
struct CachedRound {
    selections: Cached<SelectionRecord, (f64, String)>,
    commands: Cached<CommandRecord, f64>,
    /// A decision never changes once written (first writer wins).
    decision: Option<Decision>,
}

/// A read cache in front of a (remote) store, for many robots in one process
/// (`circle-fleet`): reads of a round are reused for `max_age_ms` of wall
/// clock or until this process writes; every record read is checked
/// (`RecordCheck`) and refusals are kept. Never: delays or reorders writes.
pub struct CachedStore<S: Store> {
    inner: S,
    max_age_ms: u64,
    rounds: RoundMap<CachedRound>,
    writes: u64,
    timer_writes: u64,
    pub check: RecordCheck,
    pub refused: Vec<Refusal>,
    refused_keys: std::collections::HashSet<(u64, &'static str, String)>,
}

impl<S: Store> CachedStore<S> {
    pub fn new(inner: S, max_age_ms: u64, check: RecordCheck) -> Self {
        CachedStore {
            inner,
            max_age_ms,
            rounds: RoundMap::default(),
            writes: 0,
            timer_writes: 0,
            check,
            refused: Vec::new(),
            refused_keys: Default::default(),
        }
    }

    fn refuse(&mut self, round: u64, kind: &'static str, robot: &str, reason: String) {
        if self.refused_keys.insert((round, kind, robot.to_string())) {
            eprintln!("gesturec: store: refused {kind} record of round {round}: {reason}");
            self.refused.push(Refusal {
                round,
                kind,
                robot: robot.to_string(),
                reason,
            });
        }
    }

    /// A cache for a process that is the only writer of its namespace
    /// (`gesturec circle`, all robots in one process in time order): reads
    /// are fetched once and then kept up to date by this process's own
    /// writes, so nothing depends on the wall clock.
    pub fn sole_writer(inner: S, check: RecordCheck) -> Self {
        Self::new(inner, SOLE_WRITER, check)
    }

    fn fresh(&self, at: u64) -> bool {
        self.max_age_ms == SOLE_WRITER
            || crate::robot::wall_ms().saturating_sub(at) <= self.max_age_ms
    }

    fn load_selections(&mut self, round: u64) -> Result<(), StoreError> {
        let ok = self
            .rounds
            .get(&round)
            .and_then(|r| r.selections.as_ref())
            .is_some_and(|c| self.fresh(c.0));
        if ok {
            return Ok(());
        }
        let raw = self.inner.selections(round)?;
        let mut good = Vec::with_capacity(raw.len());
        for r in raw {
            match self.check.check(&r.robot, r.t) {
                Ok(()) => good.push(r),
                Err(e) => self.refuse(round, "selected", &r.robot.clone(), e),
            }
        }
        good.sort_by(|a, b| a.robot.cmp(&b.robot));
        let first = good
            .iter()
            .filter(|s| s.selected)
            .min_by(|a, b| a.t.total_cmp(&b.t))
            .map(|s| (s.t, s.robot.clone()));
        self.rounds.entry(round).or_default().selections =
            Some((crate::robot::wall_ms(), good, first));
        Ok(())
    }

    fn load_commands(&mut self, round: u64) -> Result<(), StoreError> {
        let ok = self
            .rounds
            .get(&round)
            .and_then(|r| r.commands.as_ref())
            .is_some_and(|c| self.fresh(c.0));
        if ok {
            return Ok(());
        }
        let raw = self.inner.commands(round)?;
        let mut good = Vec::with_capacity(raw.len());
        for c in raw {
            let res = self.check.check(&c.robot, c.t).and_then(|()| {
                if c.weight.is_finite() && c.weight >= 0.0 && c.lateral.is_finite() {
                    Ok(())
                } else {
                    Err(format!(
                        "robot {:?}: weight {} is not a finite non-negative number",
                        c.robot, c.weight
                    ))
                }
            });
            match res {
                Ok(()) => good.push(c),
                Err(e) => self.refuse(round, "command", &c.robot.clone(), e),
            }
        }
        good.sort_by(|a, b| a.robot.cmp(&b.robot));
        let first = good.iter().map(|c| c.t).min_by(|a, b| a.total_cmp(b));
        self.rounds.entry(round).or_default().commands =
            Some((crate::robot::wall_ms(), good, first));
        Ok(())
    }

    fn wrote(&mut self) {
        self.writes += 1;
    }

    pub fn inner_mut(&mut self) -> &mut S {
        &mut self.inner
    }
}

impl<S: Store> Store for CachedStore<S> {
    fn post_selection(&mut self, round: u64, rec: &SelectionRecord) -> Result<(), StoreError> {
        let before = self.first_selected_t(round).ok().flatten();
        self.inner.post_selection(round, rec)?;
        self.wrote();
        // Keep the cached round up to date with this process's own write.
        if let Some((_, v, first)) = self
            .rounds
            .get_mut(&round)
            .and_then(|r| r.selections.as_mut())
        {
            upsert_by_robot(v, rec.clone(), |x| &x.robot);
            *first = v
                .iter()
                .filter(|s| s.selected)
                .min_by(|a, b| a.t.total_cmp(&b.t))
                .map(|s| (s.t, s.robot.clone()));
        }
        if rec.selected && before.is_none_or(|b| rec.t < b) {
            self.timer_writes += 1;
        }
        Ok(())
    }
    fn selections(&mut self, round: u64) -> Result<Vec<SelectionRecord>, StoreError> {
        self.load_selections(round)?;
        Ok(self.rounds[&round]
            .selections
            .as_ref()
            .map(|c| c.1.clone())
            .unwrap_or_default())
    }
    fn post_command(&mut self, round: u64, rec: &CommandRecord) -> Result<(), StoreError> {
        let before = self.earliest_command(round).ok().flatten();
        self.inner.post_command(round, rec)?;
        self.wrote();
        if let Some((_, v, first)) = self
            .rounds
            .get_mut(&round)
            .and_then(|r| r.commands.as_mut())
        {
            upsert_by_robot(v, rec.clone(), |x| &x.robot);
            *first = v.iter().map(|c| c.t).min_by(|a, b| a.total_cmp(b));
        }
        if before.is_none_or(|b| rec.t < b) {
            self.timer_writes += 1;
        }
        Ok(())
    }
    fn commands(&mut self, round: u64) -> Result<Vec<CommandRecord>, StoreError> {
        self.load_commands(round)?;
        Ok(self.rounds[&round]
            .commands
            .as_ref()
            .map(|c| c.1.clone())
            .unwrap_or_default())
    }
    fn post_decision(&mut self, d: &Decision) -> Result<(), StoreError> {
        if self
            .rounds
            .get(&d.round)
            .is_some_and(|r| r.decision.is_some())
        {
            // The store already holds one; first writer wins, so this is a no-op.
            return Ok(());
        }
        self.inner.post_decision(d)?;
        self.writes += 1;
        let stored = self.inner.decision(d.round)?;
        self.rounds.entry(d.round).or_default().decision = stored;
        Ok(())
    }
    fn decision(&mut self, round: u64) -> Result<Option<Decision>, StoreError> {
        if let Some(d) = self.rounds.get(&round).and_then(|r| r.decision.clone()) {
            return Ok(Some(d));
        }
        let d = self.inner.decision(round)?;
        if d.is_some() {
            self.rounds.entry(round).or_default().decision = d.clone();
        }
        Ok(d)
    }
    fn earliest_selected(&mut self, round: u64) -> Result<Option<(f64, String)>, StoreError> {
        self.load_selections(round)?;
        Ok(self.rounds[&round]
            .selections
            .as_ref()
            .and_then(|c| c.2.clone()))
    }
    fn first_selected_t(&mut self, round: u64) -> Result<Option<f64>, StoreError> {
        self.load_selections(round)?;
        Ok(self.rounds[&round]
            .selections
            .as_ref()
            .and_then(|c| c.2.as_ref().map(|x| x.0)))
    }
    fn earliest_command(&mut self, round: u64) -> Result<Option<f64>, StoreError> {
        self.load_commands(round)?;
        Ok(self.rounds[&round].commands.as_ref().and_then(|c| c.2))
    }
    fn version(&self) -> Option<u64> {
        Some(self.writes)
    }
    /// Changes on own writes that move a timer, and at least every cache
    /// period (another client may have written): the driver then looks again.
    fn timer_version(&self) -> Option<u64> {
        if self.max_age_ms == SOLE_WRITER {
            return Some(self.timer_writes);
        }
        Some(self.timer_writes * 1_000_000 + crate::robot::wall_ms() / self.max_age_ms.max(1))
    }
}

/// A store that remembers its first error and from then on answers empty
/// (so the robots run on offline) instead of failing: `circle-fleet` uses it
/// to give a partial report when the server dies mid-round.
pub struct FailSoft<S: Store> {
    pub inner: S,
    pub error: Option<(f64, StoreError)>,
}

impl<S: Store> FailSoft<S> {
    pub fn new(inner: S) -> Self {
        FailSoft { inner, error: None }
    }
    fn guard<T: Default>(&mut self, r: Result<T, StoreError>) -> Result<T, StoreError> {
        match r {
            Ok(v) => Ok(v),
            Err(e) => {
                if self.error.is_none() {
                    eprintln!("gesturec: {e}; continuing without the store (partial report)");
                    self.error = Some((crate::robot::wall_ms() as f64, e));
                }
                Ok(T::default())
            }
        }
    }
}

impl<S: Store> Store for FailSoft<S> {
    fn post_selection(&mut self, round: u64, rec: &SelectionRecord) -> Result<(), StoreError> {
        if self.error.is_some() {
            return Ok(());
        }
        let r = self.inner.post_selection(round, rec);
        self.guard(r)
    }
    fn selections(&mut self, round: u64) -> Result<Vec<SelectionRecord>, StoreError> {
        if self.error.is_some() {
            return Ok(Vec::new());
        }
        let r = self.inner.selections(round);
        self.guard(r)
    }
    fn post_command(&mut self, round: u64, rec: &CommandRecord) -> Result<(), StoreError> {
        if self.error.is_some() {
            return Ok(());
        }
        let r = self.inner.post_command(round, rec);
        self.guard(r)
    }
    fn commands(&mut self, round: u64) -> Result<Vec<CommandRecord>, StoreError> {
        if self.error.is_some() {
            return Ok(Vec::new());
        }
        let r = self.inner.commands(round);
        self.guard(r)
    }
    fn post_decision(&mut self, d: &Decision) -> Result<(), StoreError> {
        if self.error.is_some() {
            return Ok(());
        }
        let r = self.inner.post_decision(d);
        self.guard(r)
    }
    fn decision(&mut self, round: u64) -> Result<Option<Decision>, StoreError> {
        if self.error.is_some() {
            return Ok(None);
        }
        let r = self.inner.decision(round);
        self.guard(r)
    }
    fn earliest_selected(&mut self, round: u64) -> Result<Option<(f64, String)>, StoreError> {
        if self.error.is_some() {
            return Ok(None);
        }
        let r = self.inner.earliest_selected(round);
        self.guard(r)
    }
    fn first_selected_t(&mut self, round: u64) -> Result<Option<f64>, StoreError> {
        if self.error.is_some() {
            return Ok(None);
        }
        let r = self.inner.first_selected_t(round);
        self.guard(r)
    }
    fn earliest_command(&mut self, round: u64) -> Result<Option<f64>, StoreError> {
        if self.error.is_some() {
            return Ok(None);
        }
        let r = self.inner.earliest_command(round);
        self.guard(r)
    }
    fn version(&self) -> Option<u64> {
        self.inner.version()
    }
    fn timer_version(&self) -> Option<u64> {
        self.inner.timer_version()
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
            votes: None,
            command_started: None,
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
