//! Command line: `tactile`, `tactile-eval`, `tactile-synth`.
//!
//! Takes: parsed arguments (clap derive; the main `gesturec` binary flattens
//! [`Command`] into its own subcommands).
//! Gives: JSON-line events on stdout (or `-o FILE`), bad input lines on
//! stderr with their line numbers, and exit codes 0 (ok), 1 (input rejected:
//! no usable sample at all), 2 (usage or I/O error, bad configuration).
//! Must never: panic on outside input or drop a bad line silently.

use crate::agents::Config;
use crate::engine::{Event, RunOptions, Session};
use crate::eval::{evaluate, summary, EvalOptions};
use crate::forces::{to_jsonl, Item, Reader};
use crate::operator::{synthesize, Goal, OperatorConfig};
use crate::trajectory::{Params, Shape};
use std::io::{BufRead, BufReader, Read, Write};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(clap::Subcommand, Debug)]
pub enum Command {
    /// Interpret tactile nudges: read a force stream recorded while the robot
    /// runs the given trajectory, and write the recognised nudges, the shape
    /// and parameter changes they cause, and the final trajectory, as JSON lines.
    #[command(after_help = "Events: nudge, filtered, shape, param, agent, trace (with --trace), final.
        Bad lines are reported on stderr as FILE:LINE and skipped; the final event counts them (bad_samples).
        Exit codes: 0 ok, 1 input rejected (no usable sample at all), 2 usage or I/O error.
        See docs/tactile.md for the trajectory contract, the agents and the configuration file.")]
    Tactile(TactileArgs),
    /// Measure the agents with a simulated operator over many seeded trials:
    /// share of trials ending in the desired shape and parameters, mean
    /// nudges per change, and false changes during steady runs without nudges.
    TactileEval(TactileEvalArgs),
    /// Write a force stream (JSON lines) of a simulated operator nudging the
    /// robot from one trajectory toward another, to try `gesturec tactile` on.
    TactileSynth(TactileSynthArgs),
}

/// The running trajectory (shared by `tactile` and `tactile-synth`).
#[derive(clap::Args, Debug, Clone)]
pub struct TrajectoryArgs {
    /// Trajectory family the robot is running at t = 0: rectangle, triangle, cross, pickplace or null.
    #[arg(long)]
    pub shape: Shape,
    /// Width w in metres (x extent).
    #[arg(long)]
    pub width: f64,
    /// Height h in metres (z extent).
    #[arg(long)]
    pub height: f64,
    /// Arm thickness t of the cross in metres (for the cross it must be smaller than width and
    /// height; on a switch to the cross a thickness that does not fit becomes half the smaller one).
    #[arg(long, default_value_t = 0.06)]
    pub thickness: f64,
    /// Centre of the trajectory as "x,z" in metres.
    #[arg(long, default_value = "0,0", value_parser = parse_point, allow_hyphen_values = true)]
    pub center: [f64; 2],
    /// Path speed in m/s.
    #[arg(long, default_value_t = 0.1)]
    pub speed: f64,
}

impl TrajectoryArgs {
    pub fn params(&self) -> Params {
        Params {
            center: self.center,
            width: self.width,
            height: self.height,
            thickness: self.thickness,
            speed: self.speed,
        }
    }
}

#[derive(clap::Args, Debug)]
pub struct TactileArgs {
    #[command(flatten)]
    pub trajectory: TrajectoryArgs,
    /// Force stream: JSON lines {"t": s, "f": [fx, fy, fz]} in newtons, in the
    /// trajectory frame (fy ignored); "-" reads standard input. Lines may also
    /// be {"t": s, "remove_agent": NAME} or {"t": s, "add_agent": {...}}.
    pub forces: PathBuf,
    /// Also write every agent's confidence over time ("trace" events).
    #[arg(long)]
    pub trace: bool,
    /// Interval of the trace events in seconds (they are also written at every nudge).
    #[arg(long, default_value_t = 0.05)]
    pub trace_every: f64,
    /// Agent configuration file (JSON, see docs/tactile.md); default: the bundled config/agents.json.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Start without this agent (repeatable), e.g. --without confusion.
    #[arg(long = "without", value_name = "AGENT")]
    pub without: Vec<String>,
    /// Write the events to this file instead of standard output.
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
}

#[derive(clap::Args, Debug)]
pub struct TactileEvalArgs {
    /// Number of seeded operator trials (each: one shape change or one or two parameter steps).
    #[arg(long, default_value_t = 400)]
    pub trials: usize,
    /// Seed of the whole evaluation (same seed, same figures).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Number of steady runs without nudges (sensor noise and filtered task contacts only).
    #[arg(long, default_value_t = 20)]
    pub steady_runs: usize,
    /// Length of each steady run in seconds.
    #[arg(long, default_value_t = 120.0)]
    pub steady_seconds: f64,
    /// A trial gives up after this many nudges.
    #[arg(long, default_value_t = 20)]
    pub max_nudges: usize,
    /// Agent configuration file; default: the bundled one.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Multiply the operator's timing, place, direction and sensor noise by this factor.
    #[arg(long, default_value_t = 1.0)]
    pub noise_scale: f64,
    /// Print the report as JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Also write one JSON line per trial to this file.
    #[arg(long)]
    pub trials_out: Option<PathBuf>,
    /// Exit with code 1 unless >= 95% of trials are correct, nudges/change <= 3 and false changes = 0.
    #[arg(long)]
    pub check: bool,
}

#[derive(clap::Args, Debug)]
pub struct TactileSynthArgs {
    #[command(flatten)]
    pub trajectory: TrajectoryArgs,
    /// Desired family (default: the starting one).
    #[arg(long)]
    pub to_shape: Option<Shape>,
    /// Desired width (default: the starting one); reached in steps of 0.05 m.
    #[arg(long)]
    pub to_width: Option<f64>,
    /// Desired height (default: the starting one); reached in steps of 0.05 m.
    #[arg(long)]
    pub to_height: Option<f64>,
    /// Desired cross thickness (default: the starting one); steps of 0.02 m.
    #[arg(long)]
    pub to_thickness: Option<f64>,
    /// Then go on to this family (repeatable; each 3 s after the previous goal is reached).
    #[arg(long = "then-shape", value_name = "SHAPE")]
    pub then_shape: Vec<Shape>,
    /// Seed of the operator's noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Sample rate in Hz.
    #[arg(long, default_value_t = 100.0)]
    pub rate: f64,
    /// Length of the stream in seconds.
    #[arg(long, default_value_t = 40.0)]
    pub duration: f64,
    /// Write to this file instead of standard output.
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
}

fn parse_point(s: &str) -> Result<[f64; 2], String> {
    let parts: Vec<&str> = s.split(',').map(|p| p.trim()).collect();
    if parts.len() != 2 {
        return Err(format!("expected \"x,z\", got '{s}'"));
    }
    let x: f64 = parts[0].parse().map_err(|_| format!("bad number '{}'", parts[0]))?;
    let z: f64 = parts[1].parse().map_err(|_| format!("bad number '{}'", parts[1]))?;
    if !x.is_finite() || !z.is_finite() {
        return Err("centre must be finite".into());
    }
    Ok([x, z])
}

fn load_config(path: &Option<PathBuf>) -> Result<Config, String> {
    match path {
        None => Config::from_json(crate::agents::DEFAULT_CONFIG),
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| format!("cannot read config {}: {e}", p.display()))?;
            Config::from_json(&text).map_err(|e| format!("{}: {e}", p.display()))
        }
    }
}

fn open_output(path: &Option<PathBuf>) -> Result<Box<dyn Write>, String> {
    Ok(match path {
        None => Box::new(std::io::BufWriter::new(std::io::stdout())),
        Some(p) => Box::new(std::io::BufWriter::new(
            std::fs::File::create(p).map_err(|e| format!("cannot create {}: {e}", p.display()))?,
        )),
    })
}

fn usage_error(msg: &str) -> ExitCode {
    eprintln!("error: {msg}");
    ExitCode::from(2)
}

pub fn run(cmd: Command) -> ExitCode {
    match cmd {
        Command::Tactile(a) => run_tactile(a),
        Command::TactileEval(a) => run_eval(a),
        Command::TactileSynth(a) => run_synth(a),
    }
}

fn run_tactile(a: TactileArgs) -> ExitCode {
    let config = match load_config(&a.config) {
        Ok(c) => c,
        Err(e) => return usage_error(&e),
    };
    let params = a.trajectory.params();
    if let Err(e) = params.validate_for(a.trajectory.shape) {
        return usage_error(&e);
    }
    if !(a.trace_every.is_finite() && a.trace_every >= 0.0) {
        return usage_error("--trace-every must be >= 0");
    }
    let options = RunOptions {
        trace: if a.trace { Some(a.trace_every) } else { None },
    };
    let mut session = match Session::new(a.trajectory.shape, params, &config, options) {
        Ok(s) => s,
        Err(e) => return usage_error(&e),
    };
    for name in &a.without {
        if !session.network_mut().remove(name) {
            return usage_error(&format!("--without {name}: no such agent in the configuration"));
        }
    }
    let label = a.forces.display().to_string();
    let input: Box<dyn Read> = if label == "-" {
        Box::new(std::io::stdin())
    } else {
        match std::fs::File::open(&a.forces) {
            Ok(f) => Box::new(f),
            Err(e) => return usage_error(&format!("cannot read {label}: {e}")),
        }
    };
    let mut out = match open_output(&a.output) {
        Ok(o) => o,
        Err(e) => return usage_error(&e),
    };
    let mut reader = Reader::new();
    let mut events: Vec<Event> = Vec::new();
    let mut good = 0usize;
    let mut bad = 0usize;
    let mut write_err: Option<String> = None;
    let flush = |events: &mut Vec<Event>, out: &mut Box<dyn Write>, write_err: &mut Option<String>| {
        for e in events.drain(..) {
            if write_err.is_none() {
                if let Err(err) = writeln!(out, "{}", e.to_json()) {
                    *write_err = Some(err.to_string());
                }
            }
        }
    };
    for (idx, line) in BufReader::new(input).split(b'\n').enumerate() {
        let bytes = match line {
            Ok(b) => b,
            Err(e) => return usage_error(&format!("reading {label}: {e}")),
        };
        let text = String::from_utf8_lossy(&bytes);
        match reader.parse_line(&text) {
            Ok(Some(item)) => {
                if matches!(item, Item::Sample(_)) {
                    good += 1;
                }
                session.push_item(&item, &mut events);
            }
            Ok(None) => {}
            Err(b) => {
                bad += 1;
                session.bad_samples = bad;
                eprintln!("{label}:{}: skipped: {}", idx + 1, b.reason);
            }
        }
        flush(&mut events, &mut out, &mut write_err);
        if write_err.is_some() {
            break;
        }
    }
    session.finish(&mut events);
    flush(&mut events, &mut out, &mut write_err);
    if let Err(e) = out.flush() {
        return usage_error(&format!("writing output: {e}"));
    }
    if let Some(e) = write_err {
        return usage_error(&format!("writing output: {e}"));
    }
    if good == 0 && bad > 0 {
        eprintln!("error: {label}: no usable force sample ({bad} bad lines)");
        return ExitCode::from(1);
    }
    ExitCode::SUCCESS
}

fn run_eval(a: TactileEvalArgs) -> ExitCode {
    let config = match load_config(&a.config) {
        Ok(c) => c,
        Err(e) => return usage_error(&e),
    };
    if !(a.steady_seconds.is_finite() && a.steady_seconds >= 0.0) {
        return usage_error("--steady-seconds must be >= 0");
    }
    if !(a.noise_scale.is_finite() && a.noise_scale >= 0.0) {
        return usage_error("--noise-scale must be >= 0");
    }
    let mut operator = OperatorConfig::default();
    operator.timing_sd *= a.noise_scale;
    operator.place_sd *= a.noise_scale;
    operator.direction_sd *= a.noise_scale;
    operator.noise_sd *= a.noise_scale;
    let opts = EvalOptions {
        operator,
        trials: a.trials,
        seed: a.seed,
        steady_runs: a.steady_runs,
        steady_seconds: a.steady_seconds,
        max_nudges: a.max_nudges.max(1),
        config,
        ..EvalOptions::default()
    };
    let (report, trials) = match evaluate(&opts) {
        Ok(r) => r,
        Err(e) => return usage_error(&e),
    };
    if let Some(p) = &a.trials_out {
        let mut text = String::new();
        for t in &trials {
            text.push_str(&serde_json::to_string(t).unwrap_or_default());
            text.push('\n');
        }
        if let Err(e) = std::fs::write(p, text) {
            return usage_error(&format!("cannot write {}: {e}", p.display()));
        }
    }
    let text = if a.json {
        format!("{}\n", serde_json::to_string_pretty(&report).unwrap_or_default())
    } else {
        summary(&report)
    };
    let mut stdout = std::io::stdout();
    if let Err(e) = stdout.write_all(text.as_bytes()).and_then(|_| stdout.flush()) {
        return usage_error(&format!("writing output: {e}"));
    }
    let met = report.correct_share >= 0.95 && report.nudges_per_change <= 3.0 && report.steady.false_changes == 0;
    if a.check && !met {
        eprintln!("goals not met (>= 95% correct, <= 3 nudges per change, 0 false changes)");
        return ExitCode::from(1);
    }
    ExitCode::SUCCESS
}

fn run_synth(a: TactileSynthArgs) -> ExitCode {
    let params = a.trajectory.params();
    if let Err(e) = params.validate_for(a.trajectory.shape) {
        return usage_error(&e);
    }
    if !(a.rate.is_finite() && a.rate > 0.0 && a.rate <= 10_000.0) {
        return usage_error("--rate must be in (0, 10000] Hz");
    }
    if !(a.duration.is_finite() && a.duration > 0.0 && a.duration <= 3600.0) {
        return usage_error("--duration must be in (0, 3600] s");
    }
    let goal = Goal {
        shape: a.to_shape.unwrap_or(a.trajectory.shape),
        width: a.to_width.unwrap_or(params.width),
        height: a.to_height.unwrap_or(params.height),
        thickness: a.to_thickness.unwrap_or(params.thickness),
    };
    let mut goals = vec![goal];
    for s in &a.then_shape {
        goals.push(Goal { shape: *s, ..goal });
    }
    let config = Config::default_config();
    let samples = match synthesize(
        a.trajectory.shape,
        params,
        &goals,
        &config,
        OperatorConfig::default(),
        a.seed,
        a.rate,
        a.duration,
    ) {
        Ok(s) => s,
        Err(e) => return usage_error(&e),
    };
    let mut out = match open_output(&a.output) {
        Ok(o) => o,
        Err(e) => return usage_error(&e),
    };
    if let Err(e) = out.write_all(to_jsonl(&samples).as_bytes()).and_then(|_| out.flush()) {
        return usage_error(&format!("writing output: {e}"));
    }
    ExitCode::SUCCESS
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points() {
        assert_eq!(parse_point("0,0").unwrap(), [0.0, 0.0]);
        assert_eq!(parse_point("-0.1, 0.25").unwrap(), [-0.1, 0.25]);
        assert!(parse_point("1").is_err());
        assert!(parse_point("a,b").is_err());
        assert!(parse_point("inf,0").is_err());
    }
}
