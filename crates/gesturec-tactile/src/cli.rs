//! Command line: `tactile`, `tactile-eval`, `tactile-synth`.
//!
//! Takes: parsed arguments (clap derive; the main `gesturec` binary flattens
//! [`Command`] into its own subcommands).
//! Gives: JSON-line events on stdout (flushed after every input line that
//! produced any) or `-o FILE` (written whole or not at all), coded
//! diagnostics on stderr naming their file, line and column, and exit codes
//! 0 (ok), 1 (input rejected: bad configuration, a line over the cap, no
//! usable sample at all), 2 (usage or I/O error).
//! Must never: panic on outside input, drop a bad line silently, open an
//! output that is one of its inputs, or read without a cap.

use crate::agents::Config;
use crate::diag::{Code, Diagnostic};
use crate::engine::{Event, RunOptions, Session};
use crate::eval::{evaluate, summary, EvalOptions};
use crate::files::{
    check_distinct, read_capped, read_line, Line, Output, DEFAULT_MAX_FILE_BYTES,
    DEFAULT_MAX_LINE_BYTES,
};
use crate::forces::{to_jsonl, Item, Reader};
use crate::operator::{synthesize, Goal, OperatorConfig};
use crate::trajectory::{Params, Shape};
use std::collections::BTreeMap;
use std::io::{BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(clap::Subcommand, Debug)]
pub enum Command {
    /// Interpret tactile nudges: read a force stream recorded while the robot
    /// runs the given trajectory, and write the recognised nudges, the shape
    /// and parameter changes they cause, and the final trajectory, as JSON lines.
    #[command(
        after_help = "Events: nudge, filtered, shape, param, agent, trace (with --trace), final.
        Bad lines are reported on stderr as FILE:LINE:COL: error[CODE] and skipped; the final event counts them (bad_samples).
        Exit codes: 0 ok, 1 input rejected (bad configuration, a line over the cap, no usable sample at all), 2 usage or I/O error.
        See docs/tactile.md for the trajectory contract, the agents and the configuration file."
    )]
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
    /// Write the events to this file instead of standard output (through a
    /// temporary file renamed at the end; refused if it is one of the inputs).
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
    /// Longest force-stream line accepted, in bytes.
    #[arg(long, default_value_t = DEFAULT_MAX_LINE_BYTES, value_name = "BYTES")]
    pub max_line_bytes: usize,
    /// Largest configuration file accepted, in bytes.
    #[arg(long, default_value_t = DEFAULT_MAX_FILE_BYTES, value_name = "BYTES")]
    pub max_config_bytes: u64,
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
    /// Largest configuration file accepted, in bytes.
    #[arg(long, default_value_t = DEFAULT_MAX_FILE_BYTES, value_name = "BYTES")]
    pub max_config_bytes: u64,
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
    let x: f64 = parts[0]
        .parse()
        .map_err(|_| format!("bad number '{}'", parts[0]))?;
    let z: f64 = parts[1]
        .parse()
        .map_err(|_| format!("bad number '{}'", parts[1]))?;
    if !x.is_finite() || !z.is_finite() {
        return Err("centre must be finite".into());
    }
    Ok([x, z])
}

fn load_config(path: &Option<PathBuf>, cap: u64) -> Result<Config, Diagnostic> {
    match path {
        None => Config::from_json(crate::agents::DEFAULT_CONFIG)
            .map_err(|d| d.in_file("bundled config/agents.json")),
        Some(p) => {
            let bytes = read_capped(p, cap, "--max-config-bytes")?;
            Config::from_bytes(&bytes).map_err(|d| d.in_file(&p.display().to_string()))
        }
    }
}

fn fail(d: &Diagnostic) -> ExitCode {
    eprintln!("{d}");
    ExitCode::from(d.exit())
}

fn usage(msg: &str) -> Diagnostic {
    Diagnostic::new(Code::Usage, msg)
}

pub fn run(cmd: Command) -> ExitCode {
    let r = match cmd {
        Command::Tactile(a) => run_tactile(a),
        Command::TactileEval(a) => run_eval(a),
        Command::TactileSynth(a) => run_synth(a),
    };
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(d) => fail(&d),
    }
}

/// Bad lines shown per code before the rest are only counted.
const SHOWN_PER_CODE: usize = 10;

fn run_tactile(a: TactileArgs) -> Result<(), Diagnostic> {
    let params = a.trajectory.params();
    params
        .validate_for(a.trajectory.shape)
        .map_err(|e| usage(&e))?;
    if !(a.trace_every.is_finite() && a.trace_every >= 0.0) {
        return Err(usage("--trace-every must be >= 0"));
    }
    if a.max_line_bytes == 0 {
        return Err(usage("--max-line-bytes must be > 0"));
    }
    let label = a.forces.display().to_string();
    let stdin = label == "-";
    if let Some(o) = &a.output {
        let mut inputs: Vec<&Path> = Vec::new();
        if !stdin {
            inputs.push(&a.forces);
        } else if cfg!(unix) {
            // standard input redirected from the output file is the same file too
            inputs.push(Path::new("/dev/stdin"));
        }
        if let Some(c) = &a.config {
            inputs.push(c);
        }
        check_distinct(o, &inputs)?;
    }
    let config = load_config(&a.config, a.max_config_bytes)?;
    let options = RunOptions {
        trace: if a.trace { Some(a.trace_every) } else { None },
    };
    let mut session =
        Session::new(a.trajectory.shape, params, &config, options).map_err(|e| usage(&e))?;
    for name in &a.without {
        if !session.network_mut().remove(name) {
            return Err(usage(&format!(
                "--without {name}: no such agent in the configuration"
            )));
        }
    }
    let input: Box<dyn Read> = if stdin {
        Box::new(std::io::stdin())
    } else {
        let f = std::fs::File::open(&a.forces).map_err(|e| {
            Diagnostic::new(Code::Read, format!("cannot read: {e}")).in_file(&label)
        })?;
        Box::new(f)
    };
    let mut input = BufReader::new(input);
    let mut out = Output::open(a.output.as_deref())?;
    let mut reader = Reader::new();
    let mut events: Vec<Event> = Vec::new();
    let mut good = 0usize;
    let mut bad = 0usize;
    let mut shown: BTreeMap<&'static str, usize> = BTreeMap::new();
    let mut buf = Vec::new();
    let mut line_no = 0usize;
    loop {
        let got = read_line(&mut input, &mut buf, a.max_line_bytes).map_err(|e| {
            Diagnostic::new(Code::Read, format!("cannot read: {e}")).in_file(&label)
        })?;
        line_no += 1;
        match got {
            Line::Eof => break,
            Line::TooLong => {
                return Err(Diagnostic::new(
                    Code::LineTooLong,
                    format!(
                        "line longer than the cap of {} bytes (raise it with --max-line-bytes); no output written beyond this line",
                        a.max_line_bytes
                    ),
                )
                .in_file(&label)
                .at(line_no, None));
            }
            Line::Line => {}
        }
        // A leading UTF-8 byte order mark (Windows editors) is no part of the first line.
        let line = if line_no == 1 {
            gesturec_fsio::strip_bom(&buf)
        } else {
            &buf[..]
        };
        match reader.parse_line(line) {
            Ok(Some(item)) => {
                if matches!(item, Item::Sample(_)) {
                    good += 1;
                }
                session.push_item(&item, &mut events);
            }
            Ok(None) => {}
            Err(d) => {
                bad += 1;
                session.bad_samples = bad;
                let n = shown.entry(d.code.as_str()).or_default();
                *n += 1;
                if *n <= SHOWN_PER_CODE {
                    eprintln!("{}; line skipped", d.in_file(&label));
                }
            }
        }
        if !events.is_empty() {
            for e in events.drain(..) {
                out.write(&format!("{}\n", e.to_json()))?;
            }
            out.flush_stdout()?;
        }
    }
    for (code, n) in &shown {
        if *n > SHOWN_PER_CODE {
            eprintln!(
                "{label}: note[{code}]: {} more lines skipped for the same reason",
                n - SHOWN_PER_CODE
            );
        }
    }
    session.finish(&mut events);
    for e in events.drain(..) {
        out.write(&format!("{}\n", e.to_json()))?;
    }
    out.flush_stdout()?;
    if good == 0 && bad > 0 {
        return Err(Diagnostic::new(
            Code::NoSample,
            format!("no usable force sample ({bad} bad lines)"),
        )
        .in_file(&label));
    }
    out.commit()
}

fn run_eval(a: TactileEvalArgs) -> Result<(), Diagnostic> {
    if !(a.steady_seconds.is_finite() && (0.0..=86_400.0).contains(&a.steady_seconds)) {
        return Err(usage("--steady-seconds must be in [0, 86400]"));
    }
    if !(a.noise_scale.is_finite() && a.noise_scale >= 0.0) {
        return Err(usage("--noise-scale must be >= 0"));
    }
    if let (Some(o), Some(c)) = (&a.trials_out, &a.config) {
        check_distinct(o, &[c])?;
    }
    let config = load_config(&a.config, a.max_config_bytes)?;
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
    let (report, trials) = evaluate(&opts).map_err(|e| usage(&e))?;
    if let Some(p) = &a.trials_out {
        let mut o = Output::open(Some(p))?;
        for t in &trials {
            o.write(&format!(
                "{}\n",
                serde_json::to_string(t).unwrap_or_default()
            ))?;
        }
        o.commit()?;
    }
    let text = if a.json {
        format!(
            "{}\n",
            serde_json::to_string_pretty(&report).unwrap_or_default()
        )
    } else {
        summary(&report)
    };
    let mut stdout = Output::open(None)?;
    stdout.write(&text)?;
    stdout.commit()?;
    let met = report.correct_share >= 0.95
        && report.nudges_per_change <= 3.0
        && report.steady.false_changes == 0;
    if a.check && !met {
        return Err(Diagnostic::new(
            Code::GoalMissed,
            "goals not met (>= 95% correct, <= 3 nudges per change, 0 false changes)",
        ));
    }
    Ok(())
}

fn run_synth(a: TactileSynthArgs) -> Result<(), Diagnostic> {
    let params = a.trajectory.params();
    params
        .validate_for(a.trajectory.shape)
        .map_err(|e| usage(&e))?;
    if !(a.rate.is_finite() && a.rate > 0.0 && a.rate <= 10_000.0) {
        return Err(usage("--rate must be in (0, 10000] Hz"));
    }
    if !(a.duration.is_finite() && a.duration > 0.0 && a.duration <= 3600.0) {
        return Err(usage("--duration must be in (0, 3600] s"));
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
    let samples = synthesize(
        a.trajectory.shape,
        params,
        &goals,
        &config,
        OperatorConfig::default(),
        a.seed,
        a.rate,
        a.duration,
    )
    .map_err(|e| usage(&e))?;
    let mut out = Output::open(a.output.as_deref())?;
    out.write(&to_jsonl(&samples))?;
    out.commit()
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
