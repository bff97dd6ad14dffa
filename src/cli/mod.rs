//! The command line: argument parsing, dispatch, exit codes.
//!
//! Takes: the process arguments.
//! Gives: one subcommand run, its output on stdout (or `-o`), diagnostics on
//! stderr, and the exit code: 0 ok, 1 the input was rejected, 2 usage or I/O error.
//! Must never: hold pipeline logic (that lives in the library's stage modules)
//! or panic on bad input.

mod bench_session;
mod check_session;
mod classify;
mod compile;
mod simulate;
mod eval_classifier;
mod eval_tokens;
mod synth;
mod tokens;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// gesturec: compile hand gestures (landmark streams or `.gest` scripts) into robot programs.
#[derive(Parser, Debug)]
#[command(name = "gesturec", version, about, long_about = None, propagate_version = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Compile a `.gest` script or a landmark session: print its tokens, AST, IR, BehaviorTree XML or listing.
    Compile(compile::CompileArgs),
    /// Run a program on a scene and write the final scene (gesturec-scene JSON).
    Simulate(simulate::SimulateArgs),
    #[command(flatten)]
    Tactile(gesturec_tactile::cli::Command),
    #[command(flatten)]
    Circle(gesturec_circle::cli::Command),
    /// Write a labelled synthetic training set of hand poses (features, optionally landmarks).
    SynthPoses(synth::SynthPosesArgs),
    /// Turn a `.gest` script into a realistic synthetic landmark session (gesturec-session JSONL).
    Synth(synth::SynthArgs),
    /// Write a synthetic session of idle and thinking motion with no intended gesture.
    SynthIdle(synth::SynthIdleArgs),
    /// Measure the pose classifier on held-out synthetic hands: accuracy, latency, throughput.
    EvalClassifier(eval_classifier::EvalClassifierArgs),
    /// Print a landmark session's gesture tokens as `.gest` text (times in comments).
    Tokens(tokens::TokensArgs),
    /// Write per-frame, per-hand pose probabilities of a landmark session as JSON lines.
    Classify(classify::ClassifyArgs),
    /// Measure token accuracy, latency and false tokens on synthesized sessions.
    EvalTokens(eval_tokens::EvalTokensArgs),
    /// Measure the landmark pipeline's throughput and memory on a long synthesized session.
    BenchSession(bench_session::BenchSessionArgs),
    /// Check that a landmark session performs a known `.gest` script (same program: exit 0).
    CheckSession(check_session::CheckSessionArgs),
}

/// A failure of a subcommand, mapped to the exit code.
#[derive(Debug)]
pub enum Failure {
    /// The input was read but rejected (diagnostics were already printed): exit 1.
    Rejected,
    /// Usage or I/O error, with its message: exit 2.
    Usage(String),
}

impl Failure {
    pub fn io(path: &std::path::Path, e: std::io::Error) -> Failure {
        Failure::Usage(format!("cannot read or write {}: {e}", path.display()))
    }
}

pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let result = match cli.command {
        Command::Compile(a) => compile::run(a),
        Command::Simulate(a) => simulate::run(a),
        // The member crates map their own failures to exit codes.
        Command::Tactile(c) => return gesturec_tactile::cli::run(c),
        Command::Circle(c) => return gesturec_circle::cli::run(c),
        Command::SynthPoses(a) => synth::run_poses(a),
        Command::Synth(a) => synth::run_session(a),
        Command::SynthIdle(a) => synth::run_idle(a),
        Command::EvalClassifier(a) => eval_classifier::run(a),
        Command::Tokens(a) => tokens::run(a),
        Command::Classify(a) => classify::run(a),
        Command::EvalTokens(a) => eval_tokens::run(a),
        Command::BenchSession(a) => bench_session::run(a),
        Command::CheckSession(a) => check_session::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Rejected) => ExitCode::from(1),
        Err(Failure::Usage(msg)) => {
            eprintln!("error: {msg}");
            ExitCode::from(2)
        }
    }
}

/// Writes `text` to `-o PATH` or stdout.
pub fn write_output(output: Option<&std::path::Path>, text: &str) -> Result<(), Failure> {
    use std::io::Write;
    match output {
        Some(p) => std::fs::write(p, text).map_err(|e| Failure::io(p, e)),
        None => {
            let mut out = std::io::stdout().lock();
            out.write_all(text.as_bytes()).map_err(|e| Failure::Usage(format!("cannot write to stdout: {e}")))
        }
    }
}
