//! CLI: the `circle`, `circle-robot`, `circle-fleet`, `circle-synth` and
//! `circle-eval` subcommands, flattened into the `gesturec` binary (and the
//! crate's own `gesturec-circle` binary).
//!
//! Takes: command-line arguments and the files they name, within size and
//! line-length limits. Gives: JSON reports on stdout or in a file (written to
//! a temporary file and renamed), bad frames on stderr with their position,
//! coded messages (C01xx rejected input, C02xx usage, I/O and store errors,
//! listed in docs/circle.md) and exit codes 0 (ok), 1 (input rejected), 2
//! (usage or I/O error, e.g. the store is unreachable). Never: panics on
//! outside input, overwrites one of its inputs, sleeps unboundedly on a frame
//! time, or talks to a store other than the one given.

use crate::arena::{synthesize, Layout, Scenario, Sensor};
use crate::command::Direction;
use crate::config::Config;
use crate::input::{self, Arena, InputError, RobotInput};
use crate::input::{Frame, Skipped};
use crate::robot::{run_live, run_live_stream, run_robots, wall_ms, Pacing};
use crate::store::{MemoryStore, RedisStore, Store};
use clap::{Args, Subcommand, ValueEnum};
use serde_json::{json, Value};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Decide which robots the user circled and the command they were given,
    /// from every robot's face and hand tracks (arena JSON and/or one JSON-lines
    /// file per robot). Prints JSON: `selected`, `command`, and per robot its
    /// decision, readings, timestamped state transitions and skipped frames.
    Circle(CircleArgs),
    /// Run ONE robot as its own process against a shared Redis store, paced in
    /// real time on the shared time base; prints that robot's JSON report.
    CircleRobot(CircleRobotArgs),
    /// Run N robots as tasks of ONE process against one shared store (Redis),
    /// paced in real time on the shared time base, and measure the round:
    /// from the last frame before the decision to every robot knowing the
    /// group and the command. Robots come from a synthesized arena (or
    /// --arena); --kill stops robots mid-round.
    CircleFleet(CircleFleetArgs),
    /// Synthesize a seeded arena: a user circling some robots and pointing
    /// left or right, seen by pinhole cameras low on every robot.
    CircleSynth(CircleSynthArgs),
    /// Measure the figures reported in docs/circle.md over seeded synthesized
    /// trials (thesis protocol, 20 robots, 100 robots).
    CircleEval(CircleEvalArgs),
}

/// Timer intervals of the agreement protocol (section 4.3.6).
#[derive(Args, Debug, Clone)]
pub struct TimerArgs {
    /// Seconds from the first "selected" record during which other robots may
    /// still declare themselves selected.
    #[arg(long, default_value_t = 1.0)]
    pub selection_interval: f64,
    /// Seconds from the first command reading during which other readings are
    /// still counted in the vote.
    #[arg(long, default_value_t = 1.5)]
    pub command_interval: f64,
    /// Seconds in read-command without any reading before giving up (no command).
    #[arg(long, default_value_t = 6.0)]
    pub command_timeout: f64,
    /// Seconds a selected robot works before returning to face finding.
    #[arg(long, default_value_t = 3.0)]
    pub work_time: f64,
}

impl TimerArgs {
    pub fn config(&self) -> Result<Config, String> {
        for (n, v) in [
            ("--selection-interval", self.selection_interval),
            ("--command-interval", self.command_interval),
            ("--command-timeout", self.command_timeout),
            ("--work-time", self.work_time),
        ] {
            if !(v.is_finite() && (0.0..=3600.0).contains(&v)) {
                return Err(format!("{n} must be between 0 and 3600 seconds"));
            }
        }
        Ok(Config {
            selection_interval: self.selection_interval,
            command_interval: self.command_interval,
            command_timeout: self.command_timeout,
            work_time: self.work_time,
            ..Config::default()
        })
    }
}

#[derive(Args, Debug)]
pub struct CircleArgs {
    /// Arena JSON (format "gesturec-circle", version 1). Optional when every
    /// robot is given with --robot.
    pub arena: Option<PathBuf>,
    /// A robot's JSON-lines stream, as ID=FILE (one frame object per line);
    /// may be repeated; added to the robots of ARENA.
    #[arg(long = "robot", value_name = "ID=FILE")]
    pub robots: Vec<String>,
    /// Where robots post and read their records: `memory` (in-process, the
    /// default) or a Redis URL such as redis://127.0.0.1:6379.
    #[arg(long, default_value = "memory")]
    pub store: String,
    /// Key namespace in a Redis store (default: a fresh name per run).
    #[arg(long)]
    pub round: Option<String>,
    /// Write the JSON report here instead of stdout.
    #[arg(short = 'o', long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub timers: TimerArgs,
    #[command(flatten)]
    pub limits: LimitArgs,
}

#[derive(Args, Debug)]
pub struct CircleRobotArgs {
    /// This robot's id (letters, digits, '-', '_', '.').
    #[arg(long)]
    pub id: String,
    /// Redis URL of the shared store, e.g. redis://127.0.0.1:6379 (or `memory`
    /// to run the robot alone).
    #[arg(long)]
    pub store: String,
    /// Name of the round: the key namespace shared by the robots of one run.
    #[arg(long)]
    pub round: String,
    /// This robot's JSON-lines frames; `-` reads standard input.
    #[arg(long)]
    pub input: PathBuf,
    /// Replay speed: frame time t is processed t/SPEED seconds after the
    /// shared epoch (1 = real time; tests use more).
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
    /// Wall-clock milliseconds to wait past a timer before reading the store.
    #[arg(long, default_value_t = 150)]
    pub grace_ms: u64,
    /// Seconds (time base) to keep listening after the input ends.
    #[arg(long, default_value_t = 8.0)]
    pub linger: f64,
    /// Expiry of this round's keys in the store, in seconds.
    #[arg(long, default_value_t = 600)]
    pub ttl: u64,
    /// Connection and command timeout in milliseconds.
    #[arg(long, default_value_t = 2000)]
    pub timeout_ms: u64,
    /// Wall-clock epoch (Unix ms) of time 0; default: the first robot of the
    /// round sets it to its start time and the others read it from the store.
    #[arg(long)]
    pub epoch_ms: Option<u64>,
    /// The robots of the round, comma-separated: records of any other robot
    /// in the store are refused (and reported).
    #[arg(long)]
    pub roster: Option<String>,
    /// A frame more than this many seconds ahead of the shared clock is
    /// skipped and reported (instead of sleeping until it is due).
    #[arg(long, default_value_t = 600.0)]
    pub max_ahead: f64,
    /// Write the JSON report here instead of stdout.
    #[arg(short = 'o', long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub timers: TimerArgs,
    #[command(flatten)]
    pub limits: LimitArgs,
}

#[derive(Args, Debug)]
pub struct CircleFleetArgs {
    /// Number of robots (a synthesized arena: 4 = the thesis layout, more =
    /// arcs of up to 50 robots, 25 cm apart, the user circling a block).
    #[arg(long, default_value_t = 1000)]
    pub robots: usize,
    /// Use this arena instead of synthesizing one (--robots is then ignored).
    #[arg(long)]
    pub arena: Option<PathBuf>,
    /// The shared store: a Redis URL such as redis://127.0.0.1:6379, or
    /// `memory` (in-process, for comparison).
    #[arg(long)]
    pub store: String,
    /// Key namespace of the round (default: a fresh name).
    #[arg(long)]
    pub round: Option<String>,
    /// Seed and tracker noise of the synthesized arena.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    #[arg(long, default_value_t = 3.0)]
    pub noise: f64,
    /// Frame rate of the synthesized trackers (Hz).
    #[arg(long, default_value_t = 15.0)]
    pub rate: f64,
    /// Replay speed (1 = real time).
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
    /// Stop robot ID at time T of the shared time base (no more frames or
    /// timers): ID@T, may be repeated.
    #[arg(long = "kill", value_name = "ID@T")]
    pub kill: Vec<String>,
    /// Reads of a round are reused for this many ms (or until this process
    /// writes): one read serves every robot due at the same time.
    #[arg(long, default_value_t = 20)]
    pub cache_ms: u64,
    /// Expiry of this round's keys in the store, in seconds (1 to 2592000).
    #[arg(long, default_value_t = 600)]
    pub ttl: u64,
    /// Connection and command timeout in milliseconds.
    #[arg(long, default_value_t = 2000)]
    pub timeout_ms: u64,
    /// Write the JSON report here instead of stdout.
    #[arg(short = 'o', long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub timers: TimerArgs,
    #[command(flatten)]
    pub limits: LimitArgs,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum CommandArg {
    Left,
    Right,
}

#[derive(Args, Debug)]
pub struct CircleSynthArgs {
    /// Seed of the simulation (same seed, same arena).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Robot layout: `thesis` (4 side by side), `20`, `100`, or
    /// ROWSxCOLS:R0:DR:DPHI (metres, radians).
    #[arg(long, default_value = "thesis")]
    pub layout: String,
    /// Circled rows, inclusive, 1-based: A-B or A.
    #[arg(long, default_value = "1")]
    pub rows: String,
    /// Circled columns (robot 1 is farthest to the user's left), inclusive,
    /// 1-based: A-B or A.
    #[arg(long, default_value = "2-3")]
    pub cols: String,
    /// Which side the user points to, in the user's own left/right.
    #[arg(long, value_enum, default_value = "left")]
    pub command: CommandArg,
    /// Tracker pixel noise (Gaussian sigma, px).
    #[arg(long, default_value_t = 3.0)]
    pub noise: f64,
    /// Probability that the hand (and, separately, the face) is not found in a frame.
    #[arg(long, default_value_t = 0.05)]
    pub dropout: f64,
    /// Probability that the hand tracker reports the face instead of the hand.
    #[arg(long, default_value_t = 0.005)]
    pub outliers: f64,
    /// Probability that the face detector fires somewhere else.
    #[arg(long, default_value_t = 0.0)]
    pub face_outliers: f64,
    /// Tracker frame rate (Hz; default 30, or with --hard drawn from the seed
    /// in 10-30 as by `circle-eval --hard`).
    #[arg(long)]
    pub rate: Option<f64>,
    /// Camera height above the floor (m).
    #[arg(long, default_value_t = 0.3)]
    pub camera_height: f64,
    /// The harder arena of `circle-eval --hard` for this seed: tracker (10 %
    /// dropped detections, 2 % outliers, frame rate and camera height drawn
    /// from the seed) and user (1-1.5 turns, varying size and eccentricity,
    /// pauses); --noise, --rate and --command still apply.
    #[arg(long)]
    pub hard: bool,
    /// Seconds the user waits after circling before pointing.
    #[arg(long, default_value_t = 1.3)]
    pub wait: f64,
    /// Write the arena JSON here (default stdout).
    #[arg(short = 'o', long)]
    pub out: Option<PathBuf>,
    /// Also write one JSON-lines file per robot (ID.jsonl) into this directory.
    #[arg(long)]
    pub jsonl_dir: Option<PathBuf>,
    /// Include the ground truth under a top-level "truth" key.
    #[arg(long)]
    pub truth: bool,
    /// Vary the arena, KEY=VALUE (the `arena.` keys of `circle-eval --set`:
    /// ar, bias_u, bias_v, image=WxH, hfov, distance and spacing (the thesis
    /// row only: with --layout thesis), turn=A-B, stamp_jitter, burst, burst_len=A-B);
    /// may be repeated.
    #[arg(long = "variant", value_name = "KEY=VALUE")]
    pub variant: Vec<String>,
}

#[derive(Args, Debug)]
pub struct CircleEvalArgs {
    /// Seed of the evaluation.
    #[arg(long, default_value_t = 2012)]
    pub seed: u64,
    /// Tracker pixel noise (Gaussian sigma, px).
    #[arg(long, default_value_t = 3.0)]
    pub noise: f64,
    /// Trials per selection of the thesis protocol (the thesis ran 5).
    #[arg(long, default_value_t = 5)]
    pub per_case: usize,
    /// Trials with 20 robots (0 skips).
    #[arg(long, default_value_t = 50)]
    pub trials_20: usize,
    /// Trials with 100 robots (0 skips).
    #[arg(long, default_value_t = 50)]
    pub trials_100: usize,
    /// Frame rate of the synthesized trackers (Hz; default 30, or 10-30 per
    /// trial with --hard).
    #[arg(long)]
    pub rate: Option<f64>,
    /// Harder arenas: 10 % dropped detections, 2 % outliers, camera heights
    /// 0.2-1.0 m, 1-1.5 turns of varying size and eccentricity, hesitations.
    #[arg(long)]
    pub hard: bool,
    /// Override a pipeline parameter (see docs/circle.md), KEY=VALUE; may
    /// be repeated (used for the documented sweeps). Keys `arena.KEY` vary
    /// the synthesized arenas instead: `arena.ar` (AR(1) noise per frame),
    /// `arena.bias_u`/`arena.bias_v` (hand box offset, face sizes),
    /// `arena.image=WxH`, `arena.hfov` (degrees), `arena.distance` (m, thesis
    /// row), `arena.spacing` (m, thesis row), `arena.turn=A-B` (s per turn), `arena.stamp_jitter` (s),
    /// `arena.burst` (hand dropout bursts per frame), `arena.burst_len=A-B`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Also write the full report as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

fn fail(code: u8, msg: impl std::fmt::Display) -> ExitCode {
    eprintln!("gesturec: {msg}");
    ExitCode::from(code)
}

/// Write the report: to stdout, or to a temporary file next to OUT renamed
/// over it at the end (a reader never sees half a report; a device or pipe is
/// written directly, a link followed: `gesturec_fsio`).
fn write_out(out: &Option<PathBuf>, v: &Value) -> Result<(), String> {
    let text = serde_json::to_string_pretty(v).map_err(|e| e.to_string())? + "\n";
    match out {
        Some(p) => gesturec_fsio::write_file(p, text.as_bytes()).map_err(|e| {
            format!(
                "C0202 cannot write {}: {}",
                p.display(),
                gesturec_fsio::create_problem(p, &e)
            )
        }),
        None => {
            use std::io::Write;
            std::io::stdout()
                .write_all(text.as_bytes())
                .map_err(|e| format!("C0202 cannot write the report to stdout: {e}"))
        }
    }
}

/// Limits on what is read (a huge or endless input must not exhaust memory).
#[derive(Args, Debug, Clone)]
pub struct LimitArgs {
    /// Largest input file accepted, in MiB.
    #[arg(long, default_value_t = 512)]
    pub max_input_mb: u64,
    /// Longest JSON-lines line accepted, in KiB.
    #[arg(long, default_value_t = 1024)]
    pub max_line_kb: u64,
}

impl LimitArgs {
    fn input_bytes(&self) -> u64 {
        self.max_input_mb.saturating_mul(1 << 20)
    }
    fn line_bytes(&self) -> usize {
        self.max_line_kb
            .saturating_mul(1 << 10)
            .min(usize::MAX as u64) as usize
    }
}

/// Why a subcommand stops: input rejected (exit 1) or usage / I/O (exit 2).
enum Stop {
    Rejected(String),
    Io(String),
}

impl Stop {
    fn exit(self) -> ExitCode {
        match self {
            Stop::Rejected(m) => fail(1, format!("input rejected: {m}")),
            Stop::Io(m) => fail(2, m),
        }
    }
}

/// "C0101 msg" about FILE -> "C0101 FILE: msg".
fn locate(e: &InputError, file: &str) -> String {
    match e.0.split_once(' ') {
        Some((code, rest)) if code.starts_with('C') => format!("{code} {file}: {rest}"),
        _ => format!("{file}: {}", e.0),
    }
}

/// -o must not name one of the inputs (compared as files: device and inode).
fn check_out(out: &Option<PathBuf>, inputs: &[&std::path::Path]) -> Result<(), Stop> {
    let Some(o) = out else { return Ok(()) };
    for i in inputs {
        if i.as_os_str() != "-" && gesturec_fsio::same_file(o, i) {
            return Err(Stop::Io(format!(
                "C0203 -o {} is the input file {}: writing it would destroy the input; choose another output",
                o.display(),
                i.display()
            )));
        }
    }
    Ok(())
}

/// Read a whole input (a file or `-` for stdin) within the size limit, as
/// UTF-8; JSON-lines inputs also get their line length checked.
fn read_input(p: &std::path::Path, lim: &LimitArgs, lines: bool) -> Result<String, Stop> {
    use std::io::Read;
    let name = if p.as_os_str() == "-" {
        "stdin".to_string()
    } else {
        p.display().to_string()
    };
    let cap = lim.input_bytes();
    let too_big = |n: u64| {
        Stop::Rejected(format!(
            "C0114 {name}: {n} bytes is more than --max-input-mb {} MiB: raise --max-input-mb if the input is right",
            lim.max_input_mb
        ))
    };
    let mut bytes = Vec::new();
    if p.as_os_str() == "-" {
        std::io::stdin()
            .take(cap.saturating_add(1))
            .read_to_end(&mut bytes)
            .map_err(|e| Stop::Io(format!("C0201 cannot read stdin: {e}")))?;
    } else {
        let f = std::fs::File::open(p)
            .map_err(|e| Stop::Io(format!("C0201 cannot read {name}: {e}")))?;
        if let Ok(m) = f.metadata() {
            if m.len() > cap {
                return Err(too_big(m.len()));
            }
            // One allocation of the right size, not a doubling of 64 MB.
            bytes.reserve_exact(m.len() as usize + 1);
        }
        f.take(cap.saturating_add(1))
            .read_to_end(&mut bytes)
            .map_err(|e| Stop::Io(format!("C0201 cannot read {name}: {e}")))?;
    }
    if bytes.len() as u64 > cap {
        return Err(too_big(bytes.len() as u64));
    }
    // A leading UTF-8 byte order mark (Windows editors) is no part of the input.
    if bytes.starts_with(gesturec_fsio::BOM) {
        bytes.drain(..gesturec_fsio::BOM.len());
    }
    let text = input::utf8_text(bytes).map_err(|e| Stop::Rejected(locate(&e, &name)))?;
    if lines {
        let max = lim.line_bytes();
        if let Some((k, l)) = text.lines().enumerate().find(|(_, l)| l.len() > max) {
            return Err(Stop::Rejected(format!(
                "C0113 {name}: line {} is {} bytes, longer than --max-line-kb {} KiB: raise --max-line-kb if the input is right",
                k + 1,
                l.len(),
                lim.max_line_kb
            )));
        }
    }
    Ok(text)
}

fn report_skipped(r: &RobotInput) {
    for s in &r.skipped {
        match s.line {
            Some(l) => eprintln!(
                "gesturec: robot {} frame {} (line {l}): skipped: {}",
                r.id, s.index, s.reason
            ),
            None => eprintln!(
                "gesturec: robot {} frames[{}]: skipped: {}",
                r.id, s.index, s.reason
            ),
        }
    }
}

fn load(args: &CircleArgs) -> Result<Vec<RobotInput>, Stop> {
    let mut robots = Vec::new();
    let mut files: Vec<&std::path::Path> = Vec::new();
    if let Some(p) = &args.arena {
        files.push(p.as_path());
        let text = read_input(p, &args.limits, false)?;
        match input::parse_arena(&text) {
            Ok(Arena { robots: rs, .. }) => robots.extend(rs),
            Err(e) => return Err(Stop::Rejected(locate(&e, &p.display().to_string()))),
        }
    }
    let mut seen: std::collections::HashSet<String> = robots.iter().map(|r| r.id.clone()).collect();
    for spec in &args.robots {
        let Some((id, file)) = spec.split_once('=') else {
            return Err(Stop::Io(format!(
                "C0204 --robot expects ID=FILE, got {spec:?}"
            )));
        };
        if let Err(e) = input::validate_id(id) {
            return Err(Stop::Rejected(format!("C0107 --robot {spec}: {e}")));
        }
        if !seen.insert(id.to_string()) {
            return Err(Stop::Rejected(format!(
                "C0108 --robot {spec}: duplicate robot id {id:?}"
            )));
        }
        let path = std::path::Path::new(file);
        files.push(path);
        let text = read_input(path, &args.limits, true)?;
        robots.push(input::parse_jsonl(id, &text));
    }
    check_out(&args.out, &files)?;
    if robots.is_empty() {
        if let Some(p) = &args.arena {
            return Err(Stop::Rejected(format!(
                "C0112 {}: the arena has no robots",
                p.display()
            )));
        }
        return Err(Stop::Io(
            "C0204 no robots: give ARENA.json and/or --robot ID=FILE".into(),
        ));
    }
    Ok(robots)
}

fn open_store(
    spec: &str,
    round: &str,
    ttl: u64,
    timeout_ms: u64,
) -> Result<Box<dyn Store>, String> {
    if spec == "memory" {
        return Ok(Box::new(MemoryStore::new()));
    }
    if !(spec.starts_with("redis://")
        || spec.starts_with("rediss://")
        || spec.starts_with("redis+unix://"))
    {
        return Err(format!(
            "C0205 --store must be `memory` or a redis:// URL, got {:?}",
            crate::store::redact_url(spec)
        ));
    }
    RedisStore::connect(spec, round, ttl, Duration::from_millis(timeout_ms.max(1)))
        .map(|s| Box::new(s) as Box<dyn Store>)
        .map_err(|e| e.to_string())
}

/// Times a record of these robots' round may carry: the span of their frames,
/// with an hour of slack on either side.
fn time_window(robots: &[RobotInput]) -> Option<(f64, f64)> {
    let lo = robots
        .iter()
        .filter_map(|r| r.frames.first().map(|f| f.t))
        .fold(f64::INFINITY, f64::min);
    let hi = robots
        .iter()
        .filter_map(|r| r.frames.last().map(|f| f.t))
        .fold(f64::NEG_INFINITY, f64::max);
    (lo.is_finite() && hi.is_finite()).then_some((lo - 3600.0, hi + 3600.0))
}

fn circle(args: CircleArgs) -> ExitCode {
    let cfg = match args.timers.config() {
        Ok(c) => c,
        Err(e) => return fail(2, e),
    };
    let robots = match load(&args) {
        Ok(r) => r,
        Err(stop) => return stop.exit(),
    };
    for r in &robots {
        report_skipped(r);
    }
    let round = args
        .round
        .clone()
        .unwrap_or_else(|| format!("circle-{}-{}", std::process::id(), wall_ms()));
    let inner = match open_store(&args.store, &round, 600, 2000) {
        Ok(s) => s,
        Err(e) => return fail(2, e),
    };
    // Records read back are checked (a shared store can hold forged ones),
    // and a store that fails mid-round gives a partial report (exit 2).
    let check = crate::store::RecordCheck {
        roster: Some(robots.iter().map(|r| r.id.clone()).collect()),
        t_window: time_window(&robots),
    };
    // All robots run in this process in time order, the only writer of the
    // round's namespace: its reads are cached and kept up to date by its writes.
    let mut store =
        crate::store::FailSoft::new(crate::store::CachedStore::sole_writer(inner, check));
    let run = match run_robots(&robots, &cfg, &mut store) {
        Ok(r) => r,
        Err(e) => return fail(2, e),
    };
    let mut rep = run.report();
    if let Some(m) = rep.as_object_mut() {
        m.insert("refused_records".into(), json!(store.inner.refused));
        m.insert(
            "store_error".into(),
            json!(store.error.as_ref().map(|e| e.1.to_string())),
        );
    }
    let code = if store.error.is_some() { 2 } else { 0 };
    let written = write_out(&args.out, &rep);
    // The process ends here (`run` is only called by the binaries' main):
    // the frames, robots and report of a large arena are left to the OS
    // instead of being freed piece by piece.
    std::mem::forget((robots, run, rep));
    match written {
        Ok(()) if code == 0 => ExitCode::SUCCESS,
        Ok(()) => ExitCode::from(code),
        Err(e) => fail(2, e),
    }
}

fn circle_robot(args: CircleRobotArgs) -> ExitCode {
    let cfg = match args.timers.config() {
        Ok(c) => c,
        Err(e) => return fail(2, e),
    };
    if let Err(e) = input::validate_id(&args.id) {
        return fail(1, format!("input rejected: C0107 --id {:?}: {e}", args.id));
    }
    if !(args.speed.is_finite() && args.speed > 0.0 && args.speed <= 1000.0) {
        return fail(2, "C0204 --speed must be in (0, 1000]");
    }
    if !(args.linger.is_finite() && (0.0..=3600.0).contains(&args.linger)) {
        return fail(2, "C0204 --linger must be between 0 and 3600 seconds");
    }
    if !(1..=2_592_000).contains(&args.ttl) {
        return fail(
            2,
            format!(
                "C0204 --ttl {} is out of range: give 1 to 2592000 seconds",
                args.ttl
            ),
        );
    }
    if !(args.max_ahead.is_finite() && args.max_ahead > 0.0) {
        return fail(2, "C0204 --max-ahead must be a positive number of seconds");
    }
    if let Err(stop) = check_out(&args.out, &[args.input.as_path()]) {
        return stop.exit();
    }
    // Connect first: an unreachable store is an error before anything is read.
    let inner: Box<dyn Store> = match args.store.as_str() {
        "memory" => Box::new(MemoryStore::new()),
        spec => match open_store(spec, &args.round, args.ttl, args.timeout_ms) {
            Ok(s) => s,
            Err(e) => return fail(2, e),
        },
    };
    let now = wall_ms();
    let epoch_ms = match (args.epoch_ms, args.store.as_str()) {
        (Some(e), _) => {
            if e.abs_diff(now) > 86_400_000 {
                return fail(
                    2,
                    format!(
                        "C0204 --epoch-ms {e} is not within a day of now ({now}): give a Unix time in ms"
                    ),
                );
            }
            e
        }
        (None, "memory") => now,
        (None, spec) => {
            // The epoch lives in the store so every robot of the round shares it.
            match RedisStore::connect(
                spec,
                &args.round,
                args.ttl,
                Duration::from_millis(args.timeout_ms.max(1)),
            )
            .and_then(|mut s| s.epoch(now))
            {
                Ok(e) => e,
                Err(e) => return fail(2, e),
            }
        }
    };
    let pacing = Pacing {
        epoch_ms,
        speed: args.speed,
        grace_ms: args.grace_ms,
        linger: args.linger,
    };
    let roster: Option<std::collections::HashSet<String>> = args.roster.as_ref().map(|r| {
        r.split(',')
            .map(|x| x.trim().to_string())
            .filter(|x| !x.is_empty())
            .chain(std::iter::once(args.id.clone()))
            .collect()
    });
    // Frames may not lie further ahead of the shared clock than --max-ahead:
    // a frame at t = 1e9 would otherwise put the robot to sleep for decades.
    let max_ahead = args.max_ahead;
    let speed = args.speed;
    let ahead = move |t: f64| -> Option<String> {
        let due = epoch_ms as f64 + t.max(0.0) * 1000.0 / speed;
        let lead = (due - wall_ms() as f64) / 1000.0;
        (lead > max_ahead).then(|| {
            format!(
                "C0302 frame time {t} is {lead:.0} s ahead of the shared clock (more than --max-ahead {max_ahead} s): skipped"
            )
        })
    };
    let (robot, skipped, store_error, refused, stream_error) = if args.input.as_os_str() == "-" {
        // Live: frames are processed as they arrive on standard input.
        let mut stream = StdinFrames {
            id: args.id.clone(),
            line: 0,
            index: 0,
            last_t: None,
            skipped: Vec::new(),
            max_line: args.limits.line_bytes(),
            max_line_kb: args.limits.max_line_kb,
            error: None,
            ahead: Box::new(ahead),
        };
        let check = crate::store::RecordCheck {
            roster,
            t_window: None,
        };
        let mut store =
            crate::store::FailSoft::new(crate::store::CachedStore::new(inner, 0, check));
        let r = run_live_stream(&args.id, &mut stream, &cfg, &mut store, &pacing);
        let err = store.error.as_ref().map(|e| e.1.to_string());
        (r, stream.skipped, err, store.inner.refused, stream.error)
    } else {
        let text = match read_input(&args.input, &args.limits, true) {
            Ok(t) => t,
            Err(stop) => return stop.exit(),
        };
        let mut input = input::parse_jsonl(&args.id, &text);
        // Drop frames too far ahead (reported like any bad frame).
        let mut kept = Vec::with_capacity(input.frames.len());
        for (k, f) in input.frames.iter().enumerate() {
            match ahead(f.t) {
                Some(reason) => input.skipped.push(Skipped {
                    index: k,
                    line: None,
                    reason,
                }),
                None => kept.push(*f),
            }
        }
        input.frames = kept;
        report_skipped(&input);
        let check = crate::store::RecordCheck {
            roster,
            t_window: time_window(std::slice::from_ref(&input)),
        };
        let mut store =
            crate::store::FailSoft::new(crate::store::CachedStore::new(inner, 0, check));
        let r = run_live(&input, &cfg, &mut store, &pacing);
        let err = store.error.as_ref().map(|e| e.1.to_string());
        (r, input.skipped, err, store.inner.refused, None)
    };
    if let Some(e) = stream_error {
        return fail(1, format!("input rejected: {e}"));
    }
    let robot = match robot {
        Ok(r) => r,
        Err(e) => return fail(2, e),
    };
    let mut rep = robot.report(&skipped);
    if let Some(m) = rep.as_object_mut() {
        m.insert("round_name".into(), json!(args.round));
        m.insert("refused_records".into(), json!(refused));
        m.insert("store_error".into(), json!(store_error));
    }
    let code = if store_error.is_some() { 2 } else { 0 };
    match write_out(&args.out, &rep) {
        Ok(()) if code == 0 => ExitCode::SUCCESS,
        Ok(()) => ExitCode::from(code),
        Err(e) => fail(2, e),
    }
}

/// JSON-lines frames read from standard input one line at a time (each
/// within the line limit, as UTF-8); bad lines are reported on stderr as they
/// come and kept for the report. A line over the limit or invalid UTF-8 stops
/// the stream with `error` (the input is rejected).
struct StdinFrames {
    id: String,
    line: usize,
    index: usize,
    last_t: Option<f64>,
    skipped: Vec<Skipped>,
    max_line: usize,
    max_line_kb: u64,
    error: Option<String>,
    ahead: Box<dyn Fn(f64) -> Option<String>>,
}

impl Iterator for StdinFrames {
    type Item = Frame;
    fn next(&mut self) -> Option<Frame> {
        use std::io::{BufRead, Read};
        // Bounded: stops at end of input, on a read error or on a bad line.
        loop {
            let mut raw = Vec::new();
            let stdin = std::io::stdin();
            let lock = stdin.lock();
            match lock
                .take(self.max_line as u64 + 2)
                .read_until(b'\n', &mut raw)
            {
                Ok(0) | Err(_) => return None,
                Ok(_) => {}
            }
            self.line += 1;
            let body = raw.strip_suffix(b"\n").unwrap_or(&raw);
            let body = body.strip_suffix(b"\r").unwrap_or(body);
            if body.len() > self.max_line {
                self.error = Some(format!(
                    "C0113 stdin: line {} is longer than --max-line-kb {} KiB: raise --max-line-kb if the input is right",
                    self.line, self.max_line_kb
                ));
                return None;
            }
            let buf = match std::str::from_utf8(body) {
                Ok(b) => b.to_string(),
                Err(e) => {
                    self.error = Some(format!(
                        "C0111 stdin: invalid UTF-8 at line {} column {}",
                        self.line,
                        e.valid_up_to() + 1
                    ));
                    return None;
                }
            };
            if buf.trim().is_empty() {
                continue;
            }
            let index = self.index;
            self.index += 1;
            let parsed = input::parse_strict(&input::sanitize_non_finite(&buf))
                .map_err(|e| format!("line is not valid JSON: {e}"))
                .and_then(|v| input::parse_frame(&v, self.last_t))
                .and_then(|f| match (self.ahead)(f.t) {
                    Some(r) => Err(r),
                    None => Ok(f),
                });
            match parsed {
                Ok(f) => {
                    self.last_t = Some(f.t);
                    return Some(f);
                }
                Err(reason) => {
                    eprintln!(
                        "gesturec: robot {} frame {} (line {}): skipped: {}",
                        self.id, index, self.line, reason
                    );
                    self.skipped.push(Skipped {
                        index,
                        line: Some(self.line),
                        reason,
                    });
                }
            }
        }
    }
}

fn parse_range(s: &str, n: usize, what: &str) -> Result<(usize, usize), String> {
    let (a, b) = match s.split_once('-') {
        Some((a, b)) => (a.trim().parse::<usize>(), b.trim().parse::<usize>()),
        None => (s.trim().parse::<usize>(), s.trim().parse::<usize>()),
    };
    match (a, b) {
        (Ok(a), Ok(b)) if a >= 1 && a <= b && b <= n => Ok((a - 1, b - 1)),
        _ => Err(format!(
            "--{what} {s:?}: expected A-B with 1 <= A <= B <= {n}"
        )),
    }
}

pub fn parse_layout(s: &str) -> Result<Layout, String> {
    match s {
        "thesis" | "4" => return Ok(Layout::thesis()),
        "20" => return Ok(Layout::twenty()),
        "100" => return Ok(Layout::hundred()),
        _ => {}
    }
    let bad = || format!("--layout {s:?}: expected thesis, 20, 100 or ROWSxCOLS:R0:DR:DPHI");
    let parts: Vec<&str> = s.split(':').collect();
    if parts.len() != 4 {
        return Err(bad());
    }
    let (r, c) = parts[0].split_once('x').ok_or_else(bad)?;
    let rows: usize = r.parse().map_err(|_| bad())?;
    let cols: usize = c.parse().map_err(|_| bad())?;
    let nums: Vec<f64> = parts[1..]
        .iter()
        .map(|x| x.parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| bad())?;
    if rows == 0
        || cols == 0
        || rows * cols > 10_000
        || nums.iter().any(|x| !x.is_finite() || *x <= 0.0)
    {
        return Err(bad());
    }
    Ok(Layout {
        rows,
        cols,
        r0: nums[0],
        dr: nums[1],
        dphi: nums[2],
    })
}

fn circle_synth(args: CircleSynthArgs) -> ExitCode {
    let layout = match parse_layout(&args.layout) {
        Ok(l) => l,
        Err(e) => return fail(2, e),
    };
    let rows = match parse_range(&args.rows, layout.rows, "rows") {
        Ok(r) => r,
        Err(e) => return fail(2, e),
    };
    let cols = match parse_range(&args.cols, layout.cols, "cols") {
        Ok(r) => r,
        Err(e) => return fail(2, e),
    };
    for (n, v) in [
        ("--dropout", args.dropout),
        ("--outliers", args.outliers),
        ("--face-outliers", args.face_outliers),
    ] {
        if !(0.0..=1.0).contains(&v) {
            return fail(2, format!("{n} must be a probability"));
        }
    }
    if !(args.noise.is_finite() && args.noise >= 0.0 && args.wait.is_finite() && args.wait >= 0.0) {
        return fail(2, "--noise and --wait must be non-negative");
    }
    let rate_ok = args
        .rate
        .is_none_or(|r| r.is_finite() && (1.0..=240.0).contains(&r));
    let height_ok = args.camera_height.is_finite() && (0.05..=3.0).contains(&args.camera_height);
    if !(rate_ok && height_ok) {
        return fail(2, "--rate must be 1-240 Hz and --camera-height 0.05-3 m");
    }
    let sensor = Sensor {
        noise_px: args.noise,
        hand_dropout: args.dropout,
        face_dropout: args.dropout,
        outlier_rate: args.outliers,
        face_outlier_rate: args.face_outliers,
        rate_hz: args.rate.unwrap_or(30.0),
        camera_height: args.camera_height,
        ..Sensor::default()
    };
    let mut variant = crate::eval::Variant::default();
    for kv in &args.variant {
        if let Err(e) = variant.set(kv) {
            return fail(2, e);
        }
    }
    let sensor = if args.hard {
        crate::eval::Spec {
            noise_px: args.noise,
            rate_hz: args.rate,
            hard: true,
            variant: crate::eval::Variant::default(),
        }
        .draw(args.seed)
        .0
    } else {
        sensor
    };
    let mut sensor = sensor;
    let mut user = if args.hard {
        crate::arena::UserModel::hard()
    } else {
        crate::arena::UserModel::default()
    };
    variant.apply(&mut sensor, &mut user);
    let layout =
        if (variant.distance.is_some() || variant.spacing.is_some()) && args.layout == "thesis" {
            variant.thesis_layout()
        } else {
            layout
        };
    let command = match args.command {
        CommandArg::Left => Direction::Left,
        CommandArg::Right => Direction::Right,
    };
    let sc = Scenario {
        seed: args.seed,
        layout,
        sensor,
        rows,
        cols,
        command,
        wait_after_circle: args.wait,
        user,
    };
    let (arena, truth) = synthesize(&sc);
    let extra = if args.truth {
        Some(json!({"truth": truth, "scenario": sc}))
    } else {
        None
    };
    if let Some(dir) = &args.jsonl_dir {
        if let Err(e) = std::fs::create_dir_all(dir) {
            return fail(2, format!("cannot create {}: {e}", dir.display()));
        }
        for r in &arena.robots {
            let p = dir.join(format!("{}.jsonl", r.id));
            if let Err(e) = gesturec_fsio::write_file(&p, input::robot_to_jsonl(r).as_bytes()) {
                return fail(2, format!("cannot write {}: {e}", p.display()));
            }
        }
    }
    match write_out(&args.out, &input::arena_to_json(&arena, extra)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => fail(2, e),
    }
}

fn circle_eval(args: CircleEvalArgs) -> ExitCode {
    if !(args.noise.is_finite() && args.noise >= 0.0) {
        return fail(2, "--noise must be non-negative");
    }
    if let Some(r) = args.rate {
        if !(r.is_finite() && (1.0..=240.0).contains(&r)) {
            return fail(2, "--rate must be between 1 and 240 Hz");
        }
    }
    let mut cfg = Config::default();
    let mut variant = crate::eval::Variant::default();
    for kv in &args.set {
        let r = if kv.trim_start().starts_with("arena.") {
            variant.set(kv)
        } else {
            cfg.set(kv)
        };
        if let Err(e) = r {
            return fail(2, e);
        }
    }
    let spec = crate::eval::Spec {
        noise_px: args.noise,
        rate_hz: args.rate,
        hard: args.hard,
        variant,
    };
    let rep = crate::eval::full(
        args.seed,
        &spec,
        args.per_case,
        args.trials_20,
        args.trials_100,
        &cfg,
    );
    print!("{}", rep.text());
    if let Some(p) = &args.json {
        let v = serde_json::to_value(&rep).unwrap_or(Value::Null);
        if let Err(e) = write_out(&Some(p.clone()), &v) {
            return fail(2, e);
        }
    }
    ExitCode::SUCCESS
}

/// The synthesized arena of `circle-fleet --robots N`.
fn fleet_arena(n: usize, seed: u64, noise: f64, rate: f64) -> (Arena, crate::arena::Truth) {
    let (layout, rows, cols) = if n <= 4 {
        (Layout::thesis(), (0, 0), (1, 2.min(n.max(1) - 1)))
    } else {
        // Arcs of up to 25 robots over a 2-radian fan, 20 cm apart in depth;
        // the user circles a block of 2 x 4 robots near the front.
        let cols = n.min(25);
        let rows = n.div_ceil(cols);
        let lay = Layout {
            rows,
            cols,
            r0: 1.5,
            dr: 0.2,
            dphi: 0.08,
        };
        let bc = cols / 2;
        (
            lay,
            (0, 1.min(rows - 1)),
            (bc.saturating_sub(2), (bc + 1).min(cols - 1)),
        )
    };
    let sc = Scenario {
        seed,
        layout,
        sensor: Sensor {
            noise_px: noise,
            rate_hz: rate,
            ..Sensor::default()
        },
        rows,
        cols,
        command: Direction::Left,
        wait_after_circle: 1.3,
        user: crate::arena::UserModel::default(),
    };
    let (mut arena, mut truth) = synthesize(&sc);
    arena.robots.truncate(n.max(1));
    let keep: std::collections::HashSet<String> =
        arena.robots.iter().map(|r| r.id.clone()).collect();
    truth.selected.retain(|id| keep.contains(id));
    (arena, truth)
}

fn circle_fleet(args: CircleFleetArgs) -> ExitCode {
    let cfg = match args.timers.config() {
        Ok(c) => c,
        Err(e) => return fail(2, e),
    };
    if args.robots == 0 || args.robots > 100_000 {
        return fail(2, "--robots must be between 1 and 100000");
    }
    if !(args.speed.is_finite() && args.speed > 0.0 && args.speed <= 1000.0) {
        return fail(2, "--speed must be in (0, 1000]");
    }
    if !(1..=2_592_000).contains(&args.ttl) {
        return fail(
            2,
            format!(
                "C0204 --ttl {} is out of range: give 1 to 2592000 seconds",
                args.ttl
            ),
        );
    }
    if !(args.noise.is_finite()
        && args.noise >= 0.0
        && args.rate.is_finite()
        && (1.0..=240.0).contains(&args.rate))
    {
        return fail(2, "--noise must be non-negative and --rate 1-240 Hz");
    }
    let (robots, truth) = match &args.arena {
        Some(p) => {
            if let Err(stop) = check_out(&args.out, &[p.as_path()]) {
                return stop.exit();
            }
            let text = match read_input(p, &args.limits, false) {
                Ok(t) => t,
                Err(stop) => return stop.exit(),
            };
            match input::parse_arena(&text) {
                Ok(a) => (a.robots, None),
                Err(e) => return Stop::Rejected(locate(&e, &p.display().to_string())).exit(),
            }
        }
        None => {
            let (a, t) = fleet_arena(args.robots, args.seed, args.noise, args.rate);
            (a.robots, Some(t))
        }
    };
    let mut kills = Vec::new();
    for k in &args.kill {
        let Some((id, t)) = k.split_once('@') else {
            return fail(2, format!("--kill expects ID@T, got {k:?}"));
        };
        let Some(ri) = robots.iter().position(|r| r.id == id) else {
            return fail(2, format!("--kill {k:?}: no robot {id:?}"));
        };
        match t.parse::<f64>() {
            Ok(t) if t.is_finite() => kills.push((ri, t)),
            _ => return fail(2, format!("--kill {k:?}: T must be a number of seconds")),
        }
    }
    let round = args
        .round
        .clone()
        .unwrap_or_else(|| format!("fleet-{}-{}", std::process::id(), wall_ms()));
    let inner = match open_store(&args.store, &round, args.ttl, args.timeout_ms) {
        Ok(s) => s,
        Err(e) => return fail(2, e),
    };
    let t_lo = robots
        .iter()
        .filter_map(|r| r.frames.first().map(|f| f.t))
        .fold(f64::INFINITY, f64::min);
    let t_hi = robots
        .iter()
        .filter_map(|r| r.frames.last().map(|f| f.t))
        .fold(f64::NEG_INFINITY, f64::max);
    let check = crate::store::RecordCheck {
        roster: Some(robots.iter().map(|r| r.id.clone()).collect()),
        t_window: Some((t_lo - 60.0, t_hi + 3600.0)),
    };
    let mut store = crate::store::FailSoft::new(crate::store::CachedStore::new(
        inner,
        args.cache_ms.max(1),
        check,
    ));
    // Start a little ahead so the first frames are not late.
    let epoch_ms = wall_ms() + 300 - (t_lo.max(0.0) * 1000.0 / args.speed) as u64;
    let pacing = Pacing {
        epoch_ms,
        speed: args.speed,
        grace_ms: 0,
        linger: 0.0,
    };
    let started = std::time::Instant::now();
    let (run, timing) =
        match crate::robot::run_robots_paced(&robots, &cfg, &mut store, Some(&pacing), &kills) {
            Ok(x) => x,
            Err(e) => return fail(2, e),
        };
    let wall_s = started.elapsed().as_secs_f64();
    // The same robots in-process with a memory store: the reference decision.
    let reference = run_robots(
        &robots
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let mut r = r.clone();
                if let Some(k) = kills.iter().find(|k| k.0 == i) {
                    r.frames.retain(|f| f.t < k.1);
                }
                r
            })
            .collect::<Vec<_>>(),
        &cfg,
        &mut MemoryStore::new(),
    )
    .ok()
    .map(|r| r.decision());
    let (group, command, agreed) = run.decision();
    let mut lags = timing.lag_ms.clone();
    lags.sort_by(|a, b| a.total_cmp(b));
    let pct = |q: f64| -> f64 {
        if lags.is_empty() {
            0.0
        } else {
            lags[((lags.len() - 1) as f64 * q).round() as usize]
        }
    };
    let decided = run
        .robots
        .iter()
        .filter(|r| !r.outcomes().is_empty())
        .count();
    let killed: Vec<&str> = kills.iter().map(|k| robots[k.0].id.as_str()).collect();
    let correct = truth.as_ref().map(|t| {
        let mut want = t.selected.clone();
        want.sort();
        // A robot killed before the circle ended cannot have posted: the
        // right group is then the intended one without it.
        let killed_early: Vec<&str> = kills
            .iter()
            .filter(|k| k.1 < t.circle.1)
            .map(|k| robots[k.0].id.as_str())
            .collect();
        let live: Vec<String> = want
            .iter()
            .filter(|id| !killed_early.contains(&id.as_str()))
            .cloned()
            .collect();
        json!({"group": live == group, "command": Some(t.command) == command,
               "intended": want, "intended_without_killed_before_circle_end": live,
               "intended_command": t.command, "circle_end": t.circle.1})
    });
    let rep = json!({
        "round_name": round,
        "store": crate::store::redact_url(&args.store),
        "robots": robots.len(),
        "killed": killed,
        "decided": decided,
        "selected": group,
        "command": command,
        "agreed": agreed,
        "correct": correct,
        "same_as_in_process": reference.as_ref().map(|r| r.0 == group && r.1 == command),
        "store_error": store.error.as_ref().map(|e| e.1.to_string()),
        "refused_records": store.inner.refused,
        "timing": {
            "wall_s": wall_s,
            "last_frame_to_all_ms": timing.last_frame_to_all_ms,
            "decision_spread_ms": timing.spread_ms,
            "lag_ms_median": pct(0.5),
            "lag_ms_p99": pct(0.99),
            "lag_ms_max": pct(1.0),
            "events": timing.events,
            "late_events": timing.late_events,
        },
    });
    eprintln!(
        "gesturec circle-fleet: {} robots ({} killed), {} decided, group of {} {}, command {}, agreed {}; last frame to all robots knowing: {:.0} ms (decision lag median {:.0} ms, max {:.0} ms); {} of {} events late by > 100 ms",
        robots.len(),
        killed.len(),
        decided,
        group.len(),
        correct
            .as_ref()
            .map(|c| if c["group"] == true { "(correct)" } else { "(WRONG)" })
            .unwrap_or(""),
        command.map(|c| c.as_str()).unwrap_or("none"),
        agreed,
        timing.last_frame_to_all_ms,
        pct(0.5),
        pct(1.0),
        timing.late_events,
        timing.events
    );
    let code = if store.error.is_some() { 2 } else { 0 };
    match write_out(&args.out, &rep) {
        Ok(()) if code == 0 => ExitCode::SUCCESS,
        Ok(()) => ExitCode::from(code),
        Err(e) => fail(2, e),
    }
}

/// Run one of the circle subcommands.
pub fn run(cmd: Command) -> ExitCode {
    match cmd {
        Command::Circle(a) => circle(a),
        Command::CircleRobot(a) => circle_robot(a),
        Command::CircleFleet(a) => circle_fleet(a),
        Command::CircleSynth(a) => circle_synth(a),
        Command::CircleEval(a) => circle_eval(a),
    }
}
